"""The pixel variant of the method ([dB20] sec. 5, Atari; here MinAtar [YT19]).

Everything the paper's image experiments add to the vector-observation
method, each as a subclass that overrides steps of the paper's classes:

- :class:`PixelDQN` (a :class:`~mini_drlcma.dqn.DQN`): the encoder is a
  convolution (:mod:`mini_drlcma.variants.conv`) for image observations (H, W, C),
  bool frames stay bool in the replay buffer, the optimiser may be centered
  :class:`RMSprop`, and the ε-greedy probability may fall linearly after the
  warm-up (MinAtar's schedule).
- :class:`PlainDQN`: plain DQN [M15] as MinAtar's own code runs it (ε-greedy
  on argmax Q, max Q⁻ target, no parameter noise): the control that tells
  the policy head's cost apart. Not part of the method.
- :class:`PixelTrial` (a :class:`~mini_drlcma.finetune.Trial`): at the switch,
  θ*'s head is distilled into one with a hidden layer
  (:mod:`mini_drlcma.variants.distill`), which joins the frozen encoder; CMA-ES tunes
  the new head's last layer.
- :data:`MINATAR` (MinAtar's DQN settings) and :data:`MINATAR_BREAKOUT` (the
  experiment's configuration, ``--preset minatar``).

Differences from the paper
--------------------------
1. MinAtar Breakout (10×10×4 binary frames) instead of Atari; MinAtar's DQN
   settings and Q network; 0.5M frames instead of 50M.
2. During DQN, MinAtar's ε-greedy schedule (1 → 0.1) acts on top of the
   parameter noise.
3. The distilled head's hidden layer has 128 units (the paper's: 512, its
   Atari Q head's width).
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from .additions import AdditionsConfig, AdditionsTrial
from .conv import ConvNet
from .distill import distill_head
from ..dqn import DQN, DQNConfig, td_target
from ..learner import History, check_box
from ..losses import huber, l2_penalty, softmax_cross_entropy
from ..mlp import MLP, ParamVector
from ..optim import Adam
from ..param_noise import AdaptiveSigma
from ..replay import ReplayBuffer

OPTIMIZERS = ("adam", "rmsprop")


@dataclass(frozen=True)
class PixelDQNConfig(DQNConfig):
    """DQN on images: the paper's DQN fields, and the convolution, optimiser and ε
    schedule of MinAtar's DQN (:data:`MINATAR`). The encoder is the convolution,
    then ``hidden`` dense ReLU layers (may be empty)."""
    conv_channels: int = 16
    """number of filters F of the convolution"""
    conv_kernel: int = 3
    """kernel size k of the convolution"""
    optimizer: str = "adam"
    """"adam" (the paper's) or "rmsprop" (centered, as MinAtar's DQN)"""
    rmsprop_alpha: float = 0.95
    """RMSprop decay α of the squared and plain gradient averages"""
    rmsprop_eps: float = 0.01
    """RMSprop ε, added after the square root"""
    epsilon_start: float = 1.0
    """random-action probability at the end of warm-up, when ``epsilon_decay_steps`` > 0"""
    epsilon_decay_steps: int = 0
    """env steps after warm-up over which that probability falls linearly from
    ``epsilon_start`` to ``epsilon_floor`` (0: ``epsilon_floor`` throughout)"""

    def __post_init__(self):
        super().__post_init__()
        for name in ("rmsprop_eps", "conv_channels", "conv_kernel"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)}")
        if self.optimizer not in OPTIMIZERS:
            raise ValueError(f"optimizer must be one of {OPTIMIZERS}, got {self.optimizer!r}")
        if not 0 <= self.rmsprop_alpha < 1:
            raise ValueError(f"rmsprop_alpha must lie in [0, 1), got {self.rmsprop_alpha}")
        if not 0 <= self.epsilon_start <= 1 or self.epsilon_decay_steps < 0:
            raise ValueError(f"epsilon_start must lie in [0, 1] and epsilon_decay_steps be "
                             f">= 0, got {self.epsilon_start} and {self.epsilon_decay_steps}")


# MinAtar's DQN (Young & Tian 2019; kenjyoung/MinAtar examples/dqn.py): replay 100k,
# batch 32, one update per frame from frame 5000, target copy every 1000 updates,
# ε 1 → 0.1 over 100k frames, centered RMSprop (lr 2.5e-4, α 0.95, ε 0.01), γ 0.99,
# no L2; the Q network is MinAtar's: one 3×3 convolution of 16 filters, dense 128
# (ReLU), linear; the policy head is linear on the convolution's output, as the
# paper's Atari policy head (sec. 5, after [P18]).
# 0.5M frames by default (the MinAtar paper trains 5M).
MINATAR = PixelDQNConfig(episodes=10**7, max_steps=500_000, hidden=(), q_hidden=(128,),
                         conv_channels=16, conv_kernel=3, batch_size=32, buffer_size=100_000,
                         gamma=0.99, optimizer="rmsprop", lr=2.5e-4, rmsprop_alpha=0.95,
                         rmsprop_eps=0.01, l2=0.0, train_every=1, target_every=1000,
                         warmup_steps=5000, epsilon_start=1.0, epsilon_floor=0.1,
                         epsilon_decay_steps=100_000)


class PixelDQN(DQN):
    """DQN with a convolutional encoder for images (H, W, C). It overrides two steps of
    :class:`~mini_drlcma.dqn.DQN` whole: building the networks (:meth:`__init__`) and
    the probability of a random action (:meth:`random_action_probability`: MinAtar's
    falling ε-greedy for the paper's fixed ``epsilon_floor``)."""

    def __init__(self, env, cfg: PixelDQNConfig, rng: np.random.Generator):
        """:class:`~mini_drlcma.dqn.DQN`'s networks, with three differences: the encoder g
        is a :class:`ConvNet` for images (a Box of shape (H, W, C); else the MLP), the
        optimiser is centered :class:`RMSprop` with ``optimizer="rmsprop"``, and bool
        frames stay bool in the replay buffer (a quarter of float32's memory)."""
        if not isinstance(env.action_space, gym.spaces.Discrete):
            raise TypeError(f"DQN needs a Discrete action space, got {env.action_space}")
        self.env, self.cfg, self.rng = env, cfg, rng
        space, self.n_act = env.observation_space, int(env.action_space.n)
        if isinstance(space, gym.spaces.Box) and len(space.shape) == 3:     # differs: conv
            self.encoder = ConvNet(space.shape, cfg.conv_channels, cfg.conv_kernel, cfg.hidden)
        else:
            check_box(space, "observation space")
            self.encoder = MLP([space.shape[0], *cfg.hidden], "tanh", True, "tanh")
        n_feat = self.encoder.out_size
        self.q_head = MLP([n_feat, *cfg.q_hidden, self.n_act], "relu", layer_norm=False,
                          out_activation="identity")
        self.pi_head = MLP([n_feat, self.n_act], out_activation="identity")
        self.params = {part: ParamVector(net.init(rng), cfg.dtype) for part, net in
                       (("enc", self.encoder), ("q", self.q_head), ("pi", self.pi_head))}
        self.target = {part: p.copy() for part, p in self.params.items()}
        self.opts = {part: RMSprop(p.vector, cfg.lr, cfg.rmsprop_alpha, cfg.rmsprop_eps)  # differs
                     if cfg.optimizer == "rmsprop" else Adam(p.vector, cfg.lr, eps=cfg.adam_eps)
                     for part, p in self.params.items()}
        self.buffer = ReplayBuffer(cfg.buffer_size, space.shape, (), discrete=True,
                                   dtype=cfg.dtype)
        if space.dtype == bool:                                             # differs: bool frames
            self.buffer.obs = np.zeros(self.buffer.obs.shape, bool)
            self.buffer.next_obs = np.zeros(self.buffer.next_obs.shape, bool)
        self.adaptive_sigma = AdaptiveSigma(cfg.sigma_init, cfg.epsilon, cfg.noise_alpha)
        self.history = History()

    def random_action_probability(self) -> float:
        """ε falls linearly from ``epsilon_start`` to ``epsilon_floor`` over
        ``epsilon_decay_steps`` env steps after the warm-up."""
        cfg = self.cfg
        if cfg.epsilon_decay_steps == 0:
            return cfg.epsilon_floor
        left = max(0.0, 1.0 - (self.history.steps - cfg.warmup_steps) / cfg.epsilon_decay_steps)
        return cfg.epsilon_floor + (cfg.epsilon_start - cfg.epsilon_floor) * left


class PlainDQN(PixelDQN):
    """Plain DQN [M15], the control: acts ε-greedily on argmax Q without parameter noise
    and bootstraps on max Q⁻. The policy head is still trained; no θ* is kept, σ never
    moves. It overrides both steps of :class:`~mini_drlcma.dqn.DQN` whole."""

    def gradients(self, b):
        """:meth:`DQN.gradients <mini_drlcma.dqn.DQN.gradients>` with the bootstrap action
        argmax Q⁻(s̄') (so the target is max Q⁻) instead of argmax π⁻(s̄')."""
        cfg = self.cfg
        p = {part: v.views for part, v in self.params.items()}
        t = {part: v.views for part, v in self.target.items()}
        feat_next = self.encoder.forward(t["enc"], b.next_obs)[0]
        q_next = self.q_head.forward(t["q"], feat_next)[0]
        y = td_target(b.rewards, b.terminated, cfg.gamma, q_next, q_next)   # differs: max Q⁻
        feat, enc_cache = self.encoder.forward(p["enc"], b.obs)
        q, q_cache = self.q_head.forward(p["q"], feat)
        rows = np.arange(len(y))
        td_loss, dq_taken = huber(q[rows, b.actions], y)
        dq = np.zeros_like(q)
        dq[rows, b.actions] = dq_taken
        q_grads, dfeat = self.q_head.backward(p["q"], q_cache, dq)
        enc_grads, _ = self.encoder.backward(p["enc"], enc_cache, dfeat)
        logits, pi_cache = self.pi_head.forward(p["pi"], feat)
        ce_loss, dlogits = softmax_cross_entropy(logits, np.argmax(q, axis=1))
        pi_grads, _ = self.pi_head.backward(p["pi"], pi_cache, dlogits)
        for part, grads in (("q", q_grads), ("pi", pi_grads)) if cfg.l2 else ():
            _, l2_grads = l2_penalty(p[part], cfg.l2)
            for k, g in l2_grads.items():
                grads[k] += g
        return td_loss, ce_loss, {"enc": enc_grads, "q": q_grads, "pi": pi_grads}

    def run_episode(self, seed=None):
        """:meth:`PixelDQN.run_episode` acting ε-greedily on argmax Q: no perturbation, no
        distance (recorded as 0), no θ*, no eq. 2."""
        cfg, history = self.cfg, self.history
        enc, q_params = self.params["enc"].views, self.params["q"].views
        obs, _ = self.env.reset(seed=seed)
        total, done = 0.0, False
        while not done:
            if self.out_of_steps():
                return None
            feat = self.encoder.predict(enc, np.asarray(obs, cfg.dtype))
            greedy = int(np.argmax(self.q_head.predict(q_params, feat)))   # differs: argmax Q
            if (history.steps < cfg.warmup_steps
                    or self.rng.random() < self.random_action_probability()):
                a = int(self.rng.integers(self.n_act))
            else:
                a = greedy
            next_obs, r, terminated, truncated, _ = self.env.step(a)
            self.buffer.add(obs, a, r, next_obs, terminated)
            history.steps += 1
            total += float(r)
            if history.steps > cfg.warmup_steps and history.steps % cfg.train_every == 0:
                self.update()
            if history.steps % cfg.target_every == 0:
                self.copy_targets()
            obs, done = next_obs, terminated or truncated
        history.returns.append(total)
        history.sigmas.append(0.0)
        history.distances.append(0.0)
        return total


@dataclass(frozen=True)
class PixelConfig(AdditionsConfig):
    """The pixel experiment: the pixel DQN, and a distilled head at the switch."""
    variant = "pixels"
    dqn: PixelDQNConfig = PixelDQNConfig()
    """settings of the DQN phase (its episodes field is ignored)"""
    distill_hidden: int | None = None
    """at the switch, train a new policy head with one hidden layer of this width by KL
    divergence to the original head ([dB20] sec. 5, Atari) and let CMA-ES tune its last
    layer only (None: CMA-ES tunes the original head)"""
    distill_steps: int = 5000
    """Adam steps (batches of 256 replay observations) of the distillation"""
    distill_lr: float = 1e-3
    """Adam learning rate of the distillation"""
    distill_obs: int = 20_000
    """replay observations sampled for the distillation (10 % of them held out)"""

    def __post_init__(self):
        super().__post_init__()
        if self.distill_hidden is not None and (self.distill_hidden < 1 or self.algo != "dqn"):
            raise ValueError(f"distill_hidden must be None, or >= 1 with algo 'dqn', "
                             f"got {self.distill_hidden} with {self.algo!r}")
        if self.distill_steps < 1 or self.distill_obs < 10 or not self.distill_lr > 0:
            raise ValueError(f"distill_steps must be >= 1, distill_obs >= 10 and distill_lr "
                             f"positive, got {self.distill_steps}, {self.distill_obs}, "
                             f"{self.distill_lr}")


class PixelTrial(AdditionsTrial):
    """A trial with the pixel DQN and, with ``distill_hidden``, the distilled head."""

    def make_agent(self):
        return PixelDQN(self.env, self.cfg.dqn, self.rng)

    def freeze_encoder(self, policy, agent):
        """θ*'s head distilled into one with a hidden layer ([dB20] sec. 5); the hidden
        layer joins the frozen encoder, CMA-ES will tune the last layer."""
        cfg = self.cfg
        if cfg.distill_hidden is None:
            return super().freeze_encoder(policy, agent)
        buffer = agent.buffer
        idx = self.rng.choice(len(buffer), min(cfg.distill_obs, len(buffer)), replace=False)
        result = distill_head(policy, buffer.obs[idx], cfg.distill_hidden, cfg.distill_steps,
                              cfg.distill_lr, self.rng)
        self.result.distill_agreement = result.agreement
        self.log(f"trial {self.trial} | distilled head ({cfg.distill_hidden} hidden units): "
                 f"greedy action agrees with θ*'s head on {100 * result.agreement:.2f} % of "
                 f"held-out replay observations, KL {result.loss:.4g}")
        if cfg.test_stages:
            self.test_stage("distilled", result.policy)
        return result.policy


# The pixel experiment at classroom scale ([dB20] Table 2 on MinAtar Breakout): MinAtar's
# DQN for 0.5M frames (the DRL phase ends at its max_steps), then the distilled head (one
# hidden layer of 128, MinAtar's Q-network width), then CMA-ES on its last layer for 2000
# episodes, K = 1, ε₀ = 0.5 (Table 2); each stage tested on 100 episodes.
MINATAR_BREAKOUT = PixelConfig(
    env_id="MinAtar/Breakout-v1", algo="dqn", dqn=MINATAR, episodes=10**7,
    switch_episode=10**7, cmaes_episodes=2000, distill_hidden=128, exploration=0.5,
    test_stages=True)


class RMSprop:
    """Centered RMSprop (Graves, 2013) as PyTorch's ``RMSprop(centered=True)`` computes it,
    the optimiser of the MinAtar DQN; ``step`` updates the parameters in place.

    v ← α v + (1 − α) g²,  ḡ ← α ḡ + (1 − α) g,
    p ← p − lr · g / (sqrt(v − ḡ²) + ε)

    ε is added *after* the square root, as PyTorch does (DeepMind's RMSProp and
    the MinAtar paper's "minimum squared gradient" put it inside; with it inside,
    DQN did not learn MinAtar Freeway in the issue's scratch runs).

    Float32 moments that decay without new gradient (a dead ReLU unit's
    weights) would become denormal numbers, which make every later step
    several times slower; every ``FLUSH_EVERY`` steps, moments below
    ``TINY`` in magnitude are set to 0 (far below ε, so the steps do not change).

    Parameters
    ----------
    params : one flat vector (for its size and dtype)
    lr : float, learning rate
    alpha : decay α of both moving averages, in [0, 1)
    eps : added to the denominator
    """

    FLUSH_EVERY = 1000
    TINY = 1e-30

    def __init__(self, params, lr=2.5e-4, alpha=0.95, eps=0.01):
        if not lr > 0:
            raise ValueError(f"lr must be positive, got {lr}")
        if not 0 <= alpha < 1:
            raise ValueError(f"alpha must lie in [0, 1), got {alpha}")
        if not eps > 0:
            raise ValueError(f"eps must be positive, got {eps}")
        self.lr, self.alpha, self.eps = float(lr), float(alpha), float(eps)
        self.v, self.g_mean = np.zeros_like(params), np.zeros_like(params)
        self._buffer = np.empty_like(params)   # scratch space for one step
        self.t = 0

    def step(self, params: np.ndarray, grads: np.ndarray) -> None:
        """One update of the flat vector ``params`` (in place) with ``grads`` (same shape)."""
        if np.shape(grads) != params.shape:
            raise ValueError(f"grads has shape {np.shape(grads)}, params has {params.shape}")
        a, buf = self.alpha, self._buffer
        self.t += 1
        # each line one pass over the vector, in place: at 10⁵ parameters and more
        # the memory traffic, not the arithmetic, is what costs time
        np.multiply(grads, grads, out=buf)
        buf *= 1 - a
        self.v *= a
        self.v += buf                                  # v ← α v + (1 − α) g²
        np.multiply(grads, 1 - a, out=buf)
        self.g_mean *= a
        self.g_mean += buf                             # ḡ ← α ḡ + (1 − α) g
        if self.t % self.FLUSH_EVERY == 0:
            for moment in (self.v, self.g_mean):
                moment[np.abs(moment) < self.TINY] = 0
        np.multiply(self.g_mean, self.g_mean, out=buf)
        np.subtract(self.v, buf, out=buf)
        np.maximum(buf, 0, out=buf)                    # v − ḡ² ≥ 0, up to rounding
        np.sqrt(buf, out=buf)
        buf += self.eps                                # sqrt(v − ḡ²) + ε
        np.divide(grads, buf, out=buf)
        buf *= self.lr
        params -= buf                                  # p ← p − lr g / (sqrt(v − ḡ²) + ε)
