"""CMA-ES benchmark: evaluations to f < 1e-8, and seconds per generation at large n.

Run:  python tests/benchmarks/bench_cmaes.py [--seeds 7] [--big-n 4868] [--generations 70]
      python tests/benchmarks/bench_cmaes.py --sep --pycma-python PATH/TO/venv/bin/python
Set OPENBLAS_NUM_THREADS=1 for the one-thread timing the issue asks for.
Reference medians measured with pycma (21 seeds) are printed beside ours. ``--sep``
compares sep-CMA-ES (``SepCMAES``) with pycma's ``CMA_diagonal=True`` on the
separable ellipsoid, pycma run in the given interpreter in the same run.
"""

import argparse
import json
import os
import resource
import subprocess
import time

import numpy as np

from mini_drlcma.cmaes import CMAES, fmin
from mini_drlcma.variants.sep_cmaes import SepCMAES

PYCMA = {(10, "sphere"): 1493, (10, "ellipsoid"): 4131, (10, "rotated ellipsoid"): 4104,
         (10, "rosenbrock"): 5181, (40, "sphere"): 5290, (40, "ellipsoid"): 48895,
         (40, "rotated ellipsoid"): 48490, (40, "rosenbrock"): 61018}


def until_stop(es, f):
    """ask/tell ``es`` on ``f`` until a stopping criterion fires (``fmin`` for any class)."""
    while not es.stop():
        X = es.ask()
        es.tell(X, np.array([f(x) for x in X]))
    return es



def problems(n):
    scales = 1e6 ** (np.arange(n) / (n - 1))
    rotation, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((n, n)))
    return {
        "sphere": lambda x: float(x @ x),
        "ellipsoid": lambda x: float(scales @ (x * x)),
        "rotated ellipsoid": lambda x: float(scales @ (rotation @ x) ** 2),
        "rosenbrock": lambda x: float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2)),
    }


def convergence(seeds):
    print(f"{'n':>3} {'function':<18} {'ours (median)':>14} {'pycma':>7} {'ratio':>6}  failures")
    for n in (10, 40):
        for name, f in problems(n).items():
            x0, s0 = (np.zeros(n), 0.5) if name == "rosenbrock" else (3 * np.ones(n), 1.0)
            evals = []
            for seed in range(seeds):
                es = fmin(f, x0, s0, seed=seed, ftarget=1e-8, maxfevals=300_000,
                          tolfun=None, tolx=None)
                evals.append(es.evaluations if es.best_f < 1e-8 else np.nan)
            med = np.nanmedian(evals)
            ref = PYCMA[(n, name)]
            print(f"{n:>3} {name:<18} {med:>14.0f} {ref:>7} {med / ref:>6.3f}  "
                  f"{int(np.isnan(evals).sum())}/{seeds}")


def sep_against_pycma(seeds, python):
    print(f"sep-CMA-ES, separable ellipsoid, x0 = 3·1, σ0 = 1, f < 1e-8 ({seeds} seeds)")
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "pycma_reference.py")
    for n in (10, 40):
        f = problems(n)["ellipsoid"]
        evals = [until_stop(SepCMAES(3 * np.ones(n), 1.0, seed=s, ftarget=1e-8,
                                    maxfevals=300_000), f).evaluations for s in range(seeds)]
        line = f"n = {n}: ours {np.median(evals):.0f}"
        if python:
            out = subprocess.run([python, script, "--n", str(n), "--seeds", str(seeds)],
                                 check=True, capture_output=True, text=True).stdout
            ref = json.loads(out.strip().splitlines()[-1])
            line += (f", pycma {ref['pycma']} {ref['median_evaluations']:.0f}, "
                     f"ratio {np.median(evals) / ref['median_evaluations']:.3f}")
        print(line)


def generation_time(n, generations):
    es = CMAES(np.zeros(n), 0.1, seed=0)
    print(f"\nn = {n}: λ = {es.popsize}, eigendecomposition every "
          f"{es.strategy.eigen_every} generations")
    start, eig_time = time.perf_counter(), 0.0
    for _ in range(generations):
        t = time.perf_counter()
        due = es.generation - es.eigen_generation >= es.strategy.eigen_every
        X = es.ask()
        if due:
            eig_time += time.perf_counter() - t
        es.tell(X, np.sum(X * X, axis=1))
    total = time.perf_counter() - start
    peak_gb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(f"{generations} generations: {total / generations:.3f} s per generation amortised, "
          f"{(total - eig_time) / generations:.3f} s without the eigendecompositions "
          f"({eig_time:.1f} s in ask() calls that refreshed B, D); peak RSS {peak_gb:.2f} GB")


def identity_skip_time(n, generations):
    """Seconds per generation before the first eigendecomposition, B = I skipped (B None,
    as CMAES starts) against B = I stored and multiplied, the two taking turns."""
    skipped, multiplied = CMAES(np.zeros(n), 0.1, seed=0), CMAES(np.zeros(n), 0.1, seed=0)
    multiplied.B = np.eye(n)
    generations = min(generations, skipped.strategy.eigen_every)
    seconds = {"skipped": 0.0, "multiplied": 0.0}
    for _ in range(generations):
        for name, es in (("skipped", skipped), ("multiplied", multiplied)):
            t = time.perf_counter()
            X = es.ask()
            es.tell(X, np.sum(X * X, axis=1))
            seconds[name] += time.perf_counter() - t
    assert np.array_equal(skipped.C, multiplied.C)
    print(f"first {generations} generations (before the first eigendecomposition): "
          f"B = I skipped {seconds['skipped'] / generations:.3f} s per generation, "
          f"multiplied {seconds['multiplied'] / generations:.3f} s; "
          f"ratio {seconds['multiplied'] / seconds['skipped']:.2f}x (the same C)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=7)
    parser.add_argument("--big-n", type=int, default=4868)
    parser.add_argument("--generations", type=int, default=70)
    parser.add_argument("--skip-convergence", action="store_true")
    parser.add_argument("--sep", action="store_true", help="sep-CMA-ES against pycma's only")
    parser.add_argument("--pycma-python", help="an interpreter with pycma installed")
    args = parser.parse_args()
    if args.sep:
        sep_against_pycma(args.seeds, args.pycma_python)
        raise SystemExit
    if not args.skip_convergence:
        convergence(args.seeds)
    generation_time(args.big_n, args.generations)
    identity_skip_time(args.big_n, args.generations)
