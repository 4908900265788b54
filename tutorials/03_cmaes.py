"""Tutorial 3 — CMA-ES with ask/tell, on the sphere and Rosenbrock.

Goal: watch CMA-ES adapt its step size σ and the shape of its covariance C
(axis ratio = sqrt of the condition number of C) while it minimises.

Paper: [dB20] sec. 4.4 uses CMA-ES (Hansen and Ostermeier 2001; pycma) with
λ = 4 + ⌊3 ln n⌋. The update is in mini_drlcma/cmaes.py, tagged with the
equations of Hansen's tutorial [H16]. Runtime: ~2 s (``--fast``: < 1 s).
Output to expect: a table per problem; f falls to 1e-8 or below.
"""

import argparse

import numpy as np

from mini_drlcma.cmaes import CMAES


def sphere(x):
    return float(x @ x)


def rosenbrock(x):
    return float(np.sum(100 * (x[1:] - x[:-1] ** 2) ** 2 + (1 - x[:-1]) ** 2))


def run(name, f, x0, sigma0, max_generations, every):
    es = CMAES(x0, sigma0, seed=0, ftarget=1e-8)
    print(f"\n{name}, n = {len(x0)}, λ = {es.popsize}")
    print(f"{'generation':>10} {'evaluations':>11} {'sigma':>10} {'axis ratio':>10} {'best f':>10}")
    while not es.stop() and es.generation < max_generations:
        X = es.ask()
        es.tell(X, [f(x) for x in X])
        if es.generation % every == 0 or es.stop():
            print(f"{es.generation:>10} {es.evaluations:>11} {es.sigma:>10.3g} "
                  f"{es.D.max() / es.D.min():>10.3g} {es.best_f:>10.3g}")
    print("stopped by:", es.stop() or "generation limit")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--fast", action="store_true")
    fast = parser.parse_args().fast
    run("sphere", sphere, 3 * np.ones(8), 1.0, 60 if fast else 1000, 10)
    run("Rosenbrock", rosenbrock, np.zeros(8), 0.5, 100 if fast else 3000, 50)
