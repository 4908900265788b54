"""Hidden cases of ex11 (grade.py --hidden): other targets, starts and caps, another seed."""

from checks.ex11_calibrate_sigma0 import compare as shipped


def compare(calibrate_sigma):
    shipped(calibrate_sigma, seed=1010,
            cases=((0.15, 0.02, 1.04, 3000), (0.08, 0.4, 1.02, 3000), (4.0, 0.02, 1.02, 120),
                   (0.25, 0.01, 1.25, 9), (1e-9, 0.8, 1.1, 30)))
