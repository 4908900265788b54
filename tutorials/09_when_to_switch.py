"""Tutorial 9 — when to switch, and does fine-tuning a converged policy help? ([dB20] Figs. 2–3)

The paper's title claim is about *fine-tuning*: DRL first learns a good
policy, then CMA-ES improves it "to a performance level not obtained by
gradient-based optimization alone". Here, on Magman, per seed one DDPG run of
2000 episodes is branched (``mini_drlcma.study.branching``) at several switch
episodes; at each, CMA-ES runs with several initial explorations ε₀ (σ_a0),
on all 4868 actor parameters (the paper) or on the last layer only (260), and
from scratch on the frozen encoder (head at zero, σ₀ = 1: Fig. 2, middle).
Every branch spends the same 2000 episodes. DDPG alone is the DDPG run itself.

Per cell the table gives the maximum training return per trial (mean [95 %
interval]: the bootstrap from 10 seeds, Student's t from 3, the seeds' own
values with fewer; the key under the table says which), θ*'s return at the
switch, the gain over θ* and the difference to DDPG alone at the same budget
(both paired by seed). Files: one folder per cell, ``cells.csv`` (a row per
cell and trial), ``drl_clock.json`` (the DRL run's wall seconds at each
switch), and the figures ``switch_fig3.png`` (mean return per episode, one
line per switch), ``switch_fig2.png`` (best return in the population per
generation) and ``switch_map.png`` (switch × ε₀ per head).

    python tutorials/09_when_to_switch.py --trials 10 --out runs/switch   # about 1.5 h here
    python tutorials/09_when_to_switch.py --replot --out runs/switch      # table and figures again
    python tutorials/09_when_to_switch.py --fast                          # seconds (the tests)
    python tutorials/09_when_to_switch.py --lab --seed 0                  # minutes: a lab
    python tutorials/09_when_to_switch.py --preset released-code --trials 10   # the authors' code

``--lab``: per seed one DDPG run of 400 episodes, switched at 50 and at 200
(ε₀ 0.5, all parameters), 2 seeds. It shows the early against the late
switch from the same run: the later switch starts from a better θ* and
ends higher (asserted), both below DDPG alone at this budget. It cannot show
whether fine-tuning a *converged* DDPG helps (the study's switch at 1000):
that needs the full run.

While it runs it prints a progress line at least every 30 s (``--quiet``: the
tables only); Ctrl-C keeps the finished branches and prints the command that
continues the run, ``--resume DIR``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import json
import math
import os
from dataclasses import replace

import numpy as np

from mini_drlcma.variants.additions import with_additions
from mini_drlcma.study.experiment import (BEST_KNOWN_MAGMAN, cell_folder, draw_curves,
                                          load_study, merge_seed_rows, run_study,
                                          study_settings, trial_count, write_rows)
from mini_drlcma.study.intervals import (T_SEEDS, interval_key, interval_name, mean_ci,
                                         mean_interval)
from mini_drlcma.finetune import TrialResult
from mini_drlcma.study.cli import DamagedFile, Parser, at_least, out_folder, read_csv
from mini_drlcma.study.folders import add_run_flags, parse_run_args, refuse_other_run
from mini_drlcma.study.progress import Progress, WallClock, stop_cleanly
from mini_drlcma.study.runtime import PRESETS, make_trial

HEADS = {"all": None, "last layer": 1}
COLUMNS = ("cell", "switch", "exploration", "head", "start", "trial", "seed", "max_return",
           "switch_return", "test_mean", "sigma0", "episodes", "wall_seconds")


LAB_EPISODES, LAB_SWITCHES = 400, (50, 200)   # --lab: an early and a late switch
KEY = ("returns are negative costs, 0 is best; a paired difference > 0 means the cell did "
       "better; a gain of +0.0000 over θ*: CMA-ES never beat θ*, so the pick is θ* itself "
       "(more: docs/lab.md, \"Reading the tables\")")


def grid(fast: bool, preset: str = "paper", lab: bool = False) -> dict:
    """{cell name: config}: switch × ε₀ × head, DDPG alone, CMA-ES alone, from scratch.

    With ``preset="released-code"``: the paper's Fig. 3 as the authors' code
    runs it, switch × σ_a0 ∈ {0.25 (Fig. 3's caption), 0.5 (their README's
    command)}, all parameters, and DDPG alone."""
    base = PRESETS[preset]
    switches, explorations, scratch = (50, 200, 1000), (0.1, 0.25, 0.5), (200, 1000)
    heads = HEADS
    if preset == "released-code":
        explorations, scratch, heads = (0.25, 0.5), (), {"all": None}
    if fast:  # a 16x16 actor on 0.4 s episodes
        base = replace(base, episodes=60, test_episodes=2, env_kwargs=(("max_seconds", 0.4),),
                       ddpg=replace(base.ddpg, hidden=(16, 16),
                                     warmup_steps=min(base.ddpg.warmup_steps, 40)))
        switches, explorations, scratch = (3, 10), (0.25, 0.5), scratch and (10,)
    if lab:   # one DDPG run of 400 episodes per seed, branched at 50 and 200
        base = replace(base, episodes=LAB_EPISODES)
        switches, explorations, scratch, heads = LAB_SWITCHES, (0.5,), (), {"all": None}
    cells = {}
    for s in switches:
        for e in explorations:
            for head, layers in heads.items():
                cells[f"switch {s}, eps0 {e}, {head}"] = replace(
                    base, switch_episode=s, exploration=e, head_layers=layers)
    cells["DDPG alone"] = replace(base, switch_episode=base.episodes)
    if preset == "paper" and not lab:
        cells["CMA-ES alone"] = replace(base, switch_episode=0, exploration=0.5)
    for s in scratch:
        cells[f"switch {s}, from zero, last layer"] = with_additions(
            replace(base, switch_episode=s, head_layers=1), head_from_zero=True)
    return cells


def rows_of(cells, results, seed) -> list:
    rows = []
    for name, cfg in cells.items():
        for t, r in enumerate(results[name]):
            rows.append(dict(cell=name, switch=cfg.switch_episode, exploration=cfg.exploration,
                             head="last layer" if cfg.head_layers == 1 else "all",
                             start="zero" if getattr(cfg, "head_from_zero", False) else "theta*",
                             trial=t, seed=seed + t, max_return=max(r.returns),
                             switch_return=r.switch_return, test_mean=r.test_mean,
                             sigma0=r.sigma0, episodes=len(r.returns), wall_seconds=r.wall_seconds))
    return rows


def report(rows, fast=False) -> list:
    """The table of every cell and its key; returns (cell, mean, diff to DDPG alone, lo, hi,
    seeds) rows (lo and hi None with too few seeds for an interval)."""
    by_cell = {}
    for row in rows:
        by_cell.setdefault(row["cell"], []).append(row)
    ddpg = {r["seed"]: r["max_return"] for r in by_cell["DDPG alone"]}
    print(f"\n{'cell':<36} {'max return per trial':>32} {'θ* at switch':>13} "
          f"{'gain over θ* (paired)':>32} {'minus DDPG alone (paired)':>32}")
    table = []
    for cell, cell_rows in by_cell.items():
        best = [r["max_return"] for r in cell_rows]
        theta = [r["switch_return"] for r in cell_rows]
        diff = [r["max_return"] - ddpg[r["seed"]] for r in cell_rows]
        finite_theta = all(math.isfinite(v) for v in theta) and cell != "DDPG alone"
        gain = mean_ci(np.subtract(best, theta)) if finite_theta else "-"
        print(f"{cell:<36} {mean_ci(best, signed=False):>32} "
              f"{(f'{np.mean(theta):+.4f}' if finite_theta else '-'):>13} {gain:>32} "
              f"{(mean_ci(diff) if cell != 'DDPG alone' else '-'):>32}")
        ci = mean_interval(diff)
        bounds = (None, None) if ci.low is None else (float(ci.low), float(ci.high))
        table.append((cell, float(np.mean(best)), float(ci.mean), *bounds, ci.seeds))
    print(interval_key(len(rs) for rs in by_cell.values()))
    print(KEY)
    best_cell = max(table, key=lambda row: row[1])
    print(f"\nbest cell: {best_cell[0]}, mean max return {best_cell[1]:.4f}"
          + ("" if fast else f" (best known {BEST_KNOWN_MAGMAN})"))
    if any(row[3] is None for row in table):
        print("cells above DDPG alone at the same budget: too few seeds for a paired interval")
        return table
    above = [row for row in table if row[0] != "DDPG alone" and row[3] > 0]
    print("cells above DDPG alone at the same budget, paired 95 % CI above 0: "
          + (", ".join(f"{c} ({d:+.4f} [{lo:+.4f}, {hi:+.4f}])" for c, _, d, lo, hi, _ in above)
             if above else "none"))
    return table


def read_cells(path) -> list:
    """The rows of a study's ``cells.csv``, numbers as numbers; a damaged file is a
    DamagedFile error naming it."""
    numbers = {key: float for key in COLUMNS[5:]}
    return read_csv(path, COLUMNS, dict(numbers, trial=int, switch=int, exploration=float))


def generation_best(result: TrialResult) -> tuple:
    """(episode at the end of each CMA-ES generation, best return in its population)."""
    lam = 4 + int(3 * math.log(result.best_policy.head_vector().size))
    first = len(result.drl_frames) or 1          # CMA-ES alone: its calibration episode first
    cmaes = np.array(result.returns[first:])
    generations = len(cmaes) // lam
    best = cmaes[:generations * lam].reshape(generations, lam).max(axis=1)
    return first + lam * np.arange(1, generations + 1), best


def plot(cells, results, table, out, fast) -> None:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figures")
        return
    best_known = None if fast else BEST_KNOWN_MAGMAN
    explorations = sorted({cfg.exploration for n, cfg in cells.items() if "eps0" in n})
    switches = sorted({cfg.switch_episode for n, cfg in cells.items() if "eps0" in n})
    heads = [h for h in HEADS if f"switch {switches[0]}, eps0 {explorations[-1]}, {h}" in cells]
    if results is not None:
        draw_learning_figures(plt, cells, results, out, best_known, switches, explorations,
                              heads)
    draw_map(plt, table, out, switches, explorations, heads)
    print(f"figures: {out}/" + ("switch_fig3.png, switch_fig2.png, " if results else "")
          + "switch_map.png")


def draw_learning_figures(plt, cells, results, out, best_known, switches, explorations,
                          heads) -> None:
    """switch_fig3.png (mean return per episode) and switch_fig2.png (best per generation)."""
    e_top = explorations[-1]
    panels = [(h, e) for h in heads for e in (explorations if len(heads) == 1 else [e_top])]
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.5), squeeze=False)
    for ax, (head, e) in zip(axes[0], panels):
        runs = {f"DDPG({s}) -> CMA-ES({e}, {head})": results[f"switch {s}, eps0 {e}, {head}"]
                for s in switches}
        runs["DDPG alone"] = results["DDPG alone"]
        draw_curves(ax, runs, switches, best_known)
        ax.set_title(f"mean return per episode, {interval_name(len(runs['DDPG alone']))} "
                     f"({head}, eps0 {e})", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "switch_fig3.png"), dpi=110)
    plt.close(fig)
    fig, axes = plt.subplots(1, len(heads), figsize=(6.5 * len(heads), 4.5), sharey=True,
                             squeeze=False)
    for ax, head in zip(axes[0], heads):
        for s in switches:
            for e in explorations:
                curves = [generation_best(r) for r in results[f"switch {s}, eps0 {e}, {head}"]]
                n = min(len(c[1]) for c in curves)
                ax.plot(curves[0][0][:n], np.mean([c[1][:n] for c in curves], axis=0), lw=1,
                        label=f"switch {s}, eps0 {e}")
        ddpg = np.array([np.maximum.accumulate(r.returns) for r in results["DDPG alone"]])
        ax.plot(np.arange(1, ddpg.shape[1] + 1), ddpg.mean(axis=0), "k--", lw=1,
                label="DDPG alone: best so far")
        if best_known is not None:
            ax.axhline(best_known, ls=":", color="gray")
            ax.set_ylim(-1.5, -0.3)
        ax.set(xlabel="episode", ylabel="best return in the population (mean over trials)",
               title=f"[dB20] Fig. 2 right: CMA-ES per generation ({head})")
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "switch_fig2.png"), dpi=110)
    plt.close(fig)


def draw_map(plt, table, out, switches, explorations, heads) -> None:
    """switch_map.png: switch × ε₀ per head, the mean max return and the paired difference
    to DDPG alone (with its interval, if the seeds are enough for one) written on each cell
    in black or white, whichever reads on its colour."""
    means = {row[0]: row for row in table}
    fig, axes = plt.subplots(1, len(heads), figsize=(6 * len(heads), 4), squeeze=False)
    for ax, head in zip(axes[0], heads):
        grid_values = np.array([[means[f"switch {s}, eps0 {e}, {head}"][1] for e in explorations]
                                for s in switches])
        image = ax.imshow(grid_values, cmap="viridis", aspect="auto")
        for i, s in enumerate(switches):
            for j, e in enumerate(explorations):
                _, mean, diff, lo, hi, _ = means[f"switch {s}, eps0 {e}, {head}"]
                light = image.norm(mean) > 0.5            # viridis: yellow at the top
                bounds = "" if lo is None else f"\n[{lo:+.3f}, {hi:+.3f}]"
                ax.text(j, i, f"{mean:.3f}\nvs DDPG {diff:+.3f}{bounds}",
                        ha="center", va="center", fontsize=7, color="k" if light else "w")
        ax.set_xticks(range(len(explorations)), [f"eps0 {e}" for e in explorations])
        ax.set_yticks(range(len(switches)), [f"switch {s}" for s in switches])
        ax.set_title(f"mean max return per trial ({head}); vs DDPG alone: paired, "
                     f"{interval_name(table[0][5])}", fontsize=9)
        fig.colorbar(image, ax=ax)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "switch_map.png"), dpi=110)
    plt.close(fig)


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--trials", type=at_least(1), default=10, help="seeds, one DDPG run each")
    parser.add_argument("--workers", type=at_least(1), default=2, help="seeds run at the same time")
    parser.add_argument("--seed", type=at_least(0), default=0, help="the first seed")
    parser.add_argument("--out", type=out_folder, default=None,
                        help="output folder (default runs/switch, runs/switch_released)")
    parser.add_argument("--replot", action="store_true",
                        help="run nothing: table and figures from --out's files")
    parser.add_argument("--table", nargs="+", metavar="CSV",
                        help="run nothing: the table and switch_map.png (into --out) from these "
                             "cells.csv files, one study whose seeds ran in several folders")
    parser.add_argument("--preset", choices=("paper", "released-code"), default="paper",
                        help="paper: the whole grid; released-code: the authors' code's "
                             "Fig. 3, switch x sigma_a0 in {0.25, 0.5}, all parameters")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="a 16x16 actor, 60 episodes of 0.4 s, 2 trials: seconds, to "
                           "check the study runs; its numbers compare with nothing")
    mode.add_argument("--lab", action="store_true",
                      help=f"the lab budget: one DDPG run of {LAB_EPISODES} episodes per seed "
                           f"switched at {LAB_SWITCHES[0]} and {LAB_SWITCHES[1]}, 2 trials "
                           f"(minutes; see the docstring)")
    add_run_flags(parser)
    args = parse_run_args(parser)
    suffix = "" if args.preset == "paper" else "_released"
    if args.fast:
        args.trials = args.trials if "--trials" in args.flags else 2
        args.out = args.out or os.path.join("runs", "tutorials", f"switch_fast{suffix}")
    elif args.out is None:
        args.out = os.path.join("runs", "tutorials", "switch_lab") if args.lab else \
            f"runs/switch{suffix}"
    if args.lab and args.preset != "paper":
        parser.error("--lab runs the paper preset only")
    if args.lab and "--trials" not in args.flags:
        args.trials = 2
    cells = grid(args.fast, args.preset, args.lab)
    csv_path = os.path.join(args.out, "cells.csv")
    if args.table:
        try:
            rows = merge_seed_rows(args.table, read_cells)
        except DamagedFile as err:
            parser.error(f"--table: {err}")
        os.makedirs(args.out, exist_ok=True)
        cells = {name: cfg for name, cfg in cells.items() if name in {r["cell"] for r in rows}}
        plot(cells, None, report(rows, args.fast), args.out, args.fast)
        return
    if args.replot:
        try:
            rows = read_cells(csv_path)
            cells = {name: cfg for name, cfg in cells.items()
                     if name in {r["cell"] for r in rows}}
            results = load_study(cells, args.out, 1 + max(r["trial"] for r in rows))
        except DamagedFile as err:
            if not (os.path.exists(csv_path) and "no such file" in str(err)):
                parser.error(f"--replot: {err}")
            print(f"{args.out} holds the table, not the per-trial files (a shipped study): "
                  f"the table and switch_map.png only")
            results = None
    else:
        refuse_other_run(parser, args.out, f"tutorial 09 ({args.preset})", args.fast, args.resume,
                         study_settings(cells, args.seed), args.flags,
                         (len(cells) * args.trials, "branches"))
        progress = Progress("branches", [cell_folder(args.out, name) for name in cells],
                            args.trials, args.out, min(args.workers, args.trials), args.quiet)
        with WallClock(args.out) as clock:      # over all sessions of the run (--resume)
            results, clocks = run_study(cells, args.trials, args.seed, args.workers, args.out,
                                        args.resume, progress)
        progress.finish()
        wall = clock.seconds
        rows = rows_of(cells, results, args.seed)
        write_rows(csv_path, rows, COLUMNS)
        with open(os.path.join(args.out, "drl_clock.json"), "w") as f:
            json.dump({"wall_seconds": wall, "drl_seconds_at_switch": clocks}, f, indent=1)
        lengths = [make_trial(cfg, args.seed).drl_length() for cfg in cells.values()]
        separate = sum(clock.get(n, 0.0) for clock in clocks for n in lengths)
        print(f"{len(cells)} cells x {trial_count(args.trials)} in {wall:.0f} s; DRL episodes "
              f"played per seed: {max(lengths)}, as separate runs {sum(lengths)} "
              f"(their DRL time: {separate:.0f} s in all, "
              f"here {sum(max(c.values(), default=0) for c in clocks):.0f} s)")
    table = report(rows, args.fast)
    if args.fast:
        print("fast mode: tiny budgets on 0.4 s episodes; these returns compare with nothing")
    plot(cells, results, table, args.out, args.fast)
    if args.lab:
        check_lab_finding(table)


def check_lab_finding(table) -> None:
    """What --lab teaches, checked: the later switch, from a better θ*, ends higher; then,
    in one sentence, what the run shows and what it cannot."""
    mean_max = {cell: mean for cell, mean, *_ in table}
    early, late = (f"switch {s}, eps0 0.5, all" for s in LAB_SWITCHES)
    assert mean_max[late] > mean_max[early], mean_max
    print(f"as documented: {late} above {early} (docs/results.md, the lab)")
    seeds = table[0][5]
    few = f", nor, with {seeds} seeds, how sure the ordering is" if seeds < T_SEEDS else ""
    print(f"This run shows that the later switch, from a better θ*, ends higher "
          f"({mean_max[late]:.4f} against {mean_max[early]:.4f}; DDPG alone "
          f"{mean_max['DDPG alone']:.4f}, at {LAB_EPISODES} episodes); it cannot show whether "
          f"fine-tuning a converged DDPG helps (the full study's switch at 1000){few}.")


if __name__ == "__main__":
    stop_cleanly(main)
