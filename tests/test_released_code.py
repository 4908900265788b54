"""The options that reproduce the authors' released code, and the preset that turns them on."""

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

import mini_drlcma  # noqa: F401
from mini_drlcma.__main__ import main
from mini_drlcma.ddpg import DDPG, DDPGConfig, td_targets
from mini_drlcma.losses import huber
from mini_drlcma.variants.released_code import (RELEASED_CODE, ReleasedCodeConfig, ReleasedCodeDDPG,
                                       ReleasedCodeDDPGConfig, ReleasedCodeTrial,
                                       broadcast_critic_loss, broadcast_td_targets)
from mini_drlcma.study.runtime import PRESETS, config_from_json, config_to_json
from trial_steps import run_to_switch

SMALL = dict(hidden=(8, 8), batch_size=8, dtype="float64")


def huber_elementwise(e, delta=1.0):
    a = abs(e)
    return 0.5 * e * e if a <= delta else delta * (a - 0.5 * delta)


def test_broadcast_target_and_its_gradient_against_the_b_by_b_computation():
    rng = np.random.default_rng(0)
    B, gamma = 5, 0.9
    r, term = rng.standard_normal(B), np.array([0.0, 1.0, 0.0, 0.0, 1.0])
    q_next, q = rng.standard_normal(B) * 2, rng.standard_normal(B) * 2
    y = broadcast_td_targets(r, term, gamma, q_next)
    loss, dq = broadcast_critic_loss(q, y)
    # written out: Q_i is fitted to r_j + γ(1 − T_j) Q′_i for every j
    expected_y = np.array([[r[j] + gamma * (1 - term[j]) * q_next[i] for j in range(B)]
                           for i in range(B)])
    np.testing.assert_allclose(y, expected_y)
    expected_loss = np.mean([[huber_elementwise(q[i] - expected_y[i, j]) for j in range(B)]
                             for i in range(B)])
    assert loss == pytest.approx(expected_loss)
    expected_dq = [sum(np.clip(q[i] - expected_y[i, j], -1, 1) for j in range(B)) / B**2
                   for i in range(B)]
    np.testing.assert_allclose(dq, expected_dq)
    # a sample's own reward is lost: shuffling the rewards (with their T) changes nothing
    perm = rng.permutation(B)
    _, dq_shuffled = broadcast_critic_loss(q, broadcast_td_targets(r[perm], term[perm], gamma,
                                                                     q_next))
    np.testing.assert_allclose(dq_shuffled, dq)
    # the per-sample target keeps it
    y_own = td_targets(r, term, gamma, q_next)
    np.testing.assert_allclose(y_own, r + gamma * (1 - term) * q_next)
    _, dq_own = huber(q, td_targets(r[perm], term[perm], gamma, q_next))
    assert not np.allclose(dq_own, huber(q, y_own)[1])


def filled_agent(cfg, rewards):
    env = gym.make("mini_drlcma/Magman-v0")
    agent = ReleasedCodeDDPG(env, cfg, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for r in rewards:
        agent.buffer.add(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 4), r, rng.uniform(-1, 1, 2),
                         False)
    return agent


def test_reward_scale_is_fixed_at_the_first_update():
    agent = filled_agent(ReleasedCodeDDPGConfig(normalize_reward=True, **SMALL), [-0.5, -2.0, -0.1] * 4)
    assert agent.reward_scale is None
    agent.update()
    assert agent.reward_scale == 2.0          # the largest |r| stored then
    agent.buffer.add(np.zeros(2), np.zeros(4), -10.0, np.zeros(2), False)
    agent.update()
    assert agent.reward_scale == 2.0          # fixed from then on
    assert filled_agent(ReleasedCodeDDPGConfig(**SMALL), [-3.0] * 8).reward_scale == 1.0


def updates_after(cfg, episodes=3):
    agent = ReleasedCodeDDPG(gym.make("mini_drlcma/Magman-v0"), cfg, np.random.default_rng(0))
    for e in range(episodes):
        agent.run_episode(seed=e)
    return agent.history.updates


def test_one_update_every_k_steps():
    # 3 episodes of 100 steps; no warm-up; updates at the steps that are multiples of 4
    cfg = ReleasedCodeDDPGConfig(warmup_steps=0, train_every=4, **SMALL)
    assert updates_after(cfg) == 74            # steps 8, 12, …, 300 (8 = first full batch)
    cfg = dataclasses.replace(cfg, update_after_episodes=1)
    assert updates_after(cfg) == 50            # steps 104, …, 300: none in the first episode
    assert updates_after(ReleasedCodeDDPGConfig(warmup_steps=0, **SMALL)) == 300 - 8 + 1


def test_epsilon_floor_takes_random_actions():
    cfg = ReleasedCodeDDPGConfig(warmup_steps=0, epsilon_floor=0.5, **SMALL)
    agent = ReleasedCodeDDPG(gym.make("mini_drlcma/Magman-v0"), cfg, np.random.default_rng(0))
    agent.run_episode(seed=0)
    actions = agent.buffer.actions[:100]
    # the actor's tanh outputs start near 0 (final layer U(±3e-3)); random ones spread over [−1, 1]
    far = np.abs(actions).max(axis=1) > 0.2
    assert 30 <= far.sum() <= 70


def small_config(**kw):
    ddpg = ReleasedCodeDDPGConfig(hidden=(16, 16), warmup_steps=40, dtype="float64")
    kw = {"episodes": 40, "switch_episode": 5, "env_kwargs": (("max_seconds", 0.4),),
          "test_episodes": 1, "ddpg": ddpg, **kw}
    return ReleasedCodeConfig(**kw)


def small_trial(**kw):
    trial = ReleasedCodeTrial(small_config(**kw), seed=3)
    run_to_switch(trial)
    return trial


def test_cmaes_starts_at_theta_star_or_at_the_calibrated_perturbation():
    at_theta = small_trial()
    np.testing.assert_array_equal(at_theta.es.mean, at_theta.policy.head_vector())
    perturbed = small_trial(cmaes_x0="perturbation")
    step = perturbed.es.mean - perturbed.policy.head_vector()
    sigma0 = perturbed.result.sigma0
    # the loop's last perturbation used σ₀ · 1.01^±1: its RMS per parameter is about σ₀
    rms = np.sqrt(np.mean(step ** 2))
    assert 0.9 * sigma0 < rms < 1.1 * sigma0, (rms, sigma0)


def test_cmaes_alone_from_zero():
    trial = small_trial(switch_episode=0, cmaes_alone_start="zero", exploration=0.3)
    np.testing.assert_array_equal(trial.es.mean, 0.0)
    assert trial.es.sigma == 0.3 and trial.result.sigma0 == 0.3
    assert trial.result.returns == []          # no calibration episode
    initial = small_trial(switch_episode=0)
    assert len(initial.result.returns) == 1    # one greedy episode to calibrate σ₀


def test_buffer_topup_before_calibration():
    trial = small_trial(buffer_topup=300)
    assert trial.es is not None
    assert len(trial.result.returns) == 5      # the top-up is not part of the budget


def test_the_buffer_top_up_plays_theta_star():
    trial = ReleasedCodeTrial(small_config(buffer_topup=300, exploration=0.05, calibration_obs=32),
                              seed=3)
    agent = run_to_switch(trial)               # 5 DRL episodes of 20 steps, then the top-up
    assert len(agent.buffer) == 300
    obs, actions = agent.buffer.obs[100:300], agent.buffer.actions[100:300]
    theta_star = agent.history.best_policy.head_params
    np.testing.assert_allclose(actions, agent.actor_net.predict(theta_star, obs),
                               rtol=0, atol=1e-12)
    final = agent.actor_net.predict(agent.actor.views, obs)   # the last actor acts otherwise
    assert np.abs(actions - final).max() > 1e-3


@pytest.mark.slow
def test_preset_round_trips_through_config_json(tmp_path):
    assert config_from_json(config_to_json(RELEASED_CODE)) == RELEASED_CODE
    assert PRESETS["released-code"] is RELEASED_CODE
    out = tmp_path / "run"
    args = ["--preset", "released-code", "--episodes", "2", "--switch-episode", "2",
            "--trials", "1", "--workers", "1", "--test-episodes", "1", "--quiet", "--out", str(out)]
    assert main(args) == 0
    saved = json.loads((out / "config.json").read_text())
    expected = dataclasses.replace(RELEASED_CODE, episodes=2, switch_episode=2, test_episodes=1)
    assert config_from_json(json.dumps(saved["config"])) == expected


def test_unknown_preset_is_a_clear_error(capsys):
    assert main(["--preset", "nope"]) == 2
    assert "--preset must be one of paper, released-code" in capsys.readouterr().err


def test_released_options_off_are_the_paper_bit_for_bit():
    """Every released-code option at its default gives the paper's numbers: each
    override changes one step only when its option is on."""
    from mini_drlcma.config import FinetuneConfig
    from mini_drlcma.study.runtime import run_trial
    kw = dict(episodes=5 + 2 * 29, switch_episode=5, env_kwargs=(("max_seconds", 0.4),),
              test_episodes=1, ddpg=DDPGConfig(hidden=(16, 16), warmup_steps=40))
    paper = run_trial(FinetuneConfig(**kw), seed=1)
    kw["ddpg"] = ReleasedCodeDDPGConfig(hidden=(16, 16), warmup_steps=40)
    released = run_trial(ReleasedCodeConfig(**kw), seed=1)
    assert released.returns == paper.returns and released.cmaes_sha256 == paper.cmaes_sha256


def test_switch_at_the_start_of_episode_50_plays_49_drl_episodes_of_2001():
    trial = small_trial(switch_at_episode_start=True)        # switch_episode 5, 40 episodes
    assert trial.result.phases.count("drl") == 4 and trial.budget == 41


def test_keras_hidden_biases_are_drawn_within_the_fan_in_bound():
    cfg = ReleasedCodeDDPGConfig(keras_hidden_biases=True, dtype="float64")
    agent = ReleasedCodeDDPG(gym.make("mini_drlcma/Magman-v0"), cfg, np.random.default_rng(0))
    for params, target in ((agent.actor, agent.actor_target), (agent.critic, agent.critic_target)):
        for i in (0, 1):                                    # the two hidden layers of 64
            b = params.views[f"b{i}"]
            assert np.abs(b).max() <= 64 ** -0.25 and np.abs(b).max() > 0.3   # U(±0.354)
            assert not params.views[f"shift{i}"].any()       # layer-norm biases stay 0
        assert np.abs(params.views["b2"]).max() <= 3e-3      # the output layer as before
        np.testing.assert_array_equal(target.vector, params.vector)


def recorded_samples(monkeypatch, buffer) -> list:
    """The observations of every minibatch ``buffer`` samples from now on, in a list."""
    batches, sample = [], buffer.sample

    def recording(n, rng):
        batch = sample(n, rng)
        batches.append(batch.obs)
        return batch
    monkeypatch.setattr(buffer, "sample", recording)
    return batches


def all_fresh(batches) -> bool:
    """Whether no two consecutive batches hold the same observations."""
    return all(not np.array_equal(a, b) for a, b in zip(batches, batches[1:]))


def test_distances_on_fresh_batches(monkeypatch):
    agent = filled_agent(ReleasedCodeDDPGConfig(distance_batches=4, **SMALL), [-1.0] * 200)
    batches = recorded_samples(monkeypatch, agent.buffer)
    d = agent.noise_distance()
    assert [len(b) for b in batches] == [agent.cfg.distance_batch] * 4 and np.isfinite(d)
    assert all_fresh(batches)
    trial = ReleasedCodeTrial(small_config(calibration_batches=4, exploration=0.3), seed=3)
    agent = trial.make_agent()
    trial.drl_phase(agent)
    batches = recorded_samples(monkeypatch, agent.buffer)
    trial.switch(agent)                        # σ₀'s loop on fresh batches
    assert len(batches) >= 8 and len(batches) % 4 == 0 and all_fresh(batches)
    obs = trial.policy.features(np.random.default_rng(2).uniform(-1, 1, (256, 2)))
    rng = np.random.default_rng(3)
    rms = np.mean([np.sqrt(np.mean((trial.policy.head_output(obs) - trial.policy.head_output(
        obs, {k: v + trial.result.sigma0 * rng.standard_normal(v.shape)
              for k, v in trial.policy.head_params.items()})) ** 2)) for _ in range(50)])
    assert 0.2 < rms < 0.4, rms
