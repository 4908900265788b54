"""Hidden cases of ex18 (grade.py --hidden): other sizes, returns (all below −1e307 in one, all
the lowest float in another) and key orders, a head of one array, another seed."""

from checks.ex18_the_switch import LOW, LOWEST, NEAR, TIED, ULP, compare as shipped


def compare(switch):
    shipped(switch, seed=1017, cases=((3, 5, 2, NEAR, ("W0", "b0")), (2, 3, 4, TIED, ("b0", "W0")),
                                      (2, 2, 2, (1.0, 3.5, 3.5 + 4e-12, 3.5), ("b0", "W0")),
                                      (3, 2, 3, LOW[::-1], ("b0", "W0")),
                                      (2, 3, 2, (LOWEST,) * 4, ("W0", "b0")),
                                      (2, 3, 3, (0.5, 2.0, 1.0, 2.0), ("W0",)),
                                      (3, 2, 3, (-2.0, -9.0, ULP[2], ULP[2], -2.0), ("b0", "W0")),
                                      (3, 3, 2, (-1.6e308, -1.8e308, -1.1e308), ("W0", "b0"))))
