"""pycma's sep-CMA-ES (``CMA_diagonal=True``) on the separable ellipsoid: median evaluations
to f < 1e-8 from x0 = 3·1, σ0 = 1. Run by ``bench_cmaes.py --sep --pycma-python PY`` with an
interpreter that has pycma installed (a venv of its own: pycma is no dependency of ours).

    python pycma_reference.py --n 10 --seeds 21      # prints one JSON line
"""

import argparse
import json
import warnings

import numpy as np

warnings.filterwarnings("ignore")
import cma  # noqa: E402


def ellipsoid(x):
    return float(1e6 ** (np.arange(x.size) / (x.size - 1)) @ (x * x))


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--n", type=int, default=10)
    p.add_argument("--seeds", type=int, default=21)
    a = p.parse_args()
    evals = []
    for seed in range(1, a.seeds + 1):
        es = cma.CMAEvolutionStrategy(3 * np.ones(a.n), 1.0, {"CMA_diagonal": True, "seed": seed,
                                      "verbose": -9, "ftarget": 1e-8, "maxfevals": 10**6})
        while not es.stop():
            X = es.ask()
            es.tell(X, [ellipsoid(np.asarray(x)) for x in X])
        evals.append(es.result.evaluations)
    print(json.dumps({"n": a.n, "median_evaluations": float(np.median(evals)),
                      "pycma": cma.__version__}))
