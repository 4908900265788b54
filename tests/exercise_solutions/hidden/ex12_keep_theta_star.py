"""Hidden cases of ex12 (grade.py --hidden): another run, other K, another seed."""

from checks.ex12_keep_theta_star import compare as shipped


def compare(keep_theta_star, cmaes_fitness):
    shipped(keep_theta_star, cmaes_fitness, seed=1011, cases=(2, 5, 9))
