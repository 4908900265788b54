"""Speed of the paper's Magman DDPG networks: µs per update and per single-observation act.

Actor 2→64→64→4 (tanh out), critic (2+4)→64→64→1, tanh + layer norm, batch 64.
One update = minibatch draw, target computation, critic Huber step, actor
step through the critic's input gradient, two Adam steps, soft target updates.

Run:  python tests/benchmarks/bench_mlp.py [--updates 3000] [--dtype float32]
                                           [--torch-python PATH/TO/venv/bin/python]

With ``--torch-python`` the same update is timed in PyTorch (CPU, 1 thread,
same dtype; ``torch_reference.py``) in that interpreter, between two runs of
ours, and the ratio printed: torch lives in a venv of its own, never in the
package's dependencies.
"""

import argparse
import json
import os
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401
from mini_drlcma.ddpg import DDPG, DDPGConfig


def bench_ours(updates, dtype):
    env = gym.make("mini_drlcma/Magman-v0")
    agent = DDPG(env, DDPGConfig(dtype=dtype), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for _ in range(1000):
        agent.buffer.add(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 4), -rng.random(),
                         rng.uniform(-1, 1, 2), False)
    for _ in range(100):
        agent.update()
    start = time.perf_counter()
    for _ in range(updates):
        agent.update()
    per_update = (time.perf_counter() - start) / updates * 1e6
    policy, obs = agent.policy(), np.array([0.1, -0.2], dtype=dtype)
    start = time.perf_counter()
    for _ in range(updates):
        policy.act(obs)
    per_act = (time.perf_counter() - start) / updates * 1e6
    return per_update, per_act


def bench_torch(python, updates, dtype):
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "torch_reference.py")
    out = subprocess.run([python, script, "update", "--dtype", dtype, "--updates", str(updates)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--updates", type=int, default=3000)
    parser.add_argument("--dtype", default="float32", choices=["float32", "float64"])
    parser.add_argument("--torch-python", help="an interpreter with torch installed")
    args = parser.parse_args()
    print(f"numpy {np.__version__}, python {sys.version.split()[0]}, dtype {args.dtype}")
    up, act = bench_ours(args.updates, args.dtype)
    print(f"mini_drlcma: {up:.0f} µs per DDPG update, {act:.1f} µs per single-observation act")
    if args.torch_python:
        ref = bench_torch(args.torch_python, args.updates, args.dtype)
        up2, act2 = bench_ours(args.updates, args.dtype)
        print(f"PyTorch:     {ref['update_us']:.0f} µs per DDPG update, "
              f"{ref['act_us']:.1f} µs per single-observation act")
        print(f"mini_drlcma again: {up2:.0f} µs per update, {act2:.1f} µs per act")
        up, act = (up + up2) / 2, (act + act2) / 2
        print(f"ratio (PyTorch / mean of our two runs): update {ref['update_us'] / up:.2f}x, "
              f"act {ref['act_us'] / act:.2f}x faster here")
