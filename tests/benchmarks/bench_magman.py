"""Magman speed: env steps per second with uniform random actions.

Run:  python tests/benchmarks/bench_magman.py [--episodes 200]
"""

import argparse
import time

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401  (registers the id)

if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=200)
    args = parser.parse_args()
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
