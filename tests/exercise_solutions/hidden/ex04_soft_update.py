"""Hidden cases of ex04 (grade.py --hidden): other τ (subnormal too), a head with layer norm (keys far from
sorted order, several of one shape) and a 0-d array, another seed."""

from checks.ex04_soft_update import compare as shipped


def compare(soft_update):
    shipped(soft_update, seed=1003, cases=(0.01, 0.3, 0.9, 1.0, 1e-6, 1e-250, (1e-299, 1e-11),
                                           (3e-311, 2.0), (1e-301, 2e-22)),
            shapes={"W0": (2, 5), "b0": (5,), "gain0": (5,), "shift0": (5,), "W1": (5, 3),
                    "b1": (3,), "log_scale": ()})
