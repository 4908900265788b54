"""What the authors' released code does on Magman where it differs from the paper's text.

The authors' code is ``timdebruin/drl-gradient-free-finetuning`` (TensorFlow 1,
GPL-3.0); ``docs/released_code.md`` lists each behaviour with its file and
line. :class:`ReleasedCodeDDPG` overrides DDPG's two steps whole (the update and
the episode, copies of the paper's with the behaviours below marked by row) and
:class:`ReleasedCodeTrial` the steps of the switch; each behaviour is
switched by one field (all off by default, so that each can be tried alone;
:data:`RELEASED_CODE` turns them all on, ``--preset released-code``):

====  ======================================================  ==========================
row   behaviour                                               override
====  ======================================================  ==========================
1     (B, B) TD target: y_ij = r_j + γ(1 − T_j) Q⁻_i          ``ReleasedCodeDDPG.update``
2     no critic L2 in effect                                  ``critic_l2=0`` (a DDPG field)
3     rewards divided by the largest |r| at the first update  ``ReleasedCodeDDPG.update``
4     one update every 4 env steps                            ``.run_episode``
5     no random warm-up; updates from the second episode      ``warmup_steps=0``, ``.run_episode``
6     1 % uniform random actions during DRL                   ``.run_episode`` (``.explore``)
7     initial parameter-noise σ = 0.2                         ``sigma_init`` (a DDPG field)
8     buffer topped up with θ*, σ₀ loop from 0.1,             ``ReleasedCodeTrial.freeze_encoder``,
      CMA-ES at the loop's last perturbation                  ``.initial_distribution``
10    CMA-ES alone from x0 = 0 with σ₀ = ε₀                   ``.initial_distribution``
11    101-step episodes                                       ``env_kwargs``
13    the switch at the start of episode 50: 49 DRL           ``ReleasedCodeTrial.drl_length``,
      episodes, 2001 in all                                   ``.episode_budget``
14    hidden biases drawn as the kernels are (Keras's         ``ReleasedCodeDDPG.__init__``
      VarianceScaling(1/3, fan_in, uniform))
15    σ's distance on fresh observations: 4 batches of 128,   ``ReleasedCodeDDPG.run_episode``,
      averaged; σ₀'s loop up to 20,000 iterations             ``.initial_distribution``
====  ======================================================  ==========================
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .additions import AdditionsConfig, AdditionsTrial
from ..ddpg import DDPG, DDPGConfig, _check_finite, actor_gradient, soft_update, td_targets
from ..learner import episode_seed
from ..losses import huber
from ..mlp import flatten
from ..param_noise import AdaptiveSigma, ddpg_distance, head_distance, perturb
from ..optim import clip_flat_by_norm
from ..policy import scale_action

TD_TARGETS = ("per-sample", "broadcast")
CMAES_X0 = ("theta*", "perturbation")
CMAES_ALONE_STARTS = ("initial", "zero")


@dataclass(frozen=True)
class ReleasedCodeDDPGConfig(DDPGConfig):
    """DDPG with the authors' released behaviours as options (defaults: the paper's)."""
    td_target: str = "per-sample"
    """"per-sample" (the paper's): y_i = r_i + γ(1 − T_i) Q⁻_i, shape (B,). "broadcast":
    the authors' code, where r and T are (B,) and Q⁻ is (B, 1), so y_ij = r_j + γ(1 − T_j) Q⁻_i
    and the Huber loss is the mean over B² pairs (``ddpg_policy.py`` 64–67, 114–145)"""
    normalize_reward: bool = False
    """divide every reward by the largest |r| in the buffer at the first update, fixed
    from then on (``common/experience_buffer.py`` 30–35, 70–106)"""
    train_every: int = 1
    """env steps between updates (the authors' code: 4, ``training_run.py``
    ``steps_between_updates = 4`` and the step loop's ``step % steps_between_updates``)"""
    update_after_episodes: int = 0
    """updates start only after this many episodes (the authors' code: 1,
    ``sgd_warm_start_duration=1`` in its README's Magman command)"""
    epsilon_floor: float = 0.0
    """probability of a uniform random action on top of the parameter noise in training
    (the authors' code: 0.01, ``training_run.py`` ``get_action_space_exploration``)"""
    keras_hidden_biases: bool = False
    """draw the hidden layers' biases as their kernels: Keras's
    ``VarianceScaling(scale=1/3, mode="fan_in", distribution="uniform")``
    (``networks.py`` 112–118 and 270); standalone Keras's ``_compute_fans`` gives
    a 1-D shape of size w the fan-in sqrt(w), so the bound is sqrt(3 · (1/3) / sqrt(w))
    = w^(-1/4), 0.354 for 64 units (False: biases 0)"""
    distance_batches: int = 1
    """the eq. 2 distance is the mean over this many fresh batches of ``distance_batch``
    replay observations (the authors' code: 4 of 128, ``ddpg_policy.py`` 418–428)"""

    def __post_init__(self):
        super().__post_init__()
        if self.distance_batches < 1:
            raise ValueError(f"distance_batches must be at least 1, got {self.distance_batches}")
        if self.td_target not in TD_TARGETS:
            raise ValueError(f"td_target must be one of {TD_TARGETS}, got {self.td_target!r}")
        if self.train_every < 1 or self.update_after_episodes < 0:
            raise ValueError(f"train_every must be at least 1 and update_after_episodes "
                             f"non-negative, got {self.train_every}, {self.update_after_episodes}")
        if not 0 <= self.epsilon_floor < 1:
            raise ValueError(f"epsilon_floor must lie in [0, 1), got {self.epsilon_floor}")


def broadcast_td_targets(rewards, terminated, gamma, q_next) -> np.ndarray:
    """Row 1: the target as the authors' code computes it, (B, B) with
    y[i, j] = r_j + γ(1 − T_j) Q⁻_i — row i holds every sample's reward."""
    return rewards[None, :] + (1 - terminated[None, :]) * gamma * q_next[:, None]


def broadcast_critic_loss(q: np.ndarray, y: np.ndarray):
    """Row 1: Huber(Q_i − y[i, j]) averaged over all B² pairs; ``(loss, dq)`` with dq (B,)
    the sum over j."""
    loss, dpred = huber(np.broadcast_to(q[:, None], y.shape), y)
    return loss, dpred.sum(axis=1)


class ReleasedCodeDDPG(DDPG):
    """DDPG with the released code's target, reward scaling, schedule and ε floor."""

    def __init__(self, env, cfg: ReleasedCodeDDPGConfig, rng):
        super().__init__(env, cfg, rng)
        self.reward_scale = None if cfg.normalize_reward else 1.0   # fixed at the first update
        if cfg.keras_hidden_biases:                                  # row 14
            for net, params, target in ((self.actor_net, self.actor, self.actor_target),
                                        (self.critic_net, self.critic, self.critic_target)):
                for i, width in enumerate(net.sizes[1:-1]):
                    bound = width ** -0.25          # sqrt(3 · (1/3) / sqrt(width))
                    params.views[f"b{i}"][...] = rng.uniform(-bound, bound, width)
                target.vector[...] = params.vector

    def update(self) -> tuple:
        """:meth:`DDPG.update <mini_drlcma.ddpg.DDPG.update>` with the released code's
        target: rewards scaled (row 3) and, with ``td_target="broadcast"``, the (B, B)
        target and its loss over B² pairs (row 1). The rest is the paper's step."""
        cfg, actor_net, critic_net = self.cfg, self.actor_net, self.critic_net
        b = self.buffer.sample(cfg.batch_size, self.rng)
        next_a = actor_net.predict(self.actor_target.views, b.next_obs)
        q_next = critic_net.predict(self.critic_target.views, np.hstack([b.next_obs, next_a]))
        if self.reward_scale is None:   # row 3: the largest |r| so far, once
            self.reward_scale = float(np.abs(self.buffer.rewards[:len(self.buffer)]).max()) or 1.0
        form = broadcast_td_targets if cfg.td_target == "broadcast" else td_targets   # row 1
        y = form(b.rewards / self.reward_scale, b.terminated, cfg.gamma, q_next[:, 0])
        q, cache = critic_net.forward(self.critic.views, np.hstack([b.obs, b.actions]))
        loss_q, dq = broadcast_critic_loss(q[:, 0], y) if y.ndim == 2 else huber(q[:, 0], y)
        _check_finite("critic", loss_q, self.history.updates + 1)
        grads, _ = critic_net.backward(self.critic.views, cache, dq[:, None])
        weights = self.critic.vector * self.critic.weight_mask
        loss_l2 = cfg.critic_l2 * float(np.dot(weights, weights))
        grad = self.critic.flat(grads) + (2 * cfg.critic_l2) * weights
        self.critic_opt.step(self.critic.vector, clip_flat_by_norm(grad, self.critic, cfg.clip_norm))
        loss_pi, grads = actor_gradient(actor_net, critic_net, self.actor.views,
                                        self.critic.views, b.obs)
        _check_finite("actor", loss_pi, self.history.updates + 1)
        self.actor_opt.step(self.actor.vector,
                            clip_flat_by_norm(self.actor.flat(grads), self.actor, cfg.clip_norm))
        soft_update(self.actor_target, self.actor, cfg.tau)
        soft_update(self.critic_target, self.critic, cfg.tau)
        self.history.updates += 1
        return loss_q + loss_l2, loss_pi

    def explore(self, actor_params, obs) -> np.ndarray:
        """The training action: uniform in warm-up, 1 % uniform after it (row 6), else the
        actor ``actor_params``'s."""
        cfg = self.cfg
        if self.history.steps < cfg.warmup_steps or (
                cfg.epsilon_floor > 0 and self.rng.random() < cfg.epsilon_floor):
            return self.rng.uniform(-1.0, 1.0, self.n_act)
        return self.actor_net.predict(actor_params, np.asarray(obs, cfg.dtype))

    def noise_distance(self) -> float:
        """Row 15: eq. 2's d, the mean over ``distance_batches`` fresh replay batches of one
        fresh perturbation's RMS action change (1 batch: the paper's)."""
        cfg = self.cfg
        if cfg.distance_batches == 1:
            obs = self.buffer.sample(cfg.distance_batch, self.rng).obs
            fresh = perturb(self.actor.views, self.adaptive_sigma.sigma, self.rng)
            return ddpg_distance(self.actor_net.predict(self.actor.views, obs),
                                 self.actor_net.predict(fresh, obs))
        fresh = perturb(self.actor.views, self.adaptive_sigma.sigma, self.rng)
        distances = []
        for _ in range(cfg.distance_batches):                           # fresh observations
            obs = self.buffer.sample(cfg.distance_batch, self.rng).obs
            distances.append(ddpg_distance(self.actor_net.predict(self.actor.views, obs),
                                           self.actor_net.predict(fresh, obs)))
        return float(np.mean(distances))

    def run_episode(self, seed=None):
        """:meth:`DDPG.run_episode <mini_drlcma.ddpg.DDPG.run_episode>` with the released
        code's ε floor (row 6, :meth:`explore`), update schedule (rows 4 and 5) and
        distance (row 15, :meth:`noise_distance`)."""
        cfg, history, sigma = self.cfg, self.history, self.adaptive_sigma
        counts = history.steps >= cfg.warmup_steps
        noisy = perturb(self.actor.views, sigma.sigma, self.rng)
        obs, _ = self.env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            if self.out_of_steps():
                return None
            a = self.explore(noisy, obs)                                       # row 6
            next_obs, r, terminated, truncated, _ = self.env.step(scale_action(a, *self.action_scale))
            self.buffer.add(obs, a, r, next_obs, terminated)
            history.steps += 1
            total += float(r)
            if (history.steps > cfg.warmup_steps and len(self.buffer) >= cfg.batch_size
                    and len(history.returns) >= cfg.update_after_episodes
                    and history.steps % cfg.train_every == 0):                 # rows 4 and 5
                self.update()
            obs, done = next_obs, terminated or truncated
        history.returns.append(total)
        history.sigmas.append(sigma.sigma if counts else 0.0)
        if counts:
            history.keep_if_best(total, lambda: self.policy(noisy))
        d = self.noise_distance()                                              # row 15
        history.distances.append(d)
        if counts:
            sigma.update(d)
        return total


def calibrate_on_fresh_batches(policy, buffer, delta, rng, sigma, batches, batch_size,
                               max_steps, alpha=1.01, window=10, min_moves=4) -> tuple:
    """Row 15: the eq. 2 loop of :func:`~mini_drlcma.param_noise.calibrate_sigma` as the
    authors' ``adjust_sigma_to_match_epsilon`` runs it (``ddpg_policy.py`` 411–432): each
    iteration one perturbation of the head, its distance averaged over ``batches`` fresh
    replay batches of ``batch_size``; σ ← α σ if that mean is below δ, else σ / α; until
    the last ``window`` moves hold ``min_moves`` of each, or ``max_steps``. Returns
    (σ, the last perturbed head) (row 8: CMA-ES may start there)."""
    moves = []
    for _ in range(max_steps):
        noisy = perturb(policy.head_params, sigma, rng)
        distances = []
        for _ in range(batches):
            obs = np.asarray(buffer.sample(batch_size, rng).obs, dtype=policy.dtype)
            distances.append(head_distance(policy, policy.features(obs), noisy, policy.discrete))
        grow = float(np.mean(distances)) < delta
        sigma = sigma * alpha if grow else sigma / alpha
        moves.append(grow)
        recent = moves[-window:]
        if len(recent) == window and sum(recent) >= min_moves and window - sum(recent) >= min_moves:
            break
    return sigma, noisy


def calibrate_keeping_last(policy, observations, delta, rng, sigma, alpha=1.01, max_steps=3000,
                           window=10, min_moves=4) -> tuple:
    """:func:`~mini_drlcma.param_noise.calibrate_sigma` on a fixed set of ``observations``,
    returning (σ, the loop's last perturbed head θ_a + σ_prev ξ) (row 8: the authors'
    CMA-ES starts there)."""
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
    return adaptive.sigma, noisy


def top_up(agent: DDPG, actor_params: dict, size: int, seed_rng) -> int:
    """Row 8: play ``actor_params`` (with the ε floor, no perturbation, no updates) until
    the buffer holds ``size`` transitions (or is full), stopping mid-episode if need be.

    The authors' code does this before calibrating CMA-ES's σ₀, with θ*
    (``training_run.py`` ``start_cmaes``). Returns the number of episodes begun.
    """
    target, episodes = min(size, agent.cfg.buffer_size), 0
    while len(agent.buffer) < target:
        obs, _ = agent.env.reset(seed=episode_seed(seed_rng))
        episodes, done = episodes + 1, False
        while not done and len(agent.buffer) < target:
            a = agent.explore(actor_params, obs)
            env_action = scale_action(a, *agent.action_scale)
            next_obs, r, terminated, truncated, _ = agent.env.step(env_action)
            agent.buffer.add(obs, a, r, next_obs, terminated)
            obs, done = next_obs, terminated or truncated
    return episodes


@dataclass(frozen=True)
class ReleasedCodeConfig(AdditionsConfig):
    """A run with the released code's behaviours as options (defaults: the paper's)."""
    variant = "released-code"
    ddpg: ReleasedCodeDDPGConfig = ReleasedCodeDDPGConfig()
    """settings of the DDPG phase (its episodes field is ignored)"""
    cmaes_x0: str = "theta*"
    """CMA-ES's initial mean: "theta*" (θ*, as the paper says) or "perturbation": the
    last perturbation θ* + σξ of the σ₀ calibration loop, as the authors' code does
    (``ddpg_policy.py`` 320–330, 411–432)"""
    calibration_sigma: float = 0.01
    """σ where the σ₀ calibration loop starts (the authors' code: 0.1, ``training_run.py``
    ``start_cmaes``)"""
    buffer_topup: int = 0
    """before calibrating σ₀, play θ* (with the DRL phase's ε floor, no updates) until the
    buffer holds this many transitions (the authors' code: 10,000, ``training_run.py``
    ``start_cmaes``). These episodes are not counted in the budget or in episodes.csv"""
    cmaes_alone_start: str = "initial"
    """CMA-ES alone (switch_episode 0) starts from "initial": the initial actor with σ₀
    calibrated to ``exploration``; or "zero": x0 = 0 and σ₀ = ``exploration``, no
    calibration, as the authors' ``cma_es_start_from="zero"`` (``ddpg_policy.py`` 323–324)"""
    switch_at_episode_start: bool = False
    """the switch happens at the *start* of episode ``switch_episode``: one DRL episode
    fewer, and ``episodes + 1`` in all (the authors' ``cma_es_start_time=50`` and their
    loop ``while time_unit <= duration``, ``training_run.py`` main loop)"""
    calibration_batches: int = 0
    """σ₀'s loop measures each perturbation on this many fresh replay batches of 128,
    averaged, for up to ``calibration_steps`` iterations (the authors' code: 4 and 20,000,
    ``ddpg_policy.py`` 411–432); 0: the paper path's fixed set of ``calibration_obs``"""
    calibration_steps: int = 20_000
    """the largest number of iterations of that loop"""

    def __post_init__(self):
        super().__post_init__()
        if self.algo != "ddpg":
            raise ValueError(f"the released-code variant is DDPG's (on Magman), got algo "
                             f"{self.algo!r}")
        if self.cmaes_x0 not in CMAES_X0:
            raise ValueError(f"cmaes_x0 must be one of {CMAES_X0}, got {self.cmaes_x0!r}")
        if self.cmaes_alone_start not in CMAES_ALONE_STARTS:
            raise ValueError(f"cmaes_alone_start must be one of {CMAES_ALONE_STARTS}, "
                             f"got {self.cmaes_alone_start!r}")
        if self.calibration_batches < 0 or self.calibration_steps < 1:
            raise ValueError(f"calibration_batches must be >= 0 and calibration_steps >= 1, "
                             f"got {self.calibration_batches}, {self.calibration_steps}")
        if not self.calibration_sigma > 0 or self.buffer_topup < 0:
            raise ValueError(f"calibration_sigma must be positive and buffer_topup >= 0, got "
                             f"{self.calibration_sigma}, {self.buffer_topup}")


class ReleasedCodeTrial(AdditionsTrial):
    """A trial with the released code's switch: rows 8 and 10."""

    def make_agent(self):
        return ReleasedCodeDDPG(self.env, self.cfg.ddpg, self.rng)

    def drl_length(self) -> int:
        return max(0, super().drl_length() - self.cfg.switch_at_episode_start)   # row 13

    def episode_budget(self) -> int:
        return super().episode_budget() + (1 if self.cfg.switch_at_episode_start else 0)  # row 13

    def freeze_encoder(self, policy, agent):
        if self.cfg.buffer_topup:   # row 8: top the buffer up with θ* first
            top_up(agent, policy.head_params, self.cfg.buffer_topup, self.episode_seeds)
        return super().freeze_encoder(policy, agent)

    def initial_distribution(self, agent) -> tuple:
        cfg = self.cfg
        x0 = self.policy.head_vector()
        if len(self.result.returns) == 0 and cfg.cmaes_alone_start == "zero":   # row 10
            return np.zeros_like(x0, dtype=np.float64), cfg.exploration
        if cfg.calibration_batches and len(agent.buffer) > 0:                  # row 15
            sigma, last = calibrate_on_fresh_batches(
                self.policy, agent.buffer, cfg.exploration, self.rng, cfg.calibration_sigma,
                cfg.calibration_batches, 128, cfg.calibration_steps)
        else:
            sigma, last = calibrate_keeping_last(self.policy, self.calibration_observations(agent),
                                                 cfg.exploration, self.rng, cfg.calibration_sigma)
        if cfg.cmaes_x0 == "perturbation":                                      # row 8
            x0 = flatten(last)
        return x0, cfg.sigma0 or sigma


def with_released_options(cfg, ddpg: dict | None = None, **fields) -> ReleasedCodeConfig:
    """``cfg`` as a :class:`ReleasedCodeConfig` with some options set: ``fields`` of the
    run, ``ddpg`` of its DDPG phase; every other setting stays as in ``cfg`` (for the
    paper's configuration: every behaviour the paper's). For ablations, such as the
    paper's DDPG with the broadcast TD target alone."""
    agent = {f.name: getattr(cfg.ddpg, f.name) for f in dataclasses.fields(cfg.ddpg)}
    run = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
    run.update(fields, ddpg=ReleasedCodeDDPGConfig(**{**agent, **(ddpg or {})}))
    return ReleasedCodeConfig(**run)


# The authors' released code on Magman, every behaviour above at once:
RELEASED_CODE = ReleasedCodeConfig(
    ddpg=ReleasedCodeDDPGConfig(td_target="broadcast",     # row 1
                                critic_l2=0.0,             # row 2
                                normalize_reward=True,     # row 3
                                train_every=4,             # row 4
                                warmup_steps=0,            # row 5: no random warm-up ...
                                update_after_episodes=1,   # ... updates from the second episode
                                epsilon_floor=0.01,        # row 6
                                sigma_init=0.2,            # row 7
                                keras_hidden_biases=True,  # row 14
                                distance_batches=4),       # row 15: 4 fresh batches of 128
    buffer_topup=10_000,                                   # row 8: top the buffer up ...
    calibration_sigma=0.1,                                 # ... start the σ₀ loop at 0.1 ...
    cmaes_x0="perturbation",                               # ... and CMA-ES at its last perturbation
    cmaes_alone_start="zero",                              # row 10
    env_kwargs=(("max_seconds", 2.02), ("max_episode_steps", 101)),  # row 11
    switch_at_episode_start=True,                          # row 13: 49 DRL episodes, 2001 in all
    calibration_batches=4, calibration_steps=20_000)       # row 15: σ₀'s loop on fresh batches
