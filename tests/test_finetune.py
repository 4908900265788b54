"""The two-phase pipeline and the command line, on tiny budgets."""

import copy
import csv
import dataclasses
import json
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import gymnasium as gym
import numpy as np
import pytest

from mini_drlcma import MAGMAN_DISCRETE_ID
from mini_drlcma.__main__ import main
from mini_drlcma.ddpg import DDPGConfig
from mini_drlcma.dqn import DQNConfig
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.evaluate import rollout
from mini_drlcma.finetune import Trial, fitness, rollout_seeds, run_method
from mini_drlcma.param_noise import calibrate_sigma
from mini_drlcma.policy import Policy
from mini_drlcma.study.runtime import (config_from_json, config_to_json, load_checkpoint, lockstep_score,
                                      run_trial, save_checkpoint)
from mini_drlcma.variants.additions import AdditionsConfig, AdditionsTrial
from trial_steps import run_to_switch

SMALL_DDPG = DDPGConfig(hidden=(8, 8), warmup_steps=100, batch_size=16)
SMALL_DQN = DQNConfig(hidden=(8, 8), warmup_steps=100, batch_size=16, target_every=100)


def ddpg_cfg(**kw):
    base = dict(episodes=3 + 2 * 6, switch_episode=3, popsize=6, test_episodes=2,
                ddpg=SMALL_DDPG)
    base.update(kw)
    return FinetuneConfig(**base)


def test_fitness_is_minus_the_mean_return():
    assert fitness([-1.0, -3.0]) == 2.0


def test_encoder_is_frozen_and_best_is_tracked():
    cfg = FinetuneConfig(env_id=MAGMAN_DISCRETE_ID, algo="dqn", episodes=3 + 3 * 5,
                         switch_episode=3, popsize=5, test_episodes=2, dqn=SMALL_DQN)
    t = Trial(cfg, seed=0)
    run_to_switch(t)
    encoder_before = {k: v.copy() for k, v in t.policy.encoder_params.items()}
    head_size = t.policy.head_vector().size
    assert t.es.mean.size == head_size  # CMA-ES sees θ_a only
    while t.generation_fits():
        t.run_generation()
    assert t.generation == 3
    for k, v in encoder_before.items():
        np.testing.assert_array_equal(t.result.best_policy.encoder_params[k], v)
    cmaes_returns = np.array(t.result.returns[3:]).reshape(3, 5)
    assert t.result.best_return >= cmaes_returns.mean(axis=1).max()
    assert t.es.best_f == pytest.approx(-cmaes_returns.max())  # K = 1: fitness = −return


# --- what reaches where: the candidates, the env seeds, σ₀'s inputs ----------------------

# 20-step Magman episodes (deterministic), two warm-up episodes, float64; a small ε₀ and
# 32 observations keep σ₀'s loop short
TINY_DDPG = dataclasses.replace(SMALL_DDPG, warmup_steps=40, dtype="float64")
TINY = dict(env_kwargs=(("max_seconds", 0.4),), test_episodes=1, exploration=0.05,
            calibration_obs=32, ddpg=TINY_DDPG)


def told_in_one_generation(trial, score=None):
    """Run one generation of ``trial``; returns (X, f, generation): the population and
    the fitness values its search distribution was told, and the generation's number."""
    es, told = trial.es, {}
    tell = es.tell

    def record(X, f):
        told.update(X=np.array(X, np.float64), f=np.array(f, np.float64))
        tell(X, f)
    es.tell, generation = record, trial.generation
    trial.run_generation(score)
    del es.tell
    return told["X"], told["f"], generation


def replayed_fitness(trial, X, generation):
    """−(mean return) of each candidate of X over its K episodes, each played again here with
    ``policy.with_head(x).act`` on the env seed the generation gave it."""
    k = trial.cfg.rollouts
    seeds = rollout_seeds(trial.seed, generation, len(X) * k).reshape(len(X), k)
    return np.array([fitness([rollout(trial.env, trial.policy.with_head(x).act, int(s))
                              for s in row]) for x, row in zip(X, seeds)])


def check_told_is_played(trial, score=None, generations=2) -> list:
    """Each generation: CMA-ES's fitness of a candidate is its own episodes' return, and the
    best policy so far replays the best return (Magman is deterministic). Returns the row of
    each generation's best candidate."""
    best_rows = []
    for _ in range(generations):
        X, f, generation = told_in_one_generation(trial, score)
        np.testing.assert_allclose(f, replayed_fitness(trial, X, generation), rtol=0, atol=1e-9)
        assert rollout(trial.env, trial.result.best_policy.act) == \
            pytest.approx(trial.result.best_return, abs=1e-9)
        best_rows.append(int(np.argmin(f)))
    return best_rows


@pytest.mark.parametrize("how", ["one by one", "lockstep", "additions"])
def test_cmaes_is_told_the_returns_its_candidates_played(how):
    # K = 2; the one DRL episode is warm-up (no θ*), so the candidates make the best policy:
    # each generation a better one, neither time the first of its generation
    kw = dict(episodes=1 + 2 * 4 * 2, switch_episode=1, popsize=4, rollouts=2, **TINY)
    cfg = AdditionsConfig(**kw, sep=True) if how == "additions" else FinetuneConfig(**kw)
    t = (AdditionsTrial if how == "additions" else Trial)(cfg, seed=1)
    run_to_switch(t)
    assert check_told_is_played(t, lockstep_score(t) if how == "lockstep" else None) == [2, 1]


class SeedRecorder(gym.Wrapper):
    """The env, with the seed of every reset kept in ``seeds``."""

    def __init__(self, env):
        super().__init__(env)
        self.seeds = []

    def reset(self, *, seed=None, options=None):
        self.seeds.append(seed)
        return self.env.reset(seed=seed, options=options)


def test_every_episode_has_an_env_seed_of_its_own_and_the_test_episodes_are_held_out():
    cfg = FinetuneConfig(env_id="CartPole-v1", algo="dqn", episodes=3 + 3 * 5, switch_episode=3,
                         popsize=5, rollouts=1, test_episodes=4, dqn=SMALL_DQN)
    t = Trial(cfg, seed=0)
    t.env = SeedRecorder(t.env)
    run_method(t)
    seeds = t.env.seeds
    assert len(seeds) == 3 + 15 + 4 and all(isinstance(s, int) for s in seeds)
    training, test = seeds[:18], seeds[18:]
    assert len(set(training)) == 18         # DRL episodes and every generation's rollouts
    assert len(set(test)) == 4 and not set(test) & set(training)


def test_each_kind_of_randomness_has_a_stream_of_its_own():
    from mini_drlcma import finetune, learner
    from mini_drlcma.variants import additions, shaped_exploration
    numbers = [learner.AGENT_STREAM, learner.EPISODE_SEED_STREAM, finetune.CMAES_STREAM,
               finetune.TEST_STREAM, finetune.ROLLOUT_STREAM, additions.RESCORE_STREAM,
               shaped_exploration.SHAPING_STREAM]
    assert len(set(numbers)) == len(numbers)


@pytest.mark.parametrize("additions", [False, True])
def test_sigma0_is_calibrated_on_theta_star_and_a_replay_sample_and_cmaes_starts_there(additions):
    kw = dict(episodes=4 + 2 * 6, switch_episode=4, popsize=6, **TINY)
    cfg = AdditionsConfig(**kw, sep=True) if additions else FinetuneConfig(**kw)
    t = (AdditionsTrial if additions else Trial)(cfg, seed=0)
    agent = t.make_agent()
    t.drl_phase(agent)
    theta_star, rng = agent.history.best_policy, copy.deepcopy(t.rng)
    assert not np.array_equal(theta_star.head_vector(), agent.policy().head_vector())
    observations = agent.buffer.sample(cfg.calibration_obs, rng).obs     # of the 80 stored
    expected = calibrate_sigma(theta_star, observations, cfg.exploration, rng)
    t.switch(agent)
    assert t.result.sigma0 == expected
    np.testing.assert_array_equal(t.es.mean, theta_star.head_vector())       # μ₀ = θ_a*


@pytest.mark.slow
def test_head_layers_freezes_the_first_actor_layers():
    t = Trial(ddpg_cfg(head_layers=1), seed=0)
    run_to_switch(t)
    assert t.es.mean.size == 8 * 4 + 4  # CMA-ES sees the last layer (8 → 4) only
    encoder_before = {k: v.copy() for k, v in t.policy.encoder_params.items()}
    while t.generation_fits():
        t.run_generation()
    assert t.generation == 2
    for k, v in encoder_before.items():
        np.testing.assert_array_equal(t.result.best_policy.encoder_params[k], v)
    drl_only = run_trial(ddpg_cfg(), seed=0)  # the same DDPG phase without the split
    assert drl_only.returns[:3] == t.result.returns[:3]


@pytest.mark.slow
def test_episode_accounting_and_phases():
    res = run_trial(ddpg_cfg(episodes=3 + 2 * 6 + 4), seed=1)  # 4 episodes too few for a generation
    assert len(res.returns) == 3 + 2 * 6
    assert res.phases == ["drl"] * 3 + ["cmaes"] * 12
    assert np.isfinite(res.test_mean) and res.sigma0 > 0


@pytest.mark.slow
def test_rollouts_per_candidate():
    res = run_trial(ddpg_cfg(episodes=3 + 2 * 6 * 2, rollouts=2), seed=1)
    assert len(res.returns) == 3 + 24


@pytest.mark.slow
def test_switch_zero_is_cmaes_alone_and_past_budget_is_drl_alone():
    alone = run_trial(ddpg_cfg(switch_episode=0, episodes=1 + 2 * 6), seed=0)
    assert alone.phases == ["cmaes"] * 13  # one greedy episode to calibrate σ₀, then CMA-ES
    drl = run_trial(ddpg_cfg(switch_episode=10, episodes=5), seed=0)
    assert drl.phases == ["drl"] * 5 and np.isnan(drl.sigma0)
    assert np.isfinite(drl.test_mean)


@pytest.mark.slow
def test_results_do_not_depend_on_workers():
    cfg = ddpg_cfg()
    serial = run_trial(cfg, seed=2)
    with ProcessPoolExecutor(2) as pool:
        parallel = run_trial(cfg, seed=2, executor=pool)
    assert serial.returns == parallel.returns
    assert serial.test_mean == parallel.test_mean


@pytest.mark.slow
def test_resume_from_checkpoint_is_identical(tmp_path):
    cfg = ddpg_cfg(episodes=3 + 4 * 6)
    full = run_trial(cfg, seed=3)
    ckpt = tmp_path / "c.npz"
    t = Trial(cfg, seed=3)  # interrupted after two generations
    run_to_switch(t)
    t.run_generation()
    t.run_generation()
    save_checkpoint(t, ckpt, 0.0)
    resumed = run_trial(cfg, seed=3, checkpoint=ckpt, resume=True, checkpoint_every=1)
    assert resumed.returns == full.returns
    assert resumed.best_return == full.best_return and resumed.test_mean == full.test_mean
    with pytest.raises(ValueError, match="another configuration"):
        load_checkpoint(ckpt, ddpg_cfg(episodes=99))
    (tmp_path / "bad.npz").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "bad.npz", cfg)


def test_worker_errors_name_the_candidate():
    cfg = ddpg_cfg()
    t = Trial(cfg, seed=0)
    run_to_switch(t)
    p = t.policy                              # every action becomes NaN: the env raises
    t.policy = Policy(p.encoder, p.encoder_params, p.head, p.head_params, np.full(4, np.nan),
                      p.action_high)
    with ThreadPoolExecutor(2) as pool, pytest.raises(RuntimeError, match="candidates 0–2"):
        t.run_generation(lockstep_score(t, pool))


def test_config_errors():
    for kw, word in ((dict(episodes=0), "episodes"), (dict(switch_episode=-1), "switch"),
                     (dict(exploration=0), "exploration"), (dict(rollouts=0), "rollouts"),
                     (dict(algo="ppo"), "algo"), (dict(head_layers=0), "head_layers"),
                     (dict(algo="dqn", head_layers=1), "head_layers")):
        with pytest.raises(ValueError, match=word):
            FinetuneConfig(**kw)
    cfg = config_from_json(config_to_json(ddpg_cfg()))
    assert cfg == ddpg_cfg()


# --- the command line --------------------------------------------------------------

CLI = ["--env", "CartPole-v1", "--episodes", "25", "--switch-episode", "2",
       "--test-episodes", "2", "--trials", "2", "--workers", "1", "--quiet"]


@pytest.mark.slow
def test_cli_writes_documented_files(tmp_path, capsys):
    assert main(CLI + ["--out", str(tmp_path / "a")]) == 0
    with open(tmp_path / "a" / "episodes.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == ["trial", "episode", "phase", "return"]
    assert {r["phase"] for r in rows} == {"drl", "cmaes"}
    assert {r["trial"] for r in rows} == {"0", "1"}
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert set(summary["trials"][0]) >= {"best_training_return", "test_mean", "test_std",
                                         "episodes", "wall_seconds"}
    assert "test mean" in capsys.readouterr().out
    # same seed, same numbers
    assert main(CLI + ["--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "a" / "episodes.csv").read_text() == \
        (tmp_path / "b" / "episodes.csv").read_text()


@pytest.mark.slow
def test_cli_fixed_sigma0_replaces_the_calibration(tmp_path):
    assert main(CLI + ["--sigma0", "0.3", "--out", str(tmp_path / "s")]) == 0
    with open(tmp_path / "s" / "summary.json") as f:
        assert [t["sigma0"] for t in json.load(f)["trials"]] == [0.3, 0.3]


@pytest.mark.parametrize("extra, message", [
    (["--env", "NoSuchEnv-v0"], "unknown environment"),
    (["--algo", "ddpg"], "does not fit"),
    (["--episodes", "-1"], "--episodes must be at least 1"),
    (["--exploration", "0"], "--exploration must be positive"),
    (["--rollouts", "0"], "--rollouts must be at least 1"),
    (["--workers", "0"], "--workers must be at least 1"),
    (["--sigma0", "0"], "--sigma0 must be positive"),
    (["--head-layers", "1"], "only with --algo ddpg"),  # CartPole: DQN, whose head is one layer
])
def test_cli_bad_input(tmp_path, capsys, extra, message):
    assert main(CLI + extra + ["--out", str(tmp_path / "x")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "x").exists()  # nothing half-written


@pytest.mark.slow
def test_cli_refuses_other_runs_folder_and_missing_resume(tmp_path, capsys):
    assert main(CLI + ["--out", str(tmp_path / "a")]) == 0
    assert main(CLI + ["--episodes", "26", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'a'} holds a run of the main job (2 of 2 trials finished): continue " \
           f"it with: python -m mini_drlcma --resume {tmp_path / 'a'}, or choose another --out" in err
    assert main(["--resume", str(tmp_path / "none")]) == 2
    assert "no config.json there, so no run of the main job to continue; start one with: " \
           f"python -m mini_drlcma --out {tmp_path / 'none'}" in capsys.readouterr().err
    assert main(["--resume", str(tmp_path / "a"), "--quiet"]) == 0  # a finished run re-runs to the same files
