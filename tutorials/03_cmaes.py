"""Tutorial 3 — CMA-ES with ask/tell, on the sphere and Rosenbrock.

Goal: watch CMA-ES adapt its step size σ and the shape of its covariance C
(axis ratio = sqrt of the condition number of C) while it minimises.

Paper: [dB20] sec. 4.4 uses CMA-ES (Hansen and Ostermeier 2001; pycma) with
λ = 4 + ⌊3 ln n⌋. The update is in mini_drlcma/cmaes.py, tagged with the
equations of Hansen's tutorial [H16]. Runtime: ~2 s (``--fast``: about a second).
Output to expect: a table per problem; f falls to 1e-8 or below (in ``--fast``
mode, on the sphere, below 1e-2; the script checks it), and, with matplotlib,
``runs/tutorials/cmaes.png``: σ, axis ratio and best f per generation.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os

import numpy as np

from mini_drlcma.cmaes import CMAES
from mini_drlcma.study.cli import Parser, out_folder
from mini_drlcma.study.progress import stop_cleanly


def sphere(x):
    return float(x @ x)


def rosenbrock(x):
    return float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def run(name, f, x0, sigma0, max_generations, every):
    """Minimise f; returns the optimiser and its (σ, axis ratio, best f) per generation."""
    es = CMAES(x0, sigma0, seed=0, ftarget=1e-8)
    print(f"\n{name}, n = {len(x0)}, λ = {es.popsize}")
    print(f"{'generation':>10} {'evaluations':>11} {'sigma':>10} {'axis ratio':>10} {'best f':>10}")
    trace = []
    while not es.stop() and es.generation < max_generations:
        X = es.ask()
        es.tell(X, [f(x) for x in X])
        trace.append((es.sigma, es.D.max() / es.D.min(), es.best_f))
        if es.generation % every == 0 or es.stop():
            print(f"{es.generation:>10} {es.evaluations:>11} {es.sigma:>10.3g} "
                  f"{trace[-1][1]:>10.3g} {es.best_f:>10.3g}")
    print("stopped by:", es.stop() or "generation limit")
    return es, np.array(trace)


def plot(traces, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for name, trace in traces.items():
        for ax, column, label in zip(axes, trace.T, ("step size σ", "axis ratio of C",
                                                     "best f so far")):
            ax.semilogy(np.arange(1, len(column) + 1), column, label=name)
            ax.set(xlabel="generation", title=label)
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print("plot saved to", path)


def main(args):
    sphere_es, sphere_trace = run("sphere", sphere, 3 * np.ones(8), 1.0,
                                  60 if args.fast else 1000, 10)
    rosen_es, rosen_trace = run("Rosenbrock", rosenbrock, np.zeros(8), 0.5,
                         100 if args.fast else 3000, 50)
    # what this tutorial teaches, checked: CMA-ES drives f to the optimum
    assert sphere_es.best_f < (1e-2 if args.fast else 1e-8), sphere_es.best_f
    try:
        os.makedirs(args.out, exist_ok=True)
        plot({"sphere": sphere_trace, "Rosenbrock": rosen_trace},
             os.path.join(args.out, "cmaes.png"))
    except ImportError:
        print("matplotlib not installed: no plot")
    print(f"shown: CMA-ES adapts its step size σ and the shape of C (axis ratio up to "
          f"{rosen_trace[:, 1].max():.3g} on Rosenbrock's valley), reaching f = "
          f"{sphere_es.best_f:.2g} on the sphere and {rosen_es.best_f:.2g} on Rosenbrock")


if __name__ == "__main__":
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="60 / 100 generations instead of 1000 / 3000, a looser check: seconds")
    parser.add_argument("--out", type=out_folder, default="runs/tutorials", help="folder for the plot")
    args = parser.parse_args()
    stop_cleanly(lambda: main(args))
