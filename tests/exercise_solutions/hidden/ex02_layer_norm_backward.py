"""Hidden cases of ex02 (grade.py --hidden): other shapes and scales (rows of variance about
ε among them, a layer of width 1, constant rows), another seed."""

from checks.ex02_layer_norm_backward import compare as shipped


def compare(layer_norm_backward):
    shipped(layer_norm_backward, seed=1001,
            cases=((3, 5, 3.0), (2, 8, 1.0), (7, 4, 3.0), (4, 7, 4e-3), (2, 5, 2e-4), (3, 1, 1.0),
                   (2, 4, 0.0)))
