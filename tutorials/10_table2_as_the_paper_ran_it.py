"""Tutorial 10 — Table 2 as the paper ran it: a converged DQN, CMA-ES with the paper's budget ([dB20] sec. 5, Fig. 2)

The paper gives CMA-ES as many frames as DQN had, or more (Freeway 50M after
DQN's 50M, Enduro 200M after 50M), and compares DQN(50M) with DQN(50M) →
CMA-ES, without a DQN that also got the extra frames. Here on MinAtar
Breakout (``pip install '.[minatar]'``), per seed, one DQN run of 1M frames
(``--preset minatar``'s DQN) is branched (``mini_drlcma.study.branching``, by
frames) at 0.25M, 0.5M and 1M frames; each branch distills θ*'s head and runs
CMA-ES on the new head's last layer with a budget in frames:

    switch 0.25M / 0.5M / 1M × ε₀ 0.1 / 0.25 / 0.5     CMA-ES 0.5M frames (Freeway's 1 : 1 at 0.5M)
    switch 0.5M × ε₀ 0.1 / 0.25 / 0.5                  CMA-ES 2M frames (Enduro's 4 : 1)
    switch 0.25M / 1M, head from zero, σ₀ = 1          CMA-ES 0.5M frames (Fig. 2 middle)

Every stage is tested greedily on the same 100 episodes of the seed: DQN's θ*
and final networks at the switch, the distilled head, CMA-ES's final mean,
the paper's pick (the single best training episode, K = 1) and the re-scored
pick (the 5 best candidates by training return, θ* among them, each on the
same 20 further episodes; the best mean is tested). The equal-budget control:
DQN at 1M frames (θ* and final networks, from the 1M branch) against DQN(0.5M)
→ CMA-ES(+0.5M frames).

Files: one folder per cell (``trial_N.json``), ``cells.csv`` (a row per cell
and seed), ``table2_curves.png`` (DQN's training return and every branch's
CMA-ES population against frames), ``table2_map.png`` (switch × ε₀ of the
test gains over θ*).

    pip install ".[minatar]"                                         # every command below needs it
    python tutorials/10_table2_as_the_paper_ran_it.py --out runs/table2     # 4 seeds, 2 at a time
    python tutorials/10_table2_as_the_paper_ran_it.py --replot --out runs/table2
    python tutorials/10_table2_as_the_paper_ran_it.py --seed 2 --trials 2 --out runs/table2_more   # seeds 2, 3
    python tutorials/10_table2_as_the_paper_ran_it.py --table runs/table2/cells.csv runs/table2_more/cells.csv --out runs/table2_all
    python tutorials/10_table2_as_the_paper_ran_it.py --fast                # seconds (the tests)
    python tutorials/10_table2_as_the_paper_ran_it.py --lab --seed 0        # minutes: a lab

``--lab`` is the experiment at lab scale (it needs MinAtar too:
``pip install ".[minatar]"``): per seed one DQN run of 50k frames (ε-greedy
1 → 0.1 over 25k instead of 100k), switched at 25k (CMA-ES gets the other
25k frames) and at 50k (DQN alone at the same frames), ε₀ 0.5, 2 seeds. It
shows the comparison the paper leaves out, DQN → CMA-ES against a DQN with
the same frames, and both selection rules. At the paper's scale DQN alone
at 1M frames beats DQN(0.5M) → CMA-ES(+0.5M) on average in every cell
(docs/results.md, "Table 2 as the paper ran it"). At 50k frames, a
twentieth of the way to a converged DQN, the lab's answer depends on the
selection rule (docs/results.md, the lab): with the paper's pick DQN alone
is ahead on both seeds, as at the paper's scale, while the re-scored pick
is ahead of DQN's θ* on both seeds and splits against its final networks.
A budget this short shows how to make the comparison, not its converged
answer. The run's last line compares its own paired difference with the
paper-scale answer. Two seeds give no
interval: a class pools its seeds with ``--table`` (each
student ``--lab --seed 2k``, then ``--table DIR/cells.csv ...``).

While it runs it prints a progress line at least every 30 s (``--quiet``: the
tables only); Ctrl-C keeps the finished branches and prints the command that
continues the run, ``--resume DIR``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os
import re
from dataclasses import replace

import numpy as np

from mini_drlcma import check_minatar
from mini_drlcma.variants.additions import with_additions
from mini_drlcma.study.experiment import (cell_folder, load_study, merge_seed_rows, run_study,
                                          study_settings, write_rows)
from mini_drlcma.study.intervals import interval_key, mean_ci
from mini_drlcma.finetune import TrialResult
from mini_drlcma.study.cli import DamagedFile, Parser, at_least, out_folder, read_csv
from mini_drlcma.study.folders import add_run_flags, parse_run_args, refuse_other_run
from mini_drlcma.study.progress import Progress, WallClock, stop_cleanly
from mini_drlcma.study.runtime import PRESETS

COLUMNS = ("cell", "switch_frames", "exploration", "start", "cmaes_budget", "trial", "seed",
           "theta_test", "drl_final_test", "distilled_test", "paper_pick_test",
           "rescored_test", "cmaes_mean_test", "cmaes_frames", "rescore_frames",
           "drl_last_50k", "wall_seconds")
WINDOW = 50_000


LAB_FRAMES = 50_000   # --lab: DQN's frames; switched at half and at the end
KEY = ("a return counts Breakout's points, higher is better; \"A - B\" > 0 means A did better; "
       "a gain of +0.00 over θ*: CMA-ES never beat θ*, so the pick is θ* itself "
       "(more: docs/lab.md, \"Reading the tables\")")


def grid(fast: bool, lab: bool = False) -> dict:
    """{cell name: config} of one DQN run's branches (see the module's docstring)."""
    switches, explorations, short, long_ = (250_000, 500_000, 1_000_000), (0.1, 0.25, 0.5), \
        500_000, 2_000_000
    base = replace(PRESETS["minatar"], cmaes_episodes=None, cmaes_frames=short)
    if lab:   # DQN to 50k frames (ε-greedy 1 → 0.1 over 25k), switched at 25k and 50k
        half = LAB_FRAMES // 2
        switches, explorations, short = (half, LAB_FRAMES), (0.5,), half
        base = replace(base, cmaes_frames=short,
                       dqn=replace(base.dqn, epsilon_decay_steps=half))
    if fast:
        switches, explorations, short, long_ = (750, 1500, 3000), (0.25, 0.5), 1500, 3000
        base = replace(base, cmaes_frames=short, test_episodes=3, distill_steps=50,
                       distill_obs=500,
                       dqn=replace(base.dqn, warmup_steps=300, epsilon_decay_steps=500))
    base = with_additions(base, rescore_top=5, rescore_episodes=3 if fast else 20)
    at = lambda frames, **kw: replace(base, dqn=replace(base.dqn, max_steps=frames), **kw)  # noqa: E731
    cells = {}
    for s in switches:
        for e in explorations:
            cells[f"switch {s}, eps0 {e}"] = at(s, exploration=e)
    if lab:
        return cells
    for e in explorations:
        cells[f"switch {switches[1]}, eps0 {e}, {long_} frames"] = at(switches[1], exploration=e,
                                                                      cmaes_frames=long_)
    for s in (switches[0], switches[-1]):
        cells[f"switch {s}, from zero"] = at(s, head_from_zero=True)
    return cells


def last_window(result: TrialResult) -> float:
    """DQN's mean training return over the episodes ending in its last 50k frames."""
    ends, returns = np.array(result.drl_frames), np.array(result.returns[:len(result.drl_frames)])
    return float(returns[ends > ends[-1] - WINDOW].mean())


def rows_of(cells, results, seed) -> list:
    rows = []
    for name, cfg in cells.items():
        for t, r in enumerate(results[name]):
            stage = lambda s: r.stage_tests.get(s, [float("nan")])[0]  # noqa: E731
            rows.append(dict(
                cell=name, switch_frames=cfg.dqn.max_steps, exploration=cfg.exploration,
                start="zero" if cfg.head_from_zero else "theta*", cmaes_budget=cfg.cmaes_frames,
                trial=t, seed=seed + t, theta_test=stage("drl"), drl_final_test=stage("drl final"),
                distilled_test=stage("distilled"), paper_pick_test=r.test_mean,
                rescored_test=stage("rescored"), cmaes_mean_test=stage("cmaes mean"),
                cmaes_frames=r.cmaes_frames[-1] if r.cmaes_frames else 0,
                rescore_frames=r.rescore_frames, drl_last_50k=last_window(r),
                wall_seconds=r.wall_seconds))
    return rows


def read_cells(path) -> list:
    """The rows of a study's ``cells.csv``, numbers as numbers; a damaged file is a
    DamagedFile error naming it."""
    return read_csv(path, COLUMNS, {key: float for key in COLUMNS[1:] if key != "start"})


def merged_rows(paths) -> list:
    """The rows of several runs' ``cells.csv`` as one study (seeds run in separate folders,
    e.g. with ``--seed``); a seed found in two files is an error."""
    try:
        return merge_seed_rows(paths, read_cells)
    except DamagedFile as err:
        raise ValueError(f"--table: {err}") from None


def ci(values) -> str:
    """A test return of Breakout: the mean and its interval, two decimals."""
    return mean_ci(values, digits=2, signed=False)


def dci(values) -> str:
    """A difference of test returns: the mean and its interval, two decimals, with its sign."""
    return mean_ci(values, digits=2)


def report(rows) -> dict:
    """The table; returns {cell: (paper-pick gain, re-scored gain)} over θ* (means)."""
    by_cell = {}
    for row in rows:
        by_cell.setdefault(row["cell"], []).append(row)
    print(f"\n{'cell':<44} {'θ* of its switch':>22} {'paper pick':>22} {'re-scored pick':>22} "
          f"{'paper - θ* (paired)':>22} {'re-scored - θ*':>22} {'CMA-ES mean':>22}")
    gains = {}
    for cell, rs in by_cell.items():
        col = lambda key: np.array([r[key] for r in rs])  # noqa: E731
        theta, paper, rescored = col("theta_test"), col("paper_pick_test"), col("rescored_test")
        print(f"{cell:<44} {ci(theta):>22} {ci(paper):>22} {ci(rescored):>22} "
              f"{dci(paper - theta):>22} {dci(rescored - theta):>22} {ci(col('cmaes_mean_test')):>22}")
        gains[cell] = (float(np.mean(paper - theta)), float(np.mean(rescored - theta)))
    seeds = [len(rs) for rs in by_cell.values()]
    print(interval_key(seeds))
    print(KEY)
    one_m = max(r["switch_frames"] for r in rows)
    half = sorted({r["switch_frames"] for r in rows})[-2]
    dqn = {r["seed"]: r for r in by_cell[f"switch {int(one_m)}, eps0 0.5"]}
    print(f"\nthe equal-budget control: DQN at {int(one_m)} frames against DQN({int(half)}) -> "
          f"CMA-ES(+{int(one_m - half)} frames), paired by seed")
    print(f"{'':<44} {'DQN θ*':>22} {'DQN final networks':>22}")
    print(f"{'DQN alone':<44} {ci([r['theta_test'] for r in dqn.values()]):>22} "
          f"{ci([r['drl_final_test'] for r in dqn.values()]):>22}")
    for cell, rs in by_cell.items():
        if rs[0]["switch_frames"] != half or rs[0]["switch_frames"] + rs[0]["cmaes_budget"] != one_m:
            continue
        for pick, key in (("paper pick", "paper_pick_test"), ("re-scored", "rescored_test")):
            theta = [r[key] - dqn[r["seed"]]["theta_test"] for r in rs]
            final = [r[key] - dqn[r["seed"]]["drl_final_test"] for r in rs]
            print(f"{cell + ', ' + pick:<44} {dci(theta):>22} {dci(final):>22}")
    print(interval_key(seeds))
    frames = {int(r["switch_frames"]): [] for r in rows}
    for r in rows:
        frames[int(r["switch_frames"])].append(r["drl_last_50k"])
    print("\nDQN's training return over its last 50k frames (exploration on): "
          + ", ".join(f"{f} frames {np.mean(v):.2f}" for f, v in sorted(frames.items())))
    return gains


def pyplot():
    """matplotlib's pyplot (the plot extra), or None with a line saying so."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figures")
        return None
    return plt


def plot(cells, results, gains, out) -> None:
    plt = pyplot()
    if plt is None:
        return
    longest = max(cells, key=lambda name: cells[name].dqn.max_steps)
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.5), sharey=True)
    for r in results[longest]:
        ends = np.array(r.drl_frames)
        returns = np.array(r.returns[:len(ends)])
        smooth = np.convolve(returns, np.ones(50) / 50, mode="valid")
        for ax in axes:
            ax.plot(ends[49:], smooth, color="k", lw=0.8, alpha=0.6)
    for ax, measure in zip(axes, ("mean", "best")):
        for name, cfg in cells.items():
            curves = [generation_curve(r, cfg.dqn.max_steps, measure) for r in results[name]]
            n = min(len(c[0]) for c in curves)
            ax.plot(curves[0][0][:n], np.mean([c[1][:n] for c in curves], axis=0), lw=1,
                    label=name)
        for s in sorted({cfg.dqn.max_steps for cfg in cells.values()}):
            ax.axvline(s, ls=":", color="gray")
        ax.set(xlabel="frames", ylabel="training return",
               title=f"DQN (black, 50-episode mean, per seed) and CMA-ES's population {measure} "
                     f"(mean over seeds)")
        ax.title.set_fontsize(8)
    axes[1].legend(fontsize=5)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "table2_curves.png"), dpi=110)
    plt.close(fig)
    plot_map(gains, out)
    print(f"figure: {out}/table2_curves.png")


def plot_map(gains, out) -> None:
    """Switch × ε₀ of the mean test gains over θ*, for the paper's and the re-scored pick."""
    plt = pyplot()
    if plt is None:
        return
    cell = re.compile(r"switch (\d+), eps0 ([\d.]+)$")
    grid = {(int(m[1]), float(m[2])): gain for name, gain in gains.items()
            if (m := cell.match(name))}
    switches, explorations = sorted({s for s, _ in grid}), sorted({e for _, e in grid})
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax, k, pick in zip(axes, (0, 1), ("paper pick", "re-scored pick")):
        values = np.array([[grid[s, e][k] for e in explorations] for s in switches])
        image = ax.imshow(values, cmap="RdBu", vmin=-abs(values).max(), vmax=abs(values).max())
        for i in range(len(switches)):
            for j in range(len(explorations)):
                dark = abs(image.norm(values[i, j]) - 0.5) > 0.3   # RdBu: dark at both ends
                ax.text(j, i, f"{values[i, j]:+.2f}", ha="center", va="center", fontsize=8,
                        color="w" if dark else "k")
        ax.set_xticks(range(len(explorations)), [f"eps0 {e}" for e in explorations])
        ax.set_yticks(range(len(switches)), [f"switch {s}" for s in switches])
        ax.set_title(f"test gain over θ* of its switch ({pick}), mean over seeds", fontsize=8)
        fig.colorbar(image, ax=ax)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "table2_map.png"), dpi=110)
    plt.close(fig)
    print(f"figure: {out}/table2_map.png")


def generation_curve(result: TrialResult, switch_frames: int, measure: str) -> tuple:
    """(frames at the end of each CMA-ES generation, the population's mean or best return)."""
    first = len(result.drl_frames)
    lam = (len(result.returns) - first) // len(result.cmaes_frames)
    returns = np.array(result.returns[first:first + lam * len(result.cmaes_frames)])
    returns = returns.reshape(len(result.cmaes_frames), lam)
    values = returns.mean(axis=1) if measure == "mean" else returns.max(axis=1)
    return switch_frames + np.array(result.cmaes_frames), values


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--trials", type=at_least(1), default=4, help="seeds, one DQN run each")
    parser.add_argument("--workers", type=at_least(1), default=2, help="seeds run at the same time")
    parser.add_argument("--seed", type=at_least(0), default=0, help="the first seed")
    parser.add_argument("--out", type=out_folder, default=None,
                        help="output folder (default runs/table2; runs/tutorials/table2_fast "
                             "or table2_lab with --fast or --lab)")
    parser.add_argument("--replot", action="store_true",
                        help="run nothing: table and figures from --out's files")
    parser.add_argument("--table", nargs="+", metavar="CSV",
                        help="run nothing: the table and table2_map.png (into --out) from these "
                             "cells.csv files, one study whose seeds ran in several folders")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="DQN for 3000 frames, CMA-ES 1500-3000, 2 seeds: seconds, to check "
                           "the experiment runs; its numbers compare with nothing")
    mode.add_argument("--lab", action="store_true",
                      help=f"the lab budget: DQN to {LAB_FRAMES} frames switched at half, "
                           f"CMA-ES the other half, against DQN at {LAB_FRAMES} (minutes; see "
                           f"the docstring)")
    add_run_flags(parser)
    args = parse_run_args(parser)
    try:
        check_minatar("MinAtar/Breakout-v1")
    except ModuleNotFoundError as err:
        parser.error(str(err))
    kind = "fast" if args.fast else "lab" if args.lab else None
    args.out = args.out or (os.path.join("runs", "tutorials", f"table2_{kind}") if kind
                            else "runs/table2")
    if args.table:
        try:
            rows = merged_rows(args.table)
        except ValueError as err:
            parser.error(str(err))
        os.makedirs(args.out, exist_ok=True)
        plot_map(report(rows), args.out)
        return
    if (args.fast or args.lab) and "--trials" not in args.flags:
        args.trials = 2
    cells = grid(args.fast, args.lab)
    csv_path = os.path.join(args.out, "cells.csv")
    if args.replot:
        try:
            trials = 1 + int(max(r["trial"] for r in read_cells(csv_path)))
            results = load_study(cells, args.out, trials)
        except DamagedFile as err:
            parser.error(f"--replot: {err}")
    else:
        refuse_other_run(parser, args.out, "tutorial 10", args.fast, args.resume,
                         study_settings(cells, args.seed), args.flags,
                         (len(cells) * args.trials, "branches"))
        progress = Progress("branches", [cell_folder(args.out, name) for name in cells],
                            args.trials, args.out, min(args.workers, args.trials), args.quiet)
        with WallClock(args.out) as clock:      # over all sessions of the run (--resume)
            results, _ = run_study(cells, args.trials, args.seed, args.workers, args.out,
                                   args.resume, progress)
        progress.finish()
        print(f"{len(cells)} cells x {args.trials} seeds in {clock.seconds:.0f} s")
    rows = rows_of(cells, results, args.seed)
    if not args.replot:
        write_rows(csv_path, rows, COLUMNS)
    gains = report(rows)
    if args.fast:
        print("fast mode: tiny budgets; these returns compare with nothing")
    plot(cells, results, gains, args.out)
    if args.lab:
        check_lab_finding(rows)


def check_lab_finding(rows) -> None:
    """What --lab shows reliably, checked: DQN learns within the lab's frames (its training
    return over the last 50k frames is higher at the end than at the switch). Whether
    CMA-ES beats θ* or DQN alone at this budget is printed, not asserted: two seeds of
    25k frames cannot settle it (docs/results.md, the lab). Then, in one sentence, the
    run's equal-budget difference against the paper-scale answer."""
    window = {}
    for r in rows:
        window.setdefault(r["switch_frames"], []).append(r["drl_last_50k"])
    early, late = (np.mean(window[frames]) for frames in sorted(window))
    assert late > early, window
    print(f"as documented: DQN's training return rises from {early:.2f} at the switch to "
          f"{late:.2f} at {LAB_FRAMES} frames")
    half = LAB_FRAMES // 2
    dqn = {r["seed"]: r["drl_final_test"] for r in rows if r["switch_frames"] == LAB_FRAMES}
    diff = [r["paper_pick_test"] - dqn[r["seed"]] for r in rows if r["switch_frames"] == half]
    verdict = "CMA-ES ahead, the reverse of" if np.mean(diff) > 0 else "DQN ahead, as in"
    print(f"This run's DQN({half}) -> CMA-ES(+{half} frames) minus DQN alone at {LAB_FRAMES} "
          f"frames (paper pick against DQN's final networks, paired by seed) is {dci(diff)}: "
          f"{verdict} the paper-scale answer, where DQN alone at 1M frames beats DQN(0.5M) -> "
          f"CMA-ES(+0.5M) on average in every cell (docs/results.md, \"Table 2 as the paper "
          f"ran it\"); at {LAB_FRAMES} frames DQN is far from converged, so the lab shows how "
          f"to make the comparison, not its converged answer.")


if __name__ == "__main__":
    stop_cleanly(main)
