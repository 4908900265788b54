"""MinAtar's own DQN (``examples/dqn.py``, PyTorch) on Breakout, read as ``minatar_dqn.py`` reads ours.

Runs in the benchmark venv (torch and MinAtar installed there, never package
dependencies): the script is imported from a checkout of the MinAtar
repository given by ``--minatar``, its frame budget set to ``--frames``, and
its ``dqn`` function called unchanged, one seed per process (one torch
thread). Its settings are MinAtar's: the full action set of 6, sticky actions
0.1, difficulty ramping, ε 1 → 0.1 over 100k frames, a target copy every 1000
updates. ``dqn.py`` seeds nothing; here Python's, NumPy's and torch's
generators and the environment's are seeded from ``--seeds``.

Prints per seed the mean training return of the episodes ending in each
50k-frame window (``minatar_dqn.py``'s windows), and the frames per second.

    python tests/benchmarks/minatar_reference.py --minatar PATH/MinAtar --seeds 0 1 --frames 1000000
"""

import argparse
import importlib.util
import os
import random
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

WINDOW = 50_000


def train(minatar_dir, seed, frames, game):
    import torch
    torch.set_num_threads(1)
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    spec = importlib.util.spec_from_file_location("minatar_dqn_example",
                                                  os.path.join(minatar_dir, "examples", "dqn.py"))
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    script.NUM_FRAMES = frames
    env = script.Environment(game)
    env.seed(seed)
    out = os.path.join(tempfile.mkdtemp(), game)
    start = time.perf_counter()
    script.dqn(env, False, False, out)
    seconds = time.perf_counter() - start
    data = torch.load(out + "_data_and_weights")
    returns, ends = np.array(data["returns"]), np.array(data["frame_stamps"])
    windows = [float(returns[(ends > lo) & (ends <= lo + WINDOW)].mean())
               for lo in range(0, frames, WINDOW)]
    return windows, frames / seconds


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--minatar", required=True, help="a checkout of kenjyoung/MinAtar")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    p.add_argument("--frames", type=int, default=1_000_000)
    p.add_argument("--game", default="breakout")
    a = p.parse_args()
    if not os.path.exists(os.path.join(a.minatar, "examples", "dqn.py")):
        sys.exit(f"--minatar {a.minatar}: no examples/dqn.py there")
    with ProcessPoolExecutor(min(2, len(a.seeds))) as pool:
        runs = list(pool.map(train, [a.minatar] * len(a.seeds), a.seeds,
                             [a.frames] * len(a.seeds), [a.game] * len(a.seeds)))
    print(f"MinAtar examples/dqn.py, {a.game}, {a.frames:,} frames; training return per "
          f"{WINDOW:,}-frame window")
    for seed, (windows, fps) in zip(a.seeds, runs):
        print(f"seed {seed}: " + " ".join(f"{w:.2f}" for w in windows) + f" | {fps:.0f} frames/s")
    for frames in (500_000, 1_000_000):
        if frames <= a.frames:
            k = frames // WINDOW - 1
            print(f"window ending at {frames:,} frames, mean over seeds: "
                  f"{np.mean([w[k] for w, _ in runs]):.2f}")
