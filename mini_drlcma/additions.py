"""Two additions to the method that are not in the paper, for every variant.

- ``sep``: sep-CMA-ES (:class:`~mini_drlcma.sep_cmaes.SepCMAES`, a diagonal
  covariance) instead of full CMA-ES, whose learning rates adapt n = 4868
  variances within a 2000-episode budget.
- ``sigma0``: a fixed CMA-ES σ₀ instead of the calibrated one. The eq. 2
  calibration still runs (and draws its random numbers, so everything after
  it stays as in the calibrated run); CMA-ES alone from zero
  (:mod:`mini_drlcma.released_code`) ignores it.
- ``head_from_zero``: CMA-ES starts the head at zero, with σ₀ = ``sigma0``
  (1 if not given) and no calibration, on the frozen encoder: "from
  scratch" as the paper's Fig. 2 (middle) runs it on CarRacing.

:class:`AdditionsTrial` overrides the two steps of the switch they change;
the released-code and pixel variants build on it, so the additions work
with every preset.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .config import FinetuneConfig
from .finetune import Trial
from .seeds import CMAES_STREAM, integer_seed
from .sep_cmaes import SepCMAES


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

    def __post_init__(self):
        super().__post_init__()
        if self.sigma0 is not None and not self.sigma0 > 0:
            raise ValueError(f"sigma0 must be positive or None, got {self.sigma0}")


def with_additions(cfg: FinetuneConfig, sep: bool = False, sigma0=None,
                   head_from_zero: bool = False) -> FinetuneConfig:
    """``cfg`` with the additions set; unchanged (still the paper's class) when none is."""
    additions = dict(sep=sep, sigma0=sigma0, head_from_zero=head_from_zero)
    if isinstance(cfg, AdditionsConfig):
        return dataclasses.replace(cfg, **additions)
    if not sep and sigma0 is None and not head_from_zero:
        return cfg
    fields = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cfg)}
    return AdditionsConfig(**fields, **additions)


class AdditionsTrial(Trial):
    """A trial with the additions: sep-CMA-ES, a fixed σ₀."""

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
