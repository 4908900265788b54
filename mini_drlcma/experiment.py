"""Experiments: independent trials in parallel, and their files and plots.

``run_trials`` runs T trials of :func:`mini_drlcma.finetune.run_trial` — one
trial per worker process, or, for a single trial, its CMA-ES candidates in
parallel. ``write_results`` writes ``episodes.csv`` (``trial,episode,phase,return``)
and ``summary.json``; ``draw_curves`` plots the mean return per episode with
95 % bootstrapped bounds, as in [dB20] Fig. 3.
"""

from __future__ import annotations

import csv
import json
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .evaluate import bootstrap_ci
from .finetune import FinetuneConfig, TrialResult, run_trial


def trial_job(cfg_json, seed, trial, out, resume, quiet, executor=None) -> TrialResult:
    """One trial (top level, so that it pickles into a worker process)."""
    log = None if quiet else (lambda line: print(line, flush=True))
    checkpoint = os.path.join(out, f"trial_{trial}.checkpoint.npz")
    return run_trial(FinetuneConfig.from_json(cfg_json), seed, executor, trial, log,
                     checkpoint, resume)


def run_trials(cfg, trials, seed, workers, out, resume=False, quiet=False) -> list:
    """All trials: one per worker process, or, for a single trial, its candidates in parallel."""
    jobs = [(cfg.to_json(), seed + t, t, out, resume, quiet) for t in range(trials)]
    if workers == 1:
        return [trial_job(*job) for job in jobs]
    if trials == 1:
        with make_pool(workers) as pool:
            return [trial_job(*jobs[0], executor=pool)]
    with make_pool(min(workers, trials)) as pool:
        futures = [pool.submit(trial_job, *job) for job in jobs]
        results = []
        for t, fut in enumerate(futures):
            try:
                results.append(fut.result())
            except Exception as err:
                raise RuntimeError(f"trial {t} failed: {err!r}") from err
        return results


def make_pool(workers: int) -> ProcessPoolExecutor:
    """Worker processes with one BLAS thread each (so that they do not fight for the cores)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


def write_json_atomic(path, obj) -> None:
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2)
    os.replace(tmp, path)


def write_results(out, cfg, results, seed) -> dict:
    """episodes.csv and summary.json for the finished trials."""
    with open(os.path.join(out, "episodes.csv.tmp"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["trial", "episode", "phase", "return"])
        for t, res in enumerate(results):
            for e, (phase, ret) in enumerate(zip(res.phases, res.returns), start=1):
                w.writerow([t, e, phase, repr(float(ret))])
    os.replace(os.path.join(out, "episodes.csv.tmp"), os.path.join(out, "episodes.csv"))
    summary = {"config": json.loads(cfg.to_json()), "trials": [
        {"trial": t, "seed": seed + t, "best_training_return": max(res.returns),
         "test_mean": res.test_mean, "test_std": res.test_std, "episodes": len(res.returns),
         "sigma0": res.sigma0, "wall_seconds": res.wall_seconds}
        for t, res in enumerate(results)]}
    write_json_atomic(os.path.join(out, "summary.json"), summary)
    return summary


def draw_curves(ax, runs: dict) -> None:
    """Mean return per episode with 95 % bootstrapped bounds, one line per entry of ``runs``.

    ``runs`` maps a label to a list of TrialResult. Curves are smoothed with a
    moving average over 1 % of the episodes before the bootstrap.
    """
    for label, results in runs.items():
        length = min(len(r.returns) for r in results)
        window = max(1, length // 100)
        curves = np.array([np.convolve(r.returns[:length], np.ones(window) / window, "valid")
                           for r in results])                        # (T, episodes − window + 1)
        lo, hi = bootstrap_ci(curves, np.random.default_rng(0))
        x = np.arange(curves.shape[1]) + window
        ax.plot(x, curves.mean(axis=0), lw=1, label=f"{label} ({len(results)} trials)")
        ax.fill_between(x, lo, hi, alpha=0.25)
    ax.set(xlabel="episode", ylabel="return (moving mean, 1 % of episodes)")
    ax.legend(loc="lower right", fontsize=8)


def plot_learning_curve(out, results, title) -> str:
    """learning_curve.png: mean return per episode with 95 % bootstrapped bounds."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return "matplotlib is not installed: no plot (pip install '.[plot]')"
    fig, ax = plt.subplots(figsize=(7, 4))
    draw_curves(ax, {"mean, 95 % bootstrapped CI": results})
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    path = os.path.join(out, "learning_curve.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return f"plot: {path}"
