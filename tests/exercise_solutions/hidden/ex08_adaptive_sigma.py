"""Hidden cases of ex08 (grade.py --hidden): more draws, another seed."""

from checks.ex08_adaptive_sigma import compare as shipped


def compare(adapt_sigma):
    shipped(adapt_sigma, seed=1007, cases=30)
