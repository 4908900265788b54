"""Hidden cases of ex02 (grade.py --hidden): other shapes, another seed."""

from checks.ex02_layer_norm_backward import compare as shipped


def compare(layer_norm_backward):
    shipped(layer_norm_backward, seed=1001, cases=((3, 5), (2, 8), (7, 4)))
