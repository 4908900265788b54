"""Hidden cases of ex14 (grade.py --hidden): other sizes, another seed; h_σ = 0 at g = 1 only by
the correction, then h_σ = 1, 0, 1; close to the threshold on both sides (g = 2, g = 40), just
above it with the exact s.chi_n (below it with [H16]'s approximation), exactly on it, and just
above it with s.chi_n = sqrt(n − ½) (below it with E‖N(0, I)‖ recomputed, either way); just
above it once corrected at g = 8 and g = 25."""

from checks.ex14_cmaes_covariance import compare as shipped, exact_chi, half_chi


def compare(covariance_update):
    shipped(covariance_update, seed=1013,
            cases=((3, 6, 1, 1.6), (5, 9, 20, 0.7), (4, 8, 4, 3.5), (6, 10, 40, 1.5),
                   (5, 10, 2, 1.4), (5, 9, 40, 1.76), (5, 9, 120, 1.7337),
                   (2, 6, 120, None), (5, 9, 120, 1.736, half_chi), (1, 3, 7, 0.8),
                   (4, 9, 6, 0.9, exact_chi, 3)),
            near=((3, 6, 8, 1e-4, 2), (5, 9, 25, 1e-9, 3)))
