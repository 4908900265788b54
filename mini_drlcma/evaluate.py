"""Rollouts and test evaluation: the one place where episodes are scored.

Returns are **undiscounted** sums of rewards: the objective the paper
fine-tunes for ([dB20] sec. 4), whatever discount the learner uses.
"""

from __future__ import annotations

from typing import Callable, NamedTuple

import numpy as np


class EvalResult(NamedTuple):
    """Undiscounted returns of ``episodes`` test episodes."""
    mean: float
    std: float
    returns: np.ndarray  # (episodes,)


def play_episode(env, act: Callable, seed=None) -> tuple:
    """Play one episode with ``act(obs) -> action``; return (its undiscounted return,
    its length in env steps). The episode ends when the env says terminated or truncated.
    """
    obs, _ = env.reset(seed=seed)
    total, done, frames = 0.0, False, 0
    while not done:
        obs, reward, terminated, truncated, _ = env.step(act(obs))
        total += float(reward)
        frames += 1
        done = terminated or truncated
    return total, frames


def rollout(env, act: Callable, seed=None) -> float:
    """The undiscounted return of one episode played with ``act(obs) -> action``."""
    return play_episode(env, act, seed)[0]


def episode_seeds(seed: int, episodes: int) -> list:
    """``episodes`` integer env seeds drawn from a generator made from ``seed``."""
    return np.random.default_rng(seed).integers(0, 2**31 - 1, episodes).tolist()


def evaluate(env, act: Callable, episodes: int = 100, seed: int = 0) -> EvalResult:
    """Mean and standard deviation of the undiscounted return over ``episodes`` rollouts.

    No exploration: pass a greedy ``act`` (for example ``policy.act``).
    """
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, got {episodes}")
    returns = np.array([rollout(env, act, s) for s in episode_seeds(seed, episodes)])
    return EvalResult(float(returns.mean()), float(returns.std()), returns)
