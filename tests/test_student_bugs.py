"""Tests aimed at the one-line bugs a student editing the code is likely to make: each
checks the code against an independent reference (the equation written out here, a
hand-computed value, or a property), never against the function under test."""

import gymnasium as gym
import numpy as np
import pytest

from trial_steps import run_to_switch
import mini_drlcma  # noqa: F401
from mini_drlcma.ddpg import DDPG, DDPGConfig, soft_update
from mini_drlcma.dqn import DQN, DQNConfig
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.finetune import Trial
from mini_drlcma.losses import huber
from mini_drlcma.mlp import MLP, ParamVector
from mini_drlcma.optim import Adam, clip_by_norm
from mini_drlcma.param_noise import AdaptiveSigma, calibrate_sigma, head_distance, perturb
from mini_drlcma.study.results import load_policy, save_policy
from mini_drlcma.policy import Policy
from mini_drlcma.replay import ReplayBuffer


def magman(**kw):
    return gym.make("mini_drlcma/Magman-v0", **kw)


# --- replay -----------------------------------------------------------------------

def test_sampling_reaches_every_stored_transition_and_only_those():
    buf = ReplayBuffer(4, obs_dim=1)
    for r in range(6):  # 0 and 1 are overwritten by 4 and 5
        buf.add(np.zeros(1), 0, float(r), np.zeros(1), False)
    seen = set(buf.sample(2000, np.random.default_rng(0)).rewards.tolist())
    assert seen == {2.0, 3.0, 4.0, 5.0}     # the newest (5) included
    one = ReplayBuffer(3, obs_dim=1)
    one.add(np.zeros(1), 0, 7.0, np.zeros(1), False)
    assert one.sample(5, np.random.default_rng(0)).rewards.tolist() == [7.0] * 5


# --- DDPG -------------------------------------------------------------------------

def test_soft_update_by_hand():
    target = ParamVector({"W0": np.zeros((2, 2))})
    online = ParamVector({"W0": np.ones((2, 2))})
    soft_update(target, online, 0.1)
    np.testing.assert_allclose(target.views["W0"], 0.1)     # θ⁻ ← 0.1·1 + 0.9·0
    soft_update(target, online, 0.1)
    np.testing.assert_allclose(target.views["W0"], 0.19)    # 0.1 + 0.9·0.1


def test_ddpg_critic_loss_is_huber_of_the_one_step_target():
    cfg = DDPGConfig(hidden=(8, 8), batch_size=4, critic_l2=0.0, gamma=0.9, dtype="float64")
    agent = DDPG(magman(), cfg, np.random.default_rng(0))
    o, a, o2 = np.array([0.3, -0.2]), np.array([0.5, -0.5, 0.1, 0.0]), np.array([0.1, 0.4])
    agent.buffer.add(o, a, -0.25, o2, False)       # one transition: every sample is it
    a2 = agent.actor_net.predict(agent.actor_target.views, o2)
    q_next = agent.critic_net.predict(agent.critic_target.views, np.concatenate([o2, a2]))[0]
    q = agent.critic_net.predict(agent.critic.views, np.concatenate([o, a]))[0]
    y = -0.25 + 0.9 * q_next                        # y = r + (1 − T) γ Q⁻(o', π⁻(o'))
    e = q - y
    expected = 0.5 * e * e if abs(e) <= 1 else abs(e) - 0.5
    critic_loss, _ = agent.update()
    assert critic_loss == pytest.approx(expected, rel=1e-9)


def test_time_limit_truncation_is_not_stored_as_terminal():
    agent = DDPG(magman(), DDPGConfig(hidden=(8, 8), warmup_steps=0, batch_size=8),
                 np.random.default_rng(0))
    agent.run_episode(seed=0)                       # Magman: truncated after 100 steps
    assert len(agent.buffer) == 100 and agent.buffer.terminated[:100].max() == 0.0


def test_ddpg_theta_star_is_the_episode_perturbation():
    cfg = DDPGConfig(hidden=(8, 8), warmup_steps=0, batch_size=200,   # > 100 steps: no update
                     sigma_init=1e-3, dtype="float64")
    agent = DDPG(magman(), cfg, np.random.default_rng(0))
    agent.adaptive_sigma.sigma = 1e-2               # σ as eq. 2 left it, not sigma_init
    agent.run_episode(seed=0)                       # no update: the actor does not move
    step = agent.history.best_policy.head_vector() - agent.policy().head_vector()
    assert 0.8e-2 < np.sqrt(np.mean(step ** 2)) < 1.2e-2   # θ_ā = θ_a + σ ξ, σ = 1e-2
    # eq. 2's d: the RMS action change of a perturbation with that σ, on replay observations
    obs = agent.buffer.obs[:100]
    expected = rms_action_change(agent.policy(), obs, 1e-2, np.random.default_rng(1))
    assert 0.5 < agent.history.distances[-1] / expected < 2


# --- DQN ----------------------------------------------------------------------------

def test_dqn_noise_goes_to_the_policy_head_and_theta_star_keeps_it():
    cfg = DQNConfig(hidden=(8, 8), warmup_steps=0, train_every=10**6, sigma_init=1e-3,
                    epsilon_floor=0.0, dtype="float64")
    agent = DQN(magman(continuous=False), cfg, np.random.default_rng(0))
    agent.adaptive_sigma.sigma = 1e-2               # σ as eq. 2 left it, not sigma_init
    agent.run_episode(seed=0)
    best = agent.history.best_policy.head_vector()
    pi, q = agent.params["pi"].vector, agent.params["q"].vector
    step = np.sqrt(np.mean((best - pi) ** 2))
    assert 0.8e-2 < step < 1.2e-2                   # θ* = the perturbed policy head θ_ā …
    assert np.sqrt(np.mean((best - q) ** 2)) > 0.02  # … not the (perturbed) Q head


# --- parameter noise --------------------------------------------------------------------

def identity_policy(discrete):
    head = MLP([2, 2], activation="identity", layer_norm=False, out_activation="identity")
    params = {"W0": np.eye(2), "b0": np.zeros(2)}
    return Policy(None, {}, head, params, None if discrete else -np.ones(2),
                  None if discrete else np.ones(2))


def test_head_distance_by_hand():
    features = np.array([[1.0, 0.0], [0.0, 1.0], [0.2, 0.1], [0.1, 0.3]])
    shifted = {"W0": np.eye(2), "b0": np.array([0.0, 0.15])}   # output += (0, 0.15)
    # DDPG: RMS over batch and action dims of the difference: sqrt(0.15² / 2)
    assert head_distance(identity_policy(False), features, shifted, False) == \
        pytest.approx(0.15 / np.sqrt(2))
    # DQN: the argmax changes on row 3 only (0.2 vs 0.25), of 4 rows
    assert head_distance(identity_policy(True), features, shifted, True) == 0.25


def rms_action_change(policy, obs, sigma, rng, draws=50):
    """d of [dB20] eq. 2 for DDPG, written out: RMS of π(o) − π̃(o) over perturbations."""
    clean = policy.head.forward(policy.head_params, obs)[0]
    diffs = [policy.head.forward({k: v + sigma * rng.standard_normal(v.shape)
                                  for k, v in policy.head_params.items()}, obs)[0] - clean
             for _ in range(draws)]
    return float(np.sqrt(np.mean(np.square(diffs))))


def test_calibrated_sigma_moves_actions_by_the_target_distance():
    rng = np.random.default_rng(0)
    head = MLP([2, 16, 4], "tanh", True, "tanh")
    policy = Policy(None, {}, head, head.init(rng), -np.ones(4), np.ones(4))
    obs = rng.uniform(-1, 1, (256, 2))
    sigma = calibrate_sigma(policy, obs, 0.3, rng)
    assert rms_action_change(policy, obs, sigma, rng) == pytest.approx(0.3, rel=0.15)


def test_sigma0_is_calibrated_to_the_requested_exploration():
    ddpg = DDPGConfig(hidden=(16, 16), warmup_steps=40, dtype="float64")   # its σ_a is 0.2
    cfg = FinetuneConfig(episodes=60, switch_episode=5, exploration=0.5, test_episodes=1,
                         env_kwargs=(("max_seconds", 0.4),), ddpg=ddpg)
    trial = Trial(cfg, seed=1)
    run_to_switch(trial)
    obs = np.random.default_rng(2).uniform(-1, 1, (256, 2))
    d = rms_action_change(trial.policy, obs, trial.result.sigma0, np.random.default_rng(3))
    assert 0.4 < d < 0.6, d


# --- precision ------------------------------------------------------------------------------

@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_the_dtype_field_reaches_networks_buffer_adam_and_policies(dtype, tmp_path):
    agent = DDPG(magman(), DDPGConfig(hidden=(8, 8), warmup_steps=0, batch_size=8, dtype=dtype),
                 np.random.default_rng(0))
    agent.run_episode(seed=0)
    assert agent.history.updates > 0
    for array in (agent.actor.vector, agent.critic_target.vector, agent.actor_opt.m,
                  agent.critic_opt.v, agent.buffer.obs, agent.buffer.rewards,
                  agent.buffer.next_obs, agent.buffer.terminated, agent.buffer.actions):
        assert array.dtype == dtype
    policy = agent.history.best_policy
    assert policy.dtype == dtype and policy.head.predict(policy.head_params, np.zeros(2, dtype)).dtype == dtype
    assert policy.with_head(policy.head_vector().astype(np.float64)).dtype == dtype  # CMA-ES's
    save_policy(policy, tmp_path / "p.npz")
    assert load_policy(tmp_path / "p.npz").dtype == dtype
    dqn = DQN(magman(continuous=False), DQNConfig(hidden=(8, 8), dtype=dtype),
              np.random.default_rng(0))
    assert dqn.params["enc"].vector.dtype == dtype and dqn.policy().dtype == dtype


def test_mlp_keeps_float64_for_gradient_checks():
    net = MLP([3, 5, 2])
    params = net.init(np.random.default_rng(0))
    y, cache = net.forward(params, np.ones((4, 3)))
    grads, dx = net.backward(params, cache, np.ones((4, 2)))
    assert y.dtype == dx.dtype == np.float64 and all(g.dtype == np.float64 for g in grads.values())
    p32 = {k: v.astype(np.float32) for k, v in params.items()}
    y32, cache32 = net.forward(p32, np.ones((4, 3), np.float32))
    g32, _ = net.backward(p32, cache32, np.ones((4, 2), np.float32))
    assert y32.dtype == np.float32 and all(g.dtype == np.float32 for g in g32.values())
    _, dq = huber(y32[:, 0], np.zeros(4, np.float32))
    assert dq.dtype == np.float32
    assert perturb(p32, 0.1, np.random.default_rng(0))["W0"].dtype == np.float32


def test_dqn_copies_its_targets_every_target_every_steps_only():
    def after_one_episode(target_every):
        cfg = DQNConfig(hidden=(8, 8), warmup_steps=10, batch_size=8, train_every=1,
                        target_every=target_every, dtype="float64")
        env = magman(continuous=False, max_seconds=1.2)       # 60-step episodes
        agent = DQN(env, cfg, np.random.default_rng(0))
        agent.run_episode(seed=0)
        return agent
    copied_at_60 = after_one_episode(60)         # copy after the update of step 60
    for part in ("enc", "q", "pi"):
        np.testing.assert_array_equal(copied_at_60.target[part].vector,
                                      copied_at_60.params[part].vector)
    copied_at_50 = after_one_episode(50)         # 10 updates since the copy at step 50
    assert not np.array_equal(copied_at_50.target["q"].vector, copied_at_50.params["q"].vector)
    initial = DQN(magman(continuous=False), DQNConfig(hidden=(8, 8), dtype="float64"),
                  np.random.default_rng(0))
    assert not np.array_equal(copied_at_50.target["q"].vector, initial.params["q"].vector)


def test_a_partly_filled_buffer_samples_only_what_was_written():
    buf = ReplayBuffer(5, obs_dim=1)
    for r in (1.0, 2.0):
        buf.add(np.zeros(1), 0, r, np.zeros(1), False)
    assert set(buf.sample(500, np.random.default_rng(0)).rewards.tolist()) == {1.0, 2.0}
    assert buf.next == 2                                    # the ring moves forward
    tiny = ReplayBuffer(1, obs_dim=1)                      # capacity 1 is allowed
    tiny.add(np.zeros(1), 0, 3.0, np.zeros(1), False)
    tiny.add(np.zeros(1), 0, 4.0, np.zeros(1), False)
    assert tiny.sample(3, np.random.default_rng(0)).rewards.tolist() == [4.0] * 3


def test_replay_rejects_non_scalar_rewards_and_terminals():
    buf = ReplayBuffer(3, obs_dim=1)
    for reward, terminated in (([1.0, 2.0], False), (1.0, [False, True])):
        with pytest.raises(ValueError, match="scalars"):
            buf.add(np.zeros(1), 0, reward, np.zeros(1), terminated)
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, obs_dim=1)


def test_adam_on_a_dict_equals_adam_on_the_flat_vector():
    rng = np.random.default_rng(0)
    params = {"W0": rng.standard_normal((3, 2)), "b0": rng.standard_normal(2),
              "W1": rng.standard_normal((2, 4))}
    flat = ParamVector(params)
    as_dict = {k: v.copy() for k, v in params.items()}
    opt_dict, opt_flat = Adam(as_dict, lr=0.1), Adam(flat.vector, lr=0.1)
    for _ in range(3):
        grads = {k: rng.standard_normal(v.shape) for k, v in params.items()}
        opt_dict.step(as_dict, grads)
        opt_flat.step(flat.vector, flat.flat(grads))
    for k in params:
        np.testing.assert_allclose(as_dict[k], flat.views[k], rtol=1e-12)


def test_hyper_parameter_bounds():
    for kw in ({"betas": (1.0, 0.9)}, {"betas": (0.9, 1.0)}, {"eps": 0.0}, {"lr": 0.0}):
        with pytest.raises(ValueError):
            Adam(np.zeros(2), **kw)
    Adam(np.zeros(2), betas=(0.0, 0.0))                     # the closed ends are allowed
    with pytest.raises(ValueError, match="max_norm"):
        clip_by_norm({"W": np.ones(2)}, 0.0)
    np.testing.assert_allclose(clip_by_norm({"W": np.ones(4)}, 0.5)["W"], 0.25)  # norm 2 → 0.5
    for sigma, delta in ((0.0, 0.2), (1.0, 0.0)):
        with pytest.raises(ValueError):
            AdaptiveSigma(sigma, delta)
    head = {"W0": np.ones((2, 2))}
    np.testing.assert_array_equal(perturb(head, 0.0, np.random.default_rng(0))["W0"], head["W0"])


def test_calibrated_sigma_changes_the_greedy_action_on_the_target_fraction():
    rng = np.random.default_rng(0)
    head = MLP([2, 16, 6], "tanh", True, "identity")
    params = head.init(rng)
    params["W1"] *= 20            # large logits: their RMS change says little about argmax
    policy = Policy(None, {}, head, params)                 # discrete: argmax of 6 logits
    obs = rng.uniform(-1, 1, (512, 2))
    sigma = calibrate_sigma(policy, obs, 0.3, rng)
    clean = np.argmax(head.forward(policy.head_params, obs)[0], axis=1)
    changed = [np.mean(np.argmax(head.forward({k: v + sigma * rng.standard_normal(v.shape)
                                               for k, v in policy.head_params.items()}, obs)[0],
                                 axis=1) != clean) for _ in range(50)]
    assert 0.15 < np.mean(changed) < 0.45, np.mean(changed)   # the eq. 2 loop stops at the median


def test_adam_defaults_are_kingma_and_ba():
    opt = Adam(np.zeros(2))
    assert (opt.lr, opt.betas, opt.eps) == (1e-3, (0.9, 0.999), 1e-8)
