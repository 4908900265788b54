"""CMA-ES shapes DDPG's exploration ([dB20] sec. 6, the first half of its last proposal).

Not in the paper. [dB20] sec. 6 proposes "introducing the ability of CMA-ES to
scale and shape the exploration to the gradient-based optimization phase".
Here the DDPG phase's parameter noise is not N(0, σ² I) with σ from eq. 2
([dB20] eqs. 1–2) but the search distribution of a CMA-ES over θ_a:

    θ_ā = θ_a + σ y_k,   y_k ~ N(0, C)           [H16 eqs. 38–40] around the learning actor

and the exploration episodes are that CMA-ES's samples: each perturbed
episode's undiscounted return is told to it (as −return: it minimises), a
generation every λ perturbed episodes. The actor keeps learning by the DPG
[L16] on every step, as in :class:`~mini_drlcma.ddpg.DDPG`.

How the mean tracks the learning actor: before each ``ask`` the CMA-ES mean
is set to the current θ_a, and each episode plays its direction y_k around
the actor *of that episode's start* (θ_a moves during a generation). CMA-ES's
own mean update is discarded at the next ask; only σ (CSA, [H16 eq. 44]),
C ([H16 eq. 47]) and the evolution paths adapt, from the ranking of the
directions y_k by their episodes' returns. C thus learns which parameter
directions it pays to explore in; σ replaces eq. 2's rule.

:class:`ShapedDDPG` overrides :meth:`DDPG.run_episode <mini_drlcma.ddpg.DDPG.run_episode>`
whole; :class:`ShapedTrial` overrides :meth:`Trial.make_agent
<mini_drlcma.finetune.Trial.make_agent>`. The switch, CMA-ES phase and test are the
paper's (a fresh CMA-ES at θ* with the calibrated σ₀ and C₀ = I); with
``switch_episode ≥ episodes`` the trial is DDPG alone, with shaped noise.

Differences from the paper's DDPG (the variant's choices)
---------------------------------------------------------
1. σ starts at ``ddpg.sigma_init`` and follows CSA, not eq. 2; the eq. 2
   distance of each episode's own perturbation is still recorded
   (``history.distances``).
2. An episode begun in the warm-up is no sample: after the warm-up steps it
   plays the unperturbed actor.
3. The perturbed episodes of an unfinished last generation are not told.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cmaes import CMAES
from ..config import FinetuneConfig
from ..ddpg import DDPG
from ..finetune import Trial, integer_seed
from ..mlp import unflatten
from ..param_noise import ddpg_distance
from ..policy import scale_action

SHAPING_STREAM = 9       # the exploration CMA-ES's seed (1-4, 7: learner, finetune; 8: additions)


@dataclass(frozen=True)
class ShapedConfig(FinetuneConfig):
    """The paper's configuration; the DDPG phase explores with a CMA-ES's distribution."""
    variant = "shaped-exploration"
    shaping_popsize: int | None = None
    """λ of the exploration CMA-ES: perturbed episodes per generation (None: 4 + ⌊3 ln n⌋)"""

    def __post_init__(self):
        super().__post_init__()
        if self.algo != "ddpg":
            raise ValueError(f"shaped exploration needs algo 'ddpg', got {self.algo!r}")
        if self.shaping_popsize is not None and self.shaping_popsize < 2:
            raise ValueError(f"shaping_popsize must be at least 2 or None, "
                             f"got {self.shaping_popsize}")


class ShapedDDPG(DDPG):
    """DDPG whose parameter noise is σ y, y ~ N(0, C), of a CMA-ES told the returns.

    Parameters
    ----------
    env, cfg, rng : as :class:`~mini_drlcma.ddpg.DDPG`
    es_seed : int, seed of the exploration CMA-ES's sampling
    popsize : int or None, its λ
    """

    def __init__(self, env, cfg, rng: np.random.Generator, es_seed: int, popsize=None):
        super().__init__(env, cfg, rng)
        self.es = CMAES(self.actor.vector, cfg.sigma_init, popsize=popsize, seed=es_seed)
        self.asked = None          # (λ, n): the generation asked, x_k, until told
        self.noise = None          # (λ, n): its σ y_k = x_k − m
        self.pending = []          # the returns of its episodes so far
        self.adaptive_sigma.sigma = self.es.sigma   # the σ the trial's log prints

    def draw_generation(self) -> np.ndarray:
        """Ask a generation around the current actor: m ← θ_a, then σ y_k for k = 1..λ,
        (λ, n) (x_k − m of [H16 eq. 40])."""
        self.es.mean = self.actor.vector.astype(np.float64)     # the mean tracks θ_a
        self.asked = self.es.ask()
        return self.asked - self.es.mean

    def tell_return(self, total: float) -> None:
        """One perturbed episode's return; with λ of them, tell CMA-ES (−return: it
        minimises) so that σ, C and the paths adapt [H16 eqs. 43–47]."""
        self.pending.append(total)
        if len(self.pending) == self.es.popsize:
            self.es.tell(self.asked, -np.array(self.pending))
            self.asked, self.noise, self.pending = None, None, []
            self.adaptive_sigma.sigma = self.es.sigma

    def run_episode(self, seed=None):
        """:meth:`DDPG.run_episode <mini_drlcma.ddpg.DDPG.run_episode>` with the
        perturbation σ y_k of the exploration CMA-ES, its return told to it."""
        cfg, history = self.cfg, self.history
        counts = history.steps >= cfg.warmup_steps       # a sample of the CMA-ES
        if counts and self.noise is None:
            self.noise = self.draw_generation()
        step = self.noise[len(self.pending)] if counts else 0.0            # σ y_k, (n,)
        noisy = unflatten(self.actor.vector + np.asarray(step, cfg.dtype), like=self.actor.views)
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
            self.buffer.add(obs, a, r, next_obs, terminated)
            history.steps += 1
            total += float(r)
            if history.steps > cfg.warmup_steps and len(self.buffer) >= cfg.batch_size:
                self.update()                                           # DPG, one per step
            obs, done = next_obs, terminated or truncated
        history.returns.append(total)
        history.sigmas.append(self.es.sigma if counts else 0.0)
        obs = self.buffer.sample(cfg.distance_batch, self.rng).obs     # eq. 2's d, recorded
        history.distances.append(ddpg_distance(self.actor_net.predict(self.actor.views, obs),
                                               self.actor_net.predict(noisy, obs)))
        if counts:
            history.keep_if_best(total, lambda: self.policy(noisy))    # θ*: the perturbed θ_ā
            self.tell_return(total)
        return total


class ShapedTrial(Trial):
    """The paper's trial whose DDPG phase explores with :class:`ShapedDDPG`."""

    def make_agent(self):
        return ShapedDDPG(self.env, self.cfg.ddpg, self.rng,
                          integer_seed(self.seed, SHAPING_STREAM), self.cfg.shaping_popsize)
