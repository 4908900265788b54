"""DDPG [L16] explored with adaptive parameter-space noise [P18] ([dB20] secs. 4.2–4.3).

Order of this module, as the algorithm runs: config → targets and losses →
networks → one update → one training episode → the training loop.

Per step: act with the perturbed actor, store (o, a, r, o', T), then one
update from a uniform minibatch:

    y = r + (1 − T) γ Q⁻(o', π⁻(o'))                  training target [dB20 sec. 4.2]
    critic:  minimise Huber(Q(o, a) − y) + c‖W_Q‖²      (L2 on the critic's weight matrices)
    actor:   ascend Q(o, π(o)), gradient ∂Q/∂a · ∂π/∂θ  deterministic policy gradient [L16]
    targets: θ⁻ ← τ θ + (1 − τ) θ⁻

Per episode: θ_ā ~ N(θ_a, σ² I) [dB20 eq. 1]; after it, σ follows [dB20 eq. 2]
with the RMS action distance on replay observations and δ = σ_a.

Differences from the paper
--------------------------
1. The first ``warmup_steps`` env steps (500) use uniform random actions (a
   common DDPG practice; the paper does not say how its buffer is first
   filled). Warm-up episodes never count as θ*.
2. After each episode σ is adapted on a fresh perturbation of the current
   actor (as [P18]'s code does), not on the episode's own one.
3. Episode returns for θ* are of whole episodes only; an episode cut short by
   ``max_steps`` is not recorded.
4. The critic's L2 coefficient is 1e-4, not the supplement's 0.01. The paper
   does not say what its 0.01 is relative to; added to our batch-mean Huber
   loss, 0.01 holds the critic near zero on Magman's small rewards
   (|r| ≤ 0.07 per step) and DDPG barely learns: mean best training return
   per trial after 2000 episodes, seeds 0–9, −1.0364 with 0.01 and −0.3424
   with 1e-4 (float64 training; docs/results.md).

What the authors' released code does differently (its TD target, reward
scaling, update schedule, ε-greedy floor) is :mod:`mini_drlcma.variants.released_code`:
a subclass of :class:`DDPG` that overrides its two steps, :meth:`DDPG.update` and
:meth:`DDPG.run_episode`, whole. Read those two first: they are the algorithm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .learner import (AGENT_STREAM, EPISODE_SEED_STREAM, History, check_box, check_config,
                      drl_episodes, stream)
from .losses import huber
from .mlp import MLP, ParamVector
from .optim import Adam, clip_flat_by_norm
from .param_noise import AdaptiveSigma, ddpg_distance, perturb
from .policy import Policy, action_scale, scale_action
from .replay import ReplayBuffer


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG hyper-parameters; defaults are the paper's Magman settings ([dB20] sec. 5 and
    supplement) where it gives them, except ``critic_l2`` (difference 4 above). It does
    not give ``warmup_steps`` (difference 1) or ``sigma_init``; ``episodes`` is the
    switch point of the main job (50)."""
    episodes: int = 50
    """number of training episodes"""
    max_steps: int | None = None
    """stop after this many env steps (None: no limit)"""
    warmup_steps: int = 500
    """first env steps with uniform random actions, before any update"""
    hidden: tuple = (64, 64)
    """hidden widths of actor and critic (tanh + layer norm)"""
    batch_size: int = 64
    """minibatch size"""
    buffer_size: int = 100_000
    """replay capacity"""
    gamma: float = 0.95
    """discount γ of the training target"""
    tau: float = 0.001
    """soft target update rate τ"""
    actor_lr: float = 1e-4
    """Adam learning rate of the actor"""
    critic_lr: float = 1e-3
    """Adam learning rate of the critic"""
    adam_eps: float = 1e-8
    """Adam ε"""
    critic_l2: float = 1e-4
    """L2 coefficient on the critic's weights (the paper: 0.01; see difference 4 above)"""
    clip_norm: float = 10.0
    """per-tensor gradient norm limit"""
    sigma_a: float = 0.2
    """desired action-space exploration δ = σ_a of eq. 2"""
    sigma_init: float = 0.05
    """initial parameter-noise scale σ (the paper does not give it)"""
    noise_alpha: float = 1.01
    """eq. 2 multiplier α"""
    distance_batch: int = 128
    """replay observations used to measure the action distance"""
    dtype: str = "float32"
    """precision of networks, Adam state, replay buffer and policies (float32 or float64)"""

    def __post_init__(self):
        check_config(self, counts=("episodes", "batch_size", "buffer_size", "distance_batch"),
                     positive=("actor_lr", "critic_lr", "clip_norm", "sigma_a", "sigma_init"))
        if not 0 < self.tau <= 1:
            raise ValueError(f"tau must lie in (0, 1], got {self.tau}")


# --- targets and losses ---------------------------------------------------------

def td_targets(rewards, terminated, gamma, q_next) -> np.ndarray:
    """The training target y = r + (1 − T) γ Q⁻(o', π⁻(o')) [dB20 sec. 4.2].

    ``rewards``, ``terminated``, ``q_next``: (B,). Returns (B,).
    """
    return rewards + (1 - terminated) * gamma * q_next


def soft_update(target: ParamVector, online: ParamVector, tau: float) -> None:
    """The soft target update θ⁻ ← τ θ + (1 − τ) θ⁻ of [L16], in place, whole network at once."""
    target.vector *= 1 - tau
    target.vector += tau * online.vector


def actor_gradient(actor, critic, actor_params, critic_params, obs):
    """The deterministic policy gradient [L16] of loss = −mean_o Q(o, π(o)).

    ∂loss/∂θ_π = −mean ∂Q/∂a · ∂π/∂θ_π: the critic's gradient w.r.t. its
    action input, backpropagated through the actor. ``obs`` is (B, n_obs).
    Returns ``(loss, grads)`` with grads keyed like ``actor_params``.
    """
    a, actor_cache = actor.forward(actor_params, obs)
    q, cache = critic.forward(critic_params, np.hstack([obs, a]))     # (B, 1)
    _, dx = critic.backward(critic_params, cache, np.full_like(q, -1.0 / len(q)),
                            param_grads=False)                       # dx: (B, n_obs + n_act)
    grads, _ = actor.backward(actor_params, actor_cache, dx[:, obs.shape[1]:])
    return -float(q.mean()), grads


def _check_finite(name: str, loss: float, update: int) -> None:
    """Stop training, before any parameter changes, when a loss is NaN or inf."""
    if not np.isfinite(loss):
        raise FloatingPointError(f"non-finite {name} loss {loss} at update {update}")


class DDPG:
    """A DDPG learner on one env; :meth:`run_episode` plays and learns one episode.

    ``actor``, ``critic`` and their targets are :class:`~mini_drlcma.mlp.ParamVector`
    s: ``.views`` is the parameter dict the MLP reads, ``.vector`` the same
    numbers as one flat array, which Adam and the soft update work on.
    """

    def __init__(self, env, cfg: DDPGConfig, rng: np.random.Generator):
        check_box(env.observation_space, "observation space")
        check_box(env.action_space)
        self.env, self.cfg, self.rng = env, cfg, rng
        n_obs, self.n_act = env.observation_space.shape[0], env.action_space.shape[0]
        self.actor_net = MLP([n_obs, *cfg.hidden, self.n_act], "tanh", True, "tanh", out_init=3e-3)
        self.critic_net = MLP([n_obs + self.n_act, *cfg.hidden, 1], "tanh", True, "identity",
                              out_init=3e-3)
        self.actor = ParamVector(self.actor_net.init(rng), cfg.dtype)
        self.critic = ParamVector(self.critic_net.init(rng), cfg.dtype)
        self.actor_target, self.critic_target = self.actor.copy(), self.critic.copy()
        self.actor_opt = Adam(self.actor.vector, cfg.actor_lr, eps=cfg.adam_eps)
        self.critic_opt = Adam(self.critic.vector, cfg.critic_lr, eps=cfg.adam_eps)
        self.buffer = ReplayBuffer(cfg.buffer_size, n_obs, (self.n_act,), dtype=cfg.dtype)
        self.adaptive_sigma = AdaptiveSigma(cfg.sigma_init, cfg.sigma_a, cfg.noise_alpha)
        self.action_scale = action_scale(env.action_space.low, env.action_space.high)  # (mid, half)
        self.history = History()

    def policy(self, actor_params=None) -> Policy:
        """The greedy policy: no encoder, the whole actor is the head θ_a."""
        params = self.actor.views if actor_params is None else actor_params
        return Policy(None, {}, self.actor_net, {k: v.copy() for k, v in params.items()},
                      self.env.action_space.low, self.env.action_space.high)

    # --- one gradient update (variants.released_code overrides it whole) --------

    def update(self) -> tuple:
        """One critic and one actor step on one minibatch; returns (critic loss, actor loss)."""
        b = self.buffer.sample(self.cfg.batch_size, self.rng)
        losses = self.critic_step(b), self.actor_step(b.obs)
        self.history.updates += 1
        return losses

    def critic_step(self, b) -> float:
        """The critic's half of an update on the minibatch ``b`` (a replay sample);
        returns its loss."""
        cfg, actor_net, critic_net = self.cfg, self.actor_net, self.critic_net
        # training target y = r + (1 − T) γ Q⁻(o', π⁻(o'))   [dB20 sec. 4.2]
        next_a = actor_net.predict(self.actor_target.views, b.next_obs)
        q_next = critic_net.predict(self.critic_target.views, np.hstack([b.next_obs, next_a]))
        y = td_targets(b.rewards, b.terminated, cfg.gamma, q_next[:, 0])
        # critic: Huber(Q(o, a) − y) + c‖W_Q‖² (the weight matrices only)
        q, cache = critic_net.forward(self.critic.views, np.hstack([b.obs, b.actions]))
        loss_q, dq = huber(q[:, 0], y)
        _check_finite("critic", loss_q, self.history.updates + 1)
        grads, _ = critic_net.backward(self.critic.views, cache, dq[:, None])
        weights = self.critic.vector * self.critic.weight_mask         # the W entries of θ_Q
        loss_l2 = cfg.critic_l2 * float(np.dot(weights, weights))      # c‖W‖²
        grad = self.critic.flat(grads) + (2 * cfg.critic_l2) * weights  # its gradient 2cW
        self.critic_opt.step(self.critic.vector, clip_flat_by_norm(grad, self.critic, cfg.clip_norm))
        soft_update(self.critic_target, self.critic, cfg.tau)         # θ⁻ ← τ θ + (1 − τ) θ⁻
        return loss_q + loss_l2

    def actor_step(self, obs) -> float:
        """The actor's half of an update on the observations ``obs`` (B, n_obs); returns
        its loss. (:mod:`mini_drlcma.variants.cem_rl` also takes the two halves apart.)"""
        cfg = self.cfg
        # actor: ascend Q(o, π(o)) through the critic's input gradient ∂Q/∂a   [L16]
        loss_pi, grads = actor_gradient(self.actor_net, self.critic_net, self.actor.views,
                                        self.critic.views, obs)
        _check_finite("actor", loss_pi, self.history.updates + 1)
        self.actor_opt.step(self.actor.vector,
                            clip_flat_by_norm(self.actor.flat(grads), self.actor, cfg.clip_norm))
        soft_update(self.actor_target, self.actor, cfg.tau)           # θ⁻ ← τ θ + (1 − τ) θ⁻
        return loss_pi

    # --- one episode (variants.released_code overrides it whole) ----------------

    def out_of_steps(self) -> bool:
        """Whether ``max_steps`` env steps are taken (checked before every step: the DRL
        phase ends there, within an episode)."""
        return self.cfg.max_steps is not None and self.history.steps >= self.cfg.max_steps

    def run_episode(self, seed=None):
        """Play one training episode (learning as it goes), then keep θ* and adapt σ;
        returns its return, or None if cut short by ``max_steps``."""
        cfg, history, sigma = self.cfg, self.history, self.adaptive_sigma
        counts = history.steps >= cfg.warmup_steps       # begun after warm-up: θ* and eq. 2
        noisy = perturb(self.actor.views, sigma.sigma, self.rng)        # eq. 1
        obs, _ = self.env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            if self.out_of_steps():
                return None
            if history.steps < cfg.warmup_steps:                        # uniform warm-up
                a = self.rng.uniform(-1.0, 1.0, self.n_act)
            else:                                                       # the perturbed actor
                a = self.actor_net.predict(noisy, np.asarray(obs, cfg.dtype))
            next_obs, r, terminated, truncated, _ = self.env.step(scale_action(a, *self.action_scale))
            self.buffer.add(obs, a, r, next_obs, terminated)  # bootstrap on terminated only
            history.steps += 1
            total += float(r)
            if history.steps > cfg.warmup_steps and len(self.buffer) >= cfg.batch_size:
                self.update()                                           # one per env step
            obs, done = next_obs, terminated or truncated
        history.returns.append(total)
        history.sigmas.append(sigma.sigma if counts else 0.0)
        if counts:
            history.keep_if_best(total, lambda: self.policy(noisy))    # θ*: the perturbed θ_ā
        # d(π, π̃) of eq. 2: the RMS action change of a fresh perturbation of the
        # current actor on ``distance_batch`` replay observations
        obs = self.buffer.sample(cfg.distance_batch, self.rng).obs
        fresh = perturb(self.actor.views, sigma.sigma, self.rng)
        d = ddpg_distance(self.actor_net.predict(self.actor.views, obs),
                          self.actor_net.predict(fresh, obs))
        history.distances.append(d)
        if counts:
            sigma.update(d)                                             # eq. 2 with δ = σ_a
        return total


def train_ddpg(env, cfg: DDPGConfig = DDPGConfig(), seed: int = 0):
    """Train DDPG for ``cfg.episodes`` episodes (or ``cfg.max_steps`` steps): the DRL
    phase of a trial with this seed (the same seed streams, :func:`mini_drlcma.learner.stream`).

    Returns ``(policy, history)``: the greedy policy of the final actor and a
    :class:`~mini_drlcma.learner.History` (``history.best_policy`` is θ*).
    """
    agent = DDPG(env, cfg, stream(seed, AGENT_STREAM))
    drl_episodes(agent, cfg.episodes, stream(seed, EPISODE_SEED_STREAM))
    return agent.policy(), agent.history
