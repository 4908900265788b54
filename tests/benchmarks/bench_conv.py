"""Speed of one DQN update of the MinAtar network (``pixels.MINATAR``), batch 32.

The network: a 3×3 convolution of 16 filters on 10×10×4 bool frames, the Q head
(dense 128, ReLU, 3 Q-values) and the linear policy head on the convolution's
output; one update = minibatch draw, the target through the target networks,
Huber TD loss into encoder and Q head, the policy head's cross-entropy,
per-tensor clipping, centered RMSprop steps. Frames are random (5 % of pixels
on, about MinAtar Breakout's density); the speed does not depend on them.

Run:  python tests/benchmarks/bench_conv.py [--updates 2000] [--dtype float32]
                                            [--torch-python PATH/TO/venv/bin/python]
      python tests/benchmarks/bench_conv.py --denormals

``--denormals`` times one RMSprop step of a vector of 132,000 float32
parameters (the Q head has 131,587) with normal moments,
with moments decayed into the denormal range (what a dead ReLU unit's moments
become after some 1,700 steps without gradient at α = 0.95), and after
RMSprop's flush, which sets those to 0.

With ``--torch-python`` the same update is timed in PyTorch (CPU, 1 thread,
same dtype; ``torch_reference.py minatar``) between two runs of ours, and the
ratio printed. Run it with one BLAS thread (``OPENBLAS_NUM_THREADS=1``), as
the experiments' workers do; it sets that itself before NumPy is imported.
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

from mini_drlcma.variants.pixels import MINATAR, PixelDQN  # noqa: E402


class FramesOnly(gym.Env):
    """Just MinAtar Breakout's spaces: DQN reads nothing else of the env here."""
    observation_space = gym.spaces.Box(0, 1, (10, 10, 4), bool)
    action_space = gym.spaces.Discrete(3)


def bench_ours(updates, dtype):
    agent = PixelDQN(FramesOnly(), dataclasses.replace(MINATAR, dtype=dtype), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for _ in range(10_000):
        agent.buffer.add(rng.random((10, 10, 4)) < 0.05, int(rng.integers(3)), rng.random(),
                         rng.random((10, 10, 4)) < 0.05, rng.random() < 0.02)
    for _ in range(100):
        agent.update()
    start = time.perf_counter()
    for _ in range(updates):
        agent.update()
    return (time.perf_counter() - start) / updates * 1e6


def bench_denormals(steps=300, n=132_000):
    """µs per RMSprop step: moments normal, denormal (flush off), flushed."""
    from mini_drlcma.variants.pixels import RMSprop
    times = {}
    for label, value in (("normal moments", 1e-3), ("denormal moments", 1e-39),
                         ("flushed moments", 1e-39)):
        p, g = np.zeros(n, np.float32), np.zeros(n, np.float32)
        g[:1000] = 1e-3                      # most parameters get no gradient
        opt = RMSprop(p)
        opt.v[:], opt.g_mean[:] = value, value
        if label == "flushed moments":
            opt.t = opt.FLUSH_EVERY - 1
            opt.step(p, g)                   # this step flushes
        opt.FLUSH_EVERY = 10**9              # no flush while timing
        start = time.perf_counter()
        for _ in range(steps):
            opt.step(p, g)
        times[label] = (time.perf_counter() - start) / steps * 1e6
    return times


def bench_torch(python, updates, dtype):
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "torch_reference.py")
    out = subprocess.run([python, script, "minatar", "--dtype", dtype, "--updates", str(updates)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])["update_us"]


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--updates", type=int, default=2000)
    parser.add_argument("--dtype", default="float32", choices=["float32", "float64"])
    parser.add_argument("--torch-python", help="an interpreter with torch installed")
    parser.add_argument("--denormals", action="store_true",
                        help="time RMSprop steps with denormal moments instead")
    args = parser.parse_args()
    if args.denormals:
        for label, us in bench_denormals().items():
            print(f"RMSprop step, 132,000 float32 parameters, {label}: {us:.0f} µs")
        sys.exit(0)
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}, dtype {args.dtype}, "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    ours = bench_ours(args.updates, args.dtype)
    print(f"mini_drlcma: {ours:.0f} µs per MinAtar DQN update (batch 32)")
    if args.torch_python:
        ref = bench_torch(args.torch_python, args.updates, args.dtype)
        again = bench_ours(args.updates, args.dtype)
        print(f"PyTorch:     {ref:.0f} µs per update")
        print(f"mini_drlcma again: {again:.0f} µs per update")
        print(f"ratio (PyTorch / mean of our two runs): {ref / ((ours + again) / 2):.2f}x faster here")
