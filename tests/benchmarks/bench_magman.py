"""Magman's speed and accuracy, side by side with the original library in the same run.

Speed: env steps per second through ``gym.make`` (as rollouts use it) on the
same random actions: ours, the original (CoR-control-benchmarks'
``MagmanBenchmark`` in the benchmark venv, ``magman_reference.py``), ours again.
Accuracy: the largest one-step position error of each against a fine RK4
solution of the ODE (``tests/test_magman.py``'s reference, 2000 sub-steps),
from the same random states (|v| < 1 m/s) and actions.

    python tests/benchmarks/bench_magman.py --reference-python /work/benchvenv/bin/python
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401  (registers the id)
from mini_drlcma.magman import MagmanEnv

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from test_magman import reference_step  # noqa: E402  (RK4, 2000 sub-steps)


def our_speed(actions) -> float:
    env = gym.make("mini_drlcma/Magman-v0")
    start = time.perf_counter()
    for episode in actions:
        env.reset(seed=0)
        for a in episode:
            env.step(a)
    return actions.shape[0] * actions.shape[1] / (time.perf_counter() - start)


def our_next_states(states, state_actions) -> list:
    env = MagmanEnv()
    out = []
    for (x, v), a in zip(states, state_actions):
        env.reset(options={"true_state": (x, v)})
        env.step(a)
        out.append(env.true_state)
    return out


def worst_error(next_states, states, state_actions) -> float:
    """Largest |x − x_RK4| after one env step, over the states that stayed on the track."""
    worst = 0.0
    for (x1, _), (x0, v0), a in zip(next_states, states, state_actions):
        x_ref, _ = reference_step(x0, v0, 0.3 * np.asarray(a) + 0.3)
        if -0.035 < x_ref < 0.105:
            worst = max(worst, abs(x1 - x_ref))
    return worst


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--reference-python", required=True,
                        help="python of the benchmark venv with cor_control_benchmarks")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--states", type=int, default=200)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (args.episodes, 100, 4)).astype(np.float32)
    states = np.column_stack([rng.uniform(-0.03, 0.1, args.states),
                              rng.uniform(-1, 1, args.states)]).tolist()
    state_actions = rng.uniform(-1, 1, (args.states, 4)).tolist()
    ours = our_speed(actions)
    job = json.dumps({"actions": actions.tolist(), "states": states,
                      "state_actions": state_actions})
    done = subprocess.run([args.reference_python, str(HERE / "magman_reference.py")],
                          input=job, capture_output=True, text=True, check=True)
    original = json.loads(done.stdout)
    again = our_speed(actions)
    print(f"env steps/s through gym.make, {actions.shape[0] * 100} steps of random actions: "
          f"mini_drlcma {ours:,.0f}, original {original['steps_per_second']:,.0f}, "
          f"mini_drlcma again {again:,.0f}; ratio (mean of ours / original) "
          f"{(ours + again) / 2 / original['steps_per_second']:.2f}x")
    err_ours = worst_error(our_next_states(states, state_actions), states, state_actions)
    err_original = worst_error(original["next_states"], states, state_actions)
    print(f"largest one-step position error against RK4 (2000 sub-steps), {args.states} "
          f"random states: mini_drlcma {err_ours:.2e} m, original {err_original:.2e} m")
