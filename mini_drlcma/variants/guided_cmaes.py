"""DDPG's gradients steer CMA-ES after the switch ([dB20] sec. 6, the second half).

Not in the paper. [dB20] sec. 6 proposes "allowing the DRL gradients to bias
the update direction of the population mean of CMA-ES". After the paper's
switch (θ* restored, σ₀ calibrated, CMA-ES at μ₀ = θ_a*), the critic is kept
and keeps learning from the population's episodes (they go into DDPG's replay
buffer), and each generation's samples lean towards the actor's deterministic
policy gradient [L16] at the CMA-ES mean.

Which of the two ways, and why: the **Guided ES subspace** (Maheswaranathan
et al., ICML 2019), not a DPG step added to the mean. Guided ES samples

    ε ~ N(0, σ_G² [(α/n) I + ((1 − α)/k) U Uᵀ])

with U (n, k) an orthonormal basis of the k most recent surrogate gradients
(here the actor's DPG gradients). The critic is a learned, biased estimate:
as a sampling direction it can only *propose* steps, and CMA-ES's ranking
by the true undiscounted return decides whether the mean moves along them,
so a misleading critic costs exploration, not the mean. A DPG step added to
the mean would move it whatever the return says, and would need a step
size of its own next to σ.

In CMA-ES's terms (x = m + σ y, [H16 eq. 40]) the guided step is

    y_k = √α B D z_k + √((1 − α) n / k) U z'_k,   z_k ~ N(0, I_n), z'_k ~ N(0, I_k)
    Cov(y) = α C + (1 − α) (n/k) U Uᵀ

which with C = I is Guided ES's covariance with σ_G = σ √n (Guided ES's σ
scales ‖ε‖, CMA-ES's each coordinate), and keeps E‖C^{-1/2} y‖² = n there,
so CSA [H16 eq. 44] sees steps of the length it expects. ``tell`` is CMA-ES's
own: the mean, paths and C learn from the guided steps too.

:class:`GuidedCMAES` adds the guided ``ask`` (:meth:`GuidedCMAES.ask_guided`) to
:class:`~mini_drlcma.cmaes.CMAES`; :class:`GuidedTrial` overrides
:meth:`Trial.switch <mini_drlcma.finetune.Trial.switch>` (the paper's, keeping the
agent) and :meth:`Trial.run_generation <mini_drlcma.finetune.Trial.run_generation>`
whole.

Differences from Guided ES and from the paper's CMA-ES phase
------------------------------------------------------------
1. Guided ES's isotropic part (α/n) I is CMA-ES's adapted α C here.
2. The generation's episodes are played one after another in this process
   (each transition stored), not in lockstep or in worker processes.
3. The critic takes ``critic_updates`` minibatch steps per env step of the
   generation (DDPG's rate by default: 1), after the generation, its target
   actor soft-tracking the CMA-ES mean; the actor itself takes no step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cmaes import CMAES
from ..config import FinetuneConfig
from ..ddpg import _check_finite, actor_gradient, soft_update, td_targets
from ..finetune import CMAES_STREAM, Trial, fitness, integer_seed, rollout_seeds
from ..losses import huber
from ..optim import clip_flat_by_norm
from ..policy import scale_action


@dataclass(frozen=True)
class GuidedConfig(FinetuneConfig):
    """The paper's configuration; CMA-ES's samples guided by the DPG after the switch."""
    variant = "guided-cmaes"
    guide_alpha: float = 0.5
    """α of Guided ES: the share of the step variance kept in CMA-ES's own C"""
    guide_k: int = 2
    """k: the most recent DPG gradients that span the guiding subspace U"""
    critic_updates: float = 1.0
    """critic minibatch steps per env step of a generation"""
    gradient_batch: int = 256
    """replay observations the DPG gradient at the mean is averaged over"""

    def __post_init__(self):
        super().__post_init__()
        if self.algo != "ddpg" or self.head_layers is not None:
            raise ValueError("guided CMA-ES needs algo 'ddpg' and head_layers None (the DPG "
                             "gradient is over the whole actor)")
        if not 0 < self.guide_alpha <= 1 or self.guide_k < 1:
            raise ValueError(f"guide_alpha must lie in (0, 1] and guide_k be >= 1, got "
                             f"{self.guide_alpha} and {self.guide_k}")
        if self.critic_updates < 0 or self.gradient_batch < 1:
            raise ValueError(f"critic_updates must be >= 0 and gradient_batch >= 1, got "
                             f"{self.critic_updates} and {self.gradient_batch}")


class GuidedCMAES(CMAES):
    """CMA-ES with Guided ES's sampling in a subspace U (:meth:`ask_guided`)."""

    def ask_guided(self, U: np.ndarray, alpha: float) -> np.ndarray:
        """Sample λ candidates x_k = m + σ y_k with Cov(y) = α C + (1 − α)(n/k) U Uᵀ.

        ``U`` (n, k) has orthonormal columns (k = 0: CMA-ES's own :meth:`ask`).
        Returns (λ, n); ``tell`` then learns from the y_k as from CMA-ES's own.
        """
        n, k = U.shape
        if k == 0:
            return self.ask()
        self._update_eigen()
        Z = self.rng.standard_normal((self.popsize, n))               # [H16 eq. 38]
        Z_sub = self.rng.standard_normal((self.popsize, k))
        Y = (math.sqrt(alpha) * self.directions(Z)                    # √α B D z: N(0, α C)
             + math.sqrt((1 - alpha) * n / k) * Z_sub @ U.T)          # (λ, k) @ (k, n)
        X = self.mean + self.sigma * Y                                # [H16 eq. 40]
        self._asked = (X, Y)
        return X.copy()


def subspace(gradients: list, n: int) -> np.ndarray:
    """U (n, k): an orthonormal basis (QR) of the k gradients (n,) given; (n, 0) for none."""
    if not gradients:
        return np.zeros((n, 0))
    return np.linalg.qr(np.array(gradients).T)[0]                     # (n, k)


def critic_step(agent) -> float:
    """The critic half of :meth:`DDPG.update <mini_drlcma.ddpg.DDPG.update>` (no actor
    step): one Huber TD step on a minibatch, then both targets soft-updated. Returns
    the critic loss."""
    cfg, actor_net, critic_net = agent.cfg, agent.actor_net, agent.critic_net
    b = agent.buffer.sample(cfg.batch_size, agent.rng)
    next_a = actor_net.predict(agent.actor_target.views, b.next_obs)
    q_next = critic_net.predict(agent.critic_target.views, np.hstack([b.next_obs, next_a]))
    y = td_targets(b.rewards, b.terminated, cfg.gamma, q_next[:, 0])  # [dB20 sec. 4.2]
    q, cache = critic_net.forward(agent.critic.views, np.hstack([b.obs, b.actions]))
    loss_q, dq = huber(q[:, 0], y)
    _check_finite("critic", loss_q, agent.history.updates + 1)
    grads, _ = critic_net.backward(agent.critic.views, cache, dq[:, None])
    weights = agent.critic.vector * agent.critic.weight_mask
    grad = agent.critic.flat(grads) + (2 * cfg.critic_l2) * weights  # + ∂(c‖W‖²)
    agent.critic_opt.step(agent.critic.vector, clip_flat_by_norm(grad, agent.critic, cfg.clip_norm))
    soft_update(agent.actor_target, agent.actor, cfg.tau)            # θ⁻ ← τ θ + (1 − τ) θ⁻
    soft_update(agent.critic_target, agent.critic, cfg.tau)
    agent.history.updates += 1
    return loss_q


def play_into_buffer(agent, params: dict, seed: int) -> tuple:
    """One greedy episode of the actor ``params``, each transition stored in the agent's
    replay buffer (the action as the actor's output in [−1, 1], as DDPG stores it).
    Returns (undiscounted return, env steps)."""
    env, dtype = agent.env, agent.cfg.dtype
    obs, _ = env.reset(seed=seed)
    total, done, frames = 0.0, False, 0
    while not done:
        a = agent.actor_net.predict(params, np.asarray(obs, dtype))
        next_obs, r, terminated, truncated, _ = env.step(scale_action(a, *agent.action_scale))
        agent.buffer.add(obs, a, r, next_obs, terminated)    # bootstrap on terminated only
        total, frames = total + float(r), frames + 1
        obs, done = next_obs, terminated or truncated
    return total, frames


class GuidedTrial(Trial):
    """The paper's trial; after the switch the critic learns on and guides CMA-ES."""

    agent = None        # the DDPG agent, kept past the switch for its critic and buffer
    gradients = ()      # the k most recent DPG gradients at the CMA-ES mean, (n,) each

    def switch(self, agent) -> None:
        """:meth:`Trial.switch <mini_drlcma.finetune.Trial.switch>` with a
        :class:`GuidedCMAES`; the agent is kept."""
        super().switch(agent)
        self.agent, self.gradients = agent, []
        if self.es is not None:                                       # μ₀ = θ_a*, C₀ = I, σ₀
            self.es = GuidedCMAES(self.es.mean, self.es.sigma, popsize=self.cfg.popsize,
                                  seed=integer_seed(self.seed, CMAES_STREAM))

    def run_generation(self, score=None) -> None:
        """Ask in the guided subspace, play each candidate into the replay buffer, tell;
        then the critic learns and the DPG gradient at the new mean joins U. (``score``,
        the study's lockstep scorer, is not used: the transitions are needed.)"""
        cfg, res, es = self.cfg, self.result, self.es
        X = es.ask_guided(subspace(self.gradients, es.mean.size), cfg.guide_alpha)
        seeds = rollout_seeds(self.seed, self.generation, len(X) * cfg.rollouts)
        played = np.array([[play_into_buffer(self.agent, self.policy.with_head(x).head_params,
                                             int(s)) for s in row]
                           for x, row in zip(X, seeds.reshape(len(X), cfg.rollouts))])  # (λ, K, 2)
        returns, frames = played[..., 0], played[..., 1].astype(np.int64)
        es.tell(X, [fitness(r) for r in returns])
        res.returns.extend(returns.ravel().tolist())
        res.phases.extend(["cmaes"] * returns.size)
        res.cmaes_frames.append(self.cmaes_frames() + int(frames.sum()))
        means = returns.mean(axis=1)
        if means.max() >= res.best_return:
            res.best_return = float(means.max())
            res.best_policy = self.policy.with_head(X[int(np.argmax(means))])
        self.learn_critic(int(round(cfg.critic_updates * frames.sum())))
        self.generation += 1
        self.log(f"trial {self.trial} | episode {len(res.returns)} | guided cmaes | gen "
                 f"{self.generation} | return {means.mean():.4f} | best {res.best_return:.4f} "
                 f"| step size {es.sigma:.4g} | critic updates {self.agent.history.updates}")

    def learn_critic(self, updates: int) -> None:
        """``updates`` critic steps with the actor at the CMA-ES mean, then the DPG
        gradient there [L16] (ascent direction, over ``gradient_batch`` replay
        observations) joins the k most recent."""
        agent, cfg = self.agent, self.cfg
        agent.actor.vector[:] = self.es.mean                          # π = the CMA-ES mean
        for _ in range(updates):
            critic_step(agent)
        obs = agent.buffer.sample(cfg.gradient_batch, agent.rng).obs
        _, grads = actor_gradient(agent.actor_net, agent.critic_net, agent.actor.views,
                                  agent.critic.views, obs)            # of −mean Q(o, π(o))
        ascent = -agent.actor.flat(grads).astype(np.float64)          # (n,)
        self.gradients = (self.gradients + [ascent])[-cfg.guide_k:]
