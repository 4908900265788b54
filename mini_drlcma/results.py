"""What one trial of the method produced (:class:`TrialResult`), and its files."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field, fields

import numpy as np

from .policy import Policy


@dataclass
class TrialResult:
    """What one trial produced."""
    returns: list = field(default_factory=list)  # undiscounted return of every episode
    phases: list = field(default_factory=list)   # "drl" or "cmaes", per episode
    best_return: float = -np.inf                 # best training return (an episode or a candidate's mean)
    best_policy: Policy | None = None
    sigma0: float = float("nan")                 # CMA-ES σ₀ (nan for DRL alone)
    test_mean: float = float("nan")
    test_std: float = float("nan")
    wall_seconds: float = 0.0
    cmaes_sha256: str = ""                       # digest of CMA-ES's final state ("" without CMA-ES)
    distill_agreement: float = float("nan")      # held-out argmax agreement of the distilled head
    stage_tests: dict = field(default_factory=dict)  # with test_stages: {stage: [mean, SD]}
    drl_frames: list = field(default_factory=list)   # env steps so far at the end of each DRL episode

    def save(self, stem) -> None:
        """``stem.json`` (every field but the policy) and ``stem.policy.npz`` (the best
        policy, :meth:`Policy.load` reads it), each written atomically."""
        self.best_policy.save(f"{stem}.policy.npz")
        write_json_atomic(f"{stem}.json",
                          {k: v for k, v in vars(self).items() if k != "best_policy"}, indent=None)

    @classmethod
    def load(cls, stem) -> "TrialResult":
        """Inverse of :meth:`save` (a null number is read back as the field's default)."""
        with open(f"{stem}.json") as f:
            record = json.load(f)
        defaults = {f.name: f.default for f in fields(cls)}
        record = {k: defaults[k] if v is None else v for k, v in record.items()}
        return cls(best_policy=Policy.load(f"{stem}.policy.npz"), **record)


def strict_json(obj):
    """``obj`` with every NaN or infinite float replaced by None, so that the file is
    JSON (which has no NaN) and a strict parser reads it."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    return obj


def write_json_atomic(path, obj, indent=2) -> None:
    """``obj`` as strict JSON (NaN written as null) to ``path``, atomically."""
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(strict_json(obj), f, indent=indent, allow_nan=False)
    os.replace(tmp, path)
