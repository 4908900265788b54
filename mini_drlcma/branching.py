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

from .results import TrialResult
from .runtime import lockstep_score, make_trial, run_to_end, run_trial


def drl_setting(cfg) -> tuple:
    """What a branch's DRL phase depends on: the same for every branch of one run."""
    return (cfg.env_id, cfg.env_kwargs, cfg.algo, cfg.episodes, cfg.ddpg, cfg.dqn)


def run_branches(branches: dict, seed: int, trial: int = 0, files=None, resume: bool = False,
                 log=None, drl_clock=None) -> dict:
    """The branches ``{name: config}`` of one seed, all from one DRL run.

    Every config must have the same :func:`drl_setting`; they differ in the
    switch episode and in what happens at and after the switch. ``files(name)``
    gives a branch's ``{"stem", "result", "checkpoint"}`` paths (None: nothing
    written). ``drl_clock``, a dict, receives the wall seconds the DRL run had taken
    at each switch episode. Returns ``{name: TrialResult}``.
    """
    if len({drl_setting(cfg) for cfg in branches.values()}) > 1:
        raise ValueError("the branches of one DRL run must share its environment, budget "
                         "and DRL settings; only the switch and what follows may differ")
    results, todo = {}, {}       # todo: the branches to run, as trials made for them
    for name, cfg in branches.items():
        paths = files(name) if files else None
        if resume and paths and os.path.exists(paths["result"]):
            results[name] = TrialResult.load(paths["stem"])
        elif resume and paths and os.path.exists(paths["checkpoint"]):
            results[name] = finish(run_trial(cfg, seed, None, trial, log, paths["checkpoint"],
                                             True), paths)
        else:
            todo[name] = make_trial(cfg, seed, trial, log)
    if not todo:
        return results
    last = max(branch.drl_length() for branch in todo.values())
    drl = make_trial(dataclasses.replace(next(iter(todo.values())).cfg, switch_episode=last),
                     seed, trial, log)
    agent, drl_seconds = drl.make_agent(), 0.0
    for switch in sorted({branch.drl_length() for branch in todo.values()}):
        start = time.perf_counter()
        drl.drl_phase(agent, until=switch)
        drl_seconds += time.perf_counter() - start
        if drl_clock is not None:
            drl_clock[switch] = drl_seconds
        for name, branch in todo.items():
            if branch.drl_length() == switch:
                paths = files(name) if files else None
                results[name] = finish(run_branch(drl, agent, branch, paths), paths)
    return {name: results[name] for name in branches}


def run_branch(drl, agent, branch, paths=None) -> TrialResult:
    """One branch: the trial ``branch`` (not yet started) takes copies of the DRL run
    ``drl``'s state and of its ``agent``, makes its switch, runs CMA-ES and its test."""
    start = time.perf_counter()                  # the branch's own wall clock
    branch.result, branch.rng, branch.episode_seeds, branch_agent = copy.deepcopy(
        (drl.result, drl.rng, drl.episode_seeds, agent))
    return run_to_end(branch, lockstep_score(branch), paths and paths["checkpoint"], start,
                      branch_agent)


def finish(result: TrialResult, paths) -> TrialResult:
    """Write a finished branch's files (if it has any) and remove its checkpoint."""
    if paths:
        result.save(paths["stem"])
        if os.path.exists(paths["checkpoint"]):
            os.remove(paths["checkpoint"])
    return result
