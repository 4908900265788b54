"""Hidden cases of ex05 (grade.py --hidden): other sizes, an actor without tanh,
another seed."""

from checks.ex05_actor_gradient import compare as shipped


def compare(actor_gradient):
    shipped(actor_gradient, seed=1004, cases=((3, 2), (1, 3), (3, 2, 7), (1, 2, 1), (3, 2, 5, "identity")))
