"""State representation learning objectives on the encoder's s̄ ([dB20] sec. 5, after [dB18b]).

[dB20] sec. 5 adds "state representation losses" to the encoder's objective on
CarRacing to regularise s̄ against over-fitting; the paper leaves the details
out. Here are the six objectives of the authors' released code, each a small
head on s̄ = g(o) (and s̄' = g(o'), the online encoder on the next frame) with
its gradient written by hand, back through the encoder's own ``backward``:

==============  =============================================  ==================
objective        loss (means over the minibatch)                 gradient into g
==============  =============================================  ==================
``reward``       mean (f([s̄, onehot a]) − r)²                    via s̄
``forward``      mean over B·d of (f([s̄, onehot a]) − s̄')²      via s̄ and s̄'
``inverse``      cross-entropy(softmax f([s̄, s̄']), a)           via s̄ and s̄'
``slowness``     mean_b ‖s̄_b − s̄'_b‖₂                            via s̄ and s̄'
``diversity``    mean_b exp(−‖s̄_b − s̄_{b+1}‖₁), b < B − 1       via s̄
``autoencoder``  mean over B·H·W·C of (f(s̄) − (2o − 1))²         via s̄
==============  =============================================  ==================

f is a one-hidden-layer MLP per objective (:data:`HEAD_HIDDEN` units, ReLU);
slowness and diversity have no head. Where the authors' code defines each
(``drl_beyond_gradients/neural_networks/srl.py`` of
timdebruin/drl-gradient-free-finetuning, commit bca23d3):
reward 73–100 (head 93–94), forward 103–132 (124–126), inverse 135–166
(150–156), slowness 169–183, diversity 186–204, auto-encoding 207–241
(vector decoder 228–230, image target 225); the scale rule 42–53, the mean
257–258; the value function as one more objective 58–70.

The weights ([dB18b]'s semantics as that code has them): each objective has a
scale w. w = 0: off (not built). w > 0: the head is trained on w·loss and
the encoder receives w·∂loss/∂s̄. w < 0: the head is trained on |w|·loss and
the loss logged, but no gradient reaches the encoder (a probe of what s̄
holds). The value function's loss (DQN's: TD + policy cross-entropy) is one
more objective, weight ``srl_value`` (the authors' ``srl_vf`` = 1). The total
is the MEAN of the active objectives' scaled losses, the value function
counted among them:

    L = (w_v L_DQN + Σ_k |w_k| L_k) / n,   n = number of nonzero weights

so every part's gradient, DQN's included, carries that 1/n.

:class:`SRLDQN` is :class:`~mini_drlcma.variants.pixels.PixelDQN` with these
heads as parts of their own (``srl_reward`` …) and its :meth:`SRLDQN.gradients`
step written whole; :data:`MINATAR_BREAKOUT_SRL` is ``--preset minatar-srl``.

Differences from the paper
--------------------------
The paper names neither the objectives nor their weights; its experiment is
CarRacing, here MinAtar Breakout (the pixel variant's DQN). Against the
authors' code, which is the specification here:

1. ReLU hidden units in the heads, not ELU (mini_drlcma's MLP has tanh, ReLU
   and identity); widths as theirs (reward 32, forward and inverse 64, decoder 32).
2. Reward prediction fits each sample's own reward. Their ``reward`` input is
   (B,) and the prediction (B, 1); Keras's ``mean_squared_error`` then
   broadcasts to (B, B) (as row 1 of docs/released_code.md for the TD target),
   so each prediction is fitted to every reward of the batch.
3. Auto-encoding decodes the flattened frame with their *vector* decoder
   (dense 32, tanh output, lines 228–230) against 2o − 1 (their image target
   o/127.5 − 1 maps uint8 to [−1, 1]; MinAtar's frames are bool). Their
   image decoder (``networks.py`` ``RGBDecoder``, 52–91) needs the image size
   divisible by 4 (two stride-2 transposed convolutions); 10×10 is not.
4. With w < 0, forward dynamics stops the gradient through its target s̄' too
   (theirs stops only the head's input, 121–122: the target still trains g).
5. ``srl_value`` must be positive (theirs may be any scale).
6. The heads' parameters join no L2 penalty (theirs: none reaches the loss,
   docs/released_code.md row 2); DQN's own L2 term is scaled with DQN's loss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from .pixels import MINATAR_BREAKOUT, PixelConfig, PixelDQN, PixelDQNConfig, PixelTrial, RMSprop
from ..dqn import td_target
from ..losses import huber, l2_penalty, softmax_cross_entropy, squared_error
from ..mlp import MLP, ParamVector
from ..optim import Adam

OBJECTIVES = ("reward", "forward", "inverse", "slowness", "diversity", "autoencoder")
WEIGHTS = ("value", *OBJECTIVES)          # the names of ``--srl name=w,...``
# the hidden widths of the heads, as the released code's (srl.py 93, 124, 150, 229)
HEAD_HIDDEN = {"reward": 32, "forward": 64, "inverse": 64, "autoencoder": 32}


class Objective(NamedTuple):
    """One objective on a minibatch: its (unscaled) loss and gradients."""
    loss: float
    head: dict               # ∂loss/∂(head parameters), keyed like them ({} without a head)
    dfeat: np.ndarray        # ∂loss/∂s̄, (B, d)
    dfeat_next: np.ndarray   # ∂loss/∂s̄', (B, d) (zeros if s̄' does not enter)


def one_hot(actions: np.ndarray, n: int, dtype) -> np.ndarray:
    """Integer actions (B,) as rows of the identity, (B, n)."""
    return np.eye(n, dtype=dtype)[actions]


def mse(pred: np.ndarray, target: np.ndarray):
    """Mean of (pred − target)² over all elements (Keras's, no ½): ``(loss, dpred)``."""
    loss, dpred = squared_error(pred, target)
    return 2.0 * loss, 2.0 * dpred


def through_head(net: MLP, params: dict, x: np.ndarray, loss_of):
    """``loss_of(f(x))`` → ``(loss, head gradients, ∂loss/∂x)`` for the head f = ``net``."""
    y, cache = net.forward(params, x)
    loss, dy = loss_of(y)
    grads, dx = net.backward(params, cache, dy)
    return float(loss), grads, dx


# --- the six objectives: each (net, params, s̄ (B, d), s̄' (B, d), batch) → Objective -----

def reward_prediction(net, params, feat, feat_next, b) -> Objective:
    """r ≈ f([s̄, onehot a]) (srl.py 73–100)."""
    d = feat.shape[1]
    x = np.concatenate([feat, one_hot(b.actions, net.sizes[0] - d, feat.dtype)], axis=1)
    loss, grads, dx = through_head(net, params, x,
                                   lambda y: mse(y, b.rewards.astype(y.dtype)[:, None]))
    return Objective(loss, grads, dx[:, :d], np.zeros_like(feat_next))


def forward_dynamics(net, params, feat, feat_next, b) -> Objective:
    """s̄' ≈ f([s̄, onehot a]), the target s̄' trained too (srl.py 103–132)."""
    d = feat.shape[1]
    x = np.concatenate([feat, one_hot(b.actions, net.sizes[0] - d, feat.dtype)], axis=1)
    y, cache = net.forward(params, x)
    loss, dy = mse(y, feat_next)
    grads, dx = net.backward(params, cache, dy)
    return Objective(float(loss), grads, dx[:, :d], -dy)   # ∂/∂s̄' of (y − s̄')²: −∂/∂y


def inverse_dynamics(net, params, feat, feat_next, b) -> Objective:
    """a from softmax f([s̄, s̄']), cross-entropy (srl.py 135–166, discrete actions)."""
    d = feat.shape[1]
    loss, grads, dx = through_head(net, params, np.concatenate([feat, feat_next], axis=1),
                                   lambda logits: softmax_cross_entropy(logits, b.actions))
    return Objective(loss, grads, dx[:, :d], dx[:, d:])


def slowness(net, params, feat, feat_next, b) -> Objective:
    """mean_b ‖s̄_b − s̄'_b‖₂ (srl.py 169–183); a zero norm's gradient is taken as 0."""
    diff = feat - feat_next                                       # (B, d)
    norm = np.sqrt((diff * diff).sum(axis=1, keepdims=True))      # (B, 1)
    dfeat = np.divide(diff, norm * len(diff), out=np.zeros_like(diff), where=norm > 0)
    return Objective(float(norm.mean()), {}, dfeat, -dfeat)


def diversity(net, params, feat, feat_next, b) -> Objective:
    """mean over neighbours in the batch of exp(−‖s̄_b − s̄_{b+1}‖₁) (srl.py 186–204:
    ``tf.norm(x, 1)`` is the 1-norm)."""
    diff = feat[:-1] - feat[1:]                                   # (B − 1, d)
    close = np.exp(-np.abs(diff).sum(axis=1, keepdims=True))      # (B − 1, 1)
    dpair = -close * np.sign(diff) / len(diff)                    # ∂/∂s̄_b of each term
    dfeat = np.zeros_like(feat)
    dfeat[:-1] += dpair
    dfeat[1:] -= dpair
    return Objective(float(close.mean()), {}, dfeat, np.zeros_like(feat_next))


def auto_encoding(net, params, feat, feat_next, b) -> Objective:
    """The frame, as 2o − 1 in [−1, 1], ≈ f(s̄) (tanh output) (srl.py 207–241)."""
    target = 2.0 * b.obs.reshape(len(feat), -1).astype(feat.dtype) - 1.0   # (B, H·W·C)
    loss, grads, dx = through_head(net, params, feat, lambda y: mse(y, target))
    return Objective(loss, grads, dx, np.zeros_like(feat_next))


OBJECTIVE_STEPS = {"reward": reward_prediction, "forward": forward_dynamics,
                   "inverse": inverse_dynamics, "slowness": slowness, "diversity": diversity,
                   "autoencoder": auto_encoding}


def make_heads(weights: dict, n_feat: int, n_actions: int, obs_size: int) -> dict:
    """The MLP head f of every active objective that has one: {name: MLP}."""
    sizes = {"reward": (n_feat + n_actions, 1), "forward": (n_feat + n_actions, n_feat),
             "inverse": (2 * n_feat, n_actions), "autoencoder": (n_feat, obs_size)}
    return {name: MLP([n_in, HEAD_HIDDEN[name], n_out], "relu", layer_norm=False,
                      out_activation="tanh" if name == "autoencoder" else "identity")
            for name, (n_in, n_out) in sizes.items() if weights[name]}


def mean_scales(weights: dict) -> dict:
    """|w| / n per objective (0 when off): the factor of each scaled loss in the mean
    (srl.py 257–258; n counts the value function too)."""
    n = sum(1 for w in weights.values() if w)
    return {name: abs(w) / n for name, w in weights.items()}


class SRLGradients(NamedTuple):
    """What the SRL objectives add to one update."""
    losses: dict             # {name: unscaled loss} of every active objective (logged)
    heads: dict              # {name: gradients of its head's parameters, scaled}
    dfeat: np.ndarray        # Σ over w > 0 of (w / n) ∂loss/∂s̄, (B, d)
    dfeat_next: np.ndarray   # the same for s̄', (B, d)


def srl_gradients(weights, heads, params, feat, feat_next, b) -> SRLGradients:
    """Every active objective on minibatch ``b`` with s̄ = ``feat`` and s̄' = ``feat_next``
    (B, d): the heads' gradients scaled by |w|/n, and the encoder's share from w > 0 only.

    ``heads``: :func:`make_heads`; ``params``: {name: the head's parameter dict}."""
    scales = mean_scales(weights)
    losses, head_grads = {}, {}
    dfeat, dfeat_next = np.zeros_like(feat), np.zeros_like(feat_next)
    for name in OBJECTIVES:
        if not weights[name]:
            continue
        out = OBJECTIVE_STEPS[name](heads.get(name), params.get(name), feat, feat_next, b)
        losses[name] = out.loss
        if name in heads:
            head_grads[name] = {k: scales[name] * g for k, g in out.head.items()}
        if weights[name] > 0:               # w < 0: trained and logged, g untouched
            dfeat += scales[name] * out.dfeat
            dfeat_next += scales[name] * out.dfeat_next
    return SRLGradients(losses, head_grads, dfeat, dfeat_next)


# --- DQN with SRL -----------------------------------------------------------------

@dataclass(frozen=True)
class SRLDQNConfig(PixelDQNConfig):
    """The pixel DQN with SRL objectives; each weight w: 0 off, > 0 on, < 0 a probe
    (head trained, no gradient into the encoder); see the module docstring."""
    srl_value: float = 1.0
    """weight of DQN's own loss in the mean (the authors' ``srl_vf``)"""
    srl_reward: float = 0.0
    """reward prediction from [s̄, a]"""
    srl_forward: float = 0.0
    """forward dynamics: s̄' from [s̄, a]"""
    srl_inverse: float = 0.0
    """inverse dynamics: a from [s̄, s̄']"""
    srl_slowness: float = 0.0
    """slowness: ‖s̄ − s̄'‖₂"""
    srl_diversity: float = 0.0
    """diversity: exp(−‖s̄_b − s̄_{b+1}‖₁)"""
    srl_autoencoder: float = 0.0
    """auto-encoding of the frame from s̄"""

    def __post_init__(self):
        super().__post_init__()
        for name in WEIGHTS:
            if not math.isfinite(getattr(self, f"srl_{name}")):
                raise ValueError(f"srl_{name} must be finite, got {getattr(self, f'srl_{name}')}")
        if not self.srl_value > 0:
            raise ValueError(f"srl_value must be positive, got {self.srl_value}")

    @property
    def srl_weights(self) -> dict:
        """{name: w} of the value function and the six objectives."""
        return {name: getattr(self, f"srl_{name}") for name in WEIGHTS}


class SRLDQN(PixelDQN):
    """:class:`~mini_drlcma.variants.pixels.PixelDQN` whose encoder also learns the SRL
    objectives. It adds the heads (:meth:`__init__`) and overrides one step of
    :class:`~mini_drlcma.dqn.DQN` whole: the losses of an update (:meth:`gradients`).

    ``srl_losses`` logs each active objective's unscaled loss at every update."""

    def __init__(self, env, cfg: SRLDQNConfig, rng: np.random.Generator):
        super().__init__(env, cfg, rng)
        weights = cfg.srl_weights
        obs_size = int(np.prod(env.observation_space.shape))
        self.srl_heads = make_heads(weights, self.encoder.out_size, self.n_act, obs_size)
        for name, net in self.srl_heads.items():   # a part each: parameters, target, optimiser
            part = self.params[f"srl_{name}"] = ParamVector(net.init(rng), cfg.dtype)
            self.target[f"srl_{name}"] = part.copy()
            self.opts[f"srl_{name}"] = (RMSprop(part.vector, cfg.lr, cfg.rmsprop_alpha,
                                                cfg.rmsprop_eps) if cfg.optimizer == "rmsprop"
                                        else Adam(part.vector, cfg.lr, eps=cfg.adam_eps))
        self.srl_losses = {name: [] for name in OBJECTIVES if weights[name]}

    def gradients(self, b):
        """:meth:`DQN.gradients <mini_drlcma.dqn.DQN.gradients>` with the SRL objectives:
        s̄ and s̄' from one encoder pass over [o; o'], every part's gradient of the mean
        L = (w_v L_DQN + Σ |w_k| L_k) / n, and one encoder backward for both."""
        cfg, batch = self.cfg, len(b.actions)
        p = {part: v.views for part, v in self.params.items()}
        t = {part: v.views for part, v in self.target.items()}
        # target: y = r + (1 − T) γ Q⁻(s̄', argmax π⁻(s̄'))   [dB20 sec. 4.2]
        feat_next_t = self.encoder.forward(t["enc"], b.next_obs)[0]
        q_next = self.q_head.forward(t["q"], feat_next_t)[0]
        y = td_target(b.rewards, b.terminated, cfg.gamma, q_next,
                      self.pi_head.forward(t["pi"], feat_next_t)[0])
        both, enc_cache = self.encoder.forward(p["enc"], np.concatenate([b.obs, b.next_obs]))
        feat, feat_next = both[:batch], both[batch:]                    # s̄, s̄' (B, d) each
        q, q_cache = self.q_head.forward(p["q"], feat)
        rows = np.arange(batch)
        td_loss, dq_taken = huber(q[rows, b.actions], y)
        dq = np.zeros_like(q)
        dq[rows, b.actions] = dq_taken
        q_grads, dfeat_q = self.q_head.backward(p["q"], q_cache, dq)
        logits, pi_cache = self.pi_head.forward(p["pi"], feat)          # stop gradient at s̄
        ce_loss, dlogits = softmax_cross_entropy(logits, np.argmax(q, axis=1))
        pi_grads, _ = self.pi_head.backward(p["pi"], pi_cache, dlogits)
        for part, head_grads in (("q", q_grads), ("pi", pi_grads)) if cfg.l2 else ():
            for k, g in l2_penalty(p[part], cfg.l2)[1].items():
                head_grads[k] += g
        # the SRL objectives, and the mean over all active ones (srl.py 257–258)
        srl = srl_gradients(cfg.srl_weights, self.srl_heads,
                            {name: p[f"srl_{name}"] for name in self.srl_heads},
                            feat, feat_next, b)
        for name, loss in srl.losses.items():
            self.srl_losses[name].append(loss)
        value = mean_scales(cfg.srl_weights)["value"]                   # w_v / n
        enc_grads, _ = self.encoder.backward(
            p["enc"], enc_cache, np.concatenate([value * dfeat_q + srl.dfeat, srl.dfeat_next]))
        grads = {"enc": enc_grads, "q": {k: value * g for k, g in q_grads.items()},
                 "pi": {k: value * g for k, g in pi_grads.items()}}
        grads.update({f"srl_{name}": g for name, g in srl.heads.items()})
        return td_loss, ce_loss, grads


@dataclass(frozen=True)
class SRLConfig(PixelConfig):
    """The pixel experiment with the SRL objectives on during the DQN phase."""
    variant = "srl"
    dqn: SRLDQNConfig = SRLDQNConfig()
    """settings of the DQN phase, the SRL weights among them"""


class SRLTrial(PixelTrial):
    """A pixel trial whose DQN phase is :class:`SRLDQN`."""

    def make_agent(self):
        return SRLDQN(self.env, self.cfg.dqn, self.rng)


def with_srl(cfg: PixelConfig, weights: dict) -> SRLConfig:
    """The pixel configuration ``cfg`` with the SRL weights ``{name: w}`` (names of
    :data:`WEIGHTS`; the ones not given: 0, and ``value`` 1)."""
    unknown = sorted(set(weights) - set(WEIGHTS))
    if unknown:
        raise ValueError(f"unknown SRL objective(s) {', '.join(unknown)} "
                         f"(known: {', '.join(WEIGHTS)})")
    if not isinstance(cfg, PixelConfig):
        raise TypeError(f"SRL needs the pixel configuration (PixelConfig), got "
                        f"{type(cfg).__name__}")
    dqn = {f.name: getattr(cfg.dqn, f.name) for f in fields(PixelDQNConfig)}
    srl = {f"srl_{name}": float(weights.get(name, 1.0 if name == "value" else 0.0))
           for name in WEIGHTS}
    outer = {f.name: getattr(cfg, f.name) for f in fields(PixelConfig) if f.name != "dqn"}
    return SRLConfig(**outer, dqn=SRLDQNConfig(**dqn, **srl))


# All six objectives at weight 1 on ``--preset minatar``'s experiment (n = 7 in the mean).
SRL_ALL = {name: 1.0 for name in OBJECTIVES}
MINATAR_BREAKOUT_SRL = with_srl(MINATAR_BREAKOUT, SRL_ALL)
