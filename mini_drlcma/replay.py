"""Experience replay: a preallocated ring of NumPy arrays, sampled uniformly."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Batch(NamedTuple):
    """A minibatch of transitions (B is the batch size)."""
    obs: np.ndarray         # (B, *obs_shape)
    actions: np.ndarray     # (B, *action_shape) the buffer's dtype, or (B,) int64 for discrete
    rewards: np.ndarray     # (B,)
    next_obs: np.ndarray    # (B, *obs_shape)
    terminated: np.ndarray  # (B,) 1.0 for a true terminal, never for truncation


class ReplayBuffer:
    """Fixed-capacity FIFO of transitions ``(o, a, r, o', T)``.

    When full, the oldest transition is overwritten. Only ``terminated`` is
    stored: a time-limit truncation is not a terminal state ([dB20] sec. 4.2,
    the (1 − T) factor of the training target).

    Parameters
    ----------
    capacity : int, maximum number of transitions kept
    obs_dim : int or tuple, length of an observation vector, or the shape of one
        observation (an image (H, W, C))
    action_shape : tuple, shape of one action; ``()`` for a discrete action
    discrete : bool, store actions as int64 (DQN) instead of floats
    dtype : float dtype of the stored arrays (the agent's training dtype)
    """

    def __init__(self, capacity: int, obs_dim, action_shape=(), discrete=False,
                 dtype=np.float64):
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1, got {capacity}")
        self.capacity = int(capacity)
        obs_shape = tuple(obs_dim) if isinstance(obs_dim, (tuple, list)) else (int(obs_dim),)
        self.obs = np.zeros((capacity, *obs_shape), dtype)
        self.actions = np.zeros((capacity, *action_shape), np.int64 if discrete else dtype)
        self.rewards = np.zeros(capacity, dtype)
        self.next_obs = np.zeros((capacity, *obs_shape), dtype)
        self.terminated = np.zeros(capacity, dtype)
        self.size = 0   # number of stored transitions
        self.next = 0   # index the next transition is written to

    def __len__(self) -> int:
        return self.size

    def add(self, obs, action, reward, next_obs, terminated) -> None:
        """Store one transition, overwriting the oldest when full."""
        obs, next_obs = np.asarray(obs), np.asarray(next_obs)
        if obs.shape != self.obs.shape[1:] or next_obs.shape != self.obs.shape[1:]:
            raise ValueError(f"obs and next_obs must have shape {self.obs.shape[1:]}, "
                             f"got {obs.shape} and {next_obs.shape}")
        if np.shape(action) != self.actions.shape[1:]:
            raise ValueError(f"action must have shape {self.actions.shape[1:]}, "
                             f"got {np.shape(action)}")
        if np.ndim(reward) != 0 or np.ndim(terminated) != 0:
            raise ValueError("reward and terminated must be scalars")
        i = self.next
        self.obs[i], self.actions[i], self.rewards[i] = obs, action, reward
        self.next_obs[i], self.terminated[i] = next_obs, float(terminated)
        self.next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def sample(self, batch_size: int, rng: np.random.Generator) -> Batch:
        """Draw ``batch_size`` transitions uniformly, with replacement."""
        if batch_size < 1:
            raise ValueError(f"batch_size must be at least 1, got {batch_size}")
        if self.size == 0:
            raise ValueError("cannot sample from an empty ReplayBuffer")
        idx = rng.integers(0, self.size, batch_size)
        return Batch(self.obs[idx], self.actions[idx], self.rewards[idx],
                     self.next_obs[idx], self.terminated[idx])
