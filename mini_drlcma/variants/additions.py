"""Two additions to the method that are not in the paper, for every variant.

- ``sep``: sep-CMA-ES (:class:`~mini_drlcma.variants.sep_cmaes.SepCMAES`, a diagonal
  covariance) instead of full CMA-ES, whose learning rates adapt n = 4868
  variances within a 2000-episode budget.
- ``sigma0``: a fixed CMA-ES σ₀ instead of the calibrated one. The eq. 2
  calibration still runs (and draws its random numbers, so everything after
  it stays as in the calibrated run); CMA-ES alone from zero
  (:mod:`mini_drlcma.variants.released_code`) ignores it.
- ``head_from_zero``: CMA-ES starts the head at zero, with σ₀ = ``sigma0``
  (1 if not given) and no calibration, on the frozen encoder: "from
  scratch" as the paper's Fig. 2 (middle) runs it on CarRacing.
- ``test_stages``: each stage's policy tested too (the final DRL policy, θ*,
  CMA-ES's final mean, a variant's own), on the same test episodes.
- ``rescore_top``: a selection rule that is not luck, beside the paper's. The
  paper tests the policy of the single best training episode (with K = 1, a
  lucky one); here also the ``rescore_top`` best candidates by training
  return (θ* among them) each play the same ``rescore_episodes`` further
  episodes, and the one with the best mean is tested too
  (``stage_tests["rescored"]``; its episodes' frames in ``rescore_frames``).

:class:`AdditionsTrial` overrides the whole steps of the method they change;
the released-code and pixel variants build on it, so the additions work
with every preset.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..cmaes import CMAES
from ..config import FinetuneConfig
from ..evaluate import evaluate
from ..finetune import CMAES_STREAM, TEST_STREAM, Trial, fitness, integer_seed, rollout_seeds
from ..param_noise import calibrate_sigma
from ..policy import split_head
from .sep_cmaes import SepCMAES

RESCORE_STREAM = 8       # env seeds of the re-scored rule's episodes (1-4, 7: learner, finetune)


def rescore_seeds(seed: int, n: int) -> np.ndarray:
    """The ``n`` env seeds every candidate of the re-scored selection rule plays."""
    return np.random.SeedSequence([seed, RESCORE_STREAM]).generate_state(n) % (2**31 - 1)


@dataclass(frozen=True)
class AdditionsConfig(FinetuneConfig):
    """The paper's configuration, and the two additions."""
    variant = "additions"
    sep: bool = False
    """sep-CMA-ES (diagonal covariance, Ros & Hansen 2008) instead of full CMA-ES"""
    sigma0: float | None = None
    """a fixed CMA-ES σ₀ instead of the calibrated one"""
    head_from_zero: bool = False
    """CMA-ES's head starts at zero with σ₀ = ``sigma0`` (or 1), not at θ_a*"""
    test_stages: bool = False
    """also test (``test_episodes`` each, same env seeds) the final DRL policy, θ* and
    CMA-ES's final mean (and a variant's stages), into ``TrialResult.stage_tests``"""
    rescore_top: int = 0
    """the re-scored selection rule's finalists (0: the paper's rule only)"""
    rescore_episodes: int = 20
    """episodes each finalist plays for the re-scored rule"""

    def __post_init__(self):
        super().__post_init__()
        if self.sigma0 is not None and not self.sigma0 > 0:
            raise ValueError(f"sigma0 must be positive or None, got {self.sigma0}")
        if self.rescore_top < 0 or self.rescore_episodes < 1:
            raise ValueError(f"rescore_top must be >= 0 and rescore_episodes >= 1, got "
                             f"{self.rescore_top} and {self.rescore_episodes}")


def with_additions(cfg: FinetuneConfig, sep: bool = False, sigma0=None,
                   head_from_zero: bool = False, rescore_top: int = 0,
                   rescore_episodes: int = 20) -> FinetuneConfig:
    """``cfg`` with the additions set; unchanged (still the paper's class) when none is."""
    additions = dict(sep=sep, sigma0=sigma0, head_from_zero=head_from_zero,
                     rescore_top=rescore_top, rescore_episodes=rescore_episodes)
    if isinstance(cfg, AdditionsConfig):
        return dataclasses.replace(cfg, **additions)
    if not sep and sigma0 is None and not head_from_zero and not rescore_top:
        return cfg
    fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
    return AdditionsConfig(**fields, **additions)


class AdditionsTrial(Trial):
    """A trial with the additions: sep-CMA-ES, a fixed σ₀, a zero head, the re-scored rule.

    It overrides three steps of :class:`~mini_drlcma.finetune.Trial` whole:
    :meth:`switch`, :meth:`run_generation` and :meth:`test`. Its switch is built
    from three steps of its own, which the released-code and pixel trials override:
    :meth:`freeze_encoder`, :meth:`initial_distribution` and :meth:`episode_budget`.
    """

    finalists = None   # the re-scored rule: [(training return, head)], best first

    def freeze_encoder(self, policy, agent):
        """θ* as encoder θ_s (frozen) and head θ_a: the paper's (``head_layers``)."""
        return policy if self.cfg.head_layers is None else split_head(policy, self.cfg.head_layers)

    def initial_distribution(self, agent) -> tuple:
        """(μ₀, σ₀): zero and ``sigma0`` (or 1) with ``head_from_zero``; else θ_a* and the
        eq. 2 calibration's σ (``sigma0`` instead, if given, the calibration still run)."""
        if self.cfg.head_from_zero:
            return np.zeros(self.policy.head_vector().size), self.cfg.sigma0 or 1.0
        sigma0 = calibrate_sigma(self.policy, self.calibration_observations(agent),
                                 self.cfg.exploration, self.rng)
        return self.policy.head_vector(), self.cfg.sigma0 or sigma0

    def episode_budget(self) -> int:
        """The episodes the trial may use: ``episodes``, or the DRL episodes plus
        ``cmaes_episodes`` (the paper's :meth:`~mini_drlcma.finetune.Trial.switch`)."""
        if self.cfg.cmaes_episodes is None:
            return self.cfg.episodes
        return len(self.result.drl_frames) + self.cfg.cmaes_episodes

    def switch(self, agent) -> None:
        """:meth:`Trial.switch <mini_drlcma.finetune.Trial.switch>` with the encoder, μ₀, σ₀
        and budget from the three steps above, sep-CMA-ES with ``sep``, and θ* as the
        re-scored rule's first finalist."""
        cfg, res, history = self.cfg, self.result, agent.history
        self.policy = history.best_policy or agent.policy()
        if cfg.test_stages:
            self.test_stage("drl final", agent.policy())
            self.test_stage("drl", self.policy)
        self.policy = self.freeze_encoder(self.policy, agent)          # differs: a step
        res.best_return, res.best_policy = history.best_return, self.policy
        res.switch_return = history.best_return
        self.budget = self.episode_budget()                            # differs: a step
        if len(res.returns) >= self.budget:
            return
        x0, res.sigma0 = self.initial_distribution(agent)              # differs: a step
        self.es = (SepCMAES if cfg.sep else CMAES)(x0, res.sigma0, popsize=cfg.popsize,
                                                    seed=integer_seed(self.seed, CMAES_STREAM))
        self.log(f"trial {self.trial} | switch after {len(res.returns)} episodes | "
                 f"n = {self.es.mean.size} | lambda = {self.es.popsize} | sigma0 = {res.sigma0:.4g}")
        if cfg.rescore_top:                                            # θ* is the first finalist
            self.finalists = [(res.switch_return, res.best_policy.head_vector())]

    def run_generation(self, score=None) -> None:
        """:meth:`Trial.run_generation <mini_drlcma.finetune.Trial.run_generation>`, and
        the generation's candidates join the re-scored rule's finalists."""
        cfg, res, es = self.cfg, self.result, self.es
        X = es.ask()
        seeds = rollout_seeds(self.seed, self.generation, len(X) * cfg.rollouts)
        returns, frames = (score or self.score)(X, seeds.reshape(len(X), cfg.rollouts))
        es.tell(X, [fitness(r) for r in returns])
        res.returns.extend(returns.ravel().tolist())
        res.phases.extend(["cmaes"] * returns.size)
        res.cmaes_frames.append(self.cmaes_frames() + int(frames.sum()))
        means = returns.mean(axis=1)
        if means.max() >= res.best_return:
            res.best_return = float(means.max())
            res.best_policy = self.policy.with_head(X[int(np.argmax(means))])
        if self.finalists is not None:        # differs: a stable sort, ties earlier first
            self.finalists = sorted(self.finalists + list(zip(means.tolist(), X)),
                                    key=lambda pair: -pair[0])[:cfg.rescore_top]
        self.generation += 1
        self.log(f"trial {self.trial} | episode {len(res.returns)} | cmaes | gen {self.generation} "
                 f"| return {means.mean():.4f} | best {res.best_return:.4f} "
                 f"| step size {es.sigma:.4g}")
        fired = es.stop()
        if fired and not self.stop_reported:
            self.stop_reported = True
            self.log(f"trial {self.trial} | CMA-ES stopping criteria fired at generation "
                     f"{self.generation}: {', '.join(fired)} (the run goes on to its budget)")

    def test_stage(self, stage: str, policy) -> None:
        """``test_stages``: the test of one stage's policy, kept in ``stage_tests``."""
        ev = evaluate(self.env, policy.act, self.cfg.test_episodes,
                      seed=integer_seed(self.seed, TEST_STREAM))
        self.result.stage_tests[stage] = [ev.mean, ev.std]
        self.log(f"trial {self.trial} | test of {stage} over {self.cfg.test_episodes} episodes: "
                 f"{ev.mean:.4f} ± {ev.std:.4f}")

    def test(self) -> None:
        """The re-scored rule's test (with ``rescore_top``) and, with ``test_stages``,
        CMA-ES's final mean's (the search's result, not a lucky candidate); then the
        paper's test."""
        if self.finalists is not None:
            self.rescore()
        if self.cfg.test_stages and self.es is not None:
            self.test_stage("cmaes mean", self.policy.with_head(self.es.mean))
        super().test()

    def rescore(self) -> None:
        """Each finalist on the same ``rescore_episodes`` episodes; the best mean is tested."""
        heads = np.array([x for _, x in self.finalists])
        seeds = np.tile(rescore_seeds(self.seed, self.cfg.rescore_episodes), (len(heads), 1))
        returns, frames = self.score(heads, seeds)
        means = returns.mean(axis=1)
        self.result.rescore_means, self.result.rescore_frames = means.tolist(), int(frames.sum())
        self.test_stage("rescored", self.policy.with_head(heads[int(np.argmax(means))]))
