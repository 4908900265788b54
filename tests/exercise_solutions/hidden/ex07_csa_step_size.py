"""Hidden cases of ex07 (grade.py --hidden): other n and path lengths (the cap reached, and
either side of it), another seed; s.chi_n exact, then sqrt(n − ½)."""

from checks.ex07_csa_step_size import compare as shipped


def compare(csa_step_size):
    shipped(csa_step_size, seed=1006, cases=(3, 7, 20),
            lengths=(0.3, 0.9, 2.5, 15.0, 60.0, 4.2, 4.3, 0.2))
