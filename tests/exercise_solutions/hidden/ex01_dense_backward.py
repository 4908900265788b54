"""Hidden cases of ex01 (grade.py --hidden): other shapes (a square W too), a batch of 3000,
another seed."""

from checks.ex01_dense_backward import compare as shipped


def compare(dense_backward):
    shipped(dense_backward, seed=1000, cases=((2, 6, 3), (4, 1, 7), (6, 3, 2), (4, 4, 3)),
            big_batch=3000)                                            # (4, 4): a square W
