"""Magman against its equations: a fine RK4 reference of the same ODE, written here."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mini_drlcma  # noqa: F401  (registers the id)
from mini_drlcma.magman import MagmanEnv, rhs

ALPHA, BETA, B, M, DT = 5.52e-10, 1.75e-4, 0.0161, 0.032, 0.02
MAGNETS = np.array([0.025, 0.05, 0.075, 0.1])


def equations(x, v, u):
    """dx/dt = v, dv/dt = (−b v + F(x, u)) / m with F = Σ u_i (−α d_i) / (d_i² + β)³,
    written here from the paper's equations."""
    d = x - MAGNETS[:len(u)]
    force = np.sum(u * (-ALPHA * d) / (d * d + BETA) ** 3)
    return v, (-B * v + force) / M


def test_the_equations_of_motion_in_magman_are_the_papers():
    rng = np.random.default_rng(5)
    for _ in range(200):
        x, v, u = rng.uniform(-0.035, 0.105), rng.uniform(-1, 1), rng.uniform(0, 0.6, 4)
        np.testing.assert_allclose(rhs(x, v, u, tuple(MAGNETS)), equations(x, v, u),
                                   rtol=1e-12, atol=1e-15)


def reference_step(x, v, u, substeps=2000):
    """RK4 on magman's equations of motion (checked above), then the position bound."""
    magnets = tuple(MAGNETS[:len(u)])

    def deriv(x, v):
        return rhs(x, v, u, magnets)
    h = DT / substeps
    for _ in range(substeps):
        k1 = deriv(x, v)
        k2 = deriv(x + h / 2 * k1[0], v + h / 2 * k1[1])
        k3 = deriv(x + h / 2 * k2[0], v + h / 2 * k2[1])
        k4 = deriv(x + h * k3[0], v + h * k3[1])
        x += h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v += h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    if not -0.035 <= x <= 0.105:
        x, v = min(max(x, -0.035), 0.105), 0.0
    return x, v


def test_check_env_passes_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(gym.make("mini_drlcma/Magman-v0").unwrapped)
        check_env(gym.make("mini_drlcma/Magman-v0", continuous=False).unwrapped)


def test_one_step_matches_reference_from_random_states():
    env = MagmanEnv()
    rng = np.random.default_rng(0)
    for _ in range(25):
        x0, v0 = rng.uniform(-0.03, 0.1), rng.uniform(-0.5, 0.5)
        a = rng.uniform(-1, 1, 4)
        env.reset(options={"true_state": (x0, v0)})
        env.step(a)
        x_ref, v_ref = reference_step(x0, v0, 0.3 * a + 0.3, substeps=400)
        x, v = env.true_state
        assert abs(x - x_ref) <= 2.3e-6   # no larger than the original library's (2 RK4 steps)
        assert abs(v - v_ref) <= 3e-4


def test_closed_loop_episode_matches_reference():
    env = MagmanEnv()
    obs, _ = env.reset()
    x_ref, v_ref, worst = 0.0, 0.0, 0.0
    for _ in range(100):
        # PD-like: the second magnet (x = 0.05 m) pulls the ball in, braking on velocity
        a = -np.ones(4)
        a[1] = np.clip(-0.5 - 5 * obs[0] - 20 * obs[1], -1, 1)
        obs, *_ = env.step(a)
        x_ref, v_ref = reference_step(x_ref, v_ref, 0.3 * a + 0.3, substeps=200)
        worst = max(worst, abs(env.true_state[0] - x_ref))
    assert worst <= 1e-5
    assert abs(x_ref - 0.035) < 0.01  # the controller really moved the ball to the target


def test_episode_length_and_truncation():
    env = gym.make("mini_drlcma/Magman-v0")
    env.reset(seed=0)
    steps, truncated, terminated = 0, False, False
    while not (truncated or terminated):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        steps += 1
    assert steps == 100 and truncated and not terminated


def test_leaving_the_track_clips_position_and_stops_ball():
    env = MagmanEnv()
    env.reset(options={"true_state": (0.104, 1.0)})
    env.step(-np.ones(4))
    assert env.true_state == (0.105, 0.0)
    env.reset(options={"true_state": (-0.034, -1.0)})
    env.step(-np.ones(4))
    assert env.true_state == (-0.035, 0.0)


def test_observation_and_reward_types():
    for reward_type in ("absolute", "quadratic", "binary"):
        env = MagmanEnv(reward_type=reward_type)
        env.reset(options={"true_state": (0.05, 0.0)})
        obs, r, *_ = env.step(-np.ones(4))  # all magnets off: only friction acts
        x, v = env.true_state
        np.testing.assert_allclose(obs, [(x - 0.035) / 0.07, v / 0.4], rtol=1e-6)
        expected = {"absolute": -abs(x - 0.035), "quadratic": -(x - 0.035) ** 2,
                    "binary": 0.0}[reward_type]
        assert r == pytest.approx(expected)
    env = MagmanEnv(reward_type="binary")
    env.reset(options={"true_state": (0.035, 0.0)})
    assert env.step(-np.ones(4))[1] == 1.0


def test_discrete_actions_are_on_off_patterns():
    env = MagmanEnv(continuous=False)
    assert env.action_space.n == 16
    assert env._currents(0b0101) == (0.6, 0.0, 0.6, 0.0)
    env_c = MagmanEnv()
    for k in (0, 5, 15):
        env.reset(options={"true_state": (0.03, 0.1)})
        env_c.reset(options={"true_state": (0.03, 0.1)})
        env.step(k)
        env_c.step(np.array([1.0 if (k >> i) & 1 else -1.0 for i in range(4)]))
        assert env.true_state == env_c.true_state


def test_out_of_range_continuous_actions_are_clipped():
    a, b = MagmanEnv(), MagmanEnv()
    a.reset(options={"true_state": (0.03, 0.0)})
    b.reset(options={"true_state": (0.03, 0.0)})
    a.step(np.array([5.0, -3.0, 1.0, 0.0]))
    b.step(np.array([1.0, -1.0, 1.0, 0.0]))
    assert a.true_state == b.true_state


def test_same_actions_same_trajectory_and_pickling():
    env = gym.make("mini_drlcma/Magman-v0")
    env.reset(seed=3)
    actions = np.random.default_rng(3).uniform(-1, 1, (30, 4))
    first = [env.step(a)[0] for a in actions]
    env.reset(seed=3)
    second = [env.step(a)[0] for a in actions]
    np.testing.assert_array_equal(first, second)
    raw = MagmanEnv()
    raw.reset()
    raw.step(actions[0])
    copy = pickle.loads(pickle.dumps(raw))
    assert copy.step(actions[1])[0].tolist() == raw.step(actions[1])[0].tolist()


def test_render_picture():
    env = MagmanEnv(render_mode="rgb_array")
    env.reset()
    env.step(np.ones(4))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert (img == (200, 30, 30)).all(axis=2).any()  # the ball is drawn
    assert MagmanEnv().render() is None


def test_fewer_magnets():
    env = gym.make("mini_drlcma/Magman-v0", magnets=2)
    assert env.action_space.shape == (2,)
    env.reset()
    env.step(np.zeros(2))


def test_bad_input():
    env = MagmanEnv()
    env.reset()
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0, 0, 0]))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="integer"):
        MagmanEnv(continuous=False).step(16)
    with pytest.raises(ValueError, match="reward_type"):
        MagmanEnv(reward_type="dense")
    with pytest.raises(ValueError, match="magnets"):
        MagmanEnv(magnets=5)
    with pytest.raises(ValueError, match="true_state"):
        env.reset(options={"true_state": (0.2, 0.0)})
