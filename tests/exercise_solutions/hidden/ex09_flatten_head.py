"""Hidden cases of ex09 (grade.py --hidden): other heads (one of a single array, one with a 0-d
array), keys out of sorted order, another seed."""

from checks.ex09_flatten_head import compare as shipped


def compare(flatten_head, unflatten_head):
    shipped(flatten_head, unflatten_head, seed=1008,
            cases=({"W0": (4, 2), "b0": (2,), "W1": (2, 3), "b1": (3,)},
                   {"b0": (3,), "W0": (2, 3)}, {"W0": (2, 5)}, {"scale": (), "b0": (4,)}))
