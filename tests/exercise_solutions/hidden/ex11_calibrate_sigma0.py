"""Hidden cases of ex11 (grade.py --hidden): other targets, starts, caps and windows, σ starting
where it settles, d = δ = 0, a cap of 0, more settling runs, δ 1e-13 × d either side of a step's
d, a run to the cap where σ reaches about 1e34, another seed."""

from checks.ex11_calibrate_sigma0 import blind_head, compare as shipped, tiny_head


def compare(calibrate_sigma):
    shipped(calibrate_sigma, seed=1010,
            cases=((tiny_head, 0.15, 0.02, 1.04, 3000, 10, 4),
                   (tiny_head, 0.08, 0.4, 1.02, 3000, 10, 4),
                   (tiny_head, 4.0, 0.02, 1.02, 120, 10, 4),
                   (tiny_head, 0.25, 0.01, 1.25, 9, 10, 4),
                   (tiny_head, 1e-9, 0.8, 1.1, 30, 10, 4),
                   (tiny_head, 0.15, 0.12, 1.05, 3000, 10, 4),
                   (tiny_head, 0.15, 0.02, 1.04, 3000, 8, 3),
                   (tiny_head, 0.25, 0.3, 1.03, 3000, 12, 5),
                   (blind_head, 0.0, 0.2, 1.05, 30, 10, 4),
                   (tiny_head, 0.15, 0.02, 1.04, 0, 8, 3),
                   (tiny_head, 0.2, 0.25, 1.06, 3000, 7, 3),
                   (tiny_head, 0.28, 0.02, 1.06, 3000, 10, 2)),
            far=(tiny_head, 6.0, 0.02, 2.5, 90, 10, 4))
