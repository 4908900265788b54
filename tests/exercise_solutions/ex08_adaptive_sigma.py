"""ex08: [dB20] eq. 2."""

import math

import numpy as np


def adapt_sigma(sigma, distance, delta, alpha=1.01):
    return sigma * alpha if distance <= delta else sigma / alpha


def _power(sigma, distance, delta, alpha=1.01):
    return sigma * alpha ** (1 if distance <= delta else -1)


def _in_log_sigma(sigma, distance, delta, alpha=1.01):
    direction = -1.0 if distance > delta else 1.0
    return math.exp(math.log(sigma) + direction * math.log(alpha))


SOLUTION = (adapt_sigma,)

RIGHT = {
    "σ α^(±1)": (_power,),
    "a step of ± log α in log σ": (_in_log_sigma,),
}

WRONG = {
    "directions swapped": (lambda sigma, d, delta, alpha=1.01:
                           sigma / alpha if d <= delta else sigma * alpha,),
    "< instead of ≤ (d = δ shrinks σ)": (lambda sigma, d, delta, alpha=1.01:
                                         sigma * alpha if d < delta else sigma / alpha,),
    "α fixed at 1.01": (lambda sigma, d, delta, alpha=1.01:
                        sigma * 1.01 if d <= delta else sigma / 1.01,),
    "additive step σ ± (α − 1)": (lambda sigma, d, delta, alpha=1.01:
                                  sigma + (alpha - 1) if d <= delta else sigma - (alpha - 1),),
    "a tolerance on the tie (d ≤ δ (1 + 1e-6))": (lambda sigma, d, delta, alpha=1.01:
                                                 sigma * alpha if d <= delta * (1 + 1e-6)
                                                 else sigma / alpha,),
    "σ unchanged at the tie (α^sign(δ − d))": (lambda sigma, d, delta, alpha=1.01:
                                               sigma * alpha ** np.sign(delta - d),),
    "d taken for a squared distance (sqrt(d) ≤ δ)": (lambda sigma, d, delta, alpha=1.01:
                                                    sigma * alpha if math.sqrt(d) <= delta
                                                    else sigma / alpha,),
    "σ (2 − α) for σ / α": (lambda sigma, d, delta, alpha=1.01:
                            sigma * alpha if d <= delta else sigma * (2 - alpha),),
    "σ floored at 1e-3": (lambda sigma, d, delta, alpha=1.01:
                          sigma * alpha if d <= delta else max(sigma / alpha, 1e-3),),
    "σ capped at 5": (lambda sigma, d, delta, alpha=1.01:
                      min(sigma * alpha, 5.0) if d <= delta else sigma / alpha,),
    "d = 0 counted as no measurement (σ shrinks)": (lambda sigma, d, delta, alpha=1.01:
                                                    sigma * alpha if 0 < d <= delta
                                                    else sigma / alpha,),
    "σ floored at 1e-12": (lambda sigma, d, delta, alpha=1.01:
                           max(sigma * alpha if d <= delta else sigma / alpha, 1e-12),),
    "σ clipped to [1e-12, 1e5]": (lambda sigma, d, delta, alpha=1.01:
                                  float(np.clip(sigma * alpha if d <= delta else sigma / alpha,
                                                1e-12, 1e5)),),
    "α's default changed to 1.1": (lambda sigma, d, delta, alpha=1.1:
                                   sigma * alpha if d <= delta else sigma / alpha,),
    "σ kept within [1e-303, 1e303] (an overflow guard)":
        (lambda sigma, d, delta, alpha=1.01: min(sigma * alpha, 1e303) if d <= delta
         else max(sigma / alpha, 1e-303),),
    "d ≤ δ + 1e-18 (an absolute tolerance on the tie)":
        (lambda sigma, d, delta, alpha=1.01: sigma * alpha if d <= delta + 1e-18
         else sigma / alpha,),
    "σ floored at the smallest normal float":
        (lambda sigma, d, delta, alpha=1.01: max(sigma * alpha if d <= delta else sigma / alpha, 2.2250738585072014e-308),),
    "σ capped at 1e308":
        (lambda sigma, d, delta, alpha=1.01: min(sigma * alpha if d <= delta else sigma / alpha, 1e308),),
    "σ returned as an array of shape (1,)":
        (lambda sigma, d, delta, alpha=1.01: np.array([sigma * alpha if d <= delta else sigma / alpha]),),
    'σ floored at 1e-315':
        (lambda sigma, d, delta, alpha=1.01: max(adapt_sigma(sigma, d, delta, alpha), 1e-315),),
}
