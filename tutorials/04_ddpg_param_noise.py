"""Tutorial 4 — DDPG with adaptive parameter-space noise on Magman.

Goal: see the gradient-based phase of [dB20]: every episode the actor is
perturbed, θ_ā ~ N(θ_a, σ² I) (eq. 1), and σ is adapted so that the RMS
action distance d(π, π̃) stays near δ = σ_a = 0.2 (eq. 2). We print σ and d
per episode next to the return, and keep θ*, the perturbed parameters of
the best episode.

Paper: [dB20] secs. 4.2–4.3; supplement settings (DDPGConfig defaults).
Output to expect: σ drifting around a few hundredths while d hovers around
0.2–0.3 (mean 0.261); the best training return −1.0895 after 50 episodes
(float32: the DRL phase of the main job's trial 0, the same seed streams),
compared with that documented value; with matplotlib,
``runs/tutorials/ddpg_noise.png``. The script checks that σ moved by α or
1/α after every episode (eq. 2). Runtime and the CPU it was measured on:
docs/results.md, "The tutorials' numbers" (``--fast``: 5 episodes, seconds).
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os

import gymnasium as gym
import numpy as np

from mini_drlcma.ddpg import DDPGConfig, train_ddpg
from mini_drlcma.evaluate import evaluate
from mini_drlcma.study.cli import Parser, compare_with_documented, out_folder
from mini_drlcma.study.progress import stop_cleanly

def plot(history, delta, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    episodes = np.arange(1, len(history.returns) + 1)
    fig, (ax_sigma, ax_d) = plt.subplots(1, 2, figsize=(10, 3.2))
    ax_sigma.plot(episodes, history.sigmas, ".-")
    ax_sigma.set(xlabel="episode", ylabel="σ", title="parameter-noise scale σ (0: warm-up)")
    ax_d.plot(episodes, history.distances, ".-", label="measured d(π, π̃)")
    ax_d.axhline(delta, ls="--", color="gray", label=f"target δ = σ_a = {delta}")
    noisy = [d for d, s in zip(history.distances, history.sigmas) if s > 0]   # after warm-up
    above = sum(d > delta for d in noisy)
    ax_d.set(xlabel="episode", ylabel="RMS action distance")
    ax_d.set_title(f"d above δ after {above} of {len(noisy)} episodes past the warm-up:\n"
                   f"eq. 2 divides σ by α after each of them, multiplies it by α otherwise",
                   fontsize=9)
    ax_d.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("plot saved to", path)


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="5 episodes instead of 50: seconds, to check it runs; the returns are not comparable")
    parser.add_argument("--out", type=out_folder, default="runs/tutorials", help="folder for the plot")
    args = parser.parse_args()
    fast = args.fast
    env = gym.make("mini_drlcma/Magman-v0")
    cfg = DDPGConfig(episodes=5 if fast else 50, warmup_steps=100 if fast else 500)
    policy, history = train_ddpg(env, cfg, seed=0)
    print(f"{'episode':>7} {'return':>8} {'sigma':>8} {'distance':>9}")
    for i, (r, s, d) in enumerate(zip(history.returns, history.sigmas, history.distances), 1):
        if fast or i % 5 == 0:        # σ is 0 in an episode that began in the warm-up
            print(f"{i:>7} {r:>8.3f} " + (f"{s:>8.4f} {d:>9.3f}" if s > 0 else
                                          "  warm-up (random actions)"))
    print(f"{history.updates} gradient updates in {history.steps} env steps")
    print(f"best training return (θ*): {history.best_return:.4f}")
    if not fast:
        compare_with_documented("θ*'s training return", history.best_return, -1.0895)
    final = evaluate(env, policy.act, episodes=5)
    best = evaluate(env, history.best_policy.act, episodes=5)
    print(f"greedy test: final actor {final.mean:.4f}, θ* {best.mean:.4f}")
    print(f"mean action distance δ target {cfg.sigma_a}: measured {np.mean(history.distances):.3f}")
    # what this tutorial teaches, checked: eq. 2 multiplies σ by α or 1/α once per episode
    noisy = [s for s in history.sigmas if s > 0]
    ratios = np.array(noisy[1:]) / np.array(noisy[:-1])
    assert np.allclose(np.minimum(np.abs(ratios - cfg.noise_alpha),
                                  np.abs(ratios - 1 / cfg.noise_alpha)), 0), ratios
    assert history.updates == history.steps - cfg.warmup_steps  # one update per step after it
    try:
        os.makedirs(args.out, exist_ok=True)
        plot(history, cfg.sigma_a, os.path.join(args.out, "ddpg_noise.png"))
    except ImportError:
        print("matplotlib not installed: no plot")


if __name__ == "__main__":
    stop_cleanly(main, lost="its DDPG episodes so far")
