"""Hidden cases of ex10 (grade.py --hidden): other batches, ties among 3 levels, perturbations of
1e-7 and 1e-10, near ties, logits × 1000, near ties at 0 1e-17 apart, logits one float spacing
apart, a few equal maxima among 120 actions, near ties among 1000, one spacing apart at 1e-322,
actions × 5, × 1e-140, × 3e149 and × 3e-153,
another seed."""

from checks.ex10_action_distances import compare as shipped


def compare(ddpg_distance, dqn_distance):
    shipped(ddpg_distance, dqn_distance, seed=1009,
            cases=(((5, 2), (3, 6), (20, 3), (24, 3, 1e-7), (10, 2, 1e-10),
                    (9, 2, None, 5.0), (9, 4, None, 1e-140), (9, 2, None, 3e149),
                    (9, 4, None, 3e-153)),
                   ((8, 3, 0), (30, 5, 0), (4, 12, 0), (20, 4, 3), (12, 2, 2), (9, 5, -1),
                    (15, 4, 0, 1000.0), (11, 4, -2), (32, 3, -3), (5, 150, 2),
                    (36, 120, -4), (8, 1000, -1), (9, 3, -5))))
