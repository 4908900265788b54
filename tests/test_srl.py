"""The SRL objectives ([dB20] sec. 5, [dB18b]): each one's gradient against central finite
differences in float64, through its head and back through the conv encoder; the weights'
rule (0 off, < 0 no gradient into the encoder, the mean over the active ones); SRLDQN's
update; the configuration, the trial and the command line."""

import dataclasses
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

import mini_drlcma  # noqa: F401
from catch_env import CATCH_ID
from test_mlp import numeric_grad
from test_pixels import CATCH_DQN
from mini_drlcma.__main__ import main
from mini_drlcma.variants.conv import ConvNet
from mini_drlcma.variants.pixels import PixelConfig, PixelDQN
from mini_drlcma.variants.srl import (OBJECTIVE_STEPS, OBJECTIVES, WEIGHTS, SRLConfig, SRLDQN,
                                      SRLDQNConfig, make_heads, mean_scales, srl_gradients,
                                      with_srl)
from mini_drlcma.study.runtime import config_from_json, config_to_json, make_trial

# (H, W, C, filters, kernel, dense widths, batch, actions): small random shapes
SHAPES = [(5, 5, 2, 2, 3, (), 4, 3), (4, 6, 3, 3, 2, (5,), 5, 4), (6, 4, 1, 2, 3, (6,), 3, 2)]


def setting(shape, seed):
    """A conv encoder, a minibatch and every objective's head, all float64."""
    height, width, channels, filters, kernel, dense, batch, n_act = shape
    rng = np.random.default_rng(seed)
    encoder = ConvNet((height, width, channels), filters, kernel, dense)
    enc = {k: v + rng.normal(scale=0.1, size=v.shape) for k, v in encoder.init(rng).items()}
    b = SimpleNamespace(obs=rng.random((batch, height, width, channels)) < 0.5,
                        next_obs=rng.random((batch, height, width, channels)) < 0.5,
                        actions=rng.integers(n_act, size=batch), rewards=rng.normal(size=batch))
    heads = make_heads({name: 1.0 for name in OBJECTIVES}, encoder.out_size, n_act,
                       height * width * channels)
    params = {name: {k: v + rng.normal(scale=0.1, size=v.shape) for k, v in net.init(rng).items()}
              for name, net in heads.items()}
    return encoder, enc, b, heads, params


def features(encoder, enc, b):
    """s̄ and s̄' from one encoder pass over [o; o'], and its cache."""
    both, cache = encoder.forward(enc, np.concatenate([b.obs, b.next_obs]))
    return both[:len(b.obs)], both[len(b.obs):], cache


@pytest.mark.parametrize("name", OBJECTIVES)
@pytest.mark.parametrize("case", range(len(SHAPES)))
def test_each_objective_gradient_matches_finite_differences(name, case):
    encoder, enc, b, heads, params = setting(SHAPES[case], seed=10 + case)
    head, head_params = heads.get(name), params.get(name)

    def loss():
        feat, feat_next, _ = features(encoder, enc, b)
        return OBJECTIVE_STEPS[name](head, head_params, feat, feat_next, b).loss
    feat, feat_next, cache = features(encoder, enc, b)
    out = OBJECTIVE_STEPS[name](head, head_params, feat, feat_next, b)
    enc_grads, _ = encoder.backward(enc, cache, np.concatenate([out.dfeat, out.dfeat_next]))
    assert np.isfinite(out.loss) and any(np.abs(g).max() > 0 for g in enc_grads.values())
    for key, grad in enc_grads.items():                # back through the conv encoder
        np.testing.assert_allclose(grad, numeric_grad(loss, enc[key]), rtol=1e-5, atol=1e-8,
                                   err_msg=f"{name} encoder {key}")
    assert set(out.head) == set(head_params or {})
    for key, grad in out.head.items():                 # the head's own parameters
        np.testing.assert_allclose(grad, numeric_grad(loss, head_params[key]), rtol=1e-5,
                                   atol=1e-8, err_msg=f"{name} head {key}")


def test_each_loss_is_its_definition():
    encoder, enc, b, heads, params = setting(SHAPES[0], seed=3)
    feat, feat_next, _ = features(encoder, enc, b)
    run = lambda name: OBJECTIVE_STEPS[name](heads.get(name), params.get(name),  # noqa: E731
                                             feat, feat_next, b).loss
    onehot = np.eye(3)[b.actions]
    pred = heads["reward"].forward(params["reward"], np.hstack([feat, onehot]))[0][:, 0]
    assert run("reward") == pytest.approx(np.mean((pred - b.rewards) ** 2))
    assert run("slowness") == pytest.approx(np.mean(np.linalg.norm(feat - feat_next, axis=1)))
    pairs = [np.exp(-np.abs(feat[i] - feat[i + 1]).sum()) for i in range(len(feat) - 1)]
    assert run("diversity") == pytest.approx(np.mean(pairs))
    decoded = heads["autoencoder"].forward(params["autoencoder"], feat)[0]
    target = np.where(b.obs.reshape(len(feat), -1), 1.0, -1.0)
    assert run("autoencoder") == pytest.approx(np.mean((decoded - target) ** 2))


def test_weights_mean_over_active_objectives_and_negative_ones_stop_at_the_encoder():
    encoder, enc, b, heads, params = setting(SHAPES[1], seed=4)
    weights = dict(value=1.0, reward=-1.0, forward=2.0, inverse=0.0, slowness=0.5,
                   diversity=0.0, autoencoder=-0.5)
    scales = mean_scales(weights)
    assert scales["forward"] == 2.0 / 5 and scales["inverse"] == 0    # n = 5 nonzero weights

    def part_loss(names):
        feat, feat_next, _ = features(encoder, enc, b)
        return sum(scales[n] * OBJECTIVE_STEPS[n](heads.get(n), params.get(n), feat,
                                                  feat_next, b).loss for n in names)
    feat, feat_next, cache = features(encoder, enc, b)
    srl = srl_gradients(weights, heads, params, feat, feat_next, b)
    assert set(srl.losses) == {"reward", "forward", "slowness", "autoencoder"}
    assert set(srl.heads) == {"reward", "forward", "autoencoder"}      # the probes train too
    enc_grads, _ = encoder.backward(enc, cache, np.concatenate([srl.dfeat, srl.dfeat_next]))
    for key, grad in enc_grads.items():           # only w > 0 reaches the encoder
        np.testing.assert_allclose(grad, numeric_grad(lambda: part_loss(["forward", "slowness"]),
                                                      enc[key]), rtol=1e-5, atol=1e-8)
    for name in ("reward", "autoencoder"):        # a probe's head: |w| / n of its loss
        key = "W1"
        np.testing.assert_allclose(srl.heads[name][key],
                                   numeric_grad(lambda: part_loss([name]), params[name][key]),
                                   rtol=1e-5, atol=1e-8)


def catch_agents(weights, seed=0):
    """A PixelDQN and an SRLDQN with the same seed on Catch (float64), with a filled buffer."""
    env = gym.make(CATCH_ID)
    srl_cfg = SRLDQNConfig(**{f.name: getattr(CATCH_DQN, f.name)
                              for f in dataclasses.fields(CATCH_DQN)},
                           **{f"srl_{k}": w for k, w in weights.items()})
    agents = PixelDQN(env, CATCH_DQN, np.random.default_rng(seed)), \
        SRLDQN(env, srl_cfg, np.random.default_rng(seed))
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        a = int(rng.integers(3))
        next_obs, r, term, trunc, _ = env.step(a)
        for agent in agents:
            agent.buffer.add(obs, a, r, next_obs, term)
        obs = env.reset()[0] if term or trunc else next_obs
    return agents


def test_srl_dqn_update_gradient_matches_finite_differences_of_the_mean():
    weights = dict(value=1.0, reward=1.0, forward=1.0, inverse=0.5, slowness=1.0, diversity=2.0,
                   autoencoder=-1.0)
    plain, agent = catch_agents(weights)
    noise = np.random.default_rng(5)
    for part in ("enc", "q", "pi"):       # θ⁻ ≠ θ, and conv biases ≠ 0 (off the ReLU's kink:
        for net in (agent.params, agent.target):     # Catch's empty patches give u = b)
            net[part].vector[...] += noise.normal(scale=0.05, size=net[part].vector.shape)
        plain.params[part].vector[...] = agent.params[part].vector
        plain.target[part].vector[...] = agent.target[part].vector
    b = agent.buffer.sample(8, np.random.default_rng(2))
    td, _, grads = agent.gradients(b)
    enc = agent.params["enc"].views
    scales = mean_scales(agent.cfg.srl_weights)

    def encoder_loss():       # what reaches θ_s: w_v/n · TD + Σ_{w>0} |w|/n · L_k
        feat, feat_next, _ = features(agent.encoder, enc, b)
        srl = srl_gradients(agent.cfg.srl_weights, agent.srl_heads,
                            {n: agent.params[f"srl_{n}"].views for n in agent.srl_heads},
                            feat, feat_next, b)
        q_loss = agent.gradients(b)[0]
        return scales["value"] * q_loss + sum(scales[n] * srl.losses[n] for n in srl.losses
                                              if weights[n] > 0)
    for key in enc:
        np.testing.assert_allclose(grads["enc"][key], numeric_grad(encoder_loss, enc[key]),
                                   rtol=1e-5, atol=1e-8, err_msg=key)
    plain_grads = plain.gradients(b)[2]
    assert td == pytest.approx(plain.gradients(b)[0])
    for part in ("q", "pi"):     # DQN's heads: its own gradients, times w_v / n = 1/7
        for key, grad in plain_grads[part].items():
            np.testing.assert_allclose(grads[part][key], grad / 7, rtol=1e-10, atol=1e-12)
    assert {"srl_reward", "srl_forward", "srl_inverse", "srl_autoencoder"} <= set(grads)


def test_without_objectives_srl_dqn_is_the_pixel_dqn():
    plain, agent = catch_agents({})
    b = plain.buffer.sample(16, np.random.default_rng(3))
    (td, ce, grads), (td2, ce2, grads2) = plain.gradients(b), agent.gradients(b)
    assert (td, ce) == pytest.approx((td2, ce2))
    for part in grads:
        for key in grads[part]:
            np.testing.assert_allclose(grads2[part][key], grads[part][key], rtol=1e-9, atol=1e-12)
    assert set(grads2) == {"enc", "q", "pi"}


def test_srl_trial_trains_every_objective_and_round_trips_through_json():
    cfg = with_srl(PixelConfig(env_id=CATCH_ID, algo="dqn",
                               dqn=dataclasses.replace(CATCH_DQN, max_steps=600), episodes=10**6,
                               switch_episode=10**6, cmaes_episodes=26, test_episodes=3),
                   {name: (-1.0 if name == "reward" else 1.0) for name in OBJECTIVES})
    assert config_from_json(config_to_json(cfg)) == cfg and isinstance(cfg, SRLConfig)
    trial = make_trial(cfg, seed=0)
    agent = trial.make_agent()
    before = agent.params["srl_reward"].vector.copy()
    trial.drl_phase(agent)
    trial.switch(agent)
    updates = agent.history.updates
    assert updates == 600 - CATCH_DQN.warmup_steps
    assert {n: len(v) for n, v in agent.srl_losses.items()} == {n: updates for n in OBJECTIVES}
    assert not np.allclose(agent.params["srl_reward"].vector, before)   # the probe's head learned
    assert trial.es is not None


def test_bad_srl_weights_are_refused():
    with pytest.raises(ValueError, match="unknown SRL objective"):
        with_srl(PixelConfig(), {"rewards": 1.0})
    with pytest.raises(ValueError, match="srl_value must be positive"):
        SRLDQNConfig(srl_value=0.0)
    with pytest.raises(ValueError, match="srl_forward must be finite"):
        SRLDQNConfig(srl_forward=float("nan"))
    assert set(WEIGHTS) == {"value", *OBJECTIVES}


@pytest.mark.parametrize("value, says", [
    ("rewards=1", "unknown SRL objective 'rewards'"), ("reward=x", "not a number"),
    ("reward", "name=weight")])
def test_a_bad_srl_flag_is_one_line_and_exit_2(value, says, capsys, tmp_path):
    code = main(["--srl", value, "--env", "MinAtar/Breakout-v1", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2 and says in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "r").exists()
