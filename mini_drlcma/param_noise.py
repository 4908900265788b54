"""Parameter-space noise with an adaptive scale ([dB20] sec. 4.3, [P18]).

At the start of an episode the head parameters are perturbed,
θ_ā ~ N(θ_a, σ² I) ([dB20] eq. 1 with μ = θ_a, C = I), and after it σ is
adapted so that the perturbation changes the *actions* by a chosen amount
([dB20] eq. 2)::

    σ ← α σ   if d(π, π̃) ≤ δ,      σ ← σ / α   otherwise      (α = 1.01)

Distances d: DDPG, the RMS difference of the actions on observations from
the replay buffer (δ = σ_a); DQN, the fraction of observations on which the
greedy actions differ (δ = ε). :func:`calibrate_sigma` repeats the eq. 2 rule
until σ settles; the fine-tuning phase uses it to pick CMA-ES's σ₀.
"""

from __future__ import annotations

import numpy as np


def perturb(head: dict, sigma: float, rng: np.random.Generator) -> dict:
    """θ_ā = θ_a + σ ξ, ξ ~ N(0, I) ([dB20] eq. 1; ξ, since ε names the exploration
    targets). Returns a new dict; ``head`` is untouched."""
    if not sigma >= 0:
        raise ValueError(f"sigma must be non-negative, got {sigma}")
    return {k: v + sigma * rng.standard_normal(v.shape, dtype=v.dtype) for k, v in head.items()}


def ddpg_distance(actions: np.ndarray, perturbed_actions: np.ndarray) -> float:
    """d = sqrt(mean over batch and action dims of (π(o) − π̃(o))²); both (B, n_actions)."""
    diff = actions - perturbed_actions
    return float(np.sqrt(np.mean(diff * diff)))


def dqn_distance(logits: np.ndarray, perturbed_logits: np.ndarray) -> float:
    """Fraction of rows whose greedy actions differ; both (B, n_actions)."""
    return float(np.mean(np.argmax(logits, axis=1) != np.argmax(perturbed_logits, axis=1)))


class AdaptiveSigma:
    """The eq. 2 rule: grow σ while the action distance is within δ, shrink it otherwise.

    Parameters
    ----------
    sigma : float > 0, initial σ
    delta : float > 0, target action-space distance δ
    alpha : float > 1, multiplier (1.01 in the paper)
    """

    def __init__(self, sigma: float, delta: float, alpha: float = 1.01):
        if not sigma > 0:
            raise ValueError(f"sigma must be positive, got {sigma}")
        if not delta > 0:
            raise ValueError(f"delta must be positive, got {delta}")
        if not alpha > 1:
            raise ValueError(f"alpha must be greater than 1, got {alpha}")
        self.sigma, self.delta, self.alpha = float(sigma), float(delta), float(alpha)

    def update(self, distance: float) -> float:
        """Apply [dB20] eq. 2 for a measured ``distance``; returns the new σ."""
        if not np.isfinite(distance):
            raise ValueError(f"distance must be finite, got {distance}")
        if distance <= self.delta:
            self.sigma *= self.alpha   # eq. 2, too little exploration
        else:
            self.sigma /= self.alpha   # eq. 2, too much
        return self.sigma


def head_distance(policy, features, head_params, discrete: bool) -> float:
    """d(π, π̃) between the policy's own head and ``head_params`` on (B, d) features."""
    clean = policy.head_output(features)
    noisy = policy.head_output(features, head_params)
    return dqn_distance(clean, noisy) if discrete else ddpg_distance(clean, noisy)


def calibrate_sigma(policy, observations, delta, rng, sigma=1e-2, alpha=1.01,
                    max_steps=3000, window=10, min_moves=4) -> float:
    """σ whose perturbations of the head move the actions by about ``delta``.

    Repeats: perturb θ_a with σ, measure d on ``observations`` (B, obs_dim),
    apply eq. 2 — until the last ``window`` moves hold at least ``min_moves``
    increases and ``min_moves`` decreases (σ oscillates around its target) or
    ``max_steps`` is reached. The distance is the DQN one for a discrete
    policy, the DDPG one otherwise. ``sigma`` is where σ starts. Returns the final σ.
    """
    adaptive = AdaptiveSigma(sigma, delta, alpha)
    features = policy.features(np.asarray(observations, dtype=policy.dtype))
    moves = []
    for _ in range(max_steps):
        noisy = perturb(policy.head_params, adaptive.sigma, rng)
        d = head_distance(policy, features, noisy, policy.discrete)
        moves.append(d <= delta)
        adaptive.update(d)
        recent = moves[-window:]
        if len(recent) == window and sum(recent) >= min_moves and window - sum(recent) >= min_moves:
            break
    return adaptive.sigma
