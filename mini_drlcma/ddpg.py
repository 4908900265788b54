"""DDPG [L16] explored with adaptive parameter-space noise [P18] ([dB20] secs. 4.2–4.3).

Order of this module, as the algorithm runs: config → networks → one update
→ one training episode → the training loop.

Per step: act with the perturbed actor, store (o, a, r, o', T), then one
update from a uniform minibatch:

    y = r + (1 − T) γ Q⁻(o', π⁻(o'))                  training target [dB20 sec. 4.2]
    critic:  minimise Huber(Q(o, a) − y) + c‖θ_Q‖²
    actor:   ascend Q(o, π(o)), gradient ∂Q/∂a · ∂π/∂θ  deterministic policy gradient [L16]
    targets: θ⁻ ← τ θ + (1 − τ) θ⁻

Per episode: θ_ā ~ N(θ_a, σ² I) [dB20 eq. 1]; after it, σ follows [dB20 eq. 2]
with the RMS action distance on replay observations and δ = σ_a.

Differences from the paper
--------------------------
1. The first ``warmup_steps`` env steps use uniform random actions (a common
   DDPG practice; the paper does not say how its buffer is first filled).
   Warm-up episodes never count as θ*.
2. After each episode σ is adapted on a fresh perturbation of the current
   actor (as [P18]'s code does), not on the episode's own one.
3. Episode returns for θ* are of whole episodes only; an episode cut short by
   ``max_steps`` is not recorded.
4. The critic's L2 coefficient is 1e-4, not the supplement's 0.01. The paper
   does not say what its 0.01 is relative to; added to our batch-mean Huber
   loss, 0.01 holds the critic near zero on Magman's small rewards
   (|r| ≤ 0.07 per step) and DDPG barely learns: mean best training return
   per trial after 2000 episodes, seeds 0–9, −1.0364 with 0.01 and −0.3424
   with 1e-4 (README, "Differences from the paper").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from .mlp import MLP, flatten, huber, l2_penalty, unflatten
from .optim import Adam, clip_by_norm
from .param_noise import AdaptiveSigma, ddpg_distance, perturb
from .policy import Policy
from .replay import ReplayBuffer


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG hyper-parameters; defaults are the paper's Magman settings ([dB20] supplement)
    except ``critic_l2`` (difference 4 above)."""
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
    """initial parameter-noise scale σ"""
    noise_alpha: float = 1.01
    """eq. 2 multiplier α"""
    distance_batch: int = 128
    """replay observations used to measure the action distance"""

    def __post_init__(self):
        check_config(self, counts=("episodes", "batch_size", "buffer_size", "distance_batch"),
                     positive=("actor_lr", "critic_lr", "clip_norm", "sigma_a", "sigma_init"))
        if not 0 < self.tau <= 1:
            raise ValueError(f"tau must lie in (0, 1], got {self.tau}")


def check_config(cfg, counts, positive) -> None:
    """The checks DDPGConfig and DQNConfig share: ``counts`` ≥ 1, ``positive`` > 0,
    max_steps ≥ 1 or None, warmup_steps ≥ 0, γ in [0, 1]. Raises ValueError naming the field."""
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


# Settings for Pendulum-v1 (the defaults above are the Magman ones):
# used by tests/benchmarks/bench_agents.py.
PENDULUM = DDPGConfig(episodes=10**6, max_steps=20_000, gamma=0.99, tau=0.005, actor_lr=1e-3,
                      warmup_steps=1000, sigma_a=0.2)


@dataclass
class History:
    """What happened during training, one entry per completed episode."""
    returns: list = field(default_factory=list)    # undiscounted return per episode
    sigmas: list = field(default_factory=list)     # σ used in each episode (0 in warm-up)
    distances: list = field(default_factory=list)  # action distance measured after it
    updates: int = 0                               # gradient updates performed
    steps: int = 0                                 # env steps taken
    best_return: float = -np.inf                   # highest undiscounted episode return
    best_policy: Policy | None = None              # θ*: the (perturbed) parameters that scored it


def check_box(space, name="action space") -> None:
    """Raise unless ``space`` is a 1-D Box (with finite bounds for actions)."""
    if not isinstance(space, gym.spaces.Box) or len(space.shape) != 1:
        raise TypeError(f"{name} must be a 1-D gymnasium Box, got {space}")
    if name == "action space" and not (np.all(np.isfinite(space.low))
                                       and np.all(np.isfinite(space.high))):
        raise ValueError(f"DDPG needs a bounded action space, got {space}")


def _check_finite(name: str, loss: float, update: int) -> None:
    """Stop training, before any parameter changes, when a loss is NaN or inf."""
    if not np.isfinite(loss):
        raise FloatingPointError(f"non-finite {name} loss {loss} at update {update}")


def soft_update(target: dict, online: dict, tau: float) -> None:
    """The soft target update θ⁻ ← τ θ + (1 − τ) θ⁻ of [L16], in place."""
    for k, t in target.items():
        t *= 1.0 - tau
        t += tau * online[k]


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


class DDPG:
    """A DDPG learner on one env; :meth:`run_episode` plays and learns one episode."""

    def __init__(self, env, cfg: DDPGConfig, rng: np.random.Generator):
        check_box(env.observation_space, "observation space")
        check_box(env.action_space)
        self.env, self.cfg, self.rng = env, cfg, rng
        n_obs, self.n_act = env.observation_space.shape[0], env.action_space.shape[0]
        self.actor = MLP([n_obs, *cfg.hidden, self.n_act], "tanh", True, "tanh", out_init=3e-3)
        self.critic = MLP([n_obs + self.n_act, *cfg.hidden, 1], "tanh", True, "identity",
                          out_init=3e-3)
        # Each network's parameters live in one flat vector; the dicts the MLP
        # reads are named views into it. Adam and the soft target update then
        # take one NumPy operation per network instead of one per tensor.
        actor_init, critic_init = self.actor.init(rng), self.critic.init(rng)
        self.online = {"actor": flatten(actor_init), "critic": flatten(critic_init)}
        self.target = {k: v.copy() for k, v in self.online.items()}
        self.actor_params = unflatten(self.online["actor"], actor_init, copy=False)
        self.critic_params = unflatten(self.online["critic"], critic_init, copy=False)
        self.actor_target = unflatten(self.target["actor"], actor_init, copy=False)
        self.critic_target = unflatten(self.target["critic"], critic_init, copy=False)
        self.actor_opt = Adam(self.online["actor"], cfg.actor_lr, eps=cfg.adam_eps)
        self.critic_opt = Adam(self.online["critic"], cfg.critic_lr, eps=cfg.adam_eps)
        self.buffer = ReplayBuffer(cfg.buffer_size, n_obs, (self.n_act,))
        self.noise = AdaptiveSigma(cfg.sigma_init, cfg.sigma_a, cfg.noise_alpha)
        self.history = History()

    def policy(self, actor_params=None) -> Policy:
        """The greedy policy: no encoder, the whole actor is the head θ_a."""
        params = self.actor_params if actor_params is None else actor_params
        return Policy(None, {}, self.actor, {k: v.copy() for k, v in params.items()},
                      self.env.action_space.low, self.env.action_space.high)

    # --- one gradient update ----------------------------------------------

    def update(self) -> tuple:
        """One critic and one actor step on a minibatch; returns (critic loss, actor loss)."""
        cfg, actor, critic = self.cfg, self.actor, self.critic
        b = self.buffer.sample(cfg.batch_size, self.rng)
        # training target y = r + (1 − T) γ Q⁻(o', π⁻(o'))   [dB20 sec. 4.2]
        next_a = actor.forward(self.actor_target, b.next_obs)[0]
        q_next = critic.forward(self.critic_target, np.hstack([b.next_obs, next_a]))[0][:, 0]
        y = b.rewards + (1.0 - b.terminated) * cfg.gamma * q_next           # (B,)
        # critic: Huber(Q(o, a) − y) + c‖θ_Q‖²
        q, cache = critic.forward(self.critic_params, np.hstack([b.obs, b.actions]))
        critic_loss, dq = huber(q[:, 0], y)
        _check_finite("critic", critic_loss, self.history.updates + 1)
        grads, _ = critic.backward(self.critic_params, cache, dq[:, None])
        l2_loss, l2_grads = l2_penalty(self.critic_params, cfg.critic_l2)
        for k, g in l2_grads.items():
            grads[k] += g
        self.critic_opt.step(self.online["critic"], flatten(clip_by_norm(grads, cfg.clip_norm)))
        # actor: ascend Q(o, π(o)) through the critic's input gradient ∂Q/∂a   [L16]
        actor_loss, grads = actor_gradient(actor, critic, self.actor_params,
                                           self.critic_params, b.obs)
        _check_finite("actor", actor_loss, self.history.updates + 1)
        self.actor_opt.step(self.online["actor"], flatten(clip_by_norm(grads, cfg.clip_norm)))
        # targets: θ⁻ ← τ θ + (1 − τ) θ⁻, both networks at once
        soft_update(self.target, self.online, cfg.tau)
        self.history.updates += 1
        return critic_loss + l2_loss, actor_loss

    # --- one episode ------------------------------------------------------------

    def run_episode(self, seed=None):
        """Play one training episode (learning as it goes); returns its return, or None if cut short."""
        cfg, h = self.cfg, self.history
        warmup = h.steps < cfg.warmup_steps
        noisy = perturb(self.actor_params, self.noise.sigma, self.rng)  # eq. 1
        low, high = self.env.action_space.low, self.env.action_space.high
        obs, _ = self.env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            if cfg.max_steps is not None and h.steps >= cfg.max_steps:
                return None
            if h.steps < cfg.warmup_steps:
                a = self.rng.uniform(-1.0, 1.0, self.n_act)
            else:
                a = self.actor.predict_one(noisy, np.asarray(obs, np.float64))
            next_obs, r, terminated, truncated, _ = self.env.step(low + (a + 1) * 0.5 * (high - low))
            self.buffer.add(obs, a, r, next_obs, terminated)  # bootstrap on terminated only
            h.steps += 1
            total += float(r)
            if h.steps > cfg.warmup_steps and len(self.buffer) >= cfg.batch_size:
                self.update()
            obs, done = next_obs, terminated or truncated
        self._end_episode(total, None if warmup else noisy)
        return total

    def _end_episode(self, total: float, noisy) -> None:
        """Record the return, keep θ* if best, adapt σ by eq. 2."""
        h = self.history
        h.returns.append(total)
        h.sigmas.append(0.0 if noisy is None else self.noise.sigma)
        if noisy is not None and total > h.best_return and all(
                np.all(np.isfinite(v)) for v in noisy.values()):
            h.best_return, h.best_policy = total, self.policy(noisy)  # θ*: the perturbed θ_ā
        obs = self.buffer.sample(self.cfg.distance_batch, self.rng).obs
        fresh = perturb(self.actor_params, self.noise.sigma, self.rng)
        d = ddpg_distance(self.actor.forward(self.actor_params, obs)[0],
                          self.actor.forward(fresh, obs)[0])
        h.distances.append(d)
        if noisy is not None:
            self.noise.update(d)  # eq. 2 with δ = σ_a


def episode_seed(rng: np.random.Generator) -> int:
    """An integer env seed drawn from ``rng``."""
    return int(rng.integers(0, 2**31 - 1))


def train_ddpg(env, cfg: DDPGConfig = DDPGConfig(), seed: int = 0):
    """Train DDPG for ``cfg.episodes`` episodes (or ``cfg.max_steps`` steps).

    Returns ``(policy, history)``: the greedy policy of the final actor and a
    :class:`History` (``history.best_policy`` is θ*).
    """
    agent = DDPG(env, cfg, np.random.default_rng(seed))
    seeds = np.random.default_rng([seed, 1])
    for _ in range(cfg.episodes):
        if agent.run_episode(episode_seed(seeds)) is None:
            break
    return agent.policy(), agent.history
