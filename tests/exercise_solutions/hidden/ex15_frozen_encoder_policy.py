"""Hidden cases of ex15 (grade.py --hidden): other sizes and key orders, another seed (each
with its batch of one observation and its head of logits 1e-17 apart near 0; b0 = [0, 1e-17]
in the case of 2 actions; each with its integer logits, over 120 actions in the last)."""

from checks.ex15_frozen_encoder_policy import compare as shipped


def compare(with_head, act):
    shipped(with_head, act, seed=1014, cases=((4, 3, 5, ("b0", "W0")), (3, 4, 2, ("W0", "b0")),
                                              (3, 2, 120, ("b0", "W0"))))
