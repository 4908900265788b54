"""The two-phase method of [dB20] sec. 4: DRL → switch → CMA-ES → test.

:func:`run_method` is the method on one screen; :class:`Trial` holds its
steps, each a method a variant may override
(:mod:`mini_drlcma.variants.released_code`, :mod:`mini_drlcma.variants.pixels`,
:mod:`mini_drlcma.variants.additions`):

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


def run_method(trial: "Trial", score=None, after_step=None, agent=None) -> TrialResult:
    """One trial of [dB20] sec. 4: DRL → switch → CMA-ES → test.

    ``score(X, seeds)`` plays a generation's candidates (default: one after
    another in this process, :meth:`Trial.score`); ``after_step(trial)`` runs
    after the switch and after every generation (checkpoints). ``agent``: a
    learner to go on with instead of a new one (a branch's copy, whose DRL
    episodes the trial already holds). A trial restored from a checkpoint has
    switched already and continues with CMA-ES.
    """
    if not trial.switched:
        agent = agent or trial.make_agent()
        trial.drl_phase(agent)       # 1. DRL with parameter noise, θ* kept
        trial.switch(agent)          # 2. restore θ*, freeze θ_s, σ₀, CMA-ES at θ*
        if after_step is not None:
            after_step(trial)
    while trial.generation_fits():   # 3. CMA-ES on θ_a, whole generations within the budget
        trial.run_generation(score)
        if after_step is not None:
            after_step(trial)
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
    """One run of the method, step by step (see :func:`run_method`)."""

    def __init__(self, cfg: FinetuneConfig, seed: int = 0, trial: int = 0, log=None):
        self.cfg, self.seed, self.trial = cfg, seed, trial
        self.log = log or (lambda line: None)
        self.env = make_env(cfg)
        self.result = TrialResult()
        self.rng = stream(seed, AGENT_STREAM)                  # agent, noise, σ₀
        self.episode_seeds = stream(seed, EPISODE_SEED_STREAM)
        self.es, self.policy, self.generation = None, None, 0
        self.switched, self.stop_reported = False, False

    # --- phase 1: DRL -------------------------------------------------------

    def make_agent(self):
        """The gradient-based learner: DDPG for Box actions, DQN for Discrete."""
        if self.cfg.algo == "ddpg":
            return DDPG(self.env, self.cfg.ddpg, self.rng)
        return DQN(self.env, self.cfg.dqn, self.rng)

    def drl_length(self) -> int:
        """The number of DRL episodes before the switch."""
        return min(self.cfg.switch_episode, self.cfg.episodes)

    def drl_phase(self, agent, until: int | None = None) -> None:
        """Train ``agent`` until ``until`` DRL episodes are done (default: the switch,
        :meth:`drl_length`), or until it reaches its ``max_steps``; every episode is logged."""
        res = self.result
        until = self.drl_length() if until is None else until

        def record(_, ret):
            res.returns.append(ret)
            res.phases.append("drl")
            res.drl_frames.append(agent.history.steps)
            best = agent.history.best_return
            self.log(f"trial {self.trial} | episode {len(res.returns)} | drl | return {ret:.4f} | "
                     + (f"best {best:.4f}" if np.isfinite(best) else "warm-up")
                     + f" | noise sigma {agent.adaptive_sigma.sigma:.4g}")
        drl_episodes(agent, until - len(res.returns), self.episode_seeds, record)

    # --- the switch [dB20 sec. 4.4] ------------------------------------------------

    def switch(self, agent) -> None:
        """Restore θ*, freeze the encoder θ_s, find σ₀, start CMA-ES at θ_a*."""
        res, history = self.result, agent.history
        self.policy = history.best_policy or agent.policy()            # θ*
        if self.cfg.test_stages:
            self.test_stage("drl final", agent.policy())
            self.test_stage("drl", self.policy)
        self.policy = self.freeze_encoder(self.policy, agent)          # θ_s frozen
        res.best_return, res.best_policy = history.best_return, self.policy
        res.switch_return = history.best_return
        self.switched = True
        if len(res.returns) >= self.budget():
            return                                                     # DRL alone
        x0, res.sigma0 = self.initial_distribution(agent)              # μ₀ = θ_a*, σ₀
        self.es = self.make_es(x0, res.sigma0)                         # C₀ = I
        self.log(f"trial {self.trial} | switch after {len(res.returns)} episodes | "
                 f"n = {self.es.mean.size} | lambda = {self.es.popsize} | sigma0 = {res.sigma0:.4g}")

    def freeze_encoder(self, policy, agent):
        """θ* as encoder θ_s (frozen) and head θ_a (for CMA-ES): the whole actor is the
        head on Magman; ``head_layers`` keeps only its last layers."""
        if self.cfg.head_layers is None:
            return policy
        return split_head(policy, self.cfg.head_layers)

    def initial_distribution(self, agent) -> tuple:
        """(μ₀, σ₀): μ₀ = θ_a*, and σ₀ from the eq. 2 loop against the desired initial
        exploration ε₀ on replay observations [dB20 sec. 4.4]."""
        calibration = calibrate_sigma(self.policy, self.calibration_observations(agent),
                                      self.cfg.exploration, self.rng)
        return self.policy.head_vector(), calibration.sigma

    def make_es(self, x0: np.ndarray, sigma0: float) -> CMAES:
        """CMA-ES at mean x0 with step size σ₀ and C₀ = I (λ = 4 + ⌊3 ln n⌋ by default)."""
        return CMAES(x0, sigma0, popsize=self.cfg.popsize,
                     seed=integer_seed(self.seed, CMAES_STREAM))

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

    def budget(self) -> int:
        """The number of episodes the trial may use: ``episodes``, or the DRL episodes
        plus ``cmaes_episodes``."""
        if self.cfg.cmaes_episodes is None:
            return self.cfg.episodes
        return len(self.result.drl_frames) + self.cfg.cmaes_episodes

    def generation_fits(self) -> bool:
        """Whether another generation may start: whole generations within the episode
        budget; with ``cmaes_frames``, while the CMA-ES phase has played fewer frames
        (its last generation may go past them by at most one generation's frames)."""
        if self.es is None:
            return False
        if self.cfg.cmaes_frames is not None:
            return self.cmaes_frames() < self.cfg.cmaes_frames
        return len(self.result.returns) + self.es.popsize * self.cfg.rollouts <= self.budget()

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
        """Ask, score (K rollouts per candidate), tell; log the generation."""
        cfg, res, es = self.cfg, self.result, self.es
        X = es.ask()
        seeds = rollout_seeds(self.seed, self.generation, len(X) * cfg.rollouts)
        returns, frames = (score or self.score)(X, seeds.reshape(len(X), cfg.rollouts))
        es.tell(X, [fitness(r) for r in returns])                  # returns, frames: (λ, K)
        res.returns.extend(returns.ravel().tolist())
        res.phases.extend(["cmaes"] * returns.size)
        res.cmaes_frames.append(self.cmaes_frames() + int(frames.sum()))
        means = returns.mean(axis=1)
        self.keep_best(X, means)
        self.generation += 1
        self.log(f"trial {self.trial} | episode {len(res.returns)} | cmaes | gen {self.generation} "
                 f"| return {means.mean():.4f} | best {res.best_return:.4f} "
                 f"| step size {es.sigma:.4g}")
        fired = es.stop()
        if fired and not self.stop_reported:
            self.stop_reported = True
            self.log(f"trial {self.trial} | CMA-ES stopping criteria fired at generation "
                     f"{self.generation}: {', '.join(fired)} (the run goes on to its budget)")

    def keep_best(self, X: np.ndarray, means: np.ndarray) -> None:
        """The best policy so far: a generation's best candidate if its mean return is at
        least the best so far (a tie goes to the candidate)."""
        res = self.result
        if means.max() >= res.best_return:
            res.best_return = float(means.max())
            res.best_policy = self.policy.with_head(X[int(np.argmax(means))])

    # --- test -------------------------------------------------------------------------

    def _evaluate(self, policy):
        """Greedy returns of ``policy`` on the ``test_episodes`` test episodes (the same
        env seeds for every policy of the trial)."""
        return evaluate(self.env, policy.act, self.cfg.test_episodes,
                        seed=integer_seed(self.seed, TEST_STREAM))

    def test_stage(self, stage: str, policy) -> None:
        """``test_stages``: the test of one stage's policy, kept in ``stage_tests``."""
        ev = self._evaluate(policy)
        self.result.stage_tests[stage] = [ev.mean, ev.std]
        self.log(f"trial {self.trial} | test of {stage} over {self.cfg.test_episodes} episodes: "
                 f"{ev.mean:.4f} ± {ev.std:.4f}")

    def test(self) -> None:
        """Greedy evaluation of the best policy on ``test_episodes`` episodes (with
        ``test_stages``, CMA-ES's final mean first: the search's result, not a lucky
        candidate)."""
        res = self.result
        if self.cfg.test_stages and self.es is not None:
            self.test_stage("cmaes mean", self.policy.with_head(self.es.mean))
        ev = self._evaluate(res.best_policy)
        res.test_mean, res.test_std = ev.mean, ev.std
        self.log(f"trial {self.trial} | test over {self.cfg.test_episodes} episodes: "
                 f"{ev.mean:.4f} ± {ev.std:.4f}")
