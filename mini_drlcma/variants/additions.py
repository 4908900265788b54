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
- ``rescore_top``: a selection rule that is not luck, beside the paper's. The
  paper tests the policy of the single best training episode (with K = 1, a
  lucky one); here also the ``rescore_top`` best candidates by training
  return (θ* among them) each play the same ``rescore_episodes`` further
  episodes, and the one with the best mean is tested too
  (``stage_tests["rescored"]``; its episodes' frames in ``rescore_frames``).

:class:`AdditionsTrial` overrides the steps of the method they change;
the released-code and pixel variants build on it, so the additions work
with every preset.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..config import FinetuneConfig
from ..finetune import CMAES_STREAM, Trial, integer_seed
from .sep_cmaes import SepCMAES

RESCORE_STREAM = 8       # env seeds of the re-scored selection rule's episodes (streams 1-7: finetune)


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
    """A trial with the additions: sep-CMA-ES, a fixed σ₀, a zero head, the re-scored rule."""

    finalists = None   # the re-scored rule: [(training return, head)], best first

    def switch(self, agent) -> None:
        super().switch(agent)
        if self.cfg.rescore_top and self.es is not None:    # θ* is the first finalist
            self.finalists = [(self.result.switch_return, self.result.best_policy.head_vector())]

    def keep_best(self, X, means) -> None:
        super().keep_best(X, means)
        if self.finalists is not None:                      # a stable sort: ties, earlier first
            self.finalists = sorted(self.finalists + list(zip(means.tolist(), X)),
                                    key=lambda pair: -pair[0])[:self.cfg.rescore_top]

    def test(self) -> None:
        if self.finalists is not None:
            self.rescore()
        super().test()

    def rescore(self) -> None:
        """Each finalist on the same ``rescore_episodes`` episodes; the best mean is tested."""
        heads = np.array([x for _, x in self.finalists])
        seeds = np.tile(rescore_seeds(self.seed, self.cfg.rescore_episodes), (len(heads), 1))
        returns, frames = self.score(heads, seeds)
        means = returns.mean(axis=1)
        self.result.rescore_means, self.result.rescore_frames = means.tolist(), int(frames.sum())
        self.test_stage("rescored", self.policy.with_head(heads[int(np.argmax(means))]))

    def initial_distribution(self, agent) -> tuple:
        if self.cfg.head_from_zero:
            return np.zeros(self.policy.head_vector().size), self.cfg.sigma0 or 1.0
        x0, sigma0 = super().initial_distribution(agent)
        return x0, self.cfg.sigma0 or sigma0

    def make_es(self, x0, sigma0):
        if not self.cfg.sep:
            return super().make_es(x0, sigma0)
        return SepCMAES(x0, sigma0, popsize=self.cfg.popsize,
                        seed=integer_seed(self.seed, CMAES_STREAM))
