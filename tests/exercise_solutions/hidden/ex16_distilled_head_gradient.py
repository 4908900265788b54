"""Hidden cases of ex16 (grade.py --hidden): other sizes, temperatures (τ = 3e-301 on Q as
small too), offsets, gaps within a row (the student's, and the teacher's Q/τ at a small τ), rows
of the student's logits 500 apart, another seed."""

from checks.ex16_distilled_head_gradient import compare as shipped


def compare(distill_loss_and_grad):
    shipped(distill_loss_and_grad, seed=1015,
            cases=((5, 3, 4, 0.8, 2.0, 0.0, 0.0), (2, 4, 3, 3.0, 5.0, 0.0, 0.0),
                   (7, 3, 5, 25.0, 80.0, 0.0, 0.0), (4, 2, 3, 0.5, 1.0, 800.0, 0.0),
                   (4, 2, 3, 0.5, 1.0, 0.0, 900.0), (6, 2, 5, 0.001, 2.0, 0.0, 0.0),
                   (3, 2, 4, 0.7, 1.0, 0.0, 0.0, 500.0), (4, 2, 3, 3e-301, 3e-301, 0.0, 0.0)))
