"""Tutorial 11 — state representation learning before the switch ([dB20] sec. 5, [dB18b])

On CarRacing the paper found that switching to CMA-ES later did worse, blamed
an over-fitting encoder, and added SRL objectives to DQN's loss: "switching
later now lead to better performance", but the final returns were lower than
without SRL (no curves shown). This tutorial asks the same question at lab
scale on MinAtar Breakout (``pip install '.[minatar]'``): per seed, two DQN
runs (``--preset minatar``'s DQN), one with the SRL objectives of
:mod:`mini_drlcma.variants.srl` on (``--srl``, default all six at weight 1)
and one without, each branched (``mini_drlcma.study.branching``, by frames) at
two switch points; each branch distills θ*'s head and runs CMA-ES on the new
head's last layer for a budget in frames (ε₀ = 0.5). Every stage is tested
greedily on the same 100 episodes of the seed.

The measure is the gain over θ*: the test return of CMA-ES's pick (the best
training episode, K = 1, as the paper) minus the test return of θ* at the
same switch, paired by seed, for SRL on and SRL off; and how the gain moves
from the early to the late switch in each arm.

    python tutorials/11_state_representation_learning.py --fast      # seconds: a smoke test
    python tutorials/11_state_representation_learning.py --lab       # minutes (see below)
    python tutorials/11_state_representation_learning.py --lab --srl reward=1,inverse=1

``--lab``: 2 seeds; DQN to 20,000 frames (the first 5000 random, ε-greedy 1 → 0.1
over 10,000), switched at 10,000 and 20,000; the distillation 1000 Adam steps;
CMA-ES 10,000 frames per branch. The SRL arm's DQN takes about 4× the time per
frame of the plain one (tests/benchmarks/bench_srl.py), which is what keeps
the lab's DQN this short. What it can show: two seeds and a
short DQN run are far too few for a claim about SRL; the assertion under
``--lab`` checks only the run's structure (every branch tested, CMA-ES spent
its budget, the pairing by seed complete), none of the gains, because no
difference between the arms was reliable in the measured lab run
(docs/results.md, "State representation learning"). The paper-scale
question (switches at 0.25M, 0.5M and 1M frames, 4 seeds) is the command in
that section.

Files: ``off/`` and ``on/`` (a folder per cell, as tutorial 10's), ``cells.csv``
(a row per arm, switch and seed) and ``srl_gain.png`` (the gain over θ* against
the switch point, SRL on and off, each seed a dot).
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os
import sys
import time
from dataclasses import replace

import numpy as np

from mini_drlcma import check_minatar
from mini_drlcma.study.cli import Parser, at_least, out_folder, refuse_other_run, weights
from mini_drlcma.study.experiment import mean_ci, run_study, write_rows
from mini_drlcma.study.runtime import PRESETS
from mini_drlcma.variants.srl import SRL_ALL, WEIGHTS, with_srl

COLUMNS = ("arm", "switch_frames", "trial", "seed", "theta_test", "pick_test", "gain",
           "cmaes_frames", "wall_seconds")
LAB_FRAMES = 20_000          # --lab: DQN's frames, switched at half and at the end
LAB_CMAES_FRAMES = 10_000    # --lab: CMA-ES's frames per branch
LAB_DISTILL_STEPS = 1000     # --lab: Adam steps of the distillation (the preset's: 5000)
PAPER_FRAMES = (250_000, 500_000, 1_000_000)   # the paper-scale switch points
PAPER_CMAES_FRAMES = 500_000


def arms(fast: bool, lab: bool, srl: dict) -> dict:
    """{"off": {cell: config}, "on": {cell: config}}: one DQN run per arm and seed,
    branched at its switch points (see the module's docstring)."""
    switches, budget = PAPER_FRAMES, PAPER_CMAES_FRAMES
    base = replace(PRESETS["minatar"], cmaes_episodes=None, exploration=0.5)
    if lab:   # ε-greedy 1 → 0.1 over the first half
        switches, budget = (LAB_FRAMES // 2, LAB_FRAMES), LAB_CMAES_FRAMES
        base = replace(base, distill_steps=LAB_DISTILL_STEPS,
                       dqn=replace(base.dqn, epsilon_decay_steps=LAB_FRAMES // 2))
    if fast:
        switches, budget = (450, 600), 300
        base = replace(base, test_episodes=3, distill_steps=20, distill_obs=300,
                       dqn=replace(base.dqn, warmup_steps=300, epsilon_decay_steps=100))
    base = replace(base, cmaes_frames=budget)

    def cells(cfg):       # the branches of one DQN run: by frames
        return {f"switch {s}": replace(cfg, dqn=replace(cfg.dqn, max_steps=s)) for s in switches}
    return {"off": cells(base), "on": cells(with_srl(base, srl))}


def rows_of(cells, results, arm, seed) -> list:
    rows = []
    for name, cfg in cells.items():
        for t, r in enumerate(results[name]):
            theta = r.stage_tests["drl"][0]
            rows.append(dict(arm=arm, switch_frames=cfg.dqn.max_steps, trial=t, seed=seed + t,
                             theta_test=theta, pick_test=r.test_mean, gain=r.test_mean - theta,
                             cmaes_frames=r.cmaes_frames[-1] if r.cmaes_frames else 0,
                             wall_seconds=r.wall_seconds))
    return rows


def table(rows) -> dict:
    """Prints the table; returns {(arm, switch): [gain per seed, in seed order]}."""
    cell = {}
    for r in sorted(rows, key=lambda r: r["seed"]):
        cell.setdefault((r["arm"], r["switch_frames"]), []).append(r)
    print(f"\n{'arm':<8} {'switch':>8} {'θ* test':>24} {'CMA-ES pick test':>24} "
          f"{'gain over θ* (paired)':>26}")
    for (arm, switch), rs in sorted(cell.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        col = lambda key: [r[key] for r in rs]  # noqa: E731
        print(f"{'SRL ' + arm:<8} {switch:>8} {mean_ci(col('theta_test'), 2, False):>24} "
              f"{mean_ci(col('pick_test'), 2, False):>24} {mean_ci(col('gain'), 2):>26}")
    switches = sorted({s for _, s in cell})
    print("\nSRL on − SRL off, paired by seed:")
    for s in switches:
        on, off = cell[("on", s)], cell[("off", s)]
        diff = lambda key: [a[key] - b[key] for a, b in zip(on, off)]  # noqa: E731
        print(f"  switch {s:>8}: θ* {mean_ci(diff('theta_test'), 2):>24}, "
              f"gain over θ* {mean_ci(diff('gain'), 2):>24}")
    for arm in ("off", "on"):
        late = [a["gain"] - b["gain"] for a, b in zip(cell[(arm, switches[-1])],
                                                       cell[(arm, switches[0])])]
        print(f"  SRL {arm}: gain at switch {switches[-1]} − gain at switch {switches[0]}: "
              f"{mean_ci(late, 2)}")
    return {key: [r["gain"] for r in rs] for key, rs in cell.items()}


def plot(gains, out) -> None:
    """The gain over θ* against the switch point, SRL on and off (mean line, seed dots)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no figure")
        return
    fig, ax = plt.subplots(figsize=(6, 4))
    for arm, colour in (("off", "tab:blue"), ("on", "tab:orange")):
        switches = sorted(s for a, s in gains if a == arm)
        ax.plot(switches, [np.mean(gains[arm, s]) for s in switches], "-o", color=colour,
                label=f"SRL {arm} (mean over seeds)")
        for s in switches:
            ax.plot([s] * len(gains[arm, s]), gains[arm, s], ".", color=colour, alpha=0.5)
    ax.axhline(0, color="gray", lw=0.8, ls=":")
    ax.set(xlabel="switch point (DQN frames)", ylabel="test return: CMA-ES pick − θ*",
           title="gain over θ* of its switch, MinAtar Breakout")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "srl_gain.png"), dpi=110)
    plt.close(fig)
    print(f"figure: {out}/srl_gain.png")


def check_lab_run(rows, trials, budget) -> None:
    """What --lab checks: the run's structure only (see the module's docstring)."""
    keys = {(r["arm"], r["switch_frames"], r["seed"]) for r in rows}
    assert len(keys) == len(rows) == 2 * 2 * trials, "an arm, switch or seed is missing"
    assert all(np.isfinite(r["theta_test"]) and np.isfinite(r["pick_test"]) for r in rows)
    assert all(r["cmaes_frames"] >= budget for r in rows), "a branch stopped short of its budget"


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--trials", type=at_least(1), default=4, help="seeds, two DQN runs each")
    parser.add_argument("--workers", type=at_least(1), default=2, help="seeds run at the same time")
    parser.add_argument("--seed", type=at_least(0), default=0, help="the first seed")
    parser.add_argument("--srl", type=weights(WEIGHTS, "SRL objective"), default=SRL_ALL,
                        metavar="NAME=W,...", help="the SRL arm's weights (default: all six at 1)")
    parser.add_argument("--out", type=out_folder, default="runs/srl", help="output folder")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true",
                      help="DQN for 600 frames, CMA-ES 300, 2 seeds: seconds, to check the "
                           "experiment runs; its numbers compare with nothing")
    mode.add_argument("--lab", action="store_true",
                      help=f"the lab budget: DQN to {LAB_FRAMES} frames switched at half and at "
                           f"the end, CMA-ES {LAB_CMAES_FRAMES} frames, 2 seeds (minutes)")
    args = parser.parse_args()
    try:
        check_minatar("MinAtar/Breakout-v1")
    except ModuleNotFoundError as err:
        parser.error(str(err))
    if args.fast or args.lab:
        args.trials = args.trials if "--trials" in sys.argv else 2
        if "--out" not in sys.argv:
            args.out = os.path.join("runs", "tutorials", "srl_fast" if args.fast else "srl_lab")
    refuse_other_run(parser, args.out, "tutorial 11", args.fast)
    start, rows = time.perf_counter(), []
    for arm, cells in arms(args.fast, args.lab, args.srl).items():
        results, _ = run_study(cells, args.trials, args.seed, args.workers,
                               os.path.join(args.out, arm))
        rows += rows_of(cells, results, arm, args.seed)
    switches = len(next(iter(arms(args.fast, args.lab, args.srl).values())))
    print(f"2 arms x {switches} switch points x {args.trials} seeds in "
          f"{time.perf_counter() - start:.0f} s")
    write_rows(os.path.join(args.out, "cells.csv"), rows, COLUMNS)
    gains = table(rows)
    if args.fast:
        print("fast mode: tiny budgets; these returns compare with nothing")
    plot(gains, args.out)
    if args.fast or args.lab:
        budget = next(iter(arms(args.fast, args.lab, args.srl)["off"].values())).cmaes_frames
        check_lab_run(rows, args.trials, budget)


if __name__ == "__main__":
    main()
