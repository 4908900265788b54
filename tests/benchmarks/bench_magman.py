"""Magman speed (env steps per second, random actions) and accuracy against RK4.

Run:  python tests/benchmarks/bench_magman.py [--episodes 200] [--states 200]
"""

import argparse
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401  (registers the id)
from mini_drlcma.magman import MagmanEnv

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from test_magman import reference_step  # noqa: E402  (RK4, 2000 sub-steps)


def accuracy(states):
    """Largest one-step error over random states (|v| < 1 m/s) and actions."""
    env, rng = MagmanEnv(), np.random.default_rng(0)
    err_x = err_v = 0.0
    for _ in range(states):
        x0, v0, a = rng.uniform(-0.03, 0.1), rng.uniform(-1, 1), rng.uniform(-1, 1, 4)
        env.reset(options={"true_state": (x0, v0)})
        env.step(a)
        x_ref, v_ref = reference_step(x0, v0, 0.3 * a + 0.3)
        if -0.035 < x_ref < 0.105:  # not clipped at an edge
            err_x = max(err_x, abs(env.true_state[0] - x_ref))
            err_v = max(err_v, abs(env.true_state[1] - v_ref))
    print(f"one-step error vs RK4 (2000 sub-steps) over {states} random states: "
          f"max {err_x:.2e} m, {err_v:.2e} m/s")

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--states", type=int, default=200)
    args = parser.parse_args()
    accuracy(args.states)
    env = gym.make("mini_drlcma/Magman-v0")
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (args.episodes, 100, 4)).astype(np.float32)
    for label, wrapped in (("gym.make (with wrappers)", env), ("unwrapped MagmanEnv", env.unwrapped)):
        steps, returns = 0, []
        start = time.perf_counter()
        for ep in range(args.episodes):
            wrapped.reset(seed=ep)
            total = 0.0
            for a in actions[ep]:
                _, r, terminated, truncated, _ = wrapped.step(a)
                total += r
                steps += 1
            returns.append(total)
        secs = time.perf_counter() - start
        print(f"{label}: {steps / secs:,.0f} steps/s ({steps} steps in {secs:.2f} s); "
              f"mean return of these random actions {np.mean(returns):.3f}")
    off = gym.make("mini_drlcma/Magman-v0")
    off.reset(seed=0)
    print(f"all magnets off: return {sum(off.step(-np.ones(4))[1] for _ in range(100)):.3f}")
