"""Hidden cases of ex04 (grade.py --hidden): other τ, a head of three arrays, another seed."""

from checks.ex04_soft_update import compare as shipped


def compare(soft_update):
    shipped(soft_update, seed=1003, cases=(0.01, 0.3, 0.9),
            shapes={"W0": (2, 5), "b0": (5,), "W1": (5, 2)})
