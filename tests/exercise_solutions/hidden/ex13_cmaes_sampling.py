"""Hidden cases of ex13 (grade.py --hidden): other n, λ and σ (λ = 1 and n = 1 too),
another seed."""

from checks.ex13_cmaes_sampling import compare as shipped


def compare(sample_population):
    shipped(sample_population, seed=1012, cases=((3, 5, 0.7), (5, 8, 1.8), (2, 4, 0.2),
                                                      (1, 3, 0.4), (4, 1, 1.2)))
