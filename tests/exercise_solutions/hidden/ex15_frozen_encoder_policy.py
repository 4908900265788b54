"""Hidden cases of ex15 (grade.py --hidden): other sizes, another seed."""

from checks.ex15_frozen_encoder_policy import compare as shipped


def compare(with_head, act):
    shipped(with_head, act, seed=1014, cases=((4, 3, 5), (3, 4, 2)))
