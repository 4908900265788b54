"""The two-phase method of [dB20] sec. 4: DRL → switch → CMA-ES → test.

1. **Gradient-based phase.** DDPG or DQN with parameter-space noise for
   ``switch_episode`` episodes (:mod:`mini_drlcma.ddpg`, :mod:`mini_drlcma.dqn`).
2. **Switch.** Restore θ*, the (perturbed) parameters of the episode with the
   highest undiscounted return so far ([dB20] sec. 4.4). Freeze the encoder
   θ_s; the critic is no longer used.
3. **Gradient-free phase.** CMA-ES on the head θ_a with μ₀ = θ_a*, C₀ = I and
   σ₀ from the eq. 2 loop run to the desired initial action-space exploration
   ε₀ on replay observations ([dB20] sec. 4.4). A candidate's fitness is the
   mean undiscounted return of K rollouts; CMA-ES minimises −fitness.
4. **Test.** The best policy seen (by training return; a tie goes to the CMA-ES
   candidate, whose return is a mean of K rollouts) is evaluated greedily
   on ``test_episodes`` episodes.

With ``distill_hidden`` (DQN on images, [dB20] sec. 5) the switch also trains a
new policy head with one hidden layer by KL divergence to θ*'s head
(:mod:`mini_drlcma.distill`); CMA-ES then tunes its last layer only.

Every episode of either phase counts towards the ``episodes`` budget (or, with
``cmaes_episodes``, the CMA-ES phase has a budget of its own; a DRL phase also
ends when the agent reaches its ``max_steps``). CMA-ES
only runs whole generations: budget left over that cannot hold one more
generation (λ·K episodes) is not used. ``switch_episode = 0`` is CMA-ES alone
(its σ₀ calibrated on the observations of one greedy episode of the initial
policy, which counts as an episode); ``switch_episode ≥ episodes`` is DRL alone.

Candidates are scored through any ``concurrent.futures.Executor``; every
rollout's env seed is derived from (seed, generation, candidate, rollout)
before dispatch, so results do not depend on the number of workers.

Differences from the paper
--------------------------
1. The paper does not say how an episode budget is split at its end; here
   a partial CMA-ES generation is never started.
2. CMA-ES runs on a budget only: when one of its stopping criteria fires
   the progress output says so once, and the run goes on.
3. ``head_layers`` (off by default) is an addition: the paper tunes every
   actor parameter on Magman; with it CMA-ES tunes only the actor's last
   layers, the first ones frozen as the encoder θ_s.
4. ``cmaes_x0``, ``calibration_sigma``, ``buffer_topup`` and
   ``cmaes_alone_start`` reproduce what the authors' released code does at
   the switch; ``config.PRESETS["released-code"]`` turns them on together
   with the DDPG options of the same kind (``ddpg.py`` difference 5).
"""

from __future__ import annotations

import atexit
import hashlib
import json
import os
import time

import gymnasium as gym
import numpy as np

from . import check_minatar
from .cmaes import CMAES
from .config import FinetuneConfig
from .ddpg import DDPG, top_up
from .distill import distill_head
from .dqn import DQN
from .evaluate import evaluate, rollout
from .learner import episode_seed
from .mlp import flatten
from .param_noise import calibrate_sigma
from .policy import Policy, save_npz_atomic, split_head
from .results import TrialResult

# The seed streams of a trial: np.random.default_rng([seed, STREAM]). Each kind
# of randomness has its own, so changing one part of the method leaves the
# numbers of the others alone.
AGENT_STREAM = 1         # the DRL agent: initial weights, minibatches, parameter noise, σ₀
EPISODE_SEED_STREAM = 2  # env seeds of the DRL-phase episodes
CMAES_STREAM = 3         # CMA-ES's own sampling
TEST_STREAM = 4          # env seeds of the test episodes
ROLLOUT_STREAM = 7       # env seeds of a generation's rollouts: SeedSequence([seed, 7, generation])

def make_env(cfg: FinetuneConfig):
    """The run's environment; the algorithm must match its action space."""
    check_minatar(cfg.env_id)
    env = gym.make(cfg.env_id, **dict(cfg.env_kwargs))
    discrete = isinstance(env.action_space, gym.spaces.Discrete)
    if (cfg.algo == "dqn") != discrete:
        raise TypeError(f"algo {cfg.algo!r} does not fit the action space {env.action_space} "
                        f"of {cfg.env_id}: use 'dqn' for Discrete, 'ddpg' for Box")
    return env


def fitness(returns) -> float:
    """CMA-ES minimises: the fitness of a candidate is −(mean undiscounted return)."""
    return -float(np.mean(returns))


def rollout_seeds(seed: int, generation: int, n: int) -> np.ndarray:
    """The env seeds of one generation's rollouts, fixed before dispatch."""
    return np.random.SeedSequence([seed, ROLLOUT_STREAM, generation]).generate_state(n) % (2**31 - 1)


_ENVS = {}  # one env per (id, kwargs) in each worker process
# freed at exit while pymunk can still free its spaces (once its module globals are
# gone at interpreter shutdown, each space left prints an "Exception ignored" traceback)
atexit.register(_ENVS.clear)


def score_candidate(cfg_json: str, policy: Policy, head: np.ndarray, seeds) -> list:
    """Undiscounted returns of the policy with head θ_a = ``head``, one per seed."""
    if cfg_json not in _ENVS:
        _ENVS[cfg_json] = make_env(FinetuneConfig.from_json(cfg_json))
    env, act = _ENVS[cfg_json], policy.with_head(head).act
    return [rollout(env, act, int(s)) for s in seeds]


def score_generation(cfg, policy, X, seeds, executor, generation, trial) -> np.ndarray:
    """Returns (λ, K) for the candidates X (λ, n); any worker error names its candidate."""
    cfg_json, seeds = cfg.to_json(), seeds.reshape(len(X), cfg.rollouts)
    if executor is not None:  # dispatch all, then collect in order
        futures = [executor.submit(score_candidate, cfg_json, policy, X[i], seeds[i])
                   for i in range(len(X))]
    returns = []
    for i in range(len(X)):
        try:
            returns.append(futures[i].result() if executor is not None
                           else score_candidate(cfg_json, policy, X[i], seeds[i]))
        except Exception as err:
            raise RuntimeError(f"trial {trial}, generation {generation}: candidate {i} "
                               f"failed: {err!r}") from err
    return np.array(returns)


class Trial:
    """One run of the method, step by step, with checkpoints (:meth:`save`, :meth:`load`)."""

    def __init__(self, cfg: FinetuneConfig, seed: int = 0, trial: int = 0, log=None):
        self.cfg, self.seed, self.trial = cfg, seed, trial
        self.log = log or (lambda line: None)
        self.env = make_env(cfg)
        self.result = TrialResult()
        self.es, self.policy, self.generation = None, None, 0
        self.stop_reported = False

    # --- phase 1: DRL -------------------------------------------------------

    def run_drl(self) -> None:
        """Play the DRL episodes (at most ``switch_episode``), then :meth:`switch`."""
        cfg, res = self.cfg, self.result
        self.rng = np.random.default_rng([self.seed, AGENT_STREAM])
        self.episode_seeds = np.random.default_rng([self.seed, EPISODE_SEED_STREAM])
        agent_cls, agent_cfg = (DDPG, cfg.ddpg) if cfg.algo == "ddpg" else (DQN, cfg.dqn)
        agent = agent_cls(self.env, agent_cfg, self.rng)
        for episode in range(min(cfg.switch_episode, cfg.episodes)):
            ret = agent.run_episode(episode_seed(self.episode_seeds))
            if ret is None:  # the agent's max_steps: the DRL phase ends (this episode unfinished)
                break
            res.returns.append(ret)
            res.phases.append("drl")
            res.drl_frames.append(agent.history.steps)
            best = agent.history.best_return
            self.log(f"trial {self.trial} | episode {episode + 1} | drl | return {ret:.4f} | "
                     + (f"best {best:.4f}" if np.isfinite(best) else "warm-up")
                     + f" | noise sigma {agent.adaptive_sigma.sigma:.4g}")
        self.switch(agent)

    # --- the switch ------------------------------------------------------------------

    def switch(self, agent) -> None:
        """The switch of [dB20] sec. 4.4: restore θ*, freeze the encoder θ_s, find σ₀,
        start CMA-ES at θ* (or at the calibration's last perturbation)."""
        cfg, res, h = self.cfg, self.result, agent.history
        self.policy = h.best_policy if h.best_policy is not None else agent.policy()  # θ*
        if cfg.test_stages:
            self.test_stage("drl final", agent.policy())
            self.test_stage("drl", self.policy)
        if cfg.distill_hidden is not None:
            self.distill(agent)
        if cfg.buffer_topup:
            top_up(agent, self.policy.head_params, cfg.buffer_topup, self.episode_seeds)
        if cfg.head_layers is not None:  # freeze the first layers as the encoder θ_s
            self.policy = split_head(self.policy, cfg.head_layers)
        res.best_return, res.best_policy = h.best_return, self.policy
        if len(res.returns) >= self.budget():
            return  # DRL alone
        x0 = self.policy.head_vector()
        if len(res.returns) == 0 and cfg.cmaes_alone_start == "zero":
            x0, res.sigma0 = np.zeros_like(x0, dtype=np.float64), cfg.exploration
        else:
            # σ₀: the eq. 2 loop against the desired initial exploration ε₀   [dB20 sec. 4.4]
            calib = calibrate_sigma(self.policy, self._calibration_observations(agent),
                                    cfg.exploration, self.rng, sigma=cfg.calibration_sigma)
            res.sigma0 = cfg.sigma0 or calib.sigma
            if cfg.cmaes_x0 == "perturbation":
                x0 = flatten(calib.last_perturbation)
        self.es = CMAES(x0, res.sigma0, popsize=cfg.popsize, diagonal=cfg.sep,
                        seed=int(np.random.default_rng([self.seed, CMAES_STREAM]).integers(2**31)))
        self.log(f"trial {self.trial} | switch after {len(res.returns)} episodes | "
                 f"n = {self.es.mean.size} | lambda = {self.es.popsize} | sigma0 = {res.sigma0:.4g}")

    def distill(self, agent) -> None:
        """θ*'s head distilled into one with a hidden layer ([dB20] sec. 5); the hidden
        layer joins the frozen encoder, CMA-ES will tune the last layer."""
        cfg, buffer = self.cfg, agent.buffer
        idx = self.rng.choice(len(buffer), min(cfg.distill_obs, len(buffer)), replace=False)
        result = distill_head(self.policy, buffer.obs[idx], cfg.distill_hidden,
                              cfg.distill_steps, cfg.distill_lr, self.rng)
        self.policy, self.result.distill_agreement = result.policy, result.agreement
        self.log(f"trial {self.trial} | distilled head ({cfg.distill_hidden} hidden units): "
                 f"greedy action agrees with θ*'s head on {100 * result.agreement:.2f} % of "
                 f"held-out replay observations, KL {result.loss:.4g}")
        if cfg.test_stages:
            self.test_stage("distilled", self.policy)

    def _calibration_observations(self, agent) -> np.ndarray:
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
        cfg = self.cfg
        if cfg.cmaes_episodes is None:
            return cfg.episodes
        return len(self.result.drl_frames) + cfg.cmaes_episodes

    def generation_fits(self) -> bool:
        return (self.es is not None and len(self.result.returns)
                + self.es.popsize * self.cfg.rollouts <= self.budget())

    def run_generation(self, executor=None) -> None:
        """Ask, score (K rollouts per candidate), tell; log every episode."""
        cfg, res, es = self.cfg, self.result, self.es
        X = es.ask()
        seeds = rollout_seeds(self.seed, self.generation, len(X) * cfg.rollouts)
        returns = score_generation(cfg, self.policy, X, seeds, executor, self.generation, self.trial)
        es.tell(X, [fitness(r) for r in returns])
        res.returns.extend(returns.ravel().tolist())
        res.phases.extend(["cmaes"] * returns.size)
        means = returns.mean(axis=1)
        if means.max() >= res.best_return:  # a tie goes to the candidate (a mean of K rollouts)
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

    # --- checkpoints ---------------------------------------------------------------------

    def save(self, path, wall_seconds: float) -> None:
        """Everything needed to continue after the switch, atomically to ``path`` (.npz)."""
        res = self.result
        arrays = {f"policy/{k}": v for k, v in self.policy.to_arrays().items()}
        arrays.update({f"best/{k}": v for k, v in res.best_policy.to_arrays().items()})
        arrays.update({f"es/{k}": v for k, v in self.es.state_dict().items()})
        arrays.update(config=self.cfg.to_json(), seed=self.seed, trial=self.trial,
                      generation=self.generation, returns=np.array(res.returns),
                      phases=np.array(res.phases), best_return=res.best_return,
                      sigma0=res.sigma0, wall_seconds=wall_seconds,
                      distill_agreement=res.distill_agreement,
                      stage_tests=json.dumps(res.stage_tests), drl_frames=np.array(res.drl_frames))
        save_npz_atomic(path, arrays)

    @classmethod
    def load(cls, path, cfg: FinetuneConfig, log=None) -> tuple:
        """A trial continued from :meth:`save`'s file; returns (trial, wall seconds so far).

        Raises ValueError if the file is unreadable or belongs to another config.
        """
        try:
            with np.load(path, allow_pickle=False) as f:
                data = {k: f[k] for k in f.files}
            saved_cfg = str(data["config"])
        except Exception as err:
            raise ValueError(f"cannot read checkpoint {path}: {err}") from err
        if saved_cfg != cfg.to_json():
            raise ValueError(f"checkpoint {path} was written by a run with another configuration")
        t = cls(cfg, int(data["seed"]), int(data["trial"]), log)
        part = lambda prefix: {k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)}  # noqa: E731
        t.policy = Policy.from_arrays(part("policy/"))
        t.es = CMAES.from_state_dict(part("es/"))
        t.generation = int(data["generation"])
        res = t.result
        res.returns, res.phases = data["returns"].tolist(), data["phases"].tolist()
        res.best_return, res.sigma0 = float(data["best_return"]), float(data["sigma0"])
        res.best_policy = Policy.from_arrays(part("best/"))
        res.distill_agreement = float(data["distill_agreement"])
        res.stage_tests = json.loads(str(data["stage_tests"]))
        res.drl_frames = data["drl_frames"].tolist()
        return t, float(data["wall_seconds"])

    # --- test -------------------------------------------------------------------------

    def _evaluate(self, policy):
        """Greedy returns of ``policy`` on the ``test_episodes`` test episodes (the same
        env seeds for every policy of the trial)."""
        return evaluate(self.env, policy.act, self.cfg.test_episodes,
                        seed=int(np.random.default_rng([self.seed, TEST_STREAM]).integers(2**31)))

    def test_stage(self, stage: str, policy) -> None:
        """``test_stages``: the test of one stage's policy, kept in ``stage_tests``."""
        ev = self._evaluate(policy)
        self.result.stage_tests[stage] = [ev.mean, ev.std]
        self.log(f"trial {self.trial} | test of {stage} over {self.cfg.test_episodes} episodes: "
                 f"{ev.mean:.4f} ± {ev.std:.4f}")

    def test(self) -> None:
        """Greedy evaluation of the best policy on ``test_episodes`` episodes."""
        res = self.result
        ev = self._evaluate(res.best_policy)
        res.test_mean, res.test_std = ev.mean, ev.std
        self.log(f"trial {self.trial} | test over {self.cfg.test_episodes} episodes: "
                 f"{ev.mean:.4f} ± {ev.std:.4f}")


def checkpoint_generation(path) -> int:
    """The CMA-ES generation a checkpoint written by :meth:`Trial.save` resumes from."""
    with np.load(path, allow_pickle=False) as f:
        return int(f["generation"])


def run_trial(cfg: FinetuneConfig, seed: int = 0, executor=None, trial: int = 0,
              log=None, checkpoint=None, resume: bool = False) -> TrialResult:
    """DRL → switch → CMA-ES → test. Returns the :class:`TrialResult`.

    With a ``checkpoint`` path, the trial's state is written there at the
    switch and every ``cfg.checkpoint_every`` generations; with ``resume``
    and an existing checkpoint, the trial continues from it (bit-identical
    results). A trial interrupted before the switch restarts from scratch.
    """
    start = time.perf_counter()
    if resume and checkpoint is not None and os.path.exists(checkpoint):
        t, before = Trial.load(checkpoint, cfg, log)
        start -= before
    else:
        t = Trial(cfg, seed, trial, log)
        t.run_drl()
        if checkpoint is not None and t.es is not None:
            t.save(checkpoint, time.perf_counter() - start)
    while t.generation_fits():
        t.run_generation(executor)
        if checkpoint is not None and t.generation % cfg.checkpoint_every == 0:
            t.save(checkpoint, time.perf_counter() - start)
    if cfg.test_stages and t.es is not None:  # CMA-ES's final mean, not a lucky candidate
        t.test_stage("cmaes mean", t.policy.with_head(t.es.mean))
    t.test()
    t.result.wall_seconds = time.perf_counter() - start
    if t.es is not None:
        t.result.cmaes_sha256 = cmaes_digest(t.es)
    return t.result


def cmaes_digest(es: CMAES) -> str:
    """SHA-256 of CMA-ES's state (mean, σ, C, paths): two runs that agree on it agree
    bit for bit, beyond the returns they printed."""
    h = hashlib.sha256()
    for array in (es.mean, np.array(es.sigma), es.C, es.p_sigma, es.p_c):
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()
