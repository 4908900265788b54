"""ex13: [H16] eqs. 38–40, y = B D z, x = m + σ y."""


def sample_population(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((lam, mean.size))                       # eq. 38
    Y = (Z * D) @ B.T                                               # eq. 39: rows B D z_k
    return Y, mean + sigma * Y                                      # eq. 40


def _with(direction):
    def sample(mean, sigma, B, D, lam, rng):
        Y = direction(rng.standard_normal((lam, mean.size)), B, D)
        return Y, mean + sigma * Y
    return sample


def _sigma_forgotten(mean, sigma, B, D, lam, rng):
    Y, _ = sample_population(mean, sigma, B, D, lam, rng)
    return Y, mean + Y


def _transposed_draw(mean, sigma, B, D, lam, rng):
    Z = rng.standard_normal((mean.size, lam)).T
    Y = (Z * D) @ B.T
    return Y, mean + sigma * Y


SOLUTION = (sample_population,)

WRONG = {
    "Bᵀ instead of B (rows z D B)": (_with(lambda Z, B, D: (Z * D) @ B),),
    "D B z (rotate, then scale)": (_with(lambda Z, B, D: (Z @ B.T) * D),),
    "D² instead of D (a sample of N(0, C²))": (_with(lambda Z, B, D: (Z * D ** 2) @ B.T),),
    "σ forgotten in x": (_sigma_forgotten,),
    "Z drawn as (n, λ) and transposed": (_transposed_draw,),
}
