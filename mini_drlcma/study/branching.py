"""Several switch points from one DRL run ([dB20] Figs. 2 right and 3: when to switch).

A trial of :func:`~mini_drlcma.finetune.run_method` plays its DRL phase up to
its switch episode. To compare switch episodes (and, at each, several ε₀ or
heads) the DRL phase need not be played again for every one: the DRL run goes
on past each switch point, and at each a *branch* starts from a copy of
everything the switch reads (the agent with its replay buffer, networks and
random state, the trial's generators and its episodes so far). A branch is
then exactly the trial a direct run with that switch episode would be (the
tests check it bit for bit), and spends the same total budget.

:func:`run_branches` runs the branches of one seed: the DRL run to the last
switch point, each branch's switch, CMA-ES phase and test. Branches whose
result file exists are skipped (``resume``), and a branch with a checkpoint
continues from it, so a DRL run is played only as far as an unfinished
branch needs.
"""

from __future__ import annotations

import copy
import dataclasses
import os
import time

from ..finetune import TrialResult
from .results import load_result, save_result
from .runtime import lockstep_score, make_trial, run_to_end, run_trial, save_checkpoint


def drl_setting(cfg) -> tuple:
    """What a branch's DRL phase depends on: the same for every branch of one run (the
    agent's ``max_steps`` aside, which is where a branch by frames switches)."""
    return (cfg.env_id, cfg.env_kwargs, cfg.algo, cfg.episodes,
            dataclasses.replace(cfg.ddpg, max_steps=None),
            dataclasses.replace(cfg.dqn, max_steps=None))


def agent_config(cfg):
    """The settings of the config's DRL agent (its ``ddpg`` or ``dqn`` field)."""
    return cfg.ddpg if cfg.algo == "ddpg" else cfg.dqn


def max_steps(cfg):
    """The DRL phase's end in env steps (its agent's ``max_steps``), or None."""
    return agent_config(cfg).max_steps


def run_branches(branches: dict, seed: int, trial: int = 0, files=None, resume: bool = False,
                 log=None, drl_clock=None) -> dict:
    """The branches ``{name: config}`` of one seed, all from one DRL run.

    Every config must have the same :func:`drl_setting`; they differ in where they
    switch — the switch episode, or the agent's ``max_steps`` (a branch by frames,
    as on MinAtar) — and in what happens at and after the switch. ``files(name)``
    gives a branch's ``{"stem", "result", "checkpoint"}`` paths (None: nothing
    written). ``drl_clock``, a dict, receives the wall seconds the DRL run had
    taken at each switch point. Returns ``{name: TrialResult}``.
    """
    if len({drl_setting(cfg) for cfg in branches.values()}) > 1:
        raise ValueError("the branches of one DRL run must share its environment, budget "
                         "and DRL settings; only the switch and what follows may differ")
    results, todo = {}, {}       # todo: the branches to run, as trials made for them
    for name, cfg in branches.items():
        paths = files(name) if files else None
        if resume and paths and os.path.exists(paths["result"]):
            results[name] = load_result(paths["stem"])
        elif resume and paths and os.path.exists(paths["checkpoint"]):
            results[name] = finish(run_trial(cfg, seed, None, trial, log, paths["checkpoint"],
                                             True), paths)
        else:
            todo[name] = make_trial(cfg, seed, trial, log)
    if todo:
        by_frames = len({max_steps(branch.cfg) for branch in todo.values()}) > 1
        run = run_by_frames if by_frames else run_by_episodes
        results.update(run(todo, seed, trial, log, files, {} if drl_clock is None else drl_clock))
    return {name: results[name] for name in branches}


def run_by_episodes(todo, seed, trial, log, files, drl_clock) -> dict:
    """The DRL run to the last switch episode, a pause at each switch episode."""
    drl = make_trial(next(iter(todo.values())).cfg, seed, trial, log)
    agent, drl_seconds, results = drl.make_agent(), 0.0, {}
    for switch in sorted({branch.drl_length() for branch in todo.values()}):
        start = time.perf_counter()
        # the DRL run goes on to this switch point: its trial takes the settings of a
        # branch that switches here (the DRL settings are the same for all)
        drl.cfg = next(b.cfg for b in todo.values() if b.drl_length() == switch)
        drl.drl_phase(agent)
        drl_seconds += time.perf_counter() - start
        drl_clock[switch] = drl_seconds
        results.update(run_branches_at(drl, agent, todo, files,
                                       lambda b: b.drl_length() == switch))
    return results


def run_by_frames(todo, seed, trial, log, files, drl_clock) -> dict:
    """The DRL run to the largest ``max_steps``, a pause at each branch's: there, within
    an episode, before the step a run with that ``max_steps`` would not take."""
    frames = sorted({max_steps(branch.cfg) or 0 for branch in todo.values()})
    if len({branch.drl_length() for branch in todo.values()}) > 1 or frames[0] == 0:
        raise ValueError("branches by frames (different max_steps) must share their "
                         "switch episode, and each must set its agent's max_steps")
    last = max(todo.values(), key=lambda b: max_steps(b.cfg))
    drl = make_trial(last.cfg, seed, trial, log)
    agent, results, clock = drl.make_agent(), {}, {"start": time.perf_counter()}
    stop = agent.out_of_steps

    def out_of_steps() -> bool:     # the DRL run's agent, pausing at each branch point
        steps = agent.history.steps
        if steps in frames[:-1]:
            frames.remove(steps)
            paused = time.perf_counter()
            drl_clock[steps] = paused - clock["start"]
            results.update(run_branches_at(drl, agent, todo, files,
                                           lambda b: max_steps(b.cfg) == steps))
            clock["start"] += time.perf_counter() - paused     # the DRL clock stops meanwhile
        return stop()
    agent.out_of_steps = out_of_steps
    drl.drl_phase(agent)
    del agent.out_of_steps
    drl_clock[agent.history.steps] = time.perf_counter() - clock["start"]
    left = {name: branch for name, branch in todo.items() if name not in results}
    results.update(run_branches_at(drl, agent, left, files, lambda b: True))  # the last point,
    return results                  # and any the run did not reach (it ran out of episodes)


def run_branches_at(drl, agent, todo, files, here) -> dict:
    """The branches of ``todo`` for which ``here(branch)`` holds, from the DRL run now."""
    results = {}
    for name, branch in todo.items():
        if here(branch):
            paths = files(name) if files else None
            results[name] = finish(run_branch(drl, agent, branch, paths), paths)
    return results


def run_branch(drl, agent, branch, paths=None) -> TrialResult:
    """One branch: the trial ``branch`` (not yet started) takes copies of the DRL run
    ``drl``'s state and of its ``agent`` (with the branch's own agent settings), makes
    its switch, runs CMA-ES and its test."""
    start = time.perf_counter()                  # the branch's own wall clock
    branch.result, branch.rng, branch.episode_seeds, branch_agent = copy.deepcopy(
        (drl.result, drl.rng, drl.episode_seeds, agent))
    branch_agent.__dict__.pop("out_of_steps", None)   # the DRL run's pause is not the branch's
    branch_agent.cfg = agent_config(branch.cfg)
    branch.switch(branch_agent)                  # its DRL phase is the DRL run's so far
    checkpoint = paths and paths["checkpoint"]
    if checkpoint and branch.es is not None:
        save_checkpoint(branch, checkpoint, time.perf_counter() - start)
    return run_to_end(branch, lockstep_score(branch), checkpoint, start, switched=True)


def finish(result: TrialResult, paths) -> TrialResult:
    """Write a finished branch's files (if it has any) and remove its checkpoint."""
    if paths:
        save_result(result, paths["stem"])
        if os.path.exists(paths["checkpoint"]):
            os.remove(paths["checkpoint"])
    return result
