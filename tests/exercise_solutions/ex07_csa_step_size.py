"""ex07: [H16] eq. 44 with purecma's cap."""

import math

import numpy as np


def csa_step_size(sigma, p_sigma, s):
    ratio = np.linalg.norm(p_sigma) / s.chi_n
    return sigma * math.exp(min(1.0, s.c_sigma / s.d_sigma * (ratio - 1)))   # eq. 44


def _factor_capped_at_e(sigma, p_sigma, s):
    factor = math.exp(s.c_sigma / s.d_sigma * (math.sqrt(p_sigma @ p_sigma) / s.chi_n - 1))
    return sigma * min(math.e, factor)          # exp is increasing: the same cap


def _log_sigma_clipped(sigma, p_sigma, s):
    step = s.c_sigma / s.d_sigma * (np.hypot.reduce(p_sigma) / s.chi_n - 1)
    return float(np.exp(np.log(sigma) + np.clip(step, -np.inf, 1.0)))


SOLUTION = (csa_step_size,)

RIGHT = {
    "the factor capped at e": (_factor_capped_at_e,),
    "in log σ, the step clipped at 1": (_log_sigma_clipped,),
}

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
    "the cap on ‖p_σ‖ / E‖N‖ − 1, before c_σ / d_σ": (lambda sigma, p, s: sigma * math.exp(
        s.c_sigma / s.d_sigma * min(1.0, np.linalg.norm(p) / s.chi_n - 1)),),
    "sqrt(n) for E‖N(0, I)‖": (lambda sigma, p, s: sigma * math.exp(
        min(1.0, s.c_sigma / s.d_sigma * (np.linalg.norm(p) / math.sqrt(len(p)) - 1))),),
    "E‖N(0, I)‖ recomputed by [H16]'s approximation, s.chi_n not read": (
        lambda sigma, p, s: sigma * math.exp(min(1.0, s.c_sigma / s.d_sigma * (
            np.linalg.norm(p) / (math.sqrt(len(p)) * (1 - 1 / (4 * len(p))
                                                      + 1 / (21 * len(p) ** 2))) - 1))),),
    "E‖N(0, I)‖ recomputed exactly (from Γ), s.chi_n not read": (
        lambda sigma, p, s: sigma * math.exp(min(1.0, s.c_sigma / s.d_sigma * (
            np.linalg.norm(p) / (math.sqrt(2) * math.exp(math.lgamma((len(p) + 1) / 2)
                                                         - math.lgamma(len(p) / 2))) - 1))),),
    "the exponent capped at e, not 1": (lambda sigma, p, s: sigma * math.exp(
        min(math.e, s.c_sigma / s.d_sigma * (np.linalg.norm(p) / s.chi_n - 1))),),
    "‖p_σ‖ / E‖N‖ capped at 1 (σ never grows)": (lambda sigma, p, s: sigma * math.exp(
        s.c_sigma / s.d_sigma * (min(1.0, np.linalg.norm(p) / s.chi_n) - 1)),),
    "the exponent clipped to [−1, 1] (a lower cap the rule has not)": (
        lambda sigma, p, s: sigma * math.exp(
            np.clip(s.c_sigma / s.d_sigma * (np.linalg.norm(p) / s.chi_n - 1), -1.0, 1.0)),),
    "the exponent clamped to [−5, 1] (a lower cap as well)":
        (lambda sigma, p, s: sigma * math.exp(min(1.0, max(-5.0, s.c_sigma / s.d_sigma * (
            np.linalg.norm(p) / s.chi_n - 1)))),),
    "the exponent floored at −700 (an overflow guard)":
        (lambda sigma, p, s: sigma * math.exp(max(-700.0, min(1.0, s.c_sigma / s.d_sigma * (np.linalg.norm(p) / s.chi_n - 1)))),),
    "σ returned as an array of shape (1,)":
        (lambda sigma, p, s: np.array([csa_step_size(sigma, p, s)]),),
    'a new σ below 1e-311 flushed to 0':
        (lambda sigma, p_sigma, s: (lambda v: 0.0 if v < 1e-311 else v)(csa_step_size(sigma, p_sigma, s)),),
    'the new σ capped at 1e100':
        (lambda sigma, p_sigma, s: min(csa_step_size(sigma, p_sigma, s), 1e100),),
}
