"""The paper's Magman experiment ([dB20] sec. 5, Figs. 3 and 4), with the main job's code.

Goal: compare, on Magman with a 2000-episode budget per trial (``--arms``),

    DDPG(50) → CMA-ES(σ_a0 = 0.5),  DDPG(50) → CMA-ES(σ_a0 = 0.25)   "fine-tuned"
    DDPG alone                                                         "ddpg-alone"
    CMA-ES alone from the initial actor, σ₀ calibrated to 0.5          "cmaes-initial"
    CMA-ES alone from zero, σ₀ = 0.5 (the authors' start)              "cmaes-zero"
    DDPG(50) → sep-CMA-ES(σ_a0) (not in the paper)                     "sep"

reporting the maximum return per trial (mean, 95 % interval, per trial;
Fig. 4 as ``fig4_magman.png``), the mean return per episode with 95 % bands
(Fig. 3, ``fig3_magman.png``), θ* at the switch, and the gap to the
best Magman return known (−0.3229). ``--replot`` redraws both from the files
of an earlier run.

Each preset (``--preset``):

    python tutorials/07_paper_magman_experiment.py --trials 10 --preset paper --out runs/paper_default
    python tutorials/07_paper_magman_experiment.py --trials 10 --preset released-code --out runs/paper_released

What to expect (docs/results.md, "Reproducing the paper"; 10 trials): with
``paper`` (this package's DDPG as the paper describes it) DDPG alone is the
best arm, max return −0.3367 [−0.3423, −0.3320], and DDPG(50) → CMA-ES(0.5)
ends at −0.6508 [−0.7294, −0.5753] (the AVX2 kernels this package pins, on
an AMD EPYC); with ``released-code`` (what the authors' code does, the
(B, B) TD target first) DDPG alone drops to about −0.86 and the fine-tuned
arms learn faster than it (Fig. 3), but their maximum returns (about −0.86
to −0.95) overlap DDPG alone's (measured with AVX-512 kernels: other digits,
the same picture). ``--td-target`` swaps only the TD target (the ablations).

With ``--discrete`` it runs the discrete-action version instead: DQN alone vs
DQN → CMA-ES on the on/off Magman and on CartPole-v1, tested on 100 episodes.
With ``--head-layers 1`` (not in the paper) the CMA-ES arms tune only the
actor's last layer (260 parameters). ``--switch 50 200`` runs one fine-tuned
arm per switch episode, ``--exploration 0.5`` keeps only that σ_a0.

``--lab`` is the experiment at lab scale: DDPG alone against DDPG(50) →
CMA-ES(σ_a0 = 0.5), 300 episodes, 2 trials (minutes). It shows the ordering
of the paper preset's full run (DDPG alone well above the fine-tuned arm,
asserted); it cannot show the 2000-episode maxima, nor CMA-ES alone. A class
pools its runs: student k runs ``--lab --seed k --trials 1 --workers 1 --out
lab07`` (docs/lab.md), then ``--pool DIR1 DIR2 ...`` prints one table over all
seeds, the differences paired by seed, and draws the figures.

Runtime on 2 cores: DDPG alone is the slow arm (200,000 updates per trial
with ``paper``, a quarter of them with ``released-code``); the measured wall
times are in ``docs/results.md``. ``--fast`` (a 16×16 actor, 40 short
episodes) takes seconds.

While it runs it prints a progress line at least every 30 s (``--quiet``: the
tables only); Ctrl-C keeps the finished trials and prints the command that
continues the run, ``--resume DIR``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import json
import math
import os
from dataclasses import replace

import numpy as np

from mini_drlcma import MAGMAN_DISCRETE_ID
from mini_drlcma.variants.additions import with_additions
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.dqn import CARTPOLE
from mini_drlcma.study.experiment import (BEST_KNOWN_MAGMAN, draw_curves, draw_max_returns,
                                          run_trials, study_settings, trial_count, write_results)
from mini_drlcma.study.intervals import T_SEEDS, interval_key, interval_name, mean_ci
from mini_drlcma.variants.released_code import with_released_options
from mini_drlcma.finetune import TrialResult
from mini_drlcma.study.cli import (DamagedFile, Parser, at_least, out_folder, positive, read_csv,
                                   read_json, write_text)
from mini_drlcma.study.folders import RUN_MARKER, add_run_flags, parse_run_args, refuse_other_run
from mini_drlcma.study.progress import Progress, WallClock, stop_cleanly
from mini_drlcma.study.runtime import PRESETS, config_from_json, config_to_json

BEST_KNOWN = BEST_KNOWN_MAGMAN  # the best Magman return known (101 steps)
MAGMAN_PRESETS = ("paper", "released-code")  # the presets for this experiment


ARMS = ("fine-tuned", "ddpg-alone", "cmaes-initial", "cmaes-zero", "sep")
LAB_EPISODES = 300                                  # --lab: the episode budget per trial
LAB_ARMS = {"DDPG(50) -> CMA-ES(0.5)", "DDPG alone"}
MAGMAN_KEY = ("returns are negative costs, 0 is best; \"A minus B\" > 0 means A did better; "
              "the test SD is 0: Magman starts every episode in the same state and the policy "
              "is deterministic (more: docs/lab.md, \"Reading the tables\")")
DISCRETE_KEY = ("higher returns are better; \"A minus B\" > 0 means A did better "
                "(more: docs/lab.md, \"Reading the tables\")")


def check_lab_finding(rows) -> None:
    """What --lab teaches, checked: at the lab budget DDPG alone reaches a higher maximum
    return than DDPG(50) → CMA-ES, on average over the seeds; then, in one sentence, what
    the run shows and what it cannot."""
    mean_max = {name: np.mean([max(r.returns) for r in results]) for name, results, *_ in rows}
    assert mean_max["DDPG alone"] > mean_max["DDPG(50) -> CMA-ES(0.5)"], mean_max
    print("as documented: DDPG alone above DDPG(50) -> CMA-ES(0.5) (docs/results.md, the lab)")
    seeds = len(next(results for name, results, *_ in rows if name == "DDPG alone"))
    cannot = (f"CMA-ES alone, or how sure the ordering is: with {seeds} seed{'s' * (seeds > 1)} "
              f"there is no interval "
              f"(pool the class's seeds with --pool)" if seeds < T_SEEDS else
              f"or CMA-ES alone (how sure the ordering is over these {seeds} seeds: the "
              f"paired interval above)")
    print(f"This run shows the full runs' ordering at {LAB_EPISODES} of their 2000 episodes, "
          f"DDPG alone above DDPG(50) -> CMA-ES(0.5); it cannot show the 2000-episode maxima, "
          f"{cannot}.")


def methods(episodes, switches, explorations, fast, head_layers=None, preset="paper",
            arms=ARMS[:4], td_target=None):
    """(name, config) of each method compared, all from the ``preset`` config:
    DDPG(s) → CMA-ES(σ_a0) for each switch episode s and exploration σ_a0
    ("fine-tuned"), DDPG alone, CMA-ES alone from the initial actor (σ₀
    calibrated to 0.5) and from zero (σ₀ = 0.5), DDPG(s) → sep-CMA-ES(σ_a0)
    ("sep"). CMA-ES tunes the actor's last ``head_layers`` layers (None: all of
    them, as in the paper). ``td_target`` overrides the preset's DDPG target."""
    base = replace(PRESETS[preset], episodes=episodes, test_episodes=100, head_layers=head_layers)
    if td_target is not None:
        base = with_released_options(base, ddpg={"td_target": td_target})
    if fast:  # a 16x16 actor on 0.4 s episodes
        base = replace(base, ddpg=replace(base.ddpg, hidden=(16, 16), warmup_steps=40),
                       env_kwargs=(("max_seconds", 0.4),), test_episodes=3)
        if preset == "released-code":
            base = replace(base, buffer_topup=0)
    layers = "" if head_layers is None else f", last {head_layers} layer(s)"
    chosen = []
    for arm in arms:
        if arm in ("fine-tuned", "sep"):
            es = "sep-CMA-ES" if arm == "sep" else "CMA-ES"
            chosen += [(f"DDPG({s}) -> {es}({e}{layers})",
                        with_additions(replace(base, switch_episode=s, exploration=e),
                                       sep=arm == "sep"))
                       for s in switches for e in explorations]
        elif arm == "ddpg-alone":
            chosen.append(("DDPG alone", replace(base, switch_episode=episodes, head_layers=None)))
        else:
            start = arm.split("-")[1]  # "initial" or "zero"
            chosen.append((f"CMA-ES alone ({start}{layers})",
                           with_released_options(base, switch_episode=0, exploration=0.5,
                                                 cmaes_alone_start=start)))
    return chosen


def discrete_methods(fast):
    test = 3 if fast else 100
    cartpole_dqn = replace(CARTPOLE, max_steps=None)
    magman = dict(env_id=MAGMAN_DISCRETE_ID, algo="dqn", test_episodes=test)
    cartpole = dict(env_id="CartPole-v1", algo="dqn", test_episodes=test, dqn=cartpole_dqn)
    e_m, s_m, e_c, s_c = (40, 20, 110, 20) if fast else (1500, 500, 600, 300)
    return [
        ("Magman on/off: DQN alone", FinetuneConfig(episodes=e_m, switch_episode=e_m, **magman)),
        (f"Magman on/off: DQN({s_m}) -> CMA-ES(0.1)",
         FinetuneConfig(episodes=e_m, switch_episode=s_m, exploration=0.1, **magman)),
        ("CartPole: DQN alone", FinetuneConfig(episodes=e_c, switch_episode=e_c, **cartpole)),
        (f"CartPole: DQN({s_c}) -> CMA-ES(0.1), K = 5",  # random starts: average 5 rollouts
         FinetuneConfig(episodes=e_c, switch_episode=s_c, exploration=0.1, rollouts=5, **cartpole)),
    ]


def theta_star_returns(results, cfg):
    """θ*'s return at the switch: the best DRL-phase episode that began after the warm-up."""
    steps = dict(cfg.env_kwargs).get("max_episode_steps", 100)
    first = math.ceil(cfg.ddpg.warmup_steps / steps)
    return [max(r.returns[first:cfg.switch_episode]) for r in results]


def report(rows, discrete, fast=False):
    """Max return per trial (mean and its interval, per trial), its gap to the best known,
    the test returns, θ* at the switch and the wall time of each arm; under the table, the
    key to it."""
    print(f"\n{'method':<40} {'max return per trial':>32} {'gap to best':>12} "
          f"{'test mean ± SD':>20} {'wall s':>7}")
    for name, results, wall, cfg, _ in rows:
        best = np.array([max(r.returns) for r in results])
        gap = "-" if discrete or fast else f"{best.mean() - BEST_KNOWN:.4f}"
        test = np.array([r.test_mean for r in results])
        sd = np.array([r.test_std for r in results])
        wall = "-" if wall is None else f"{wall:.0f}"
        print(f"{name:<40} {mean_ci(best, signed=False):>31} {gap:>12} "
              f"{test.mean():>10.4f} ± {sd.mean():<7.4f} {wall:>7}")
    print(interval_key(len(results) for _, results, *_ in rows))
    print(DISCRETE_KEY if discrete else MAGMAN_KEY)
    for name, results, _, cfg, _ in rows:
        print(f"{name}: per trial " + ", ".join(f"{max(r.returns):.4f}" for r in results))
        length = min(len(r.returns) for r in results)
        spans = [(50, 500), (500, 1000), (1500, length)] if length > 1500 else [(0, length)]
        print(f"{name}: mean return per episode over episodes " + " / ".join(
            f"{a + 1}–{b}: {np.mean([r.returns[a:b] for r in results]):.3f}" for a, b in spans)
            + unplayed(cfg, length))
        if not discrete and 0 < cfg.switch_episode < cfg.episodes:
            print(f"{name}: θ* at the switch " + ", ".join(
                f"{v:.4f}" for v in theta_star_returns(results, cfg)))


def unplayed(cfg, length) -> str:
    """Why an arm played fewer episodes than its budget, or nothing if it played them all."""
    if length >= cfg.episodes:
        return ""
    return (f" (of {cfg.episodes}: CMA-ES plays whole generations and starts none it "
            f"cannot finish)")


def plot(rows, out, discrete, fast=False):
    """[dB20] Fig. 3 (fig3_*.png: mean return per episode, 95 % bands, switches marked) and
    Fig. 4 (fig4_*.png: each trial's maximum return, and their mean with a 95 % interval);
    with fewer than 3 seeds, no interval: each seed's curve instead of a band."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    runs = {name: results for name, results, *_ in rows}
    switches = [cfg.switch_episode for _, _, _, cfg, _ in rows
                if 0 < cfg.switch_episode < cfg.episodes]
    best_known = None if discrete or fast else BEST_KNOWN
    tag = "discrete" if discrete else "magman"
    fig, ax = plt.subplots(figsize=(8, 4.5))
    draw_curves(ax, runs, switches, best_known)
    names = "; ".join(sorted({interval_name(len(results)) for results in runs.values()}))
    ax.set_title(f"{os.path.basename(os.path.normpath(out))}: mean return per episode, {names}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"fig3_{tag}.png"), dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(8, 4.5))
    draw_max_returns(ax, runs, best_known)
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"fig4_{tag}.png"), dpi=120)
    plt.close(fig)
    print(f"plots: {os.path.join(out, f'fig3_{tag}.png')}, {os.path.join(out, f'fig4_{tag}.png')}")


def folder_of(out, name):
    return os.path.join(out, "".join(c if c.isalnum() or c in "-.()" else "_" for c in name))


def read_arm(folder):
    """(results, config, seeds) of an arm run before, from its summary.json and episodes.csv."""
    summary = read_json(os.path.join(folder, "summary.json"), required=("config", "trials"))
    rows = read_csv(os.path.join(folder, "episodes.csv"), ("trial", "episode", "phase", "return"))
    results = []
    try:
        for t in summary["trials"]:
            mine = [r for r in rows if int(r["trial"]) == t["trial"]]
            if not mine:
                raise DamagedFile(f"{folder}/episodes.csv: no episode of trial {t['trial']}")
            results.append(TrialResult(returns=[float(r["return"]) for r in mine],
                                       phases=[r["phase"] for r in mine],
                                       test_mean=t["test_mean"], test_std=t["test_std"]))
        seeds = [int(t["seed"]) for t in summary["trials"]]
        return results, config_from_json(json.dumps(summary["config"])), seeds
    except DamagedFile:
        raise
    except (KeyError, TypeError, ValueError) as err:
        raise DamagedFile(f"{folder}: summary.json and episodes.csv do not fit together "
                          f"({type(err).__name__}: {err})") from None


def mode_of(args) -> str:
    """The kind of run the flags ask for: "fast", "lab" or "full"."""
    return "fast" if args.fast else "lab" if args.lab else "full"


def pooled_rows(folders, chosen, kind) -> list:
    """The arms ``chosen`` ((name, config) pairs) of several runs of ``kind`` (each
    student's ``--out``) as one run: each arm's trials from every folder; a folder of
    another kind, an arm it lacks or ran with another configuration, or a seed found
    twice is a DamagedFile error."""
    for folder in folders:
        if not os.path.isdir(folder):
            raise DamagedFile(f"{folder}: no such folder")
        held = read_json(os.path.join(folder, RUN_MARKER), required=("kind",))["kind"]
        if held != kind:
            raise DamagedFile(f"{folder} holds a run of {held}, not of {kind}: pool runs made "
                              f"with the same flags")
    rows = []
    for name, wanted in chosen:
        results, seeds, where = [], [], {}
        for folder in folders:
            arm = folder_of(folder, name)
            more, cfg, more_seeds = read_arm(arm)
            if config_to_json(cfg) != config_to_json(wanted):
                raise DamagedFile(f"{arm} ran another configuration than these flags give "
                                  f"(another --preset, --episodes or --head-layers?)")
            for s in more_seeds:
                if s in where:
                    raise DamagedFile(f"seed {s} of {name} is in both {where[s]} and {folder}: "
                                      f"give each student other seeds (--seed)")
                where[s] = folder
            results += more
            seeds += more_seeds
        if results:
            rows.append((name, results, None, cfg, seeds))
    return rows


def paired_differences(rows) -> None:
    """Each arm's maximum return minus DDPG alone's, paired by seed (the mean and its
    interval), and the key to the intervals."""
    alone = {s: max(r.returns) for name, results, _, _, seeds in rows if name == "DDPG alone"
             for s, r in zip(seeds, results)}
    counts = []
    for name, results, _, _, seeds in rows:
        pairs = [(max(r.returns), alone[s]) for s, r in zip(seeds, results) if s in alone]
        if name != "DDPG alone" and pairs:
            diffs = [mine - base for mine, base in pairs]
            n_seeds = f"{len(diffs)} seed{'' if len(diffs) == 1 else 's'}"
            print(f"{name} minus DDPG alone (max return, paired by seed, {n_seeds}): "
                  f"{mean_ci(diffs)}")
            counts.append(len(diffs))
    if counts:
        print(interval_key(counts))


def arm_rows(args, chosen, parser) -> list:
    """Run (or, with --replot, read back) each chosen arm: (name, results, wall, cfg, seeds);
    a progress line at least every 30 s while they run."""
    progress = None if args.replot else Progress(
        "trials", [folder_of(args.out, name) for name, _ in chosen], args.trials, args.out,
        min(args.workers, args.trials), args.quiet)
    rows = []
    for name, cfg in chosen:
        out = folder_of(args.out, name)
        if args.replot:
            if os.path.exists(os.path.join(out, "summary.json")):
                try:
                    results, cfg, seeds = read_arm(out)
                except DamagedFile as err:
                    parser.error(f"--replot: {err}")
                rows.append((name, results, None, cfg, seeds))
            continue
        os.makedirs(out, exist_ok=True)
        with WallClock(out) as clock:      # over all sessions of the run (--resume)
            results = run_trials(cfg, args.trials, args.seed, args.workers, out, args.resume,
                                 quiet=True, progress=progress)
        write_results(out, cfg, results, args.seed)
        rows.append((name, results, clock.seconds, cfg,
                     [args.seed + t for t in range(args.trials)]))
        if not args.quiet:
            print(f"{name}: {trial_count(args.trials)} in {clock.seconds:.0f} s", flush=True)
    if progress is not None:
        progress.finish()
    return rows


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--trials", type=at_least(1), default=5,
                        help="trials per arm, seeds --seed, --seed + 1, ... (default: %(default)s)")
    parser.add_argument("--workers", type=at_least(1), default=2,
                        help="worker processes, one trial each (default: %(default)s)")
    parser.add_argument("--episodes", type=at_least(1), default=2000,
                        help="episodes per trial, DRL and CMA-ES together (default: %(default)s)")
    parser.add_argument("--switch", type=at_least(0), nargs="+", default=None,
                        help="switch episode(s) of the fine-tuned arms (default 50; "
                             "the paper's Fig. 3 shows several)")
    parser.add_argument("--exploration", type=positive, nargs="+", default=[0.5, 0.25],
                        help="initial exploration(s) σ_a0 of the fine-tuned arms")
    parser.add_argument("--seed", type=at_least(0), default=0,
                        help="the first trial's seed (default: %(default)s)")
    parser.add_argument("--out", type=out_folder, default=None,
                        help="output folder (default runs/paper; runs/tutorials/paper_fast, "
                             "_lab or _pooled with --fast, --lab or --pool)")
    parser.add_argument("--head-layers", type=at_least(1), default=None,
                        help="CMA-ES tunes only the actor's last N layers (default: all)")
    parser.add_argument("--preset", choices=MAGMAN_PRESETS, default="paper",
                        help="the configuration the arms start from (default: %(default)s)")
    parser.add_argument("--arms", nargs="+", choices=ARMS, default=None,
                        help=f"which arms to run (default: {' '.join(ARMS[:4])})")
    parser.add_argument("--td-target", choices=["per-sample", "broadcast"], default=None,
                        help="override the preset's DDPG TD target (for the ablations)")
    parser.add_argument("--discrete", action="store_true", help="the DQN experiment instead")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="a 16x16 actor, 0.4 s episodes, 40 episodes, at most 2 trials: "
                           "seconds, to check the experiment runs; its returns are not "
                           "comparable with the full runs' or the best known")
    mode.add_argument("--lab", action="store_true",
                      help=f"the lab budget: DDPG alone against DDPG(50) -> CMA-ES(0.5), "
                           f"{LAB_EPISODES} episodes, 2 trials (minutes; see the docstring)")
    parser.add_argument("--pool", nargs="+", metavar="DIR", type=out_folder,
                        help="run nothing: one table and figure from several runs' folders "
                             "(with --lab: a class's --lab runs, each with its own --seed)")
    parser.add_argument("--replot", action="store_true",
                        help="run nothing: redraw the table and figures from the arms' files in --out")
    add_run_flags(parser)
    args = parse_run_args(parser)
    kind = "pooled" if args.pool else "fast" if args.fast else "lab" if args.lab else None
    if args.out is None:
        args.out = os.path.join("runs", "tutorials", f"paper_{kind}") if kind else "runs/paper"
    if args.head_layers is not None and args.head_layers > 3:
        parser.error(f"--head-layers must be 1..3 (the actor's layers), got {args.head_layers}")
    if args.replot and not os.path.isdir(args.out):
        parser.error(f"--replot: no folder {args.out} (give the --out of an earlier run)")
    if args.lab:
        args.episodes, args.switch, args.exploration = LAB_EPISODES, [50], [0.5]
        args.trials = args.trials if "--trials" in args.flags else 2
        args.arms = args.arms or ["fine-tuned", "ddpg-alone"]
    if args.fast:
        args.trials = args.trials if "--trials" in args.flags else 2
        args.episodes = args.episodes if "--episodes" in args.flags else 40
    args.switch = args.switch or ([5] if args.fast else [50])
    chosen = (discrete_methods(args.fast) if args.discrete
              else methods(args.episodes, args.switch, args.exploration, args.fast,
                           args.head_layers, args.preset, args.arms or list(ARMS[:4]),
                           args.td_target))
    if args.pool:
        try:
            rows = pooled_rows(args.pool, chosen, f"tutorial 07 ({mode_of(args)})")
        except DamagedFile as err:
            parser.error(f"--pool: {err}")
    else:
        if not args.replot:
            refuse_other_run(parser, args.out, f"tutorial 07 ({mode_of(args)})",
                             args.fast or args.lab, args.resume,
                             study_settings(dict(chosen), args.seed), args.flags,
                             (len(chosen) * args.trials, "trials"))
        rows = arm_rows(args, chosen, parser)
    if not rows:
        parser.error(f"{args.pool or args.out} holds none of these arms' summary.json "
                     f"({', '.join(name for name, _ in chosen)}): not a run of this tutorial "
                     f"with these flags?")
    if args.pool:
        refuse_other_run(parser, args.out, "tutorial 07 (pooled)", True)
    report(rows, args.discrete, args.fast)
    paired_differences(rows)
    if args.fast:
        print("fast mode: tiny budgets on 0.4 s episodes; these returns compare with nothing "
              "(not with full runs, nor with the best known return)")
    plot(rows, args.out, args.discrete, args.fast)
    if not args.replot and not args.pool:
        write_text(os.path.join(args.out, "experiment.json"), json.dumps(
            {name: {"max_returns": [max(r.returns) for r in results], "wall_seconds": wall}
             for name, results, wall, _, _ in rows}))
    if args.lab and LAB_ARMS <= {name for name, *_ in rows}:
        check_lab_finding(rows)


if __name__ == "__main__":
    stop_cleanly(main)
