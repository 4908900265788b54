"""DQN [M15] with an explicit policy head [P18], explored with parameter noise ([dB20] secs. 4.2–4.3).

Order of this module, as the algorithm runs: config → networks → one update
→ one training episode → the training loop.

Networks: a shared encoder s̄ = g(o; θ_s) (an MLP, tanh + layer norm), a Q
head Q(s̄, ·; θ_Q) and a linear policy head π(s̄; θ_a) = softmax(logits).
Every ``train_every`` env steps, one update from a uniform minibatch:

    y = r + (1 − T) γ Q⁻(s̄', argmax π⁻(s̄'))        target [dB20 sec. 4.2]
    Q:      minimise Huber(Q(s̄, a) − y) + c‖θ_{Q,a}‖²  (L2 on the Q and policy heads' weights)
    policy: minimise cross-entropy(π(s̄), argmax_a Q(s̄, a)), with s̄ held
            fixed: its gradient stops at the encoder
    targets: θ⁻ ← θ every ``target_every`` env steps

Per episode: θ_ā ~ N(θ_a, σ² I) on the policy head [dB20 eq. 1]; after it, σ
follows [dB20 eq. 2] with d = the fraction of the episode's observations on
which argmax π̃ ≠ argmax π, and δ = ε ([dB20] sec. 4.3: "the fraction of
observations per episode for which π ≠ π̃"). π there is the head as it was
when θ_ā was drawn, so d measures the noise alone: the head learns during the
episode, and comparing π̃ with the live head would count every action that
learning changed as noise. Both heads read the same (live) encoder features.
θ* is the episode's perturbed head θ_ā with the encoder as it was at the
episode's end: the encoder learns while the episode runs, so no single
parameter set played all of it; "restore all network parameters θ to the
values θ* that resulted in the highest undiscounted return" (sec. 4.4) is
read as the parameters there were when that return was known, as the
authors' code saves them after the best episode (``training_run.py``, the
``last_episode_was_best`` branch of its main loop).

Differences from the paper
--------------------------
1. A small MLP encoder for vector observations instead of the Atari/CarRacing
   networks (the pixel DQN, with a convolution, is :mod:`mini_drlcma.variants.pixels`).
2. The first ``warmup_steps`` env steps (1000) use uniform random actions, and
   never count as θ*.
3. The L2 penalty c‖θ_{Q,a}‖² is applied to the weight matrices of the Q and
   policy heads (the paper's θ_{Q,a}); biases and layer-norm gains are not
   penalised.
4. On top of the parameter noise, a uniform random action with probability
   ``epsilon_floor`` = 0.01, as [P18] keep (the paper does not say whether it
   does).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from .learner import (AGENT_STREAM, EPISODE_SEED_STREAM, History, check_box, check_config,
                      drl_episodes, stream)
from .losses import huber, l2_penalty, softmax_cross_entropy
from .mlp import MLP, ParamVector
from .optim import Adam, clip_by_norm
from .param_noise import AdaptiveSigma, dqn_distance, perturb
from .policy import Policy
from .replay import ReplayBuffer


@dataclass(frozen=True)
class DQNConfig:
    """DQN hyper-parameters; defaults are the paper's ([dB20] supplement, for its long
    Atari/CarRacing budgets) where it gives them. They are not the paper's for the
    encoder ``hidden`` (difference 1), ``warmup_steps`` (difference 2) and
    ``epsilon_floor`` (difference 4), nor for ``sigma_init``, which it does not give."""
    episodes: int = 100
    """number of training episodes"""
    max_steps: int | None = None
    """stop after this many env steps (None: no limit)"""
    warmup_steps: int = 1000
    """first env steps with uniform random actions, before any update"""
    hidden: tuple = (64, 64)
    """encoder widths (tanh + layer norm); the last one is the size of s̄"""
    q_hidden: tuple = ()
    """hidden widths (ReLU) of the Q head; the paper's Atari Q head has one of 512 (sec. 5)"""
    batch_size: int = 32
    """minibatch size"""
    buffer_size: int = 1_000_000
    """replay capacity"""
    gamma: float = 0.99
    """discount γ"""
    lr: float = 1e-4
    """Adam learning rate"""
    adam_eps: float = 1e-4
    """Adam ε"""
    l2: float = 0.01
    """L2 coefficient c on the Q- and policy-head weights"""
    clip_norm: float = 10.0
    """per-tensor gradient norm limit"""
    train_every: int = 4
    """env steps between updates"""
    target_every: int = 10_000
    """env steps between hard target copies"""
    epsilon: float = 0.1
    """desired fraction of changed actions δ = ε of eq. 2"""
    epsilon_floor: float = 0.01
    """probability of a uniform random action on top of the parameter noise"""
    sigma_init: float = 0.05
    """initial parameter-noise scale σ (the paper does not give it)"""
    noise_alpha: float = 1.01
    """eq. 2 multiplier α"""
    dtype: str = "float32"
    """precision of networks, Adam state, replay buffer and policies (float32 or float64)"""

    def __post_init__(self):
        check_config(self, counts=("episodes", "batch_size", "buffer_size", "train_every",
                                   "target_every"),
                     positive=("lr", "clip_norm", "sigma_init"))
        if not 0 < self.epsilon < 1:
            raise ValueError(f"epsilon must lie in (0, 1), got {self.epsilon}")
        if not 0 <= self.epsilon_floor < 1:
            raise ValueError(f"epsilon_floor must lie in [0, 1), got {self.epsilon_floor}")


# Settings for CartPole-v1 (the defaults above are for the paper's long Atari/CarRacing
# budgets): used by tutorial 5, tutorial 7 --discrete and
# tests/benchmarks/bench_agents.py. Every seed reaches a training return of 500,
# and over 20 greedy episodes the final policy tests 500.0 on seeds 0, 1 and 2
# (θ*: 480.2, 496.9, 461.2; docs/results.md).
CARTPOLE = DQNConfig(episodes=10**6, max_steps=50_000, lr=1e-3, batch_size=64, train_every=1,
                     target_every=100, warmup_steps=1000, buffer_size=50_000, l2=1e-4,
                     gamma=0.99, epsilon_floor=0.0)


def td_target(rewards, terminated, gamma, q_next_target, logits_next_target):
    """y = r + (1 − T) γ Q⁻(s̄', argmax π⁻(s̄')); all arrays (B,) or (B, n_actions).

    Only a true terminal (T = 1) stops the bootstrap; a time-limit truncation
    is stored as T = 0.
    """
    chosen = np.argmax(logits_next_target, axis=1)                    # argmax π⁻(s̄')
    q_chosen = q_next_target[np.arange(len(chosen)), chosen]          # (B,)
    return rewards + (1.0 - terminated) * gamma * q_chosen


class DQN:
    """A DQN learner on one env; :meth:`run_episode` plays and learns one episode.

    Read :meth:`gradients` (the losses of one update) and :meth:`run_episode` (eqs. 1
    and 2) first. :mod:`mini_drlcma.variants.pixels` overrides steps whole: its
    ``PixelDQN`` the networks (:meth:`__init__`) and :meth:`random_action_probability`,
    its control ``PlainDQN`` these two.
    """

    def __init__(self, env, cfg: DQNConfig, rng: np.random.Generator):
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise TypeError(f"DQN needs a Discrete action space, got {env.action_space}")
        self.env, self.cfg, self.rng = env, cfg, rng
        space, self.n_act = env.observation_space, int(env.action_space.n)
        check_box(space, "observation space")
        self.encoder = MLP([space.shape[0], *cfg.hidden], "tanh", True, "tanh")    # g
        n_feat = self.encoder.out_size                                 # size of s̄
        self.q_head = MLP([n_feat, *cfg.q_hidden, self.n_act], "relu", layer_norm=False,
                          out_activation="identity")
        self.pi_head = MLP([n_feat, self.n_act], out_activation="identity")
        # one ParamVector per part: θ_s (encoder), θ_Q (Q head), θ_a (policy head);
        # ``.views`` is the dict the MLP reads, ``.vector`` what Adam steps
        self.params = {part: ParamVector(net.init(rng), cfg.dtype) for part, net in
                       (("enc", self.encoder), ("q", self.q_head), ("pi", self.pi_head))}
        self.target = {part: p.copy() for part, p in self.params.items()}
        self.opts = {part: Adam(p.vector, cfg.lr, eps=cfg.adam_eps)
                     for part, p in self.params.items()}
        self.buffer = ReplayBuffer(cfg.buffer_size, space.shape, (), discrete=True,
                                   dtype=cfg.dtype)
        self.adaptive_sigma = AdaptiveSigma(cfg.sigma_init, cfg.epsilon, cfg.noise_alpha)
        self.history = History()

    def policy(self, pi_params=None, enc_params=None) -> Policy:
        """The greedy policy argmax π(g(o)) with copies of the given (default: current) parameters."""
        enc = self.params["enc"].views if enc_params is None else enc_params
        pi = self.params["pi"].views if pi_params is None else pi_params
        return Policy(self.encoder, {k: v.copy() for k, v in enc.items()},
                      self.pi_head, {k: v.copy() for k, v in pi.items()})

    # --- one gradient update ----------------------------------------------

    def gradients(self, b):
        """Losses and gradients on a minibatch ``b``: ``(td_loss, ce_loss, grads)``.

        ``grads`` has one dict per part ("enc", "q", "pi"), L2 included.
        """
        cfg = self.cfg
        p = {part: v.views for part, v in self.params.items()}
        t = {part: v.views for part, v in self.target.items()}
        # target: y = r + (1 − T) γ Q⁻(s̄', argmax π⁻(s̄'))   [dB20 sec. 4.2]
        feat_next = self.encoder.forward(t["enc"], b.next_obs)[0]
        q_next = self.q_head.forward(t["q"], feat_next)[0]
        y = td_target(b.rewards, b.terminated, cfg.gamma, q_next,
                      self.pi_head.forward(t["pi"], feat_next)[0])
        # Q loss through the Q head into the encoder
        feat, enc_cache = self.encoder.forward(p["enc"], b.obs)
        q, q_cache = self.q_head.forward(p["q"], feat)                # (B, n_actions)
        rows = np.arange(len(y))
        td_loss, dq_taken = huber(q[rows, b.actions], y)
        dq = np.zeros_like(q)
        dq[rows, b.actions] = dq_taken
        q_grads, dfeat = self.q_head.backward(p["q"], q_cache, dq)
        enc_grads, _ = self.encoder.backward(p["enc"], enc_cache, dfeat)
        # policy head: cross-entropy towards argmax Q; s̄ is a constant here (stop
        # gradient): its dfeat is dropped, so nothing reaches the encoder
        logits, pi_cache = self.pi_head.forward(p["pi"], feat)
        ce_loss, dlogits = softmax_cross_entropy(logits, np.argmax(q, axis=1))
        pi_grads, _ = self.pi_head.backward(p["pi"], pi_cache, dlogits)
        for part, grads in (("q", q_grads), ("pi", pi_grads)) if cfg.l2 else ():
            _, l2_grads = l2_penalty(p[part], cfg.l2)
            for k, g in l2_grads.items():
                grads[k] += g
        return td_loss, ce_loss, {"enc": enc_grads, "q": q_grads, "pi": pi_grads}

    def update(self) -> tuple:
        """One optimiser step of every part on a fresh minibatch; returns (td loss, ce loss)."""
        b = self.buffer.sample(self.cfg.batch_size, self.rng)
        td_loss, ce_loss, grads = self.gradients(b)
        if not (np.isfinite(td_loss) and np.isfinite(ce_loss)):  # stop before it spreads
            raise FloatingPointError(f"non-finite loss at update {self.history.updates + 1}: "
                                     f"TD {td_loss}, cross-entropy {ce_loss}")
        for part, g in grads.items():
            params = self.params[part]
            self.opts[part].step(params.vector, params.flat(clip_by_norm(g, self.cfg.clip_norm)))
        self.history.updates += 1
        return td_loss, ce_loss

    def copy_targets(self) -> None:
        """θ⁻ ← θ, every part at once."""
        for part, params in self.params.items():
            self.target[part].vector[...] = params.vector

    # --- one episode ------------------------------------------------------------

    def out_of_steps(self) -> bool:
        """Whether ``max_steps`` env steps are taken (checked before every step: the DRL
        phase ends there, within an episode)."""
        return self.cfg.max_steps is not None and self.history.steps >= self.cfg.max_steps

    def random_action_probability(self) -> float:
        """The probability of a uniform random action on top of the parameter noise
        (``epsilon_floor``; the pixel DQN lets it fall from a start value)."""
        return self.cfg.epsilon_floor

    def run_episode(self, seed=None):
        """Play one training episode (learning as it goes), then keep θ* and adapt σ;
        returns its return, or None if cut short by ``max_steps``."""
        cfg, history = self.cfg, self.history
        enc = self.params["enc"].views
        counts = history.steps >= cfg.warmup_steps       # begun after warm-up: θ* and eq. 2
        # θ_a as the episode starts: Adam updates the live head in place as it learns
        pi = {k: v.copy() for k, v in self.params["pi"].views.items()}
        noisy = perturb(pi, self.adaptive_sigma.sigma, self.rng)       # eq. 1 on θ_a
        obs, _ = self.env.reset(seed=seed)
        total, done, logits, noisy_logits = 0.0, False, [], []
        while not done:
            if self.out_of_steps():
                return None
            feat = self.encoder.predict(enc, np.asarray(obs, cfg.dtype))
            noisy_logits.append(self.pi_head.predict(noisy, feat))     # π̃(o)
            logits.append(self.pi_head.predict(pi, feat))              # π(o), for eq. 2's d
            if (history.steps < cfg.warmup_steps
                    or self.rng.random() < self.random_action_probability()):
                a = int(self.rng.integers(self.n_act))                  # warm-up, ε floor
            else:
                a = int(np.argmax(noisy_logits[-1]))
            next_obs, r, terminated, truncated, _ = self.env.step(a)
            self.buffer.add(obs, a, r, next_obs, terminated)  # bootstrap on terminated only
            history.steps += 1
            total += float(r)
            if history.steps > cfg.warmup_steps and history.steps % cfg.train_every == 0:
                self.update()
            if history.steps % cfg.target_every == 0:
                self.copy_targets()
            obs, done = next_obs, terminated or truncated
        # d of eq. 2: the fraction of this episode's observations whose greedy action
        # the noise changed (π and π̃ differ by the noise only: both are the start's head)
        steps = len(logits)
        d = dqn_distance(np.reshape(logits, (steps, -1)), np.reshape(noisy_logits, (steps, -1)))
        history.returns.append(total)
        history.sigmas.append(self.adaptive_sigma.sigma if counts else 0.0)
        history.distances.append(d)
        if counts:
            history.keep_if_best(total, lambda: self.policy(noisy))    # θ*: θ_ā, encoder as at the end
            self.adaptive_sigma.update(d)                               # eq. 2, δ = ε
        return total


def train_dqn(env, cfg: DQNConfig = DQNConfig(), seed: int = 0):
    """Train DQN for ``cfg.episodes`` episodes (or ``cfg.max_steps`` steps): the DRL
    phase of a trial with this seed (the same seed streams, :func:`mini_drlcma.learner.stream`).

    Returns ``(policy, history)``: the greedy policy-head policy of the final
    networks and a :class:`~mini_drlcma.learner.History` (``best_policy`` is θ*).
    """
    agent = DQN(env, cfg, stream(seed, AGENT_STREAM))
    drl_episodes(agent, cfg.episodes, stream(seed, EPISODE_SEED_STREAM))
    return agent.policy(), agent.history
