"""Tighter combinations of DDPG and CMA-ES ([dB20] sec. 6, future work), against CEM-RL.

[dB20] ends (sec. 6) by proposing "introducing the ability of CMA-ES to scale
and shape the exploration to the gradient-based optimization phase, or
allowing the DRL gradients to bias the update direction of the population
mean of CMA-ES". This tutorial runs both on Magman, with CEM-RL (Pourchot &
Sigaud, ICLR 2019) as the anchor, each against the paper's two reference arms,
on the same seeds:

    DDPG alone                                                  the paper's
    DDPG(50) → CMA-ES(σ_a0 = 0.5)                               the paper's
    DDPG alone, its noise shaped by a CMA-ES (shaped)           variants.shaped_exploration
    DDPG(50) → CMA-ES guided by the DPG (guided)                variants.guided_cmaes
    CEM-RL, N = 10, compute-matched (the package's own form)    variants.cem_rl
    CEM-RL, N = 10, published (Pourchot & Sigaud's steps)       variants.cem_rl

The two CEM-RL arms differ only in the gradient steps of the N/2 = 5
DDPG-stepped actors, S being the env steps of the previous generation: the
published form trains the critic S/5 minibatches with each actor and then
that actor S minibatches from a fresh Adam (5 S actor steps per generation);
the compute-matched form gives each actor 2 S / N whole DDPG updates (S in
all, DDPG alone's one update per env step).

Every episode counts towards the budget (2000 per trial), whoever plays it.
Reported: each arm's maximum return per trial and its learning curve's area
(the mean return over all of the trial's episodes), the mean with its 95 %
interval (bootstrapped from 10 seeds, Student's t from 3, none with fewer);
the paired differences by seed of each hybrid from DDPG alone and from
DDPG(50) → CMA-ES on both, and of the published CEM-RL from the
compute-matched one; the wall time of each arm; which arm's mean maximum
comes within 1 % of Magman's limit (−0.32280, ``MAGMAN_LIMIT``, tutorial 13),
each seed's max return minus −0.32603; and a figure of the learning curves
with the tuned PD controller's −0.3229 (``BEST_KNOWN_MAGMAN``).

Modes:

    python tutorials/12_tighter_combinations.py --fast   # seconds: 16x16 actor, 40 short episodes
    python tutorials/12_tighter_combinations.py --lab    # minutes: 300 episodes, 2 seeds
    python tutorials/12_tighter_combinations.py          # the experiment: 2000 episodes, 10 seeds

``--lab`` (``--episodes`` sets another lab budget) asserts only what a
2-seed, 300-episode run shows every time: that each arm spent its budget
as the rules say (DDPG alone, shaped and both CEM-RL arms all 300 episodes; the
CMA-ES arms 50 DDPG episodes and then only whole generations of λ = 29,
282 in all). At 2 seeds and a few hundred episodes the returns' differences
are not reliable, so nothing is asserted about which arm is better: that is
the full experiment's question (docs/results.md, "Tighter combinations").

While it runs it prints a progress line at least every 30 s (``--quiet``: the
tables only); Ctrl-C keeps the finished trials and prints the command that
continues the run, ``--resume DIR``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import dataclasses
import json
import os
from dataclasses import replace

import numpy as np

from mini_drlcma.cmaes import Strategy
from mini_drlcma.mlp import MLP
from mini_drlcma.study.cli import Parser, at_least, out_folder, write_text
from mini_drlcma.study.experiment import (BEST_KNOWN_MAGMAN, MAGMAN_LIMIT, draw_curves,
                                          run_trials, study_settings, trial_count,
                                          write_results)
from mini_drlcma.study.folders import add_run_flags, parse_run_args, refuse_other_run
from mini_drlcma.study.intervals import interval_key, interval_name, mean_ci
from mini_drlcma.study.progress import Progress, WallClock, stop_cleanly
from mini_drlcma.study.runtime import PRESETS
from mini_drlcma.variants.cem_rl import CEMRLConfig
from mini_drlcma.variants.guided_cmaes import GuidedConfig
from mini_drlcma.variants.shaped_exploration import ShapedConfig

SWITCH = 50                               # the paper's switch episode (5 with --fast)
CEM_MATCHED, CEM_PUBLISHED = "CEM-RL (N = 10, compute-matched)", "CEM-RL (N = 10, published)"
KEY = ("returns are negative costs, 0 is best; \"A minus B\" > 0 means A did better; a "
       "CMA-ES arm plays whole generations of λ, so it may stop short of the budget (282 of "
       "300 episodes at the lab's) (more: docs/lab.md, \"Reading the tables\")")
LAB_EPISODES, LAB_TRIALS = 300, 2
NEAR_LIMIT = MAGMAN_LIMIT * 1.01          # the stretch: a max return within 1 % of the limit


def fields(cfg, **changes) -> dict:
    """The fields of a configuration, as keyword arguments, with ``changes``."""
    return {**{f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}, **changes}


def methods(episodes: int, fast: bool) -> list:
    """(name, config) of each arm, all from the paper's configuration."""
    base = replace(PRESETS["paper"], episodes=episodes, test_episodes=100)
    switch = 5 if fast else SWITCH
    shaping = {}
    if fast:  # a 16x16 actor on 0.4 s episodes; λ = 8, so that the guided arm is guided
        base = replace(base, ddpg=replace(base.ddpg, hidden=(16, 16), warmup_steps=40),
                       env_kwargs=(("max_seconds", 0.4),), test_episodes=3, popsize=8)
        shaping = dict(shaping_popsize=8)
    return [
        ("DDPG alone", replace(base, switch_episode=episodes)),
        (f"DDPG({switch}) -> CMA-ES(0.5)", replace(base, switch_episode=switch, exploration=0.5)),
        ("shaped: DDPG alone, CMA-ES noise",
         ShapedConfig(**fields(base, switch_episode=episodes), **shaping)),
        (f"guided: DDPG({switch}) -> DPG-guided CMA-ES(0.5)",
         GuidedConfig(**fields(base, switch_episode=switch, exploration=0.5))),
        (CEM_MATCHED, CEMRLConfig(**fields(base, switch_episode=0, popsize=10),
                                  gradient_steps="compute-matched")),
        (CEM_PUBLISHED, CEMRLConfig(**fields(base, switch_episode=0, popsize=10),
                                    gradient_steps="published")),
    ]


def folder_of(out, name):
    return os.path.join(out, "".join(c if c.isalnum() or c in "-.()" else "_" for c in name))


def area(result) -> float:
    """The learning curve's area per episode: the mean return over all the trial's episodes."""
    return float(np.mean(result.returns))


def report(rows, workers: int) -> None:
    """Each arm's max return and area (the mean and its interval), wall time and seconds per
    episode; under the table, its key."""
    print(f"\n{'arm':<46} {'max return per trial':>28} {'curve area per episode':>28} "
          f"{'wall s':>7} {'s/episode':>10}")
    for name, results, wall, cfg in rows:
        per_episode = wall * min(workers, len(results)) / sum(len(r.returns) for r in results)
        print(f"{name:<46} {mean_ci([max(r.returns) for r in results], signed=False):>28} "
              f"{mean_ci([area(r) for r in results], signed=False):>28} {wall:>7.0f} "
              f"{per_episode:>10.4f}")
    print(interval_key(len(results) for _, results, _, _ in rows))
    print(KEY)


def paired(name, results, reference, base) -> None:
    """One arm minus another, paired by seed, on the max return and on the area."""
    d_max = [max(a.returns) - max(b.returns) for a, b in zip(results, base)]
    d_area = [area(a) - area(b) for a, b in zip(results, base)]
    print(f"{name} minus {reference} (paired, {len(d_max)} seeds): max return "
          f"{mean_ci(d_max)}, area {mean_ci(d_area)}")


def paired_differences(rows) -> None:
    """Each hybrid (the rows after the first two) minus each reference arm (the first two:
    DDPG alone, DDPG → CMA-ES), then the published CEM-RL minus the compute-matched one,
    paired by seed (each row's trials are the seeds ``seed``, ``seed + 1``, … in order)."""
    references, hybrids = rows[:2], rows[2:]
    print()
    for name, results, _, _ in hybrids:
        for reference, base, _, _ in references:
            paired(name, results, reference, base)
    arms = {name: results for name, results, _, _ in rows}
    paired(CEM_PUBLISHED, arms[CEM_PUBLISHED], CEM_MATCHED, arms[CEM_MATCHED])
    print(interval_key(len(results) for _, results, _, _ in rows))


def near_the_limit(rows) -> None:
    """Which arm's mean max return comes within 1 % of Magman's limit (tutorial 13): each
    arm's max return minus the return 1 % below the limit, by seed, the mean and its
    interval (>= 0: within 1 %)."""
    print(f"\nwithin 1 % of Magman's limit ({MAGMAN_LIMIT:.5f}, tutorial 13), max return "
          f"minus {NEAR_LIMIT:.5f} (>= 0: within), by seed:")
    for name, results, _, _ in rows:
        gaps = [max(r.returns) - NEAR_LIMIT for r in results]
        print(f"  {name:<46} {mean_ci(gaps)}  ({sum(g >= 0 for g in gaps)} of {len(gaps)} "
              f"seeds within)")
    print(interval_key(len(results) for _, results, _, _ in rows))


def plot(rows, out, fast: bool) -> None:
    """Learning curves of all arms with their 95 % bands (each seed's curve with fewer than
    3 seeds), the best known return."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    runs = {name: results for name, results, _, _ in rows}
    switches = [cfg.switch_episode for _, _, _, cfg in rows if 0 < cfg.switch_episode < cfg.episodes]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    draw_curves(ax, runs, switches, None if fast else BEST_KNOWN_MAGMAN)
    names = "; ".join(sorted({interval_name(len(results)) for results in runs.values()}))
    ax.set_title(f"tighter combinations of DDPG and CMA-ES: mean return per episode, {names}",
                 fontsize=10)
    fig.tight_layout()
    path = os.path.join(out, "tighter_combinations.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"plot: {path}")


def expected_episodes(cfg) -> int:
    """The episodes an arm plays by the rules: all for DDPG alone, shaped and CEM-RL
    (N divides the lab budget); else the DDPG episodes and the whole CMA-ES generations."""
    if cfg.variant == "cem-rl" or cfg.switch_episode >= cfg.episodes:
        return cfg.episodes - cfg.episodes % (cfg.popsize if cfg.variant == "cem-rl" else 1)
    actor = MLP([2, *cfg.ddpg.hidden, 4], "tanh", True, "tanh").init(np.random.default_rng(0))
    lam = cfg.popsize or Strategy(sum(v.size for v in actor.values())).popsize
    return cfg.switch_episode + (cfg.episodes - cfg.switch_episode) // lam * lam


def check_lab(rows) -> None:
    """What --lab reliably shows: every arm spent its budget as the rules say; then, in one
    sentence, what the run shows and what it cannot."""
    for name, results, _, cfg in rows:
        assert all(len(r.returns) == expected_episodes(cfg) for r in results), name
    print("as documented: every arm played exactly the episodes its budget rules give")
    seeds = len(rows[0][1])
    print(f"This run shows every arm spending its budget by its rules (the CMA-ES arms in "
          f"whole generations); it cannot show which arm is better: {seeds} seeds of "
          f"{rows[0][3].episodes} episodes are far too few (docs/results.md, \"Tighter "
          f"combinations\", has the 10-seed experiment).")


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--trials", type=at_least(1), default=10)
    parser.add_argument("--workers", type=at_least(1), default=2)
    parser.add_argument("--episodes", type=at_least(1), default=2000)
    parser.add_argument("--seed", type=at_least(0), default=0)
    parser.add_argument("--out", type=out_folder, default=None,
                        help="output folder (default runs/tighter; runs/tutorials/tighter_fast "
                             "or _lab with --fast or --lab)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="a 16x16 actor, 0.4 s episodes, 40 episodes, 2 trials: seconds")
    mode.add_argument("--lab", action="store_true",
                      help=f"{LAB_EPISODES} episodes, {LAB_TRIALS} trials (minutes)")
    add_run_flags(parser)
    args = parse_run_args(parser)
    kind = "fast" if args.fast else "lab" if args.lab else None
    if args.out is None:
        args.out = os.path.join("runs", "tutorials", f"tighter_{kind}") if kind else "runs/tighter"
    if args.fast:
        args.trials, args.episodes = min(args.trials, 2), 40
    if args.lab:
        args.trials = LAB_TRIALS
        args.episodes = args.episodes if "--episodes" in args.flags else LAB_EPISODES
    arms = methods(args.episodes, args.fast)
    refuse_other_run(parser, args.out, "tutorial 12", args.fast or args.lab, args.resume,
                     study_settings(dict(arms), args.seed), args.flags,
                     (len(arms) * args.trials, "trials"))
    progress = Progress("trials", [folder_of(args.out, name) for name, _ in arms], args.trials,
                        args.out, min(args.workers, args.trials), args.quiet)
    rows = []
    for name, cfg in arms:
        out = folder_of(args.out, name)
        os.makedirs(out, exist_ok=True)
        with WallClock(out) as clock:      # over all sessions of the run (--resume)
            results = run_trials(cfg, args.trials, args.seed, args.workers, out, args.resume,
                                 quiet=True, progress=progress)
        write_results(out, cfg, results, args.seed)
        rows.append((name, results, clock.seconds, cfg))
        if not args.quiet:
            print(f"{name}: {trial_count(args.trials)} in {clock.seconds:.0f} s", flush=True)
    progress.finish()
    report(rows, args.workers)
    paired_differences(rows)
    if not args.fast:      # --fast's short episodes are not the default task
        near_the_limit(rows)
    if args.fast:
        print("fast mode: tiny budgets on 0.4 s episodes; these returns compare with nothing")
    plot(rows, args.out, args.fast)
    write_text(os.path.join(args.out, "experiment.json"), json.dumps(
        {name: {"max_returns": [max(r.returns) for r in results],
                "areas": [area(r) for r in results], "wall_seconds": wall}
         for name, results, wall, _ in rows}))
    if args.lab:
        check_lab(rows)


if __name__ == "__main__":
    stop_cleanly(main)
