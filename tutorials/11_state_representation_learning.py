"""Tutorial 11 — state representation learning before the switch ([dB20] sec. 5, [dB18b])

On CarRacing the paper found that switching to CMA-ES later did worse, blamed
an over-fitting encoder, and added SRL objectives to DQN's loss: "switching
later now lead to better performance", but the final returns were lower than
without SRL (no curves shown). This tutorial asks the same question on
MinAtar Breakout (``pip install '.[minatar]'``): per seed, two DQN runs
(``--preset minatar``'s DQN), one with the SRL objectives of
:mod:`mini_drlcma.variants.srl` on (``--srl``, default all six at weight 1)
and one without, each branched (``mini_drlcma.study.branching``, by frames) at
its switch points; each branch distills θ*'s head and runs CMA-ES on the new
head's last layer for a budget in frames (ε₀ = 0.1, Table 2's cell of
tutorial 10). Every stage is tested greedily on the same 100 episodes of the
seed.

The measures, each paired by seed: the gain over θ* (the test return of
CMA-ES's pick minus that of θ* at the same switch) for both selection rules of
tutorial 10 (the paper's pick, the single best training episode, K = 1; the
re-scored pick, the 5 best candidates by training return, θ* among them, each
on 20 further episodes); SRL on − SRL off at each switch; the later switch
against the first after CMA-ES, in each arm and SRL on − off of that change
(the paper's "switching later now lead to better performance"); and
DQN(s) → CMA-ES(+budget) against DQN alone at the same frames (θ*).

    pip install ".[minatar]"                                          # every command below needs it
    python tutorials/11_state_representation_learning.py --fast      # seconds: a smoke test
    python tutorials/11_state_representation_learning.py --lab       # minutes (see below)
    python tutorials/11_state_representation_learning.py --lab --srl reward=1,inverse=1
    python tutorials/11_state_representation_learning.py --frames 200000 --out runs/srl_200k
    python tutorials/11_state_representation_learning.py --out runs/srl   # the paper's scale
    python tutorials/11_state_representation_learning.py --replot --frames 200000 --out runs/srl_200k

``--frames N`` (default 1,000,000, the paper's Table 2 scale): DQN to N
frames (ε-greedy 1 → 0.1 over N/10 after the 5000 random ones, as the preset
at 1M), switched at N/4, N/2 and N; CMA-ES N/2 frames per branch (Freeway's
1 : 1 at N/2), so DQN(N/2) → CMA-ES meets DQN alone at N. The SRL arm's DQN
takes about 4× the time per frame of the plain one
(tests/benchmarks/bench_srl.py): the paper's scale is hours per seed.

``--lab`` (MinAtar too: ``pip install ".[minatar]"``): 2 seeds; DQN to
20,000 frames (ε-greedy 1 → 0.1 over 10,000), switched at 10,000 and 20,000;
the distillation 1000 Adam steps; CMA-ES 10,000 frames per branch. Two seeds
and a short DQN run are far too few for a claim about SRL (and two seeds
give no interval: the tables print each seed's value); the assertion under
``--lab`` checks only the run's structure (every branch tested by both rules,
CMA-ES spent its budget, the pairing by seed complete), none of the gains
(docs/results.md, "State representation learning", has the measured runs).

Files: ``off/`` and ``on/`` (a folder per cell, as tutorial 10's), ``cells.csv``
(a row per arm, switch and seed) and ``srl_gain.png`` (the gain over θ* against
the switch point, SRL on and off, each seed a dot; a panel per rule).

While it runs it prints a progress line at least every 30 s (``--quiet``: the
tables only); Ctrl-C keeps the finished branches and prints the command that
continues the run, ``--resume DIR``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os
from dataclasses import replace

import numpy as np

from mini_drlcma import check_minatar
from mini_drlcma.study.cli import DamagedFile, Parser, at_least, out_folder, read_csv, weights
from mini_drlcma.study.experiment import cell_folder, run_study, study_settings, trial_count, write_rows
from mini_drlcma.study.folders import add_run_flags, parse_run_args, refuse_other_run
from mini_drlcma.study.intervals import interval_key, mean_ci
from mini_drlcma.study.progress import Progress, WallClock, stop_cleanly
from mini_drlcma.study.runtime import PRESETS
from mini_drlcma.variants.additions import with_additions
from mini_drlcma.variants.srl import SRL_ALL, WEIGHTS, with_srl

COLUMNS = ("arm", "switch_frames", "trial", "seed", "theta_test", "pick_test", "gain",
           "rescored_test", "rescored_gain", "cmaes_frames", "wall_seconds")
PAPER_FRAMES = 1_000_000     # DQN's frames at the paper's scale (the default of --frames)
EXPLORATION = 0.1            # CMA-ES's ε₀, one of tutorial 10's Table 2 grid
RESCORE_TOP, RESCORE_EPISODES = 5, 20   # the re-scored rule, as tutorial 10 runs it
LAB_FRAMES = 20_000          # --lab: DQN's frames, switched at half and at the end
LAB_CMAES_FRAMES = 10_000    # --lab: CMA-ES's frames per branch
LAB_DISTILL_STEPS = 1000     # --lab: Adam steps of the distillation (the preset's: 5000)
MIN_FRAMES = 40_000         # --frames: the first switch at 10,000 frames, after the warm-up
INTEGERS = ("switch_frames", "trial", "seed", "cmaes_frames")     # the others: floats
PICKS = (("paper pick", "pick_test"), ("re-scored pick", "rescored_test"))
KEY = ("a return counts Breakout's points, higher is better; \"A − B\" > 0 means A did better; "
       "a gain of +0.00 over θ*: CMA-ES never beat θ*, so the pick is θ* itself "
       "(more: docs/lab.md, \"Reading the tables\")")


def arms(srl: dict, frames: int = PAPER_FRAMES, lab: bool = False, fast: bool = False) -> dict:
    """{"off": {cell: config}, "on": {cell: config}}: one DQN run per arm and seed,
    branched at its switch points (see the module's docstring)."""
    switches, budget, decay = (frames // 4, frames // 2, frames), frames // 2, frames // 10
    if lab:   # ε-greedy 1 → 0.1 over the first half
        switches, budget, decay = (LAB_FRAMES // 2, LAB_FRAMES), LAB_CMAES_FRAMES, LAB_FRAMES // 2
    minatar = PRESETS["minatar"]
    base = replace(minatar, cmaes_episodes=None, cmaes_frames=budget, exploration=EXPLORATION,
                   dqn=replace(minatar.dqn, epsilon_decay_steps=decay))
    if lab:
        base = replace(base, distill_steps=LAB_DISTILL_STEPS)
    if fast:
        switches = (450, 600)
        base = replace(base, cmaes_frames=300, test_episodes=3, distill_steps=20,
                       distill_obs=300,
                       dqn=replace(base.dqn, warmup_steps=300, epsilon_decay_steps=100))
    base = with_additions(base, rescore_top=RESCORE_TOP,
                          rescore_episodes=3 if fast else RESCORE_EPISODES)

    def cells(cfg):       # the branches of one DQN run: by frames
        return {f"switch {s}": replace(cfg, dqn=replace(cfg.dqn, max_steps=s)) for s in switches}
    return {"off": cells(base), "on": cells(with_srl(base, srl))}


def rows_of(cells, results, arm, seed) -> list:
    rows = []
    for name, cfg in cells.items():
        for t, r in enumerate(results[name]):
            theta, rescored = r.stage_tests["drl"][0], r.stage_tests["rescored"][0]
            rows.append(dict(arm=arm, switch_frames=cfg.dqn.max_steps, trial=t, seed=seed + t,
                             theta_test=theta, pick_test=r.test_mean, gain=r.test_mean - theta,
                             rescored_test=rescored, rescored_gain=rescored - theta,
                             cmaes_frames=r.cmaes_frames[-1] if r.cmaes_frames else 0,
                             wall_seconds=r.wall_seconds))
    return rows


def read_cells(path) -> list:
    """The rows of a run's ``cells.csv``, numbers as numbers (for ``--replot``); a damaged
    file is a DamagedFile error naming it."""
    return read_csv(path, COLUMNS, {key: int if key in INTEGERS else float
                                    for key in COLUMNS[1:]})


def paired(rows_a, rows_b, key_a, key_b=None) -> list:
    """row[key_a] of ``rows_a`` minus row[key_b] (default: key_a) of ``rows_b``, paired by
    seed, in seed order; the two must hold the same seeds."""
    a, b = ({r["seed"]: r for r in rows} for rows in (rows_a, rows_b))
    if a.keys() != b.keys():
        raise ValueError(f"the seeds differ: {sorted(a)} and {sorted(b)}")
    return [a[s][key_a] - b[s][key_b or key_a] for s in sorted(a)]


def table(rows, budget) -> dict:
    """Prints the table and the paired comparisons; returns {rule: {(arm, switch): [the
    gain over θ* per seed, in seed order]}} for the paper's and the re-scored pick."""
    cell = {}
    for r in sorted(rows, key=lambda r: r["seed"]):
        cell.setdefault((r["arm"], r["switch_frames"]), []).append(r)
    switches = sorted({s for _, s in cell})
    print(f"\n{'arm':<8} {'switch':>8} {'θ* test':>20} {'paper pick test':>20} "
          f"{'re-scored pick test':>20} {'paper − θ*':>22} {'re-scored − θ*':>22}")
    for s in switches:
        for arm in ("off", "on"):
            col = lambda key: [r[key] for r in cell[arm, s]]  # noqa: E731
            print(f"{'SRL ' + arm:<8} {s:>8} {mean_ci(col('theta_test'), 2, False):>20} "
                  f"{mean_ci(col('pick_test'), 2, False):>20} "
                  f"{mean_ci(col('rescored_test'), 2, False):>20} "
                  f"{mean_ci(col('gain'), 2):>22} {mean_ci(col('rescored_gain'), 2):>22}")
    seeds = [len(rs) for rs in cell.values()]
    print(interval_key(seeds))
    print(KEY)
    comparisons(cell, switches, budget)
    print(interval_key(seeds))
    return {rule: {key: [r[gain] for r in rs] for key, rs in cell.items()}
            for rule, gain in (("paper pick", "gain"), ("re-scored pick", "rescored_gain"))}


def comparisons(cell, switches, budget) -> None:
    """The paired comparisons of the module's docstring, printed; ``cell``: {(arm, switch):
    rows}."""
    both = lambda differences: "; ".join(mean_ci(differences(key), 2)  # noqa: E731
                                         for _, key in PICKS)
    print("\nSRL on − SRL off, paired by seed (θ*; paper pick; re-scored pick):")
    for s in switches:
        print(f"  switch {s:>8}: " + "; ".join(
            mean_ci(paired(cell["on", s], cell["off", s], key), 2)
            for key in ("theta_test", "pick_test", "rescored_test")))
    print("\nThe later switch − the first, after CMA-ES, paired by seed (paper pick; re-scored):")
    first = switches[0]
    change = lambda arm, s, key: paired(cell[arm, s], cell[arm, first], key)  # noqa: E731
    for arm in ("off", "on"):
        for s in switches[1:]:
            print(f"  SRL {arm:<3} {s:>8} − {first}: "
                  + both(lambda key: change(arm, s, key)))
    for s in switches[1:]:
        print(f"  (SRL on − off) of ({s} − {first}): "
              + both(lambda key: np.subtract(change("on", s, key), change("off", s, key))))
    equal = [(s, s + budget) for s in switches if s + budget in switches]
    print("\nDQN(s) → CMA-ES(+budget) − DQN alone at the same frames (θ*), paired by seed "
          "(paper pick; re-scored):" if equal else
          f"\nNo switch point is {budget} frames (CMA-ES's budget) after another: no "
          f"comparison with DQN alone at the same frames.")
    for s, total in equal:
        for arm in ("off", "on"):
            print(f"  SRL {arm:<3} {s:>8} → {total}: " + both(
                lambda key: paired(cell[arm, s], cell[arm, total], key, "theta_test")))


def plot(gains, out) -> None:
    """The gain over θ* against the switch point, SRL on and off (mean line, seed dots),
    a panel per selection rule."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, (rule, gain) in zip(axes, gains.items()):
        for arm, colour in (("off", "tab:blue"), ("on", "tab:orange")):
            switches = sorted(s for a, s in gain if a == arm)
            ax.plot(switches, [np.mean(gain[arm, s]) for s in switches], "-o", color=colour,
                    label=f"SRL {arm} (mean over seeds)")
            for s in switches:    # the arms' seed dots side by side, not on top of each other
                shift = (0.02 if arm == "on" else -0.02) * (switches[-1] - switches[0])
                ax.plot([s + shift] * len(gain[arm, s]), gain[arm, s], ".", color=colour,
                        alpha=0.5)
        ax.axhline(0, color="gray", lw=0.8, ls=":")
        ax.set(xlabel="switch point (DQN frames)", title=rule)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("test return: CMA-ES's pick − θ*")
    fig.suptitle("gain over θ* of its switch, MinAtar Breakout")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "srl_gain.png"), dpi=110)
    plt.close(fig)
    print(f"figure: {out}/srl_gain.png")


def check_lab_run(rows, trials, budget, lab=False) -> None:
    """What --lab checks: the run's structure only (see the module's docstring); with
    ``lab``, then one sentence: what the run shows and what it cannot."""
    keys = {(r["arm"], r["switch_frames"], r["seed"]) for r in rows}
    assert len(keys) == len(rows) == 2 * 2 * trials, "an arm, switch or seed is missing"
    assert all(np.isfinite([r["theta_test"], r["pick_test"], r["rescored_test"]]).all()
               for r in rows), "a stage was not tested"
    assert all(r["cmaes_frames"] >= budget for r in rows), "a branch stopped short of its budget"
    if lab:
        print(f"This run shows the SRL study's whole pipeline on {trials} seeds (both arms "
              f"branched, every branch tested by both rules, paired by seed); it cannot show "
              f"whether SRL helps: {LAB_FRAMES} DQN frames and {trials} seeds are far too few "
              f"(docs/results.md, \"State representation learning\", has the measured runs).")


def replot(parser, out, experiment, budget) -> None:
    """``--replot``: the table and the figure of the run in ``out``, whose switch points must
    be those of ``experiment``."""
    try:
        rows = read_cells(os.path.join(out, "cells.csv"))
    except DamagedFile as err:
        parser.error(f"--replot: {err}")
    switches = sorted(cfg.dqn.max_steps for cfg in experiment["off"].values())
    held = sorted({int(r["switch_frames"]) for r in rows})
    if held != switches:
        parser.error(f"--replot: {out}/cells.csv has the switch points {held}, these flags "
                     f"{switches}: pass the run's --frames, --lab or --fast")
    plot(table(rows, budget), out)


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--trials", type=at_least(1), default=4,
                        help="seeds, two DQN runs each (default 4; 2 with --fast or --lab)")
    parser.add_argument("--workers", type=at_least(1), default=2,
                        help="seeds run at the same time (default 2)")
    parser.add_argument("--seed", type=at_least(0), default=0, help="the first seed (default 0)")
    parser.add_argument("--srl", type=weights(WEIGHTS, "SRL objective"), default=SRL_ALL,
                        metavar="NAME=W,...",
                        help=f"the SRL arm's weights, of {', '.join(WEIGHTS)} (value: the "
                             f"Q-learning loss, above 0, 1 if not given; the others 0 if not "
                             f"given: off; below 0: the head learns, the encoder gets no "
                             f"gradient from it); default: the six objectives at 1")
    parser.add_argument("--out", type=out_folder, default=None,
                        help="output folder (default runs/srl; runs/tutorials/srl_fast or "
                             "srl_lab with --fast or --lab; a --fast run writes over the last "
                             "--fast run, any other run needs a folder of its own)")
    parser.add_argument("--replot", action="store_true",
                        help="the table and the figure again, from the cells.csv in --out of "
                             "a run with the same --frames, --lab or --fast")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--frames", type=at_least(MIN_FRAMES), default=PAPER_FRAMES,
                      help=f"DQN's frames, switched at a quarter, half and the end; CMA-ES "
                           f"at least half of them per branch (at least {MIN_FRAMES}; default "
                           f"{PAPER_FRAMES}, the paper's scale)")
    mode.add_argument("--fast", action="store_true",
                      help="DQN for 600 frames switched at 450 and 600, CMA-ES 300 frames, 3 "
                           "test and 3 re-scoring episodes, 2 seeds: seconds, to check the "
                           "experiment runs; its numbers compare with nothing")
    mode.add_argument("--lab", action="store_true",
                      help=f"the lab budget: DQN to {LAB_FRAMES} frames switched at half and at "
                           f"the end, CMA-ES {LAB_CMAES_FRAMES} frames, 2 seeds (minutes)")
    add_run_flags(parser)
    args = parse_run_args(parser)
    if args.fast or args.lab:
        args.trials = args.trials if "--trials" in args.flags else 2
    kind = "fast" if args.fast else "lab" if args.lab else None
    args.out = args.out or (os.path.join("runs", "tutorials", f"srl_{kind}") if kind
                            else "runs/srl")
    try:
        experiment = arms(args.srl, args.frames, args.lab, args.fast)
    except ValueError as err:
        parser.error(f"--srl: {err}")
    budget = next(iter(experiment["off"].values())).cmaes_frames
    if args.replot:
        replot(parser, args.out, experiment, budget)
        return
    try:
        check_minatar("MinAtar/Breakout-v1")
    except ModuleNotFoundError as err:
        parser.error(str(err))
    refuse_other_run(parser, args.out, "tutorial 11", args.fast, args.resume,
                     {arm: study_settings(cells, args.seed) for arm, cells in experiment.items()},
                     args.flags, (2 * len(experiment["off"]) * args.trials, "branches"))
    progress = Progress("branches", [cell_folder(os.path.join(args.out, arm), name)
                                     for arm, cells in experiment.items() for name in cells],
                        args.trials, args.out, min(args.workers, args.trials), args.quiet)
    rows = []
    with WallClock(args.out) as clock:          # over all sessions of the run (--resume)
        for arm, cells in experiment.items():
            results, _ = run_study(cells, args.trials, args.seed, args.workers,
                                   os.path.join(args.out, arm), args.resume, progress)
            rows += rows_of(cells, results, arm, args.seed)
    progress.finish()
    print(f"2 arms x {len(experiment['off'])} switch points x {trial_count(args.trials)} in "
          f"{clock.seconds:.0f} s")
    write_rows(os.path.join(args.out, "cells.csv"), rows, COLUMNS)
    gains = table(rows, budget)
    if args.fast:
        print("fast mode: tiny budgets; these returns compare with nothing")
    plot(gains, args.out)
    if args.fast or args.lab:
        check_lab_run(rows, args.trials, budget, args.lab)


if __name__ == "__main__":
    stop_cleanly(main)
