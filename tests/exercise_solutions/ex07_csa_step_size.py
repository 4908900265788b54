"""ex07: [H16] eq. 44 with purecma's cap."""

import math

import numpy as np


def csa_step_size(sigma, p_sigma, s):
    ratio = np.linalg.norm(p_sigma) / s.chi_n
    return sigma * math.exp(min(1.0, s.c_sigma / s.d_sigma * (ratio - 1)))   # eq. 44


SOLUTION = (csa_step_size,)

WRONG = {
    "min(1, ·) cap left out": (lambda sigma, p, s: sigma * math.exp(
        s.c_sigma / s.d_sigma * (np.linalg.norm(p) / s.chi_n - 1)),),
    "− 1 forgotten": (lambda sigma, p, s: sigma * math.exp(
        min(1.0, s.c_sigma / s.d_sigma * np.linalg.norm(p) / s.chi_n)),),
    "‖p_σ‖² instead of ‖p_σ‖": (lambda sigma, p, s: sigma * math.exp(
        min(1.0, s.c_sigma / s.d_sigma * (np.sum(p * p) / s.chi_n - 1))),),
    "c_σ · d_σ instead of c_σ / d_σ": (lambda sigma, p, s: sigma * math.exp(
        min(1.0, s.c_sigma * s.d_sigma * (np.linalg.norm(p) / s.chi_n - 1))),),
    "cap on the factor at 1 (σ never grows)": (lambda sigma, p, s: sigma * min(1.0, math.exp(
        s.c_sigma / s.d_sigma * (np.linalg.norm(p) / s.chi_n - 1))),),
}
