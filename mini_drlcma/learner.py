"""What the two gradient-based learners, DQN and DDPG, share.

- :class:`History`: what happened during training, one entry per episode,
  and θ* ([dB20] sec. 4.4: the perturbed parameters of the best episode).
- :func:`check_config`: the checks both configs make of their fields.
- :func:`check_box`: the observation (and DDPG's action) space must be a 1-D Box.
- :func:`drl_episodes`: the DRL loop, the one both ``train_*`` functions and a
  trial's DRL phase run.
- :data:`DTYPES`: the training precisions an agent's ``dtype`` field accepts.
- :func:`stream`, :func:`episode_seed`: where the random numbers come from.
  Each kind of randomness has a generator of its own, made from the trial's
  seed and a stream number, ``np.random.default_rng([seed, STREAM])``, so
  that changing one part of the method leaves the numbers of the others
  alone. The DRL phase uses streams 1 and 2; :mod:`mini_drlcma.finetune`
  numbers 3, 4 and 7, the variants 8 and 9 (5 and 6 are unused).
  ``train_ddpg`` / ``train_dqn`` use the same streams as a trial's DRL
  phase, so both give the same run for the same seed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from .policy import Policy
DTYPES = ("float32", "float64")

AGENT_STREAM = 1         # the DRL agent: initial weights, minibatches, parameter noise, σ₀
EPISODE_SEED_STREAM = 2  # env seeds of the DRL-phase episodes


def stream(seed: int, number: int) -> np.random.Generator:
    """The generator of stream ``number`` of the trial with seed ``seed``."""
    return np.random.default_rng([seed, number])


def episode_seed(rng: np.random.Generator) -> int:
    """An integer env seed drawn from ``rng``."""
    return int(rng.integers(0, 2**31 - 1))


@dataclass
class History:
    """What happened during training, one entry per completed episode."""
    returns: list = field(default_factory=list)    # undiscounted return per episode
    sigmas: list = field(default_factory=list)     # σ used in each episode (0 in warm-up)
    distances: list = field(default_factory=list)  # action distance measured after it
    updates: int = 0                               # gradient updates performed
    steps: int = 0                                 # env steps taken
    best_return: float = -np.inf                   # highest undiscounted episode return
    best_policy: Policy | None = None              # θ*: the parameters that scored it (DQN: dqn.py)

    def keep_if_best(self, total: float, policy_of_episode) -> None:
        """θ*: keep the episode's (perturbed) policy if its return is the highest so far.

        ``policy_of_episode`` is called only then (it copies parameters); a
        policy with non-finite parameters is never kept.
        """
        if total > self.best_return:
            policy = policy_of_episode()
            if all(np.all(np.isfinite(v)) for v in policy.head_params.values()):
                self.best_return, self.best_policy = total, policy


def check_config(cfg, counts, positive) -> None:
    """The checks DDPGConfig and DQNConfig share: ``counts`` ≥ 1, ``positive`` > 0,
    max_steps ≥ 1 or None, warmup_steps ≥ 0, γ in [0, 1], dtype in :data:`DTYPES`.
    Raises ValueError naming the field."""
    for name in counts:
        if getattr(cfg, name) < 1:
            raise ValueError(f"{name} must be at least 1, got {getattr(cfg, name)}")
    for name in positive:
        if not getattr(cfg, name) > 0:
            raise ValueError(f"{name} must be positive, got {getattr(cfg, name)}")
    if cfg.max_steps is not None and cfg.max_steps < 1:
        raise ValueError(f"max_steps must be at least 1 or None, got {cfg.max_steps}")
    if cfg.warmup_steps < 0:
        raise ValueError(f"warmup_steps must be non-negative, got {cfg.warmup_steps}")
    if not 0 <= cfg.gamma <= 1:
        raise ValueError(f"gamma must lie in [0, 1], got {cfg.gamma}")
    if cfg.dtype not in DTYPES:
        raise ValueError(f"dtype must be one of {DTYPES}, got {cfg.dtype!r}")


def check_box(space, name="action space") -> None:
    """Raise unless ``space`` is a 1-D Box (with finite bounds for actions)."""
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise TypeError(f"{name} must be a 1-D gymnasium Box, got {space}")
    if name == "action space" and not (np.all(np.isfinite(space.low))
                                       and np.all(np.isfinite(space.high))):
        raise ValueError(f"DDPG needs a bounded action space, got {space}")


def drl_episodes(agent, episodes: int, seeds: np.random.Generator, on_episode=None) -> int:
    """Play up to ``episodes`` training episodes of ``agent`` (a DDPG or DQN), each on an
    env seed drawn from ``seeds``; stop early when the agent reaches its ``max_steps``.

    ``on_episode(episode, return)`` is called after each finished episode.
    Returns the number of episodes finished.
    """
    for episode in range(episodes):
        ret = agent.run_episode(episode_seed(seeds))
        if ret is None:  # the agent's max_steps: this episode is left unfinished
            return episode
        if on_episode is not None:
            on_episode(episode, ret)
    return episodes
