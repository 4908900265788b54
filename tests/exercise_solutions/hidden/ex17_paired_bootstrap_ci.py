"""Hidden cases of ex17 (grade.py --hidden): other numbers of seeds and of bootstrap samples,
another seed."""

from checks.ex17_paired_bootstrap_ci import compare as shipped


def compare(paired_bootstrap_ci):
    shipped(paired_bootstrap_ci, seed=1016, cases=((10, 1500), (6, 400), (25, 800), (8, 300, 3e14)))
