"""Hidden cases of ex18 (grade.py --hidden): other sizes, another seed."""

from checks.ex18_the_switch import compare as shipped


def compare(switch):
    shipped(switch, seed=1017, cases=((3, 5, 2), (2, 3, 4)))
