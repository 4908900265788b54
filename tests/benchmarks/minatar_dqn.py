"""DQN alone on MinAtar Breakout, against the MinAtar paper's DQN at the same frames.

Two learners with the same settings (``pixels.MINATAR``), one seed per process
(one BLAS thread each, as the experiments):

- ``--act-on policy``: this package's DQN, as the pixel experiment's first phase
  runs it (acting on the perturbed policy head, target Q⁻(s̄', argmax π⁻));
- ``--act-on q``: plain DQN, as MinAtar's ``examples/dqn.py`` (ε-greedy on
  argmax Q, target max Q⁻, no parameter noise).

Prints per seed the mean training return (exploration on: what MinAtar's
learning curves plot) of the episodes ending in each 50k-frame window, and the
greedy test (100 episodes) of the final networks.

    python tests/benchmarks/minatar_dqn.py --act-on q --seeds 0 1 [--frames 500000]
"""

import argparse
import dataclasses

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401  (registers the MinAtar ids)
from mini_drlcma.evaluate import evaluate
from mini_drlcma.study.experiment import make_pool
from mini_drlcma.variants.pixels import MINATAR, PixelDQN, PlainDQN
from mini_drlcma.policy import Policy
from mini_drlcma.learner import episode_seed

WINDOW = 50_000


def train(seed, frames, act_on, env_id):
    env = gym.make(env_id)
    cfg = dataclasses.replace(MINATAR, max_steps=frames)
    agent = (PlainDQN if act_on == "q" else PixelDQN)(env, cfg, np.random.default_rng([seed, 1]))
    seeds, ends = np.random.default_rng([seed, 2]), []
    while agent.run_episode(episode_seed(seeds)) is not None:
        ends.append(agent.history.steps)
    if act_on == "q":   # the greedy policy of plain DQN: argmax Q
        p = agent.params
        policy = Policy(agent.encoder, dict(p["enc"].views), agent.q_head, dict(p["q"].views))
    else:
        policy = agent.policy()
    test = evaluate(env, policy.act, 100, seed=int(np.random.default_rng([seed, 4]).integers(2**31)))
    returns, ends = np.array(agent.history.returns[:len(ends)]), np.array(ends)
    windows = [float(returns[(ends > lo) & (ends <= lo + WINDOW)].mean())
               for lo in range(0, frames, WINDOW)]
    return windows, test.mean, test.std


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--act-on", choices=["policy", "q"], default="q")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    p.add_argument("--frames", type=int, default=500_000)
    p.add_argument("--env", default="MinAtar/Breakout-v1")
    a = p.parse_args()
    with make_pool(min(2, len(a.seeds))) as pool:
        runs = list(pool.map(train, a.seeds, [a.frames] * len(a.seeds),
                             [a.act_on] * len(a.seeds), [a.env] * len(a.seeds)))
    print(f"{a.env}, act_on={a.act_on}, {a.frames:,} frames; training return per "
          f"{WINDOW:,}-frame window, then the greedy test of the final networks (100 episodes)")
    for seed, (windows, mean, std) in zip(a.seeds, runs):
        print(f"seed {seed}: " + " ".join(f"{w:.2f}" for w in windows)
              + f" | test {mean:.2f} ± {std:.2f}")
    last = [w[-1] for w, _, _ in runs]
    print(f"last window, mean over seeds: {np.mean(last):.2f}; greedy test mean over seeds: "
          f"{np.mean([m for _, m, _ in runs]):.2f}")
