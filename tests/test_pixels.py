"""The pixel pieces: the conv encoder, centered RMSprop, DQN on images, the distilled
head, and MinAtar (only the last tests need it installed; the rest use Catch)."""

import copy
import dataclasses

import gymnasium as gym
import numpy as np
import pytest

import mini_drlcma
from catch_env import CATCH_ID, SIZE
from test_mlp import numeric_grad
from mini_drlcma.variants.conv import ConvNet, col2im, im2col
from mini_drlcma.variants.distill import distill_head, kl_divergence
from mini_drlcma.evaluate import evaluate
from mini_drlcma.variants.pixels import (MINATAR, PixelConfig, PixelDQN, PixelDQNConfig, PixelTrial,
                                PlainDQN, RMSprop)
from mini_drlcma.study.results import load_policy, save_policy
from mini_drlcma.mlp import MLP
from mini_drlcma.policy import Policy
from mini_drlcma.study.runtime import run_trial, save_checkpoint
from mini_drlcma.finetune import TEST_STREAM, integer_seed
from mini_drlcma.learner import episode_seed
from trial_steps import run_to_switch

# DQN on Catch: learns to catch every ball in 3000 steps (about a second)
CATCH_DQN = PixelDQNConfig(episodes=10**6, max_steps=3000, hidden=(), q_hidden=(32,), conv_channels=8,
                      buffer_size=5000, lr=3e-3, train_every=1, target_every=100,
                      warmup_steps=200, l2=0.0, epsilon_start=1.0, epsilon_floor=0.05,
                      epsilon_decay_steps=1000, dtype="float64")


def train(agent, seed=0):
    """Run DQN episodes, each env seeded, until the agent's max_steps."""
    seeds = np.random.default_rng(seed)
    while agent.run_episode(episode_seed(seeds)) is not None:
        pass
    return agent


# --- the convolution --------------------------------------------------------

def direct_convolution(x, w, b):
    """relu(conv) written as the definition: a sum over every output pixel's window."""
    batch, height, width, _ = x.shape
    k, filters = w.shape[0], w.shape[3]
    out = np.zeros((batch, height - k + 1, width - k + 1, filters))
    for n in range(batch):
        for i in range(height - k + 1):
            for j in range(width - k + 1):
                window = x[n, i:i + k, j:j + k, :]
                out[n, i, j] = np.tensordot(window, w, axes=3) + b
    return np.maximum(out, 0)


def test_conv_forward_is_the_convolution_of_its_definition():
    rng = np.random.default_rng(0)
    net = ConvNet((6, 5, 3), channels=4, kernel=3, dense=())
    params = net.init(rng)
    params["conv_b"] = rng.normal(size=4)
    x = rng.normal(size=(2, 6, 5, 3))
    features, _ = net.forward(params, x)
    expected = direct_convolution(x, params["conv_W"], params["conv_b"]).reshape(2, -1)
    np.testing.assert_allclose(features, expected, rtol=1e-12, atol=1e-12)


def test_col2im_is_the_adjoint_of_im2col():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(2, 5, 6, 3))
    y = rng.normal(size=(2, 3, 4, 27))          # H' = W' − 2 for k = 3
    lhs = np.sum(im2col(x, 3) * y)              # <im2col(x), y>
    rhs = np.sum(x * col2im(y, 3, (5, 6, 3)))   # <x, col2im(y)>
    assert lhs == pytest.approx(rhs, rel=1e-12)


def test_conv_net_gradients_match_finite_differences():
    rng = np.random.default_rng(2)
    net = ConvNet((5, 5, 2), channels=3, kernel=2, dense=(4,))
    params = net.init(rng)
    params = {k: v + rng.normal(scale=0.1, size=v.shape) for k, v in params.items()}  # biases ≠ 0
    x = rng.normal(size=(3, 5, 5, 2))
    dy = rng.normal(size=(3, 4))
    loss = lambda: float(np.sum(net.forward(params, x)[0] * dy))  # noqa: E731
    _, cache = net.forward(params, x)
    grads, dx = net.backward(params, cache, dy, input_grad=True)
    for key in params:
        np.testing.assert_allclose(grads[key], numeric_grad(loss, params[key]),
                                   rtol=1e-5, atol=1e-7, err_msg=key)
    np.testing.assert_allclose(dx, numeric_grad(loss, x), rtol=1e-5, atol=1e-7)


def test_conv_net_rejects_images_of_the_wrong_shape():
    net = ConvNet((5, 5, 2))
    with pytest.raises(ValueError, match=r"x must be images \(B, 5, 5, 2\)"):
        net.forward(net.init(np.random.default_rng(0)), np.zeros((1, 5, 5, 3)))
    with pytest.raises(ValueError, match="kernel must lie in 1..5"):
        ConvNet((5, 5, 2), kernel=6)


# --- centered RMSprop -------------------------------------------------------

def test_rmsprop_first_step_is_the_closed_form_with_eps_after_the_root():
    # after one step v = (1 − α) g², ḡ = (1 − α) g, so v − ḡ² = α (1 − α) g²
    lr, alpha, eps = 0.1, 0.9, 0.01
    g = np.array([0.5, -2.0, 0.0])
    p = np.zeros(3)
    RMSprop(p, lr, alpha, eps).step(p, g)
    expected = -lr * g / (np.sqrt(alpha * (1 - alpha)) * np.abs(g) + eps)
    np.testing.assert_allclose(p, expected, rtol=1e-12)


def test_rmsprop_finds_the_minimum_of_a_quadratic():
    target = np.array([1.0, -3.0, 0.5])
    p = np.zeros(3)
    opt = RMSprop(p, lr=0.01, alpha=0.95, eps=1e-3)
    for _ in range(3000):
        opt.step(p, 2 * (p - target))     # ∇‖p − target‖²
    np.testing.assert_allclose(p, target, atol=0.02)


def test_rmsprop_flushes_denormal_moments():
    p = np.zeros(2, np.float32)
    opt = RMSprop(p)
    opt.v[:] = [1e-38, 1.0]               # a float32 denormal and a normal number
    opt.t = opt.FLUSH_EVERY - 1           # the next step flushes
    opt.step(p, np.zeros(2, np.float32))
    assert opt.v[0] == 0 and opt.v[1] == pytest.approx(0.95)


# --- DQN on images --------------------------------------------------------------

@pytest.mark.slow
def test_dqn_on_images_stores_bool_frames_and_learns_catch():
    env = gym.make(CATCH_ID)
    agent = PixelDQN(env, CATCH_DQN, np.random.default_rng(0))
    assert isinstance(agent.encoder, ConvNet) and agent.buffer.obs.dtype == bool
    train(agent)
    assert agent.history.steps == CATCH_DQN.max_steps
    # a uniform random paddle catches about 1 in 5 balls: mean ≈ −0.6. The final head
    # tests 0.56 here (seeds 1-3 of the same run: 1.0 each), so 0.5 separates learning
    # from chance with room
    assert evaluate(env, agent.policy().act, 50, seed=1).mean >= 0.5


def test_epsilon_decays_linearly_after_warmup():
    agent = PixelDQN(gym.make(CATCH_ID), CATCH_DQN, np.random.default_rng(0))
    expected = {200: 1.0, 700: 0.525, 1200: 0.05, 5000: 0.05}   # warm-up 200, decay over 1000
    for steps, eps in expected.items():
        agent.history.steps = steps
        assert agent.random_action_probability() == pytest.approx(eps)


def test_the_falling_epsilon_reaches_the_pixel_dqns_actions():
    # just after the warm-up ε is epsilon_start: 1 makes every action uniform (about a third
    # of them the greedy one, of 3), 0 none; σ ≈ 0 and no update: greedy is θ_a's argmax
    def share_greedy(epsilon_start):
        cfg = dataclasses.replace(CATCH_DQN, warmup_steps=0, epsilon_start=epsilon_start,
                                  epsilon_floor=0.0, epsilon_decay_steps=10**6,
                                  sigma_init=1e-9, train_every=10**6)
        agent = PixelDQN(gym.make(CATCH_ID), cfg, np.random.default_rng(0))
        for seed in range(10):
            agent.run_episode(seed)
        steps, policy = agent.history.steps, agent.policy()
        greedy = [policy.act(o) for o in agent.buffer.obs[:steps]]
        return np.mean(agent.buffer.actions[:steps] == greedy)
    assert share_greedy(0.0) == 1.0 and share_greedy(1.0) < 0.6


def test_minatar_preset_is_the_minatar_papers_dqn():
    assert (MINATAR.buffer_size, MINATAR.batch_size, MINATAR.target_every,
            MINATAR.warmup_steps, MINATAR.train_every) == (100_000, 32, 1000, 5000, 1)
    assert (MINATAR.optimizer, MINATAR.lr, MINATAR.rmsprop_alpha, MINATAR.rmsprop_eps) == \
        ("rmsprop", 2.5e-4, 0.95, 0.01)
    assert (MINATAR.epsilon_start, MINATAR.epsilon_floor, MINATAR.epsilon_decay_steps) == \
        (1.0, 0.1, 100_000)


def test_bad_dqn_image_options_name_the_field():
    with pytest.raises(ValueError, match="optimizer must be one of"):
        PixelDQNConfig(optimizer="sgd")
    with pytest.raises(ValueError, match="conv_channels must be positive"):
        PixelDQNConfig(conv_channels=0)


# --- the distilled head --------------------------------------------------------

def test_kl_gradient_matches_finite_differences():
    rng = np.random.default_rng(3)
    teacher, student = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    loss, grad = kl_divergence(teacher, student)
    numeric = numeric_grad(lambda: kl_divergence(teacher, student)[0], student)
    np.testing.assert_allclose(grad, numeric, rtol=1e-6, atol=1e-9)
    assert loss > 0 and kl_divergence(teacher, teacher + 5.0)[0] == pytest.approx(0, abs=1e-12)


@pytest.fixture(scope="module")
def trained_catch_agent():
    return train(PixelDQN(gym.make(CATCH_ID), CATCH_DQN, np.random.default_rng(0)))


@pytest.mark.slow
def test_distilled_head_agrees_with_the_original_and_leaves_it_alone(trained_catch_agent):
    agent = trained_catch_agent
    policy = agent.policy()
    before = {k: v.copy() for k, v in {**policy.encoder_params, **policy.head_params}.items()}
    obs = agent.buffer.obs[:2000]
    result = distill_head(policy, obs, hidden=16, steps=500, lr=1e-3,
                          rng=np.random.default_rng(0))
    assert result.agreement >= 0.95
    for key, value in {**policy.encoder_params, **policy.head_params}.items():
        np.testing.assert_array_equal(value, before[key], err_msg=key)  # untouched
    new = result.policy
    assert new.encoder.dense_widths == (16,) and new.head.sizes == [16, 3]
    np.testing.assert_array_equal(new.encoder_params["conv_W"], policy.encoder_params["conv_W"])
    # the greedy actions of the new policy on fresh observations are mostly the old ones
    same = np.mean([new.act(o) == policy.act(o) for o in agent.buffer.obs[2000:2500]])
    assert same >= 0.95


def test_the_held_out_observations_only_measure_the_distilled_head():
    # a random conv policy on random Catch-shaped frames, 50 of them: the last 5 (HELD_OUT)
    # are held out. Other frames in their place must leave the trained head bit for bit as
    # it was and change only the agreement and KL measured on them; another first frame
    # (a training one) changes the head
    rng = np.random.default_rng(0)
    encoder = ConvNet((SIZE, SIZE, 2), channels=4, kernel=3, dense=())
    head = MLP([encoder.out_size, 3], out_activation="identity")
    policy = Policy(encoder, encoder.init(rng), head, head.init(rng))
    frames = rng.random((50, SIZE, SIZE, 2)) < 0.3

    def distilled(changed):
        obs = frames.copy()
        obs[changed] = ~obs[changed]
        result = distill_head(policy, obs, hidden=4, steps=3, lr=1e-2,
                              rng=np.random.default_rng(1))
        trained = np.concatenate([result.policy.head_vector(),
                                  *[v.ravel() for v in result.policy.encoder_params.values()]])
        return trained, result.agreement, result.loss
    trained, agreement, loss = distilled(slice(0, 0))
    other_held_out = distilled(slice(45, 50))
    np.testing.assert_array_equal(other_held_out[0], trained)
    assert other_held_out[2] != loss and np.isfinite(loss) and 0 <= agreement <= 1
    assert not np.array_equal(distilled(slice(0, 1))[0], trained)


def test_the_head_is_distilled_on_a_sample_of_the_whole_replay_buffer():
    # 200 DQN steps on Catch (no update: learning is not the point), then 50 of the 200
    # replay observations drawn without replacement from the trial's generator (not the 50
    # oldest), the rest of the distillation from the same generator: rebuilt here from a
    # copy of it (no CMA-ES budget: the switch ends after the distillation)
    dqn = dataclasses.replace(CATCH_DQN, max_steps=200, warmup_steps=20, train_every=10**6)
    cfg = PixelConfig(env_id=CATCH_ID, algo="dqn", dqn=dqn, episodes=10**6, switch_episode=10**6,
                      cmaes_episodes=0, distill_hidden=4, distill_steps=3, distill_obs=50,
                      test_episodes=1)
    t = PixelTrial(cfg, seed=0)
    agent = t.make_agent()
    t.drl_phase(agent)
    rng = copy.deepcopy(t.rng)
    idx = rng.choice(len(agent.buffer), 50, replace=False)
    assert len(agent.buffer) == 200 and idx.max() >= 50
    expected = distill_head(agent.history.best_policy, agent.buffer.obs[idx], 4, 3,
                            cfg.distill_lr, rng)
    t.switch(agent)
    assert t.result.distill_agreement == expected.agreement
    np.testing.assert_array_equal(t.policy.head_vector(), expected.policy.head_vector())


def test_a_policy_with_a_conv_encoder_saves_and_loads(trained_catch_agent, tmp_path):
    policy = trained_catch_agent.policy()
    save_policy(policy, tmp_path / "p.npz")
    loaded = load_policy(tmp_path / "p.npz")
    obs = trained_catch_agent.buffer.obs[:50]
    assert [loaded.act(o) for o in obs] == [policy.act(o) for o in obs]
    with pytest.raises(ValueError, match=r"obs must be one observation of shape \(5, 5, 2\)"):
        policy.act(np.zeros(SIZE * SIZE * 2))


@pytest.mark.slow
def test_pipeline_dqn_then_distilled_head_then_cmaes():
    cfg = PixelConfig(env_id=CATCH_ID, algo="dqn", dqn=CATCH_DQN, episodes=10**6,
                         switch_episode=10**6, cmaes_episodes=45, distill_hidden=8,
                         distill_steps=300, distill_obs=2000, test_stages=True, test_episodes=20)
    res = run_trial(cfg, seed=0)
    drl = res.phases.count("drl")
    # n = 8·3 + 3 = 27, λ = 4 + ⌊3 ln 27⌋ = 13: three whole generations fit in 45 episodes
    assert res.phases.count("cmaes") == 39 and len(res.returns) == drl + 39
    assert set(res.stage_tests) == {"drl final", "drl", "distilled", "cmaes mean"}
    assert res.distill_agreement >= 0.95
    assert res.best_policy.head.sizes == [8, 3]       # CMA-ES tuned the new head's last layer


@pytest.mark.slow
def test_pixel_pipeline_resumes_from_its_checkpoint_bit_for_bit(tmp_path):
    cfg = PixelConfig(env_id=CATCH_ID, algo="dqn", dqn=CATCH_DQN, episodes=10**6,
                         switch_episode=10**6, cmaes_episodes=39, distill_hidden=8,
                         distill_steps=300, distill_obs=2000, test_stages=True, test_episodes=20)
    full = run_trial(cfg, seed=0)
    t = PixelTrial(cfg, seed=0)     # interrupted after one CMA-ES generation
    run_to_switch(t)
    t.run_generation()
    save_checkpoint(t, tmp_path / "c.npz", 0.0)
    resumed = run_trial(cfg, seed=0, checkpoint=tmp_path / "c.npz", resume=True)
    assert resumed.returns == full.returns and resumed.test_mean == full.test_mean
    assert (resumed.stage_tests, resumed.distill_agreement, resumed.drl_frames) == \
        (full.stage_tests, full.distill_agreement, full.drl_frames)


def test_distill_options_are_checked():
    with pytest.raises(ValueError, match="distill_hidden must be None, or >= 1 with algo 'dqn'"):
        PixelConfig(distill_hidden=32)                 # algo ddpg
    with pytest.raises(ValueError, match="cmaes_episodes must be >= 0"):
        PixelConfig(cmaes_episodes=-1)


# --- MinAtar ----------------------------------------------------------------------

def test_without_minatar_the_error_says_how_to_install_it(monkeypatch):
    monkeypatch.setattr(mini_drlcma, "MINATAR_INSTALLED", False)
    with pytest.raises(ModuleNotFoundError, match=r"pip install 'mini_drlcma\[minatar\]'"):
        mini_drlcma.check_minatar("MinAtar/Breakout-v1")


@pytest.mark.slow
def test_minatar_breakout_smoke():
    pytest.importorskip("minatar")
    env = gym.make("MinAtar/Breakout-v1")
    assert env.spec.max_episode_steps == mini_drlcma.MINATAR_MAX_STEPS
    assert env.observation_space.shape == (10, 10, 4) and env.action_space.n == 3
    agent = PixelDQN(env, dataclasses.replace(MINATAR, max_steps=300, warmup_steps=100),
                np.random.default_rng(0))
    train(agent)
    assert agent.history.updates == 200 and agent.encoder.out_size == 8 * 8 * 16


@pytest.mark.slow
def test_plain_dqn_control_acts_on_q_without_parameter_noise():
    env = gym.make(CATCH_ID)
    agent = train(PlainDQN(env, CATCH_DQN, np.random.default_rng(0)))
    assert agent.adaptive_sigma.sigma == CATCH_DQN.sigma_init and agent.history.best_policy is None
    p = agent.params
    q_policy = Policy(agent.encoder, dict(p["enc"].views), agent.q_head, dict(p["q"].views))
    assert evaluate(env, q_policy.act, 50, seed=1).mean >= 0.9


FRAMES_CFG = PixelConfig(env_id=CATCH_ID, algo="dqn", dqn=CATCH_DQN, episodes=10**6,
                         switch_episode=10**6, cmaes_frames=130, distill_hidden=8,
                         distill_steps=100, distill_obs=1000, test_stages=True, test_episodes=5,
                         rescore_top=3, rescore_episodes=4)


@pytest.mark.slow
def test_a_cmaes_budget_in_frames_runs_generations_while_fewer_frames_are_played():
    res = run_trial(FRAMES_CFG, seed=0)
    cmaes = res.phases.count("cmaes")
    # Catch's episodes are 4 frames: λ = 13 candidates play 52 frames a generation,
    # so generations start at 0, 52 and 104 frames (< 130) and the budget ends at 156
    assert res.cmaes_frames == [52, 104, 156] and cmaes == 39
    with pytest.raises(ValueError, match="cmaes_frames"):
        dataclasses.replace(FRAMES_CFG, cmaes_episodes=10)


@pytest.mark.slow
def test_the_rescored_rule_tests_the_finalist_with_the_best_mean_over_fresh_episodes():
    t = PixelTrial(FRAMES_CFG, seed=0)
    run_to_switch(t)
    while t.generation_fits():
        t.run_generation()
    finalists = list(t.finalists)
    cmaes_returns = t.result.returns[-39:]
    # the finalists: the 3 best training returns of θ* and the 39 candidates, best first
    expected = sorted([t.result.switch_return] + cmaes_returns, reverse=True)[:3]
    assert [r for r, _ in finalists] == expected
    t.test()
    res = t.result
    # every finalist played the same 4 Catch episodes of 4 frames
    assert len(res.rescore_means) == 3 and res.rescore_frames == 3 * 4 * 4
    best = finalists[int(np.argmax(res.rescore_means))][1]
    again = evaluate(t.env, t.policy.with_head(best).act, 5,
                     seed=integer_seed(0, TEST_STREAM))
    assert res.stage_tests["rescored"] == [again.mean, again.std]


@pytest.mark.slow
def test_the_rescored_rule_resumes_from_a_checkpoint(tmp_path):
    full = run_trial(FRAMES_CFG, seed=0)
    t = PixelTrial(FRAMES_CFG, seed=0)
    run_to_switch(t)
    t.run_generation()
    save_checkpoint(t, tmp_path / "c.npz", 0.0)
    resumed = run_trial(FRAMES_CFG, seed=0, checkpoint=tmp_path / "c.npz", resume=True)
    assert (resumed.returns, resumed.cmaes_frames, resumed.rescore_means, resumed.stage_tests) \
        == (full.returns, full.cmaes_frames, full.rescore_means, full.stage_tests)
