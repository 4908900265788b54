"""Tutorial 5 — DQN with an explicit policy head on CartPole-v1.

Goal: see the discrete-action learner of [dB20]: a shared encoder s̄ = g(o),
a linear Q head and a linear policy head trained with cross-entropy to
predict argmax Q (its gradient stops at the encoder). The TD target uses the
target network's Q at the target *policy head's* action. Parameter noise
perturbs the policy head; σ adapts so that a fraction ε = 0.1 of the
episode's actions change (eq. 2).

Paper: [dB20] secs. 4.2–4.3, after Plappert et al. (2018). Output to
expect: returns climbing from ~20 to several hundred (σ is 0 during the
random warm-up), a best training return of 500, and a final policy head
that tests 500.0 at seed 1 after 30,000 steps (compared with that documented
value; it need not hold the 500: DQN's last policy can fall back between two
good ones, docs/results.md); the fraction of changed actions around 0.2
while σ keeps shrinking. d counts only what the noise changes (the
unperturbed head is the head as the episode started), but on CartPole many
states have two nearly equal action values, so the head's two logits are
close and a small perturbation flips the greedy action there: σ shrinks
towards the scale at which only ε = 0.1 of the actions flip.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
from dataclasses import replace

import gymnasium as gym
import numpy as np

from mini_drlcma.dqn import CARTPOLE, train_dqn
from mini_drlcma.evaluate import evaluate
from mini_drlcma.study.cli import Parser, compare_with_documented
from mini_drlcma.study.progress import stop_cleanly

def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="3000 steps instead of 30,000: seconds, to check it runs; DQN "
                             "has not learned yet")
    fast = parser.parse_args().fast
    env = gym.make("CartPole-v1")
    # settings for CartPole (the paper's defaults are meant for Atari-size budgets)
    cfg = replace(CARTPOLE, max_steps=3000 if fast else 30_000)
    policy, history = train_dqn(env, cfg, seed=1)
    chunks = np.array_split(np.arange(len(history.returns)), 10)
    print(f"{'episodes':>12} {'mean return':>12} {'sigma':>8} {'changed actions':>16}")
    for c in chunks:
        if len(c):
            print(f"{c[0] + 1:>5}-{c[-1] + 1:<6} {np.mean(np.array(history.returns)[c]):>12.1f} "
                  f"{np.array(history.sigmas)[c].mean():>8.4f} "
                  f"{np.array(history.distances)[c].mean():>16.3f}")
    print(f"{history.updates} updates; best training return {history.best_return:.0f}")
    final = evaluate(env, policy.act, 10).mean
    print(f"greedy test of the final policy head: {final:.1f}")
    if not fast:
        compare_with_documented("the final policy head's test", final, 500.0, digits=1)
    # what this tutorial teaches, checked: the TD and policy-head updates ran, and the
    # changed-action fraction d of eq. 2 is a fraction of the episode's actions
    assert history.updates > 0 and all(0 <= d <= 1 for d in history.distances)


if __name__ == "__main__":
    stop_cleanly(main, lost="its DQN episodes so far")
