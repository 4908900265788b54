"""Hidden cases of ex06 (grade.py --hidden): other n, λ, c_m, μ, c_σ and sums of
the positive weights, another seed."""

from checks.ex06_cmaes_mean_and_path import compare as shipped


def compare(mean_and_path):
    shipped(mean_and_path, seed=1005, cases=((5, 8, 0.6), (2, 5, 1.3), (7, 12, 0.9), (4, 10, 1.2, 2),
                                             (3, 6, 0.9, 3, 0.25), (4, 7, 1.1, 3, 0.35, 0.7),
                                             (5, 9, 1.0, 4, None, 1 + 1e-6), (1, 5, 1.1)))
