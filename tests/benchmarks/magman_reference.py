"""The original Magman (CoR-control-benchmarks' ``MagmanBenchmark``, two RK4 steps of
0.01 s per action), run in the benchmark venv: its env steps per second on the given
random actions, and its next state from given states. Reads a JSON job on stdin,
prints JSON. Never imported by the package; ``bench_magman.py`` calls it.
"""

import json
import sys
import time

import numpy as np
from cor_control_benchmarks.control_benchmark import RewardType
from cor_control_benchmarks.magman import MagmanBenchmark

if __name__ == "__main__":
    job = json.load(sys.stdin)
    env = MagmanBenchmark(max_seconds=2.0, reward_type=RewardType.ABSOLUTE)
    actions = np.array(job["actions"])                       # (episodes, 100, 4) in [-1, 1]
    start = time.perf_counter()
    for episode in actions:
        env.reset()
        for a in episode:
            env.step(a)
    steps_per_second = actions.shape[0] * actions.shape[1] / (time.perf_counter() - start)
    env = MagmanBenchmark(max_seconds=2.0, reward_type=RewardType.ABSOLUTE, do_not_normalize=True)
    next_states = []
    for (x, v), a in zip(job["states"], job["state_actions"]):
        env.reset_to_specific_state(np.array([x, v]))
        env.step(0.3 * np.array(a) + 0.3)                    # squared currents u = 0.3 a + 0.3
        next_states.append([float(s) for s in env.true_state])
    json.dump({"steps_per_second": steps_per_second, "next_states": next_states}, sys.stdout)
