"""CEM-RL (Pourchot & Sigaud, ICLR 2019), the anchor of the tighter combinations.

Not in the paper; an established way of running an evolution strategy and
DDPG *together* from the first episode, against which [dB20] sec. 6's hybrids
(:mod:`.shaped_exploration`, :mod:`.guided_cmaes`) can be measured. At the
paper's network sizes (actor 2 → 64 → 64 → 4, critic as DDPG's, [dB20] supplement):

- a CEM, a diagonal Gaussian N(μ, diag(v)) over all actor parameters;
- each generation, N actors are drawn from it; the first N/2 of them are
  each given DDPG gradient steps [L16] from one shared critic (which learns
  in those steps) before they are evaluated;
- all N are evaluated, one episode each (every episode counts towards the
  budget), every transition into one replay buffer;
- the CEM update from the K = N/2 best, the gradient-stepped actors in
  the ranking as they are after their steps:

      μ ← Σ_i w_i z_i,   v ← Σ_i w_i (z_i − μ_old)² + ε,   ε ← τ_ε ε + (1 − τ_ε) ε_end

  (Pourchot & Sigaud sec. 4; weights w_i ∝ ln((K + 1)/i), as CMA-ES's
  [H16 eq. 49]; the variance around the old mean, as CMA-ES's rank-μ update).

:class:`CEM` is the search distribution (ask/tell); :class:`CEMRLTrial` overrides
:meth:`Trial.switch <mini_drlcma.finetune.Trial.switch>` (CEM at the initial actor,
no DRL phase) and :meth:`Trial.run_generation
<mini_drlcma.finetune.Trial.run_generation>` whole.

The gradient steps, two forms (``gradient_steps``)
--------------------------------------------------
S is the env steps of the previous generation's N episodes.

``"published"`` (the default), as Pourchot & Sigaud's code runs them
(github.com/apourchot/CEM-RL, ``es_grad.py`` at commit 1a45822, line numbers
of that file). For each gradient actor x in turn (ll. 418–436):

1. the actor and its target are set to x (ll. 421–422) and the actor gets a
   fresh Adam (ll. 423–424); the critic's Adam is made once and kept (l. 154);
2. the critic takes ⌊S / (N/2)⌋ minibatch steps (ll. 427–428). The call
   passes the actor x where ``Critic.update`` expects the target actor
   (ll. 175, 182): the TD target is y = r + (1 − T) γ Q⁻(o', x(o')), x as
   drawn, which its target still equals (neither has moved since ll. 421–422);
3. then the actor takes S minibatch steps on that critic (ll. 431–433;
   ``Actor.update``, ll. 119–138, also soft-updates its own target, which
   nothing reads afterwards);
4. x goes back into the population (l. 436).

S is counted anew each generation (l. 437) over all the generation's
episodes (ll. 448–453; the noisy actors of ll. 440–444 are none by default,
l. 338), and N/2 is their ``n_grad`` at their defaults (N = 10, ``n_grad`` 5,
ll. 326, 328). Per generation: N/2 · ⌊S / (N/2)⌋ ≈ S critic steps and
N/2 · S actor steps (at N = 10 and Magman's 100-step episodes, S = 1000: about
1000 critic and 5000 actor minibatches).

``"compute-matched"``, the package's own form: each gradient actor gets
⌊2 S / N⌋ whole DDPG updates (one critic and one actor step per minibatch,
:meth:`DDPG.update <mini_drlcma.ddpg.DDPG.update>`) with the shared Adam
states: S critic and S actor steps per generation in all, DDPG alone's one
update per env step, five times fewer actor steps than published at N = 10.

Differences from CEM-RL as published
------------------------------------
1. DDPG, not TD3, and the package's DDPG steps (Huber loss, c‖W‖², per-tensor
   clipping; ``es_grad.py``'s critic loss is a plain MSE, l. 189). CEM-TD3,
   their main variant (``--use_td3``, l. 311: twin critics, target smoothing
   noise and the smaller target, ll. 202–290; the actor ascends Q₁, ll. 125–126),
   is not included: it needs a second critic with its own target and Adam,
   a TD3 learner rather than a few lines, and against the tutorials'
   reference arm, the paper's DDPG alone, it would change the learner as well
   as the combination.
2. The first generation has no gradient steps (the buffer is empty); theirs
   start after ``start_steps`` env steps (l. 416).
3. The results files know two phases: CEM-RL's episodes are written with
   phase ``cmaes`` (the gradient-free search's).
4. The CEM is the one above; their code's ``sepCEM`` (``ES.py`` at the same
   commit) differs from it: antithetic samples at even N (ll. 491–493, set by
   ``es_grad.py`` l. 400), a further factor 1/K on the variance (ll. 517–518),
   σ_init as the initial *variance* (l. 466), and ε decayed before it is
   added (l. 513).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import FinetuneConfig
from ..finetune import CMAES_STREAM, Trial, fitness, rollout_seeds, stream
from ..optim import Adam
from .guided_cmaes import play_into_buffer


GRADIENT_STEPS = ("published", "compute-matched")


@dataclass(frozen=True)
class CEMRLConfig(FinetuneConfig):
    """CEM-RL's settings (Pourchot & Sigaud, their defaults), on the paper's DDPG."""
    variant = "cem-rl"
    switch_episode: int = 0
    """no DRL phase: the CEM and DDPG run together from the first episode"""
    popsize: int | None = 10
    """N, the CEM population (half of it gradient-stepped)"""
    cem_sigma_init: float = 1e-3
    """initial standard deviation of every parameter"""
    cem_noise_init: float = 1e-3
    """ε added to the variances, at first"""
    cem_noise_end: float = 1e-5
    """the value ε decays towards"""
    cem_noise_tau: float = 0.95
    """ε's decay rate τ_ε per generation"""
    gradient_steps: str = "published"
    """the gradient actors' steps: "published" or "compute-matched" (the module's docstring)"""

    def __post_init__(self):
        super().__post_init__()
        if self.algo != "ddpg" or self.head_layers is not None or self.rollouts != 1:
            raise ValueError("CEM-RL needs algo 'ddpg', head_layers None and rollouts 1")
        if self.popsize is None or self.popsize < 2:
            raise ValueError(f"CEM-RL's popsize must be at least 2, got {self.popsize}")
        if self.gradient_steps not in GRADIENT_STEPS:
            raise ValueError(f"gradient_steps must be one of {', '.join(GRADIENT_STEPS)}, "
                             f"got {self.gradient_steps!r}")
        if not (self.cem_sigma_init > 0 and self.cem_noise_init >= 0
                and self.cem_noise_end >= 0 and 0 <= self.cem_noise_tau < 1):
            raise ValueError("cem_sigma_init must be > 0, the noise terms >= 0, "
                             "cem_noise_tau in [0, 1)")


class CEM:
    """The cross-entropy method with a diagonal Gaussian, ask/tell, minimisation.

    Parameters
    ----------
    mean : (n,) array, initial μ
    cfg : CEMRLConfig, its σ_init, ε schedule and N
    rng : np.random.Generator, the source of every sample
    """

    def __init__(self, mean: np.ndarray, cfg: CEMRLConfig, rng: np.random.Generator):
        self.mean = np.array(mean, dtype=np.float64)
        self.variances = np.full(self.mean.size, cfg.cem_sigma_init ** 2)
        self.noise, self.cfg, self.rng = cfg.cem_noise_init, cfg, rng
        self.popsize, self.elites = cfg.popsize, cfg.popsize // 2
        w = math.log(self.elites + 1) - np.log(np.arange(1, self.elites + 1))  # ln((K + 1)/i)
        self.weights = w / w.sum()                                     # (K,), sum 1
        self.generation, self.evaluations = 0, 0

    @property
    def sigma(self) -> float:
        """The RMS standard deviation sqrt(mean v) (for the log)."""
        return float(np.sqrt(self.variances.mean()))

    def ask(self) -> np.ndarray:
        """N samples z ~ N(μ, diag(v)), (N, n)."""
        Z = self.rng.standard_normal((self.popsize, self.mean.size))
        return self.mean + np.sqrt(self.variances) * Z

    def tell(self, X: np.ndarray, f: np.ndarray) -> None:
        """Move μ and v to the K best rows of X (N, n) by ``f`` (N,), to minimise."""
        f = np.asarray(f, dtype=np.float64)
        if np.shape(X) != (self.popsize, self.mean.size) or f.shape != (self.popsize,):
            raise ValueError(f"X must be ({self.popsize}, {self.mean.size}) and f "
                             f"({self.popsize},), got {np.shape(X)} and {f.shape}")
        if not np.all(np.isfinite(f)):
            raise ValueError(f"f must be finite; NaN/inf at indices "
                             f"{np.flatnonzero(~np.isfinite(f)).tolist()}")
        elite = X[np.argsort(f, kind="stable")[:self.elites]]         # (K, n), best first
        old = self.mean
        self.mean = self.weights @ elite                               # μ ← Σ w_i z_i
        self.variances = self.weights @ (elite - old) ** 2 + self.noise  # v ← Σ w_i (z_i − μ)² + ε
        c = self.cfg
        self.noise = c.cem_noise_tau * self.noise + (1 - c.cem_noise_tau) * c.cem_noise_end
        self.generation += 1
        self.evaluations += len(X)


class CEMRLTrial(Trial):
    """CEM over the actor with half the population DDPG-stepped (see the module)."""

    agent = None            # the DDPG agent: shared critic, replay buffer, gradient steps
    last_frames = 0         # S: the env steps of the previous generation
    critic_steps = 0        # the critic's minibatch steps so far
    actor_steps = 0         # the gradient actors' minibatch steps so far, all actors

    def switch(self, agent) -> None:
        """No DRL phase: the CEM starts at the agent's initial actor."""
        self.agent, res = agent, self.result
        self.policy = res.best_policy = agent.policy()
        self.budget = self.cfg.episodes
        self.es = CEM(self.policy.head_vector(), self.cfg, stream(self.seed, CMAES_STREAM))
        self.log(f"trial {self.trial} | CEM-RL | n = {self.es.mean.size} | N = {self.es.popsize} "
                 f"| {self.cfg.gradient_steps} gradient steps")

    def load_actor(self, x: np.ndarray):
        """The agent with its actor and the actor's target set to x (n,)."""
        self.agent.actor.vector[:] = x
        self.agent.actor_target.vector[:] = x
        return self.agent

    def compute_matched_steps(self, x: np.ndarray) -> np.ndarray:
        """The actor x (n,) after ⌊2 S / N⌋ whole DDPG updates, the package's own form."""
        agent, steps = self.load_actor(x), 2 * self.last_frames // self.es.popsize
        for _ in range(steps):
            agent.update()                                             # critic, actor [L16]
        self.critic_steps += steps
        self.actor_steps += steps
        return agent.actor.vector.astype(np.float64)

    def published_steps(self, x: np.ndarray) -> np.ndarray:
        """The actor x (n,) after es_grad.py's steps: a fresh actor Adam, ⌊S / (N/2)⌋ critic
        steps with x as the TD target's actor, then S actor steps."""
        agent, cfg = self.load_actor(x), self.agent.cfg
        agent.actor_opt = Adam(agent.actor.vector, cfg.actor_lr, eps=cfg.adam_eps)
        critic_steps = self.last_frames // (self.es.popsize // 2)
        for _ in range(critic_steps):                                  # y with Q⁻(o', x(o'))
            agent.critic_step(agent.buffer.sample(cfg.batch_size, agent.rng))
        for _ in range(self.last_frames):                              # ascend Q(o, x(o)) [L16]
            agent.actor_step(agent.buffer.sample(cfg.batch_size, agent.rng).obs)
        self.critic_steps += critic_steps
        self.actor_steps += self.last_frames
        return agent.actor.vector.astype(np.float64)

    def run_generation(self, score=None) -> None:
        """Ask; DDPG steps for the first half; play all N into the replay buffer; tell.
        (``score``, the study's lockstep scorer, is not used: the transitions are needed.)"""
        res, es, agent = self.result, self.es, self.agent
        X = es.ask()
        if len(agent.buffer) >= agent.cfg.batch_size:
            step = (self.published_steps if self.cfg.gradient_steps == "published"
                    else self.compute_matched_steps)
            for i in range(es.popsize // 2):
                X[i] = step(X[i])
        seeds = rollout_seeds(self.seed, self.generation, len(X))
        played = np.array([play_into_buffer(agent, self.policy.with_head(x).head_params, int(s))
                           for x, s in zip(X, seeds)])                # (N, 2)
        returns, frames = played[:, 0], played[:, 1].astype(np.int64)
        es.tell(X, np.array([fitness([r]) for r in returns]))
        res.returns.extend(returns.tolist())
        res.phases.extend(["cmaes"] * len(returns))
        res.cmaes_frames.append(self.cmaes_frames() + int(frames.sum()))
        self.last_frames = int(frames.sum())
        if returns.max() >= res.best_return:
            res.best_return = float(returns.max())
            res.best_policy = self.policy.with_head(X[int(np.argmax(returns))])
        self.generation += 1
        self.log(f"trial {self.trial} | episode {len(res.returns)} | cem-rl | gen {self.generation} "
                 f"| return {returns.mean():.4f} | best {res.best_return:.4f} "
                 f"| sigma {es.sigma:.4g} | critic steps {self.critic_steps} "
                 f"| actor steps {self.actor_steps}")
