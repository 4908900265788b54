"""The two-phase method of [dB20] sec. 4: DRL → switch → CMA-ES → test.

:func:`run_method` is the method on one screen: read it first, then the
:class:`Trial` steps it calls (:meth:`Trial.switch` and :meth:`Trial.run_generation`
hold the paper's sec. 4.4). A variant overrides a whole step
(:mod:`mini_drlcma.variants.additions`, ``.released_code``, ``.pixels``):

1. **Gradient-based phase.** DDPG or DQN with parameter-space noise for
   ``switch_episode`` episodes (:mod:`mini_drlcma.ddpg`, :mod:`mini_drlcma.dqn`).
2. **Switch** ([dB20] sec. 4.4). Restore θ*, the (perturbed) parameters of the
   episode with the highest undiscounted return so far; freeze the encoder
   θ_s (the critic is no longer used); find σ₀ with the eq. 2 loop run to the
   desired initial action-space exploration ε₀ on replay observations; start
   CMA-ES at μ₀ = θ_a*, C₀ = I.
3. **Gradient-free phase.** CMA-ES on the head θ_a. A candidate's fitness is
   the mean undiscounted return of K rollouts; CMA-ES minimises −fitness.
4. **Test.** The best policy seen (by training return; a tie goes to the CMA-ES
   candidate, whose return is a mean of K rollouts) is evaluated greedily
   on ``test_episodes`` episodes.

Every episode of either phase counts towards the ``episodes`` budget (or, with
``cmaes_episodes``, the CMA-ES phase has a budget of its own, as the paper's
Atari runs; a DRL phase also ends when the agent reaches its ``max_steps``).
CMA-ES only runs whole generations: budget left over that cannot hold one
more generation (λ·K episodes) is not used. ``switch_episode = 0`` is CMA-ES
alone (its σ₀ calibrated on the observations of one greedy episode of the
initial policy, which counts as an episode); ``switch_episode ≥ episodes``
is DRL alone.

The paper writes the search distribution N(μ, σC) (eq. 1); the code reads it
as N(μ, σ² C), as [H16] and pycma do, so with C₀ = I its first samples are
N(θ_a*, σ₀² I), the same form as the perturbations of eq. 1.

Differences from the paper
--------------------------
1. The paper does not say how an episode budget is split at its end; here
   a partial CMA-ES generation is never started.
2. CMA-ES runs on a budget only: when one of its stopping criteria fires
   the progress output says so once, and the run goes on.
3. ``head_layers`` (None by default: every actor parameter, as the paper on
   Magman) moves the split π = h(g(o)) of sec. 4.1: CMA-ES tunes only the
   actor's last layers, the first ones frozen as the encoder θ_s.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import gymnasium as gym
import numpy as np

from .cmaes import CMAES
from .config import FinetuneConfig
from .ddpg import DDPG
from .dqn import DQN
from .evaluate import evaluate, play_episode, rollout
from .learner import AGENT_STREAM, EPISODE_SEED_STREAM, drl_episodes, episode_seed, stream
from .param_noise import calibrate_sigma
from .policy import Policy, split_head

# The seed streams of a trial beyond the DRL phase's (1 and 2, mini_drlcma.learner):
CMAES_STREAM = 3         # CMA-ES's own sampling
TEST_STREAM = 4          # env seeds of the test episodes
ROLLOUT_STREAM = 7       # env seeds of a generation's rollouts: SeedSequence([seed, 7, generation])


def integer_seed(seed: int, number: int) -> int:
    """One integer drawn from stream ``number`` (CMA-ES's seed, the test episodes' seed)."""
    return int(stream(seed, number).integers(2**31))


def rollout_seeds(seed: int, generation: int, n: int) -> np.ndarray:
    """The env seeds of one CMA-ES generation's ``n`` rollouts, fixed before they are
    played (so they do not depend on which worker plays which)."""
    return np.random.SeedSequence([seed, ROLLOUT_STREAM, generation]).generate_state(n) % (2**31 - 1)


@dataclass
class TrialResult:
    """What one trial produced (its files: :mod:`mini_drlcma.study.results`)."""
    returns: list = field(default_factory=list)  # undiscounted return of every episode
    phases: list = field(default_factory=list)   # "drl" or "cmaes", per episode
    best_return: float = -np.inf                 # best training return (an episode or a candidate's mean)
    switch_return: float = -np.inf               # θ*'s training return at the switch
    best_policy: Policy | None = None
    sigma0: float = float("nan")                 # CMA-ES σ₀ (nan for DRL alone)
    test_mean: float = float("nan")
    test_std: float = float("nan")
    wall_seconds: float = 0.0
    cmaes_sha256: str = ""                       # digest of CMA-ES's final state ("" without CMA-ES)
    distill_agreement: float = float("nan")      # held-out argmax agreement of the distilled head
    stage_tests: dict = field(default_factory=dict)  # with test_stages: {stage: [mean, SD]}
    drl_frames: list = field(default_factory=list)   # env steps so far at the end of each DRL episode
    cmaes_frames: list = field(default_factory=list)  # CMA-ES's env steps so far after each generation
    rescore_means: list = field(default_factory=list)  # re-scored rule: each finalist's mean return
    rescore_frames: int = 0                           # re-scored rule: the env steps it played


def run_method(trial: "Trial") -> TrialResult:
    """One trial of [dB20] sec. 4: DRL → switch → CMA-ES → test. (The study machinery
    runs the same steps with checkpoints and lockstep scoring: ``study.runtime.run_to_end``.)"""
    agent = trial.make_agent()
    trial.drl_phase(agent)           # 1. DRL with parameter noise, θ* kept
    trial.switch(agent)              # 2. restore θ*, freeze θ_s, σ₀, CMA-ES at θ*
    while trial.generation_fits():   # 3. CMA-ES on θ_a, whole generations within the budget
        trial.run_generation()
    trial.test()                     # 4. the best policy, greedy, on the test episodes
    return trial.result


def make_env(cfg: FinetuneConfig):
    """The run's environment; the algorithm must match its action space."""
    env = gym.make(cfg.env_id, **dict(cfg.env_kwargs))
    discrete = isinstance(env.action_space, gym.spaces.Discrete)
    if (cfg.algo == "dqn") != discrete:
        raise TypeError(f"algo {cfg.algo!r} does not fit the action space {env.action_space} "
                        f"of {cfg.env_id}: use 'dqn' for Discrete, 'ddpg' for Box")
    return env


def fitness(returns) -> float:
    """CMA-ES minimises: the fitness of a candidate is −(mean undiscounted return)."""
    return -float(np.mean(returns))


class Trial:
    """One run of the method, step by step (see :func:`run_method`). A variant overrides
    a whole step: :meth:`make_agent`, :meth:`switch`, :meth:`run_generation`,
    :meth:`test` (and :meth:`drl_length`, where phase 1 ends)."""

    def __init__(self, cfg: FinetuneConfig, seed: int = 0, trial: int = 0, log=None):
        self.cfg, self.seed, self.trial = cfg, seed, trial
        self.log = log or (lambda line: None)
        self.env = make_env(cfg)
        self.result = TrialResult()
        self.rng = stream(seed, AGENT_STREAM)                  # agent, noise, σ₀
        self.episode_seeds = stream(seed, EPISODE_SEED_STREAM)
        self.es, self.policy, self.generation = None, None, 0
        self.budget, self.stop_reported = cfg.episodes, False  # budget: set at the switch

    # --- phase 1: DRL -------------------------------------------------------

    def make_agent(self):
        """The gradient-based learner: DDPG for Box actions, DQN for Discrete."""
        if self.cfg.algo == "ddpg":
            return DDPG(self.env, self.cfg.ddpg, self.rng)
        return DQN(self.env, self.cfg.dqn, self.rng)

    def drl_length(self) -> int:
        """The number of DRL episodes before the switch."""
        return min(self.cfg.switch_episode, self.cfg.episodes)

    def drl_phase(self, agent) -> None:
        """Train ``agent`` until :meth:`drl_length` DRL episodes are done, or until it
        reaches its ``max_steps``; every episode is logged."""
        res = self.result

        def record(_, ret):
            started = res.drl_frames[-1] if res.drl_frames else 0    # its first env step
            res.returns.append(ret)
            res.phases.append("drl")
            res.drl_frames.append(agent.history.steps)
            best = agent.history.best_return
            self.log(f"trial {self.trial} | episode {len(res.returns)} | drl | return {ret:.4f} | "
                     + ("warm-up (random actions)" if started < agent.cfg.warmup_steps else
                        f"best {best:.4f} | noise sigma {agent.adaptive_sigma.sigma:.4g}"))
        drl_episodes(agent, self.drl_length() - len(res.returns), self.episode_seeds, record)

    # --- the switch [dB20 sec. 4.4] ------------------------------------------------

    def switch(self, agent) -> None:
        """Restore θ*, freeze the encoder θ_s, find σ₀, start CMA-ES at μ₀ = θ_a*, C₀ = I."""
        cfg, res, history = self.cfg, self.result, agent.history
        self.policy = history.best_policy or agent.policy()            # θ*
        if cfg.head_layers is not None:        # θ_s frozen: all of the actor is θ_a on Magman,
            self.policy = split_head(self.policy, cfg.head_layers)     # or its last layers
        res.best_return, res.best_policy = history.best_return, self.policy
        res.switch_return = history.best_return
        if cfg.cmaes_episodes is not None:     # the CMA-ES phase's own budget
            self.budget = len(res.drl_frames) + cfg.cmaes_episodes
        if len(res.returns) >= self.budget:
            return                                                     # DRL alone
        # σ₀ from the eq. 2 loop against the desired initial exploration ε₀
        res.sigma0 = calibrate_sigma(self.policy, self.calibration_observations(agent),
                                     cfg.exploration, self.rng)
        self.es = CMAES(self.policy.head_vector(), res.sigma0, popsize=cfg.popsize,  # μ₀ = θ_a*
                        seed=integer_seed(self.seed, CMAES_STREAM))   # C₀ = I, λ = 4 + ⌊3 ln n⌋
        self.log(f"trial {self.trial} | switch after {len(res.returns)} episodes | "
                 f"n = {self.es.mean.size} | lambda = {self.es.popsize} | sigma0 = {res.sigma0:.4g}")

    def calibration_observations(self, agent) -> np.ndarray:
        """Replay observations for σ₀; for CMA-ES alone (an empty buffer) those of one
        greedy episode of the initial policy, which counts as a CMA-ES-phase episode."""
        res = self.result
        if len(agent.buffer) > 0:
            return agent.buffer.sample(self.cfg.calibration_obs, self.rng).obs
        observations = []

        def act_and_record(obs):
            observations.append(obs)
            return self.policy.act(obs)
        ret = rollout(self.env, act_and_record, episode_seed(self.episode_seeds))
        res.returns.append(ret)
        res.phases.append("cmaes")
        res.best_return = max(res.best_return, ret)
        return np.array(observations)

    # --- phase 2: CMA-ES ----------------------------------------------------------

    def generation_fits(self) -> bool:
        """Whether another generation may start: whole generations within the episode
        budget; with ``cmaes_frames``, while the CMA-ES phase has played fewer frames
        (its last generation may go past them by at most one generation's frames)."""
        if self.es is None:
            return False
        if self.cfg.cmaes_frames is not None:
            return self.cmaes_frames() < self.cfg.cmaes_frames
        return len(self.result.returns) + self.es.popsize * self.cfg.rollouts <= self.budget

    def cmaes_frames(self) -> int:
        """The env steps of the CMA-ES generations played so far."""
        return self.result.cmaes_frames[-1] if self.result.cmaes_frames else 0

    def score(self, X: np.ndarray, seeds: np.ndarray) -> tuple:
        """(returns, frames), both (λ, K): the undiscounted return and the length of each
        candidate head of X (λ, n) played on each of its K env seeds (λ, K), one
        after another."""
        played = np.array([[play_episode(self.env, self.policy.with_head(x).act, int(s))
                            for s in row] for x, row in zip(X, seeds)])     # (λ, K, 2)
        return played[..., 0], played[..., 1].astype(np.int64)

    def run_generation(self, score=None) -> None:
        """Ask, score (K rollouts per candidate; ``score`` default :meth:`score`), tell;
        keep the best policy (a tie goes to the candidate); log the generation."""
        cfg, res, es = self.cfg, self.result, self.es
        X = es.ask()
        seeds = rollout_seeds(self.seed, self.generation, len(X) * cfg.rollouts)
        returns, frames = (score or self.score)(X, seeds.reshape(len(X), cfg.rollouts))
        es.tell(X, [fitness(r) for r in returns])                  # returns, frames: (λ, K)
        res.returns.extend(returns.ravel().tolist())
        res.phases.extend(["cmaes"] * returns.size)
        res.cmaes_frames.append(self.cmaes_frames() + int(frames.sum()))
        means = returns.mean(axis=1)
        if means.max() >= res.best_return:                         # the best policy so far
            res.best_return = float(means.max())
            res.best_policy = self.policy.with_head(X[int(np.argmax(means))])
        self.generation += 1
        self.log(f"trial {self.trial} | episode {len(res.returns)} | cmaes | gen {self.generation} "
                 f"| return {means.mean():.4f} | best {res.best_return:.4f} "
                 f"| step size {es.sigma:.4g}")
        fired = es.stop()
        if fired and not self.stop_reported:
            self.stop_reported = True
            self.log(f"trial {self.trial} | CMA-ES stopping criteria fired at generation "
                     f"{self.generation}: {', '.join(fired)} (the run goes on to its budget)")

    # --- test -------------------------------------------------------------------------

    def test(self) -> None:
        """Greedy evaluation of the best policy on ``test_episodes`` episodes (the same env
        seeds for every policy of the trial)."""
        res = self.result
        ev = evaluate(self.env, res.best_policy.act, self.cfg.test_episodes,
                      seed=integer_seed(self.seed, TEST_STREAM))
        res.test_mean, res.test_std = ev.mean, ev.std
        self.log(f"trial {self.trial} | test over {self.cfg.test_episodes} episodes: "
                 f"{ev.mean:.4f} ± {ev.std:.4f}")
