"""Branches of one DRL run are the direct runs with those switch episodes, bit for bit."""

import dataclasses

import pytest

from mini_drlcma.variants.additions import with_additions
from mini_drlcma.study.branching import run_branches
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.ddpg import DDPGConfig
from mini_drlcma.study.experiment import trial_files
from mini_drlcma.study.runtime import run_trial

BASE = FinetuneConfig(episodes=9 + 2 * 6, switch_episode=3, popsize=6, test_episodes=2,
                      env_kwargs=(("max_seconds", 0.1),),
                      ddpg=DDPGConfig(hidden=(8, 8), warmup_steps=10, batch_size=8))


def grid():
    return {"cmaes alone": dataclasses.replace(BASE, switch_episode=0),
            "switch 3": BASE,
            "switch 6, eps 0.2": dataclasses.replace(BASE, switch_episode=6, exploration=0.2),
            "switch 6, last layer": dataclasses.replace(BASE, switch_episode=6, head_layers=1),
            "switch 9, from zero": with_additions(
                dataclasses.replace(BASE, switch_episode=9, head_layers=1), head_from_zero=True),
            "drl alone": dataclasses.replace(BASE, switch_episode=BASE.episodes)}


@pytest.mark.slow
def test_a_branch_writes_the_episodes_of_a_direct_run():
    branched = run_branches(grid(), seed=4)
    for name, cfg in grid().items():
        direct = run_trial(cfg, seed=4)
        got = branched[name]
        assert got.returns == direct.returns and got.phases == direct.phases, name
        assert (got.test_mean, got.cmaes_sha256, got.switch_return) == \
            (direct.test_mean, direct.cmaes_sha256, direct.switch_return), name
        assert len(got.returns) <= cfg.episodes                # every branch: the same budget
    assert branched["switch 9, from zero"].sigma0 == 1.0


@pytest.mark.slow
def test_branches_resume_from_their_files(tmp_path):
    files = lambda name: trial_files(tmp_path, name.replace(" ", "_").replace(",", ""))  # noqa: E731
    first = run_branches(grid(), seed=1, files=files)
    (tmp_path / "trial_switch_3.json").unlink()                 # one branch to run again
    again = run_branches(grid(), seed=1, files=files, resume=True)
    assert {n: r.returns for n, r in again.items()} == {n: r.returns for n, r in first.items()}


def test_branches_must_share_their_drl_run():
    with pytest.raises(ValueError, match="share"):
        run_branches({"a": BASE, "b": dataclasses.replace(BASE, episodes=30)}, seed=0)


@pytest.mark.slow
def test_a_branch_by_frames_is_the_direct_run_that_stops_there():
    from test_pixels import FRAMES_CFG
    frames = lambda n, **kw: dataclasses.replace(  # noqa: E731
        FRAMES_CFG, dqn=dataclasses.replace(FRAMES_CFG.dqn, max_steps=n), **kw)
    grid = {"301": frames(301), "450": frames(450), "450, eps 0.2": frames(450, exploration=0.2),
            "603, from zero": frames(603, head_from_zero=True)}   # 301, 603: within an episode
    clock = {}
    branched = run_branches(grid, seed=2, drl_clock=clock)
    assert sorted(clock) == [301, 450, 603]
    for name, cfg in grid.items():
        direct = run_trial(cfg, seed=2)
        got = branched[name]
        assert (got.returns, got.drl_frames, got.cmaes_frames) == \
            (direct.returns, direct.drl_frames, direct.cmaes_frames), name
        assert (got.stage_tests, got.rescore_means, got.cmaes_sha256) == \
            (direct.stage_tests, direct.rescore_means, direct.cmaes_sha256), name
    assert max(branched["301"].drl_frames) <= 301 < max(branched["450"].drl_frames)


def test_branches_switch_by_episodes_or_by_frames_not_both():
    from test_pixels import FRAMES_CFG
    with pytest.raises(ValueError, match="switch episode"):
        run_branches({"a": FRAMES_CFG, "b": dataclasses.replace(
            FRAMES_CFG, switch_episode=5, dqn=dataclasses.replace(FRAMES_CFG.dqn, max_steps=99))},
            seed=0)
