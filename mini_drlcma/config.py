"""The configuration of one run of the method ([dB20] sec. 4).

:class:`FinetuneConfig` holds every setting of a trial — the environment, the
DRL learner's own config (``ddpg`` or ``dqn``), the switch and the CMA-ES
phase (:mod:`mini_drlcma.study.runtime` writes it as JSON for worker processes,
checkpoints and ``config.json``). A variant's configuration is a subclass
that adds its own fields (:mod:`mini_drlcma.variants.additions`,
:mod:`mini_drlcma.variants.released_code`, :mod:`mini_drlcma.variants.pixels`); its
:attr:`variant` name, written into the JSON, says which it is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from . import MAGMAN_ID
from .ddpg import DDPGConfig
from .dqn import DQNConfig


@dataclass(frozen=True)
class FinetuneConfig:
    """One run of the method; defaults are the paper's Magman run ([dB20] sec. 5) with
    ε₀ = σ_a0 = 0.5, the authors' released command (Fig. 3's caption has 0.25)."""
    variant: ClassVar[str] = "paper"
    env_id: str = MAGMAN_ID
    """gymnasium id of the environment"""
    env_kwargs: tuple = ()
    """keyword arguments for gymnasium.make, as (name, value) pairs"""
    algo: str = "ddpg"
    """gradient-based learner: "ddpg" (Box actions) or "dqn" (Discrete actions)"""
    episodes: int = 2000
    """episode budget of both phases together"""
    switch_episode: int = 50
    """DRL episodes before the switch to CMA-ES"""
    exploration: float = 0.5
    """initial action-space exploration ε₀ (DQN) or σ_a0 (DDPG) that σ₀ is calibrated to"""
    rollouts: int = 1
    """K: episodes averaged into one candidate's fitness"""
    popsize: int | None = None
    """CMA-ES λ; None is 4 + ⌊3 ln n⌋"""
    head_layers: int | None = None
    """DDPG: CMA-ES tunes only the actor's last N layers, the first ones become the
    frozen encoder (None: all layers, as the paper does on Magman)"""
    calibration_obs: int = 256
    """replay observations used to calibrate σ₀"""
    test_episodes: int = 100
    """greedy test episodes at the end"""
    cmaes_episodes: int | None = None
    """the CMA-ES phase's own budget, counted from the switch (None: what ``episodes``
    leaves after the DRL phase): for a DRL phase that ends at the agent's ``max_steps``"""
    cmaes_frames: int | None = None
    """the CMA-ES phase's budget in env steps (frames), as the paper counts it on Atari;
    when set, generations run while fewer frames are played, and no episode budget holds"""
    ddpg: DDPGConfig = DDPGConfig()
    """settings of the DDPG phase (its episodes field is ignored)"""
    dqn: DQNConfig = DQNConfig()
    """settings of the DQN phase (its episodes field is ignored)"""

    def __post_init__(self):
        if self.algo not in ("ddpg", "dqn"):
            raise ValueError(f"algo must be 'ddpg' or 'dqn', got {self.algo!r}")
        if self.episodes < 1:
            raise ValueError(f"episodes must be at least 1, got {self.episodes}")
        if self.switch_episode < 0:
            raise ValueError(f"switch_episode must be non-negative, got {self.switch_episode}")
        if not self.exploration > 0:
            raise ValueError(f"exploration must be positive, got {self.exploration}")
        if self.rollouts < 1:
            raise ValueError(f"rollouts (K) must be at least 1, got {self.rollouts}")
        actor_layers = len(self.ddpg.hidden) + 1
        if self.head_layers is not None and (not 1 <= self.head_layers <= actor_layers
                                             or self.algo != "ddpg"):
            raise ValueError(f"head_layers must be None or 1..{actor_layers} (the actor's "
                             f"layers), and only with algo 'ddpg' (DQN's head is its policy "
                             f"layer), got {self.head_layers}")
        if self.popsize is not None and self.popsize < 2:
            raise ValueError(f"popsize must be at least 2 or None, got {self.popsize}")
        if self.test_episodes < 1 or self.calibration_obs < 1:
            raise ValueError("test_episodes and calibration_obs must be >= 1")
        if self.cmaes_episodes is not None and self.cmaes_episodes < 0:
            raise ValueError(f"cmaes_episodes must be >= 0 or None, got {self.cmaes_episodes}")
        if self.cmaes_frames is not None and (self.cmaes_frames < 1
                                              or self.cmaes_episodes is not None):
            raise ValueError(f"cmaes_frames must be >= 1 or None, and cmaes_episodes None "
                             f"with it (one CMA-ES budget), got {self.cmaes_frames} and "
                             f"{self.cmaes_episodes}")
