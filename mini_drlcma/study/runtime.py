"""What a trial needs around the method: its variant's classes, worker processes,
checkpoints.

- :data:`VARIANTS`: each configuration class and the :class:`Trial` class that
  runs it (the paper's first); :func:`config_to_json` writes any of them,
  :func:`config_from_json` reads it back.
- :func:`run_trial`: the steps of :func:`~mini_drlcma.finetune.run_method` with a wall
  clock, a checkpoint at the switch and every :data:`CHECKPOINT_EVERY`
  generations, ``resume`` from it, and each CMA-ES generation played in
  lockstep (:func:`lockstep_score`), in worker processes when an ``executor``
  is given.
- :func:`make_pool`, :func:`stop_workers`: worker processes with one BLAS thread each,
  that leave Ctrl-C to the main process, and their end.
- :func:`save_checkpoint` / :func:`load_checkpoint`: everything needed to
  continue a trial after its switch, bit for bit (CMA-ES's part:
  :func:`cmaes_state` / :func:`cmaes_from_state`).
- :data:`PRESETS`: the named configurations of ``--preset``.
"""

from __future__ import annotations

import atexit
import dataclasses
import hashlib
import json
import multiprocessing
import os
import signal
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from .. import check_minatar
from ..cmaes import CMAES
from ..config import FinetuneConfig
from ..finetune import Trial, TrialResult, make_env
from ..policy import Policy
from ..variants.additions import AdditionsConfig, AdditionsTrial
from ..variants.cem_rl import CEMRLConfig, CEMRLTrial
from ..variants.guided_cmaes import GuidedConfig, GuidedTrial
from ..variants.pixels import MINATAR_BREAKOUT, PixelConfig, PixelTrial
from ..variants.released_code import RELEASED_CODE, ReleasedCodeConfig, ReleasedCodeTrial
from ..variants.sep_cmaes import SepCMAES
from ..variants.shaped_exploration import ShapedConfig, ShapedTrial
from ..variants.srl import MINATAR_BREAKOUT_SRL, SRLConfig, SRLTrial
from .cli import DamagedFile
from .lockstep import lockstep_episodes
from .results import policy_arrays, policy_from_arrays, save_npz_atomic

CHECKPOINT_EVERY = 10    # CMA-ES generations between checkpoints (with an output folder)

VARIANTS = {"paper": (FinetuneConfig, Trial), "additions": (AdditionsConfig, AdditionsTrial),
            "released-code": (ReleasedCodeConfig, ReleasedCodeTrial),
            "pixels": (PixelConfig, PixelTrial), "srl": (SRLConfig, SRLTrial),
            "shaped-exploration": (ShapedConfig, ShapedTrial),
            "guided-cmaes": (GuidedConfig, GuidedTrial), "cem-rl": (CEMRLConfig, CEMRLTrial)}
# Variants whose state past the switch is more than a checkpoint holds (a critic that
# learns on, its replay buffer, the CEM): they run without checkpoints, and a resumed
# run restarts them from the first episode.
NOT_CHECKPOINTED = ("guided-cmaes", "cem-rl")


def config_to_json(cfg: FinetuneConfig) -> str:
    """The config as JSON, with its variant's name (for checkpoints, summaries and
    worker processes)."""
    return json.dumps({"variant": cfg.variant, **dataclasses.asdict(cfg)}, sort_keys=True)


def config_from_json(text: str) -> FinetuneConfig:
    """The configuration written by :func:`config_to_json`, of whichever variant it is."""
    d = json.loads(text)
    variant = d.pop("variant", "paper")
    if variant not in VARIANTS:
        raise ValueError(f"unknown variant {variant!r} (known: {', '.join(VARIANTS)})")
    cls = VARIANTS[variant][0]
    d["env_kwargs"] = tuple(tuple(kv) for kv in d["env_kwargs"])
    for field in dataclasses.fields(cls):
        if dataclasses.is_dataclass(field.default):   # ddpg, dqn: of the default's class
            d[field.name] = type(field.default)(**{
                k: tuple(v) if isinstance(v, list) else v for k, v in d[field.name].items()})
    return cls(**d)


def make_trial(cfg: FinetuneConfig, seed: int = 0, trial: int = 0, log=None) -> Trial:
    """A trial of ``cfg``'s variant (a MinAtar id without MinAtar: an error saying how to
    install it)."""
    check_minatar(cfg.env_id)
    return VARIANTS[cfg.variant][1](cfg, seed, trial, log)


# --- scoring in worker processes ------------------------------------------------

_ENVS = {}  # the envs of each configuration, in each process
# freed at exit while pymunk can still free its spaces (once its module globals are
# gone at interpreter shutdown, each space left prints an "Exception ignored" traceback)
atexit.register(_ENVS.clear)


def envs_of(cfg_json: str, count: int) -> list:
    """At least ``count`` envs of the configuration, made once per process and kept."""
    envs = _ENVS.setdefault(cfg_json, [])
    while len(envs) < count:
        envs.append(make_env(config_from_json(cfg_json)))
    return envs


def score_chunk(cfg_json: str, policy: Policy, X: np.ndarray, seeds: np.ndarray) -> tuple:
    """(returns, frames), both (c, K), of c candidates X (c, n), played in lockstep (in a
    worker or here)."""
    return lockstep_episodes(envs_of(cfg_json, seeds.size), policy, X, seeds)


def lockstep_score(trial: Trial, executor=None, chunks: int = 2):
    """A ``score(X, seeds)`` for :meth:`Trial.run_generation`: the generation in lockstep
    (:mod:`mini_drlcma.study.lockstep`), in this process, or with an ``executor`` split into
    ``chunks`` chunks of candidates, one per worker (the same numbers: each episode's
    arithmetic does not depend on the others). An error names the candidates of its chunk."""
    cfg_json = config_to_json(trial.cfg)

    def score(X, seeds):
        if executor is None:
            return score_chunk(cfg_json, trial.policy, X, seeds)
        parts = np.array_split(np.arange(len(X)), chunks)
        futures = [(c, executor.submit(score_chunk, cfg_json, trial.policy, X[c], seeds[c]))
                   for c in parts if c.size]
        parts = []
        for c, future in futures:
            try:
                parts.append(future.result())
            except Exception as err:
                raise RuntimeError(f"trial {trial.trial}, generation {trial.generation}: "
                                   f"candidates {c[0]}–{c[-1]} failed: {err!r}") from err
        returns, frames = zip(*parts)
        return np.concatenate(returns), np.concatenate(frames)
    return score


# --- worker processes ---------------------------------------------------------

BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the main process, which stops them (no tracebacks)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def make_pool(workers: int) -> ProcessPoolExecutor:
    """Worker processes with one BLAS thread each (set before they import NumPy)."""
    for var in BLAS_THREAD_VARS:
        os.environ[var] = "1"
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_ignore_sigint)


def stop_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and end the running worker processes."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def stop_workers_and_exit(pool: ProcessPoolExecutor) -> None:
    """A trial worker's SIGTERM handler: end its candidate workers, then itself. (Not
    ``pool.shutdown``: the handler may run inside ``pool.submit``, which holds the lock
    that ``shutdown`` takes.)"""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=2)
    os._exit(143)


# --- one trial, with checkpoints ---------------------------------------------------

def run_trial(cfg: FinetuneConfig, seed: int = 0, executor=None, trial: int = 0,
              log=None, checkpoint=None, resume: bool = False, workers: int = 2,
              checkpoint_every: int = CHECKPOINT_EVERY) -> TrialResult:
    """DRL → switch → CMA-ES → test (:func:`~mini_drlcma.finetune.run_method`).

    With a ``checkpoint`` path, the trial's state is written there at the
    switch and every ``checkpoint_every`` generations; with ``resume``
    and an existing checkpoint, the trial continues from it (bit-identical
    results). A trial interrupted before the switch restarts from scratch. With an
    ``executor``, each generation is split into ``workers`` chunks of candidates.
    A variant of :data:`NOT_CHECKPOINTED` runs without checkpoints.
    """
    start, switched = time.perf_counter(), False
    if cfg.variant in NOT_CHECKPOINTED:
        checkpoint = None
    if resume and checkpoint is not None and os.path.exists(checkpoint):
        t, before = load_checkpoint(checkpoint, cfg, log)
        start, switched = start - before, True
    else:
        t = make_trial(cfg, seed, trial, log)
    return run_to_end(t, lockstep_score(t, executor, workers), checkpoint, start, switched,
                      checkpoint_every)


def run_to_end(t: Trial, score, checkpoint=None, start=None, switched=False,
               checkpoint_every: int = CHECKPOINT_EVERY) -> TrialResult:
    """The steps of :func:`~mini_drlcma.finetune.run_method` with what is kept around
    them: a checkpoint at the switch and every ``checkpoint_every`` generations, each
    generation scored by ``score`` (lockstep), the wall clock since ``start``, CMA-ES's
    digest. A trial that has ``switched`` already (restored from a checkpoint, or a
    branch) goes on with CMA-ES."""
    start = time.perf_counter() if start is None else start

    def save():
        if checkpoint is not None and t.es is not None \
                and t.generation % checkpoint_every == 0:
            save_checkpoint(t, checkpoint, time.perf_counter() - start)
    if not switched:
        agent = t.make_agent()
        t.drl_phase(agent)           # 1.
        t.switch(agent)              # 2.
        save()
    while t.generation_fits():       # 3.
        t.run_generation(score)
        save()
    t.test()                         # 4.
    result = t.result
    result.wall_seconds = time.perf_counter() - start
    if t.es is not None:
        result.cmaes_sha256 = cmaes_digest(t.es)
    return result


def cmaes_digest(es) -> str:
    """SHA-256 of CMA-ES's state (mean, σ, C, paths), or of CEM-RL's CEM (mean,
    variances): two runs that agree on it agree bit for bit, beyond the returns they
    printed."""
    h = hashlib.sha256()
    state = ((es.mean, np.array(es.sigma), es.C, es.p_sigma, es.p_c) if isinstance(es, CMAES)
             else (es.mean, es.variances))
    for array in state:
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


CMAES_ARRAYS = ("mean", "C", "B", "D", "p_sigma", "p_c", "best_x")


def cmaes_state(es: CMAES) -> dict:
    """All of CMA-ES's changing state as arrays and plain numbers/strings (no pickle needed)."""
    d = {k: getattr(es, k).copy() for k in CMAES_ARRAYS if getattr(es, k) is not None}
    d.update(sigma=es.sigma, generation=es.generation, evaluations=es.evaluations,
             diagonal=isinstance(es, SepCMAES), eigen_generation=es.eigen_generation, best_f=es.best_f,
             popsize=es.popsize, f_history=np.array(es.f_history),
             options=json.dumps(es.options), rng_state=json.dumps(es.rng.bit_generator.state))
    if es.pending is not None:
        d["asked_X"], d["asked_Y"] = es.pending[0].copy(), es.pending[1].copy()
    return d


def cmaes_from_state(d: dict) -> CMAES:
    """A CMAES (or SepCMAES) whose next ask/tell are bit-identical to the saved one's."""
    cls = SepCMAES if bool(d.get("diagonal", False)) else CMAES
    es = cls(np.asarray(d["mean"]), float(d["sigma"]), popsize=int(d["popsize"]),
             **json.loads(str(d["options"])))
    for k in CMAES_ARRAYS:
        if k in d:
            setattr(es, k, np.array(d[k], dtype=np.float64))
    es.sigma, es.best_f = float(d["sigma"]), float(d["best_f"])
    es.generation, es.evaluations = int(d["generation"]), int(d["evaluations"])
    es.eigen_generation = int(d["eigen_generation"])
    es.f_history = [float(v) for v in np.asarray(d["f_history"])]
    es.rng.bit_generator.state = json.loads(str(d["rng_state"]))
    if "asked_X" in d:
        es.pending = (d["asked_X"], d["asked_Y"])
    return es


def save_checkpoint(t: Trial, path, wall_seconds: float) -> None:
    """Everything needed to continue ``t`` after its switch, atomically to ``path`` (.npz)."""
    res = t.result
    arrays = {f"policy/{k}": v for k, v in policy_arrays(t.policy).items()}
    arrays.update({f"best/{k}": v for k, v in policy_arrays(res.best_policy).items()})
    arrays.update({f"es/{k}": v for k, v in cmaes_state(t.es).items()})
    arrays.update(config=config_to_json(t.cfg), seed=t.seed, trial=t.trial,
                  generation=t.generation, budget=t.budget, returns=np.array(res.returns),
                  phases=np.array(res.phases), best_return=res.best_return,
                  switch_return=res.switch_return,
                  sigma0=res.sigma0, wall_seconds=wall_seconds,
                  distill_agreement=res.distill_agreement,
                  stage_tests=json.dumps(res.stage_tests), drl_frames=np.array(res.drl_frames),
                  cmaes_frames=np.array(res.cmaes_frames, dtype=np.int64))
    if getattr(t, "finalists", None) is not None:     # additions: the re-scored rule's
        arrays.update({"finalists/returns": np.array([r for r, _ in t.finalists]),
                       "finalists/heads": np.array([x for _, x in t.finalists])})
    save_npz_atomic(path, arrays)


def checkpoint_generation(path) -> int:
    """The CMA-ES generation a checkpoint written by :func:`save_checkpoint` resumes from."""
    try:
        with np.load(path, allow_pickle=False) as f:
            return int(f["generation"])
    except Exception as err:   # a truncated zip, a foreign .npz
        raise DamagedFile(f"{path}: not a readable checkpoint ({type(err).__name__}: "
                          f"{err})") from None


def load_checkpoint(path, cfg: FinetuneConfig, log=None) -> tuple:
    """A trial continued from :func:`save_checkpoint`'s file; returns (trial, wall seconds
    so far). Raises ValueError if the file is unreadable or belongs to another config."""
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
        saved_cfg = str(data["config"])
    except Exception as err:
        raise DamagedFile(f"{path}: not a readable checkpoint ({type(err).__name__}: "
                          f"{err})") from None
    if saved_cfg != config_to_json(cfg):
        raise ValueError(f"checkpoint {path} was written by a run with another configuration")
    t = make_trial(cfg, int(data["seed"]), int(data["trial"]), log)
    part = lambda prefix: {k[len(prefix):]: v for k, v in data.items() if k.startswith(prefix)}  # noqa: E731
    t.policy = policy_from_arrays(part("policy/"))
    t.es = cmaes_from_state(part("es/"))
    t.generation, t.budget = int(data["generation"]), int(data["budget"])
    res = t.result
    res.returns, res.phases = data["returns"].tolist(), data["phases"].tolist()
    res.best_return, res.sigma0 = float(data["best_return"]), float(data["sigma0"])
    res.switch_return = float(data["switch_return"])
    res.best_policy = policy_from_arrays(part("best/"))
    res.distill_agreement = float(data["distill_agreement"])
    res.stage_tests = json.loads(str(data["stage_tests"]))
    res.drl_frames = data["drl_frames"].tolist()
    res.cmaes_frames = data["cmaes_frames"].tolist()
    if "finalists/heads" in data:
        t.finalists = list(zip(data["finalists/returns"].tolist(), data["finalists/heads"]))
    return t, float(data["wall_seconds"])


# Named starting configurations for `python -m mini_drlcma --preset` and the tutorials.
PRESETS = {"paper": FinetuneConfig(), "released-code": RELEASED_CODE,
           "minatar": MINATAR_BREAKOUT, "minatar-srl": MINATAR_BREAKOUT_SRL}
