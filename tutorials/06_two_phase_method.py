"""Tutorial 6 — the whole method: DDPG → switch → CMA-ES fine-tuning → test.

Goal: the paper's claim in miniature. DDPG learns for 50 episodes; we restore
θ* (the perturbed parameters of the best episode), calibrate σ₀ so that
CMA-ES's first samples move the actions by ε₀ = 0.5 (eq. 2 loop), and let
CMA-ES fine-tune all actor parameters on the undiscounted return. A
before/after test table shows what the gradient-free phase added.

Paper: [dB20] sec. 4.4 and sec. 5 (Magman). Output to expect: the test
return of θ* (−1.0895, float32, as tutorial 4's at the same seed) and of the
fine-tuned policy (better: −0.9455 after 1000 episodes), each compared with
these documented values, and ``runs/tutorials/tutorial6_curve.png`` when
matplotlib is installed: every episode's return, θ*'s, the best so far and
the switch. The script checks that fine-tuning never ends below θ* (the best
policy seen includes θ* itself). Runtime and the CPU it was measured on:
docs/results.md, "The tutorials' numbers".
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os
from dataclasses import replace

import numpy as np

from mini_drlcma.ddpg import DDPGConfig
from mini_drlcma.evaluate import evaluate
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.finetune import Trial
from mini_drlcma.study.cli import Parser, compare_with_documented, out_folder
from mini_drlcma.study.experiment import warmup_episodes
from mini_drlcma.study.progress import stop_cleanly

def main():
    DOCUMENTED_THETA_STAR, DOCUMENTED_FINE_TUNED = -1.0895, -0.9455
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="a 16x16 actor, 120 episodes of 0.4 s: seconds, to check the "
                             "pipeline runs; its returns are not comparable with a full run's")
    parser.add_argument("--out", type=out_folder, default="runs/tutorials", help="folder for the plot")
    args = parser.parse_args()
    fast = args.fast
    cfg = FinetuneConfig(episodes=1000, switch_episode=50, test_episodes=10)
    if fast:  # a 16x16 actor, 120 episodes of 0.4 s: seconds instead of a minute
        cfg = replace(cfg, episodes=120, switch_episode=10, env_kwargs=(("max_seconds", 0.4),),
                      ddpg=DDPGConfig(hidden=(16, 16), warmup_steps=40))
    trial = Trial(cfg, seed=0, log=lambda line: print(line) if "switch" in line else None)
    seen = {}

    def report(t):
        """Called after the switch and after every CMA-ES generation."""
        if t.generation == 0:
            seen["theta*"] = t.policy                 # what CMA-ES starts from
        elif t.generation % 5 == 0:
            print(f"generation {t.generation:3d}: best return {t.result.best_return:.4f}, "
                  f"sigma {t.es.sigma:.4f}")
    # run_method(trial) is these steps; here we look in after the switch and each generation
    agent = trial.make_agent()
    trial.drl_phase(agent)                            # 1. DRL with parameter noise
    trial.switch(agent)                               # 2. θ*, σ₀, CMA-ES at θ*
    report(trial)
    while trial.generation_fits():                    # 3. CMA-ES, whole generations
        trial.run_generation()
        report(trial)
    trial.test()                                      # 4. the best policy, greedy
    theta_star = seen["theta*"]
    before = evaluate(trial.env, theta_star.act, 10)
    after = evaluate(trial.env, trial.result.best_policy.act, 10)
    print(f"\n{'policy':<28} {'test return (10 episodes)':>26}")
    print(f"{'DDPG θ* (before CMA-ES)':<28} {before.mean:>18.4f} ± {before.std:.4f}")
    print(f"{'after CMA-ES fine-tuning':<28} {after.mean:>18.4f} ± {after.std:.4f}")
    if fast:
        print("fast mode: 0.4 s episodes and a 16x16 actor; these returns compare with nothing")
    else:
        compare_with_documented("θ*'s test return", before.mean, DOCUMENTED_THETA_STAR)
        compare_with_documented("the fine-tuned policy's", after.mean, DOCUMENTED_FINE_TUNED)
    assert after.mean >= before.mean - 1e-9, "the fine-tuned policy tests below θ*"
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        r = np.array(trial.result.returns)
        episodes = np.arange(1, len(r) + 1)
        fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
        ax.plot(episodes, r, lw=0.5, color="0.6", label="episode return")
        warm = warmup_episodes(trial.result, cfg)         # random actions: θ* skips them
        ax.plot(episodes[warm:], np.maximum.accumulate(r[warm:]), color="C0",
                label=f"best so far (after the {warm} warm-up episodes)")
        ax.axhline(trial.result.switch_return, color="C1", ls=":",
                   label=f"θ* at the switch ({trial.result.switch_return:.4f})")
        ax.axvline(cfg.switch_episode, color="k", ls="--", lw=1, label="switch to CMA-ES")
        ax.set_ylim(max(r.min(), 2 * trial.result.switch_return - r.max()) - 0.05, r.max() + 0.05)
        ax.set(xlabel="episode", ylabel="undiscounted return",
               title=f"DDPG for {cfg.switch_episode} episodes, then CMA-ES from θ*: every "
                     f"episode's return and the best so far")
        ax.title.set_fontsize(10)
        fig.legend(loc="outside lower center", ncol=4, fontsize=8)   # below the axes
        os.makedirs(args.out, exist_ok=True)
        path = os.path.join(args.out, "tutorial6_curve.png")
        fig.savefig(path, dpi=100)
        plt.close(fig)
        print("learning curve saved to", path)
    except ImportError:
        print("matplotlib not installed: no plot")


if __name__ == "__main__":
    stop_cleanly(main, lost="its DDPG and CMA-ES episodes so far")
