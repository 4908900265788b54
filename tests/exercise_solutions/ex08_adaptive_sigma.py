"""ex08: [dB20] eq. 2."""


def adapt_sigma(sigma, distance, delta, alpha=1.01):
    return sigma * alpha if distance <= delta else sigma / alpha


SOLUTION = (adapt_sigma,)

WRONG = {
    "directions swapped": (lambda sigma, d, delta, alpha=1.01:
                           sigma / alpha if d <= delta else sigma * alpha,),
    "< instead of ≤ (d = δ shrinks σ)": (lambda sigma, d, delta, alpha=1.01:
                                         sigma * alpha if d < delta else sigma / alpha,),
    "α fixed at 1.01": (lambda sigma, d, delta, alpha=1.01:
                        sigma * 1.01 if d <= delta else sigma / 1.01,),
    "additive step σ ± (α − 1)": (lambda sigma, d, delta, alpha=1.01:
                                  sigma + (alpha - 1) if d <= delta else sigma - (alpha - 1),),
}
