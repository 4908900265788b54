"""The seed streams of a trial: where every random number of a run comes from.

Each kind of randomness has a generator of its own, made from the trial's seed
and a stream number, ``np.random.default_rng([seed, STREAM])``; so changing
one part of the method (another CMA-ES, another test) leaves the numbers of
the others alone. The library functions ``train_ddpg`` / ``train_dqn`` use
the same streams as a trial's DRL phase, so both give the same run for the
same seed.
"""

from __future__ import annotations

import numpy as np

AGENT_STREAM = 1         # the DRL agent: initial weights, minibatches, parameter noise, σ₀
EPISODE_SEED_STREAM = 2  # env seeds of the DRL-phase episodes
CMAES_STREAM = 3         # CMA-ES's own sampling
TEST_STREAM = 4          # env seeds of the test episodes
ROLLOUT_STREAM = 7       # env seeds of a generation's rollouts: SeedSequence([seed, 7, generation])
RESCORE_STREAM = 8       # env seeds of the re-scored selection rule's episodes (additions)


def stream(seed: int, number: int) -> np.random.Generator:
    """The generator of stream ``number`` of the trial with seed ``seed``."""
    return np.random.default_rng([seed, number])


def episode_seed(rng: np.random.Generator) -> int:
    """An integer env seed drawn from ``rng``."""
    return int(rng.integers(0, 2**31 - 1))


def rollout_seeds(seed: int, generation: int, n: int) -> np.ndarray:
    """The env seeds of one CMA-ES generation's ``n`` rollouts, fixed before they are
    played (so they do not depend on which worker plays which)."""
    return np.random.SeedSequence([seed, ROLLOUT_STREAM, generation]).generate_state(n) % (2**31 - 1)


def rescore_seeds(seed: int, n: int) -> np.ndarray:
    """The ``n`` env seeds every candidate of the re-scored selection rule plays."""
    return np.random.SeedSequence([seed, RESCORE_STREAM]).generate_state(n) % (2**31 - 1)


def integer_seed(seed: int, number: int) -> int:
    """One integer drawn from stream ``number`` (CMA-ES's seed, the test episodes' seed)."""
    return int(stream(seed, number).integers(2**31))
