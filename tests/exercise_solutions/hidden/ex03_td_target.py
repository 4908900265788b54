"""Hidden cases of ex03 (grade.py --hidden): batches of other sizes (up to 1000
actions), another seed."""

from checks.ex03_td_target import compare as shipped


def compare(td_target):
    shipped(td_target, seed=1002, cases=((5, 4), (3, 6), (12, 2), (9, 3), (32, 3), (9, 150),
                                         (36, 120), (12, 1000), (1, 4)))
