"""DQN, DDPG, the policy split, parameter noise and evaluation."""

import gymnasium as gym
import numpy as np
import pytest

import mini_drlcma  # noqa: F401
from mini_drlcma.ddpg import DDPG, DDPGConfig, actor_gradient, train_ddpg
from mini_drlcma.dqn import DQN, DQNConfig, td_target, train_dqn
from mini_drlcma.evaluate import evaluate, rollout
from mini_drlcma.losses import softmax_cross_entropy
from mini_drlcma.mlp import MLP
from mini_drlcma.param_noise import (AdaptiveSigma, calibrate_sigma, ddpg_distance,
                                     dqn_distance, head_distance, perturb)
from mini_drlcma.study.results import load_policy, save_policy
from mini_drlcma.policy import Policy, split_head
from mini_drlcma.replay import Batch

from test_mlp import numeric_grad, rel_err


def magman(**kw):
    return gym.make("mini_drlcma/Magman-v0", **kw)


# --- targets and gradients ---------------------------------------------------

def test_td_target_terminal_vs_truncated():
    q_next = np.array([[1.0, 5.0], [2.0, 3.0], [4.0, -1.0]])
    logits_next = np.array([[0.0, 1.0], [3.0, 0.0], [0.0, 2.0]])  # target policy picks 1, 0, 1
    rewards = np.array([1.0, 1.0, 1.0])
    terminated = np.array([0.0, 1.0, 0.0])  # a truncated step is stored as terminated = 0
    y = td_target(rewards, terminated, 0.9, q_next, logits_next)
    # uses Q⁻ at argmax π⁻, not max Q⁻ (row 0: both 5; row 2: π⁻ picks −1 though max is 4)
    np.testing.assert_allclose(y, [1 + 0.9 * 5.0, 1.0, 1 + 0.9 * -1.0])


def test_actor_gradient_through_critic_matches_finite_differences():
    rng = np.random.default_rng(0)
    actor = MLP([3, 5, 2], "tanh", True, "tanh")
    critic = MLP([5, 6, 1], "tanh", True, "identity")
    ap, cp = actor.init(rng), critic.init(rng)
    obs = rng.standard_normal((7, 3))
    _, grads = actor_gradient(actor, critic, ap, cp, obs)
    for key in ap:
        num = numeric_grad(lambda: actor_gradient(actor, critic, ap, cp, obs)[0], ap[key])
        assert rel_err(grads[key], num) < 1e-6, key


def dqn_agent(seed=0, **kw):
    env = magman(continuous=False)
    return DQN(env, DQNConfig(warmup_steps=50, **{"dtype": "float64", **kw}),
               np.random.default_rng(seed))


def random_batch(rng, n_obs=2, n_act=16, size=8):
    return Batch(rng.standard_normal((size, n_obs)), rng.integers(0, n_act, size),
                 rng.standard_normal(size), rng.standard_normal((size, n_obs)),
                 (rng.random(size) < 0.3).astype(float))


def test_policy_head_cross_entropy_gradient_matches_finite_differences():
    agent = dqn_agent()
    batch = random_batch(np.random.default_rng(1))
    _, _, grads = agent.gradients(batch)
    p = {part: v.views for part, v in agent.params.items()}
    feat = agent.encoder.forward(p["enc"], batch.obs)[0]
    labels = np.argmax(agent.q_head.forward(p["q"], feat)[0], axis=1)

    def loss():
        logits = agent.pi_head.forward(p["pi"], feat)[0]
        return softmax_cross_entropy(logits, labels)[0] + agent.cfg.l2 * np.sum(p["pi"]["W0"] ** 2)
    for key in p["pi"]:
        np.testing.assert_allclose(grads["pi"][key], numeric_grad(loss, p["pi"][key]),
                                   rtol=1e-6, atol=1e-9)


def test_policy_head_gradient_does_not_reach_encoder():
    a, b = dqn_agent(), dqn_agent()
    b.params["pi"].vector += 5.0  # a very different policy head
    batch = random_batch(np.random.default_rng(2))
    ga, gb = a.gradients(batch)[2], b.gradients(batch)[2]
    for key in ga["enc"]:
        np.testing.assert_array_equal(ga["enc"][key], gb["enc"][key])
    assert not np.array_equal(ga["pi"]["W0"], gb["pi"]["W0"])


# --- parameter noise -----------------------------------------------------------

def test_adaptive_sigma_moves_the_right_way():
    s = AdaptiveSigma(1.0, delta=0.2)
    assert s.update(0.1) == pytest.approx(1.01)      # too little exploration: grow
    assert s.update(0.2) == pytest.approx(1.01 ** 2)  # d = δ counts as "within"
    assert s.update(0.5) == pytest.approx(1.01)      # too much: shrink
    with pytest.raises(ValueError, match="alpha"):
        AdaptiveSigma(1.0, 0.2, alpha=1.0)
    with pytest.raises(ValueError, match="distance"):
        s.update(np.nan)


def test_perturb_leaves_input_untouched_and_has_scale_sigma():
    head = MLP([10, 200, 5]).init(np.random.default_rng(0))
    before = {k: v.copy() for k, v in head.items()}
    noisy = perturb(head, 0.3, np.random.default_rng(1))
    for k in head:
        np.testing.assert_array_equal(head[k], before[k])
    diff = np.concatenate([(noisy[k] - head[k]).ravel() for k in head])
    assert diff.std() == pytest.approx(0.3, rel=0.05)  # ~3200 draws: 1 % standard error


def test_distances():
    a = np.array([[0.0, 1.0], [2.0, 0.0]])
    assert ddpg_distance(a, a + 0.5) == pytest.approx(0.5)
    assert dqn_distance(a, np.array([[1.0, 0.0], [3.0, 0.0]])) == 0.5


@pytest.mark.parametrize("discrete", [False, True])
def test_calibrate_sigma_reaches_target_distance(discrete):
    rng = np.random.default_rng(0)
    head = MLP([2, 16, 4], "tanh", True, "identity" if discrete else "tanh")
    policy = Policy(None, {}, head, head.init(rng),
                    None if discrete else -np.ones(4), None if discrete else np.ones(4))
    obs = rng.uniform(-1, 1, (256, 2))
    target = 0.3
    sigma = calibrate_sigma(policy, obs, target, rng)
    d = np.mean([head_distance(policy, obs, perturb(policy.head_params, sigma, rng), discrete)
                 for _ in range(100)])
    assert d == pytest.approx(target, rel=0.3)


# --- policy ----------------------------------------------------------------------

def test_policy_head_vector_and_save_load(tmp_path):
    agent = dqn_agent()
    policy = agent.policy()
    vec = policy.head_vector()
    assert vec.size == sum(v.size for v in policy.head_params.values())
    other = policy.with_head(vec + 1.0)
    np.testing.assert_array_equal(policy.head_vector(), vec)           # original untouched
    assert other.encoder_params is policy.encoder_params               # θ_s shared, as is
    save_policy(policy, tmp_path / "p.npz")
    loaded = load_policy(tmp_path / "p.npz")
    obs = np.array([0.2, -0.1])
    assert loaded.act(obs) == policy.act(obs)
    np.testing.assert_array_equal(loaded.head_vector(), vec)
    ddpg_policy = DDPG(magman(), DDPGConfig(), np.random.default_rng(0)).policy()
    save_policy(ddpg_policy, tmp_path / "d.npz")
    np.testing.assert_array_equal(load_policy(tmp_path / "d.npz").act(obs), ddpg_policy.act(obs))
    assert ddpg_policy.act(obs).shape == (4,)


def test_split_head_keeps_the_policy_and_shrinks_the_head(tmp_path):
    policy = DDPG(magman(), DDPGConfig(), np.random.default_rng(0)).policy()
    for v in policy.head_params.values():  # away from the init values (gain 1, shift 0)
        v += 0.1 * np.random.default_rng(1).standard_normal(v.shape)
    obs = np.random.default_rng(2).uniform(-1, 1, (5, 2))
    assert split_head(policy, 3) is policy  # all three layers: nothing to split
    for layers, n in ((1, 64 * 4 + 4), (2, 64 * 64 + 64 + 2 * 64 + 64 * 4 + 4)):
        split = split_head(policy, layers)
        assert split.head_vector().size == n
        # θ_a = the actor's last layers: the tail of its flat parameter vector
        np.testing.assert_array_equal(split.head_vector(), policy.head_vector()[-n:])
        for o in obs:
            np.testing.assert_array_equal(split.act(o), policy.act(o))
        save_policy(split, tmp_path / f"s{layers}.npz")
        np.testing.assert_array_equal(load_policy(tmp_path / f"s{layers}.npz").act(obs[0]),
                                      policy.act(obs[0]))
    for bad in (0, 4):
        with pytest.raises(ValueError, match="head_layers"):
            split_head(policy, bad)
    with pytest.raises(ValueError, match="encoder"):
        split_head(split, 1)


# --- smoke runs ---------------------------------------------------------------------

def test_ddpg_smoke_run_updates_and_is_deterministic():
    cfg = DDPGConfig(episodes=3, warmup_steps=100, batch_size=16)
    policy, h = train_ddpg(magman(), cfg, seed=4)
    assert len(h.returns) == 3 and h.steps == 300
    assert h.updates == 200  # one per step after the warm-up
    assert h.sigmas[0] == 0.0 and h.sigmas[1] > 0  # warm-up, then parameter noise
    assert h.best_return == max(h.returns[1:]) and h.best_policy is not None
    _, h2 = train_ddpg(magman(), cfg, seed=4)
    assert h.returns == h2.returns and h.sigmas == h2.sigmas
    _, h3 = train_ddpg(magman(), cfg, seed=5)
    assert h.returns != h3.returns


def test_best_policy_reproduces_best_return():
    env = magman()
    _, h = train_ddpg(env, DDPGConfig(episodes=4, warmup_steps=100, batch_size=16), seed=0)
    # Magman is deterministic: θ* replays its episode's return exactly
    assert rollout(env, h.best_policy.act) == pytest.approx(h.best_return, abs=1e-9)


def test_dqn_smoke_run_updates_and_is_deterministic():
    cfg = DQNConfig(episodes=3, warmup_steps=100, batch_size=16, train_every=4, target_every=50)
    policy, h = train_dqn(magman(continuous=False), cfg, seed=1)
    assert h.steps == 300 and h.updates == 50  # steps 104, 108, ..., 300
    assert all(0 <= d <= 1 for d in h.distances)
    _, h2 = train_dqn(magman(continuous=False), cfg, seed=1)
    assert h.returns == h2.returns and h.distances == h2.distances
    assert isinstance(policy.act(np.zeros(2)), int)


def test_max_steps_cuts_training():
    _, h = train_ddpg(magman(), DDPGConfig(episodes=10, max_steps=250, warmup_steps=50), seed=0)
    assert h.steps == 250 and len(h.returns) == 2  # the cut third episode is not recorded


def test_non_finite_loss_stops_training():
    agent = DDPG(magman(), DDPGConfig(warmup_steps=0, batch_size=4), np.random.default_rng(0))
    for _ in range(4):
        agent.buffer.add(np.zeros(2), np.zeros(4), np.nan, np.zeros(2), False)
    with pytest.raises(FloatingPointError, match="critic"):
        agent.update()


def test_bad_spaces_and_configs():
    with pytest.raises(TypeError, match="Discrete"):
        DQN(magman(), DQNConfig(), np.random.default_rng(0))
    with pytest.raises(TypeError, match="Box"):
        DDPG(magman(continuous=False), DDPGConfig(), np.random.default_rng(0))
    with pytest.raises(TypeError, match="observation space"):
        DQN(gym.make("FrozenLake-v1"), DQNConfig(), np.random.default_rng(0))
    with pytest.raises(ValueError, match="gamma"):
        DDPGConfig(gamma=1.5)
    with pytest.raises(ValueError, match="tau"):
        DDPGConfig(tau=0)
    with pytest.raises(ValueError, match="batch_size"):
        DQNConfig(batch_size=0)
    with pytest.raises(ValueError, match="epsilon"):
        DQNConfig(epsilon=0)


# --- evaluation -------------------------------------------------------------------------

def test_evaluate_scores_undiscounted_returns():
    env = magman()
    res = evaluate(env, lambda obs: -np.ones(4), episodes=3, seed=0)
    # all magnets off from x = 0: the ball stays, reward −0.035 for 100 steps
    assert res.mean == pytest.approx(-3.5) and res.std == pytest.approx(0.0, abs=1e-12)
    assert res.returns.shape == (3,)
    with pytest.raises(ValueError, match="episodes"):
        evaluate(env, lambda obs: -np.ones(4), episodes=0)


# --- eq. 2's distance and θ* of DQN -------------------------------------------------------

@pytest.mark.parametrize("pixels", [False, True])
def test_dqn_distance_counts_the_noise_not_the_learning(pixels):
    # σ → 0: the perturbed head is the head the episode started with, so d must be 0
    # even though the head learns at every step (the CartPole preset, 200 warm-up steps;
    # when π was read from the live head, the first two episodes after warm-up measured
    # d = 0.364 and 0.278 here)
    from mini_drlcma.dqn import CARTPOLE
    kw = {f: getattr(CARTPOLE, f) for f in ("lr", "batch_size", "train_every", "target_every",
                                           "buffer_size", "l2", "epsilon_floor")}
    kw.update(sigma_init=1e-9, warmup_steps=200)
    if pixels:
        from mini_drlcma.variants.pixels import PixelDQN, PixelDQNConfig
        agent = PixelDQN(gym.make("CartPole-v1"),
                         PixelDQNConfig(**kw, optimizer="adam", epsilon_decay_steps=0),
                         np.random.default_rng(0))
    else:
        agent = DQN(gym.make("CartPole-v1"), DQNConfig(**kw), np.random.default_rng(0))
    seeds = np.random.default_rng(1)
    after_warmup = []
    while len(agent.history.returns) < 16:
        start = agent.history.steps
        head = agent.params["pi"].vector.copy()
        agent.run_episode(int(seeds.integers(2**31 - 1)))
        if start >= 200:
            assert not np.array_equal(agent.params["pi"].vector, head)   # the head learned
            after_warmup.append(agent.history.distances[-1])
    assert len(after_warmup) >= 3 and all(d == 0.0 for d in after_warmup)


def test_dqn_distance_sees_the_noise():
    # the other side: a large σ changes greedy actions, and d counts them
    agent = DQN(gym.make("CartPole-v1"), DQNConfig(warmup_steps=0, sigma_init=10.0,
                                                   epsilon_floor=0.0, train_every=10**6),
                np.random.default_rng(0))
    agent.run_episode(3)
    assert agent.history.distances[-1] > 0.2


def test_dqn_theta_star_is_the_perturbed_head_and_the_end_encoder():
    agent = DQN(gym.make("CartPole-v1"), DQNConfig(warmup_steps=0, train_every=1, batch_size=8,
                                                   epsilon_floor=0.0, lr=1e-3),
                np.random.default_rng(2))
    head_before = agent.params["pi"].vector.copy()
    enc_before = agent.params["enc"].vector.copy()
    rng_copy = np.random.default_rng(2)
    rng_copy.bit_generator.state = agent.rng.bit_generator.state
    agent.run_episode(5)
    best = agent.history.best_policy
    # the head: θ_a as the episode started, plus the episode's one draw σ ξ of eq. 1
    start_views = agent.params["pi"].__class__(agent.pi_head.init(np.random.default_rng(9)),
                                               "float32")
    start_views.vector[...] = head_before
    expected = perturb(start_views.views, 0.05, rng_copy)
    for k in expected:
        np.testing.assert_array_equal(best.head_params[k], expected[k])
    # the encoder: as it was at the episode's end (it learned during the episode)
    assert not np.array_equal(agent.params["enc"].vector, enc_before)
    for k, v in agent.params["enc"].views.items():
        np.testing.assert_array_equal(best.encoder_params[k], v)


@pytest.mark.parametrize("pixels", [False, True])
def test_dqn_acts_with_the_perturbed_head(pixels):
    # eq. 1's noise chooses the actions: with no update and no ε floor, every action of the
    # episode is argmax π̃ for θ_ā = θ_a + σ ξ, the episode's one draw, rebuilt here from a
    # copy of the agent's generator; σ = 1 makes the unperturbed head choose otherwise often
    kw = dict(warmup_steps=0, sigma_init=1.0, epsilon_floor=0.0, train_every=10**6,
              dtype="float64")
    env, rng = magman(continuous=False), np.random.default_rng(0)
    if pixels:
        from mini_drlcma.variants.pixels import PixelDQN, PixelDQNConfig
        agent = PixelDQN(env, PixelDQNConfig(**kw, epsilon_decay_steps=0), rng)
    else:
        agent = DQN(env, DQNConfig(**kw), rng)
    draws = np.random.default_rng()
    draws.bit_generator.state = agent.rng.bit_generator.state
    noisy = perturb(agent.params["pi"].views, 1.0, draws)
    agent.run_episode(seed=0)
    obs, actions = agent.buffer.obs[:100], agent.buffer.actions[:100]
    feat = agent.encoder.forward(agent.params["enc"].views, obs)[0]
    perturbed = np.argmax(agent.pi_head.forward(noisy, feat)[0], axis=1)
    clean = np.argmax(agent.pi_head.forward(agent.params["pi"].views, feat)[0], axis=1)
    np.testing.assert_array_equal(actions, perturbed)
    assert np.mean(clean != perturbed) > 0.2
