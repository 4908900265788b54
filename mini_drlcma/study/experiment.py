"""Experiments: independent trials in worker processes, and their files and plots.

``run_trials`` runs T trials of :func:`mini_drlcma.study.runtime.run_trial`, each
in a worker process with one BLAS thread, so that a trial's numbers do not
depend on how it was launched: BLAS libraries round large matrix products
(CMA-ES's n × n covariance at n = 4868) differently with different thread
counts. A single trial with several workers scores its CMA-ES candidates in
a pool of its own. Each finished trial leaves ``trial_N.json`` (its returns
and results) and ``trial_N.policy.npz`` (its best policy); an unfinished one
leaves ``trial_N.checkpoint.npz`` to resume from. ``write_results`` writes
``episodes.csv`` (``trial,episode,phase,return``) and ``summary.json``;
``plot_learning_curve`` draws [dB20] Figs. 3 and 4 for one method.

A *study* (tutorials 09 and 10) runs, per seed in a worker, the branches of
one DRL run (:func:`mini_drlcma.study.branching.run_branches`), one folder per
cell: :func:`run_study`, :func:`load_study`, and its table of rows,
:func:`write_rows`. The intervals of the tables and figures: :mod:`.intervals`.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import numpy as np

from .. import MAGMAN_ID
from .branching import run_branches
from .runtime import (config_from_json, config_to_json, make_pool, run_trial, stop_workers,
                      stop_workers_and_exit)
from ..finetune import TrialResult
from .cli import DamagedFile
from .intervals import interval_name, mean_interval
from .progress import wait_showing
from .results import load_result, save_result, write_json_atomic

BEST_KNOWN_MAGMAN = -0.3229  # the best Magman return known (de Bruin et al.; 101 steps)
# Magman's limit: the best controller realised in this env on the default task (100 steps
# from rest at x = 0), tutorial 13's (DP on a 736 x 323 grid with 625 actions, CMA-ES on
# its first 16 actions; docs/results.md, "Magman's limit"). It does not replace
# BEST_KNOWN_MAGMAN: that is the PD controller's over 101 steps, where the limit's
# controller scores -0.32315, so neither is shown better than the other.
MAGMAN_LIMIT = -0.32280


def trial_files(out, trial) -> dict:
    """The files of trial ``trial`` in folder ``out``."""
    stem = os.path.join(out, f"trial_{trial}")
    return {"stem": stem, "result": f"{stem}.json", "checkpoint": f"{stem}.checkpoint.npz"}


def trial_job(cfg_json, seed, trial, out, resume, quiet, candidate_workers=1) -> TrialResult:
    """One trial, run in a worker process: loaded if it finished before (``resume``),
    else run (from its checkpoint if there is one); then its result files are written
    and its checkpoint removed."""
    files = trial_files(out, trial)
    if resume and os.path.exists(files["result"]):
        return load_result(files["stem"])
    log = None if quiet else (lambda line: print(line, flush=True))
    cfg = config_from_json(cfg_json)
    if candidate_workers > 1:
        with make_pool(candidate_workers) as pool:
            # the main process stops this worker with SIGTERM: its own workers go with it
            signal.signal(signal.SIGTERM, lambda *_: stop_workers_and_exit(pool))
            result = run_trial(cfg, seed, pool, trial, log, files["checkpoint"], resume,
                               candidate_workers)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
    else:
        result = run_trial(cfg, seed, None, trial, log, files["checkpoint"], resume)
    save_result(result, files["stem"])
    if os.path.exists(files["checkpoint"]):
        os.remove(files["checkpoint"])
    return result


def run_trials(cfg, trials, seed, workers, out, resume=False, quiet=False,
               dask_address=None, progress=None) -> list:
    """All trials, each in a worker process: ``min(workers, trials)`` at a time, or, for a
    single trial, its candidates over ``workers`` processes. With ``dask_address`` the
    trials run on that dask.distributed cluster instead (one task per trial).
    ``quiet``: no per-episode lines; ``progress`` (a :class:`~.progress.Progress`) is
    updated while they run. Returns the TrialResults."""
    files = [trial_files(out, t) for t in range(trials)]
    if resume and all(os.path.exists(f["result"]) for f in files):   # nothing left to run
        return [load_result(f["stem"]) for f in files]
    jobs = [(config_to_json(cfg), seed + t, t, out, resume, quiet) for t in range(trials)]
    if dask_address is not None:
        return run_on_dask(jobs, dask_address, progress)
    candidate_workers = workers if trials == 1 else 1
    with make_pool(min(workers, trials)) as pool:
        futures = [pool.submit(trial_job, *job, candidate_workers) for job in jobs]
        try:
            wait_showing(futures, progress)
            return collect(futures)
        except BaseException:  # Ctrl-C or a failed trial: stop the other trials now
            stop_workers(pool)
            raise


def collect(futures) -> list:
    """The futures' results in order; a failed trial's error names the trial."""
    results = []
    for t, fut in enumerate(futures):
        try:
            results.append(fut.result())
        except DamagedFile as err:   # already names its file
            raise RuntimeError(f"trial {t}: {err}") from None
        except Exception as err:
            raise RuntimeError(f"trial {t} failed: {err!r}") from err
    return results


def run_on_dask(jobs, address, progress=None) -> list:
    """The trials as tasks of a dask.distributed cluster, through its
    ``concurrent.futures`` executor. Its workers must see ``out`` (a shared folder)
    and should run with one BLAS thread each (``OPENBLAS_NUM_THREADS=1``, as
    ``make_pool`` sets for local workers) for the same numbers as a local run."""
    try:
        from distributed import Client
    except ImportError:
        raise ValueError("--dask needs the dask extra: pip install '.[dask]'") from None
    with Client(address) as client:
        executor = client.get_executor(pure=False)
        futures = [executor.submit(trial_job, *job) for job in jobs]
        wait_showing(futures, progress)
        return collect(futures)


def warmup_episodes(result: TrialResult, cfg) -> int:
    """How many DRL episodes of the trial began in its agent's warm-up (uniform random
    actions, which θ* and eq. 2 skip)."""
    warmup = (cfg.ddpg if cfg.algo == "ddpg" else cfg.dqn).warmup_steps
    return sum(start < warmup for start in [0, *result.drl_frames][:len(result.drl_frames)])


def write_results(out, cfg, results, seed) -> dict:
    """episodes.csv and summary.json for the finished trials; a trial's best training
    return is its best episode after the warm-up."""
    with open(os.path.join(out, "episodes.csv.tmp"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["trial", "episode", "phase", "return"])
        for t, res in enumerate(results):
            for e, (phase, ret) in enumerate(zip(res.phases, res.returns), start=1):
                w.writerow([t, e, phase, repr(float(ret))])
    os.replace(os.path.join(out, "episodes.csv.tmp"), os.path.join(out, "episodes.csv"))
    summary = {"config": json.loads(config_to_json(cfg)), "trials": [
        {"trial": t, "seed": seed + t, "warmup_episodes": warmup_episodes(res, cfg),
         "best_training_return": max(res.returns[warmup_episodes(res, cfg):], default=None),
         "test_mean": res.test_mean, "test_std": res.test_std, "episodes": len(res.returns),
         "sigma0": res.sigma0, "wall_seconds": res.wall_seconds,
         "cmaes_sha256": res.cmaes_sha256, "distill_agreement": res.distill_agreement,
         "stage_tests": res.stage_tests}
        for t, res in enumerate(results)]}
    write_json_atomic(os.path.join(out, "summary.json"), summary)
    return summary


def draw_curves(ax, runs: dict, switches=(), best_known=None) -> None:
    """[dB20] Fig. 3: mean return per episode with 95 % bounds (by
    :func:`.intervals.mean_interval`: the bootstrap from 10 seeds, Student's t from 3; with
    fewer, each seed's curve, thin),
    one line per entry of ``runs`` (a label → a list of TrialResult); ``switches`` episodes
    are marked with dotted lines, ``best_known`` with a dashed one. Curves are smoothed with
    a moving average over 1 % of the episodes first; the y axis fits the bands."""
    bottom, top = np.inf, -np.inf
    for label, results in runs.items():
        length = min(len(r.returns) for r in results)
        window = max(1, length // 100)
        curves = np.array([np.convolve(r.returns[:length], np.ones(window) / window, "valid")
                           for r in results])                        # (T, episodes − window + 1)
        band = mean_interval(curves)
        x = np.arange(curves.shape[1]) + window
        line, = ax.plot(x, band.mean, lw=1, label=f"{label} ({interval_name(len(results))})")
        if band.low is None:           # too few seeds for an interval: the seeds' own curves
            lo, hi = curves.min(axis=0), curves.max(axis=0)
            ax.plot(x, curves.T, lw=0.5, alpha=0.5, color=line.get_color())
        else:
            lo, hi = band.low, band.high
            ax.fill_between(x, lo, hi, alpha=0.25)
        bottom, top = min(bottom, lo.min()), max(top, hi.max(), best_known or -np.inf)
    margin = 0.05 * (top - bottom) or 0.05
    ax.set_ylim(bottom - margin, top + margin)
    for episode in sorted(set(switches)):
        ax.axvline(episode, ls=":", color="k", lw=1)
    if best_known is not None:
        ax.axhline(best_known, ls="--", color="gray", lw=1, label=f"best known ({best_known})")
    ax.set(xlabel="episode (dotted: switch to CMA-ES)",
           ylabel="return (moving mean, 1 % of episodes)")
    ax.legend(loc="lower right", fontsize=7)


def draw_max_returns(ax, runs: dict, best_known=None) -> None:
    """[dB20] Fig. 4: each trial's maximum return (points) and their mean with its 95 %
    interval (:func:`.intervals.mean_interval`; none with fewer than 3 seeds), one column
    per entry of ``runs``."""
    for column, (label, results) in enumerate(runs.items()):
        best = np.array([max(r.returns) for r in results])
        ci = mean_interval(best)
        jitter = np.linspace(-0.15, 0.15, len(best))
        ax.plot(column + jitter, best, ".", color="gray", ms=4)
        yerr = None if ci.low is None else [[ci.mean - ci.low], [ci.high - ci.mean]]
        ax.errorbar([column], [ci.mean], yerr=yerr, fmt="o", capsize=4)
    if best_known is not None:
        ax.axhline(best_known, ls="--", color="gray", lw=1, label=f"best known ({best_known})")
        ax.legend(fontsize=7)
    ax.set_xticks(range(len(runs)), list(runs), rotation=20, fontsize=7, ha="right")
    names = sorted({interval_name(len(results)) for results in runs.values()})
    ax.set(ylabel="maximum return per trial",
           title=f"max return per trial: trials and mean, {'; '.join(names)}")


def running_max_curves(ax, results, switch=None) -> None:
    """Each trial's best return so far per episode (the quantity of [dB20] Fig. 4)."""
    for t, r in enumerate(results):
        ax.plot(np.arange(1, len(r.returns) + 1), np.maximum.accumulate(r.returns), lw=1,
                label=f"trial {t}")
    if switch:
        ax.axvline(switch, ls=":", color="k", lw=1)
    ax.set(xlabel="episode", ylabel="best return so far", title="running maximum per trial")
    ax.legend(fontsize=7)


def plot_learning_curve(out, results, cfg, title) -> str:
    """learning_curve.png: the mean return per episode with 95 % bounds (or, with fewer than
    3 trials, each trial's curve), the switch marked, and beside it each trial's running
    maximum."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return "matplotlib is not installed: no plot (pip install '.[plot]')"
    switch = cfg.switch_episode if 0 < cfg.switch_episode < cfg.episodes else None
    best_known = BEST_KNOWN_MAGMAN if cfg.env_id == MAGMAN_ID else None
    fig, (ax, ax_max) = plt.subplots(1, 2, figsize=(11, 4))
    draw_curves(ax, {"mean": results}, [switch] if switch else (),
                best_known)
    running_max_curves(ax_max, results, switch)
    if best_known is not None:
        ax.set_ylim(-4, 0)
        ax_max.axhline(best_known, ls="--", color="gray", lw=1)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path = os.path.join(out, "learning_curve.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return f"plot: {path}"


# --- studies: the branches of one DRL run per seed, one folder per cell ----------

def cell_folder(out, cell: str) -> str:
    """The folder of a study's cell: its name with every non-alphanumeric character as _."""
    return os.path.join(out, "".join(c if c.isalnum() else "_" for c in cell))


def study_job(cells_json, seed, trial, out, resume) -> tuple:
    """One seed's branches (in a worker); returns ({cell: TrialResult}, DRL clock)."""
    cells = {name: config_from_json(text) for name, text in cells_json.items()}
    for name in cells:
        os.makedirs(cell_folder(out, name), exist_ok=True)
    clock = {}
    results = run_branches(cells, seed, trial,
                           lambda name: trial_files(cell_folder(out, name), trial), resume,
                           drl_clock=clock)
    return results, clock


def run_study(cells: dict, trials, seed, workers, out, resume=False, progress=None) -> tuple:
    """Seeds ``seed`` … ``seed + trials − 1``, one worker each at a time, ``progress``
    updated meanwhile; returns ({cell: [TrialResult per seed]}, [the DRL clock of each
    seed])."""
    cells_json = {name: config_to_json(cfg) for name, cfg in cells.items()}
    with make_pool(min(workers, trials)) as pool:
        futures = [pool.submit(study_job, cells_json, seed + t, t, out, resume)
                   for t in range(trials)]
        try:
            wait_showing(futures, progress)
            done = collect(futures)
        except BaseException:
            stop_workers(pool)
            raise
    return {name: [d[0][name] for d in done] for name in cells}, [d[1] for d in done]


def study_settings(cells: dict, seed: int) -> dict:
    """What a study's results depend on besides its number of seeds, as JSON data: the
    first seed and each cell's config (for :func:`~mini_drlcma.study.cli.refuse_other_run`,
    which refuses to resume a run with other settings)."""
    return {"seed": seed, "cells": {name: json.loads(config_to_json(cfg))
                                    for name, cfg in cells.items()}}


def load_study(cells, out, trials) -> dict:
    """{cell: [TrialResult per seed]} from a finished study's files."""
    return {name: [load_result(trial_files(cell_folder(out, name), t)["stem"])
                   for t in range(trials)] for name in cells}


def merge_seed_rows(paths, read_rows) -> list:
    """The rows (dicts with a "seed") of several runs' tables, read by ``read_rows(path)``,
    as one study (a class's runs, each with its own ``--seed``); a seed found in two
    files is a DamagedFile error."""
    rows, file_of_seed = [], {}
    for path in paths:
        part = read_rows(path)
        for seed in sorted({int(r["seed"]) for r in part}):
            if seed in file_of_seed:
                raise DamagedFile(f"seed {seed} is in both {file_of_seed[seed]} and {path}")
            file_of_seed[seed] = path
        rows += part
    return rows


def write_rows(path, rows: list, columns) -> None:
    """A study's table, a row per cell and seed, as CSV (atomically)."""
    with open(f"{path}.tmp", "w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(f"{path}.tmp", path)


def trial_count(n: int) -> str:
    """"1 trial" or "n trials", as the runs' headers and summaries print a count."""
    return f"{n} trial{'s' * (n > 1)}"

