"""Hidden cases of ex10 (grade.py --hidden): other batches, another seed."""

from checks.ex10_action_distances import compare as shipped


def compare(ddpg_distance, dqn_distance):
    shipped(ddpg_distance, dqn_distance, seed=1009,
            cases=(((5, 2), (3, 6), (20, 3)), ((8, 3), (30, 5), (4, 12))))
