"""A generation played in lockstep gives the returns of the one-by-one path."""

import numpy as np
import pytest

from catch_env import CATCH_ID
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.ddpg import DDPGConfig
from mini_drlcma.finetune import Trial, make_env
from mini_drlcma.study.lockstep import env_actions, lockstep_episodes, stack_heads, stacked_forward
from mini_drlcma.mlp import MLP
from mini_drlcma.variants.pixels import PixelConfig, PixelTrial
from mini_drlcma.policy import Policy
from mini_drlcma.finetune import rollout_seeds
from test_pixels import CATCH_DQN
from trial_steps import run_to_switch


def test_stacked_forward_is_each_head_on_its_own_row():
    cfg = FinetuneConfig(episodes=3 + 12, switch_episode=3, popsize=6, test_episodes=1,
                         env_kwargs=(("max_seconds", 0.1),), ddpg=DDPGConfig(hidden=(8, 8)))
    t = Trial(cfg, seed=0)
    run_to_switch(t)
    X, obs = t.es.ask(), np.random.default_rng(1).uniform(-1, 1, (6, 2)).astype(np.float32)
    rows = stacked_forward(t.policy.head, stack_heads(t.policy, X), obs)
    for i, x in enumerate(X):
        np.testing.assert_allclose(rows[i], t.policy.with_head(x).head.predict(
            t.policy.with_head(x).head_params, obs[i]), rtol=1e-6, atol=1e-7)


def test_the_actions_of_a_batch_are_to_env_row_by_row():
    head = MLP([2, 3], "tanh", False, "tanh")
    outputs = np.array([[0.2, -0.5, 0.9], [0.7, 0.7, -1.0], [-1.0, 0.0, 1.0]], np.float32)
    discrete = Policy(None, {}, head, head.init(np.random.default_rng(0)))
    assert env_actions(discrete, outputs) == [2, 0, 2]                # a tie: the first, as argmax
    assert env_actions(discrete, outputs) == [discrete.to_env(row) for row in outputs]
    continuous = Policy(None, {}, head, head.init(np.random.default_rng(0)),
                        action_low=[0.0, -2.0, 10.0], action_high=[1.0, 2.0, 30.0])
    for action, row in zip(env_actions(continuous, outputs), outputs):
        np.testing.assert_array_equal(action, continuous.to_env(row))
    np.testing.assert_allclose(env_actions(continuous, outputs)[0], [0.6, -1.0, 29.0], rtol=1e-6)


@pytest.mark.parametrize("variant", ["magman", "catch"])
@pytest.mark.slow
def test_lockstep_episodes_are_the_one_by_one_episodes(variant):
    if variant == "magman":   # float32 actions: the returns agree to float32 rounding
        cfg = FinetuneConfig(episodes=3 + 2 * 29, switch_episode=3, rollouts=2, test_episodes=1,
                             ddpg=DDPGConfig(warmup_steps=100))
        t = Trial(cfg, seed=0)
    else:                     # discrete: the same argmax, so exactly the same episodes
        cfg = PixelConfig(env_id=CATCH_ID, algo="dqn", dqn=CATCH_DQN, episodes=10**6,
                          switch_episode=10**6, cmaes_episodes=45, test_episodes=1)
        t = PixelTrial(cfg, seed=0)
    run_to_switch(t)
    X = t.es.ask()
    seeds = rollout_seeds(0, 0, X.shape[0] * cfg.rollouts).reshape(X.shape[0], cfg.rollouts)
    one_by_one, frames_one_by_one = t.score(X, seeds)
    envs = [make_env(cfg) for _ in range(seeds.size)]
    together, frames = lockstep_episodes(envs, t.policy, X, seeds)
    np.testing.assert_array_equal(frames, frames_one_by_one)
    assert frames.min() >= 1 and (variant != "magman" or np.all(frames == 100))
    if variant == "magman":
        # 100 steps of |x − x*| ≤ 0.07: action rounding of 1e-7 moves a return by far less
        np.testing.assert_allclose(together, one_by_one, rtol=0, atol=1e-5)
    else:
        np.testing.assert_array_equal(together, one_by_one)
    # in chunks (as worker processes split a generation): the same numbers
    halves = np.concatenate([lockstep_episodes(envs, t.policy, X[c], seeds[c])[0]
                             for c in np.array_split(np.arange(len(X)), 2)])
    np.testing.assert_array_equal(halves, together)


@pytest.mark.slow
def test_minatar_episodes_depend_on_their_seed_alone_whatever_the_env_played_before():
    import mini_drlcma
    if not mini_drlcma.MINATAR_INSTALLED:
        pytest.skip("needs the minatar extra")
    # MinAtar's sticky action (p = 0.1) would repeat the previous episode's last action at
    # an episode's first frame; reset clears it, so envs that played other episodes first
    # (lockstep envs are reused) give the one-by-one episodes
    cfg = PixelConfig(env_id="MinAtar/Breakout-v1", algo="dqn", episodes=10**6, switch_episode=0,
                      cmaes_episodes=100, test_episodes=1)
    t = PixelTrial(cfg, seed=3)
    run_to_switch(t)
    envs = [make_env(cfg) for _ in range(2 * t.es.popsize)]
    for generation in range(3):
        X = t.es.ask()
        seeds = rollout_seeds(3, generation, len(X)).reshape(len(X), 1)
        one_by_one = t.score(X, seeds)
        for played in (envs[:len(X)], envs[len(X):][::-1]):   # other envs, other histories
            together = lockstep_episodes(played, t.policy, X, seeds)
            np.testing.assert_array_equal(together[0], one_by_one[0])
            np.testing.assert_array_equal(together[1], one_by_one[1])
        t.es.tell(X, -one_by_one[0].ravel())


def test_a_seeded_minatar_reset_plays_the_episode_minatar_seeds_itself():
    import mini_drlcma
    if not mini_drlcma.MINATAR_INSTALLED:
        pytest.skip("needs the minatar extra")
    from minatar import Environment
    # the reset reseeds the game's generator in place; MinAtar's own seed() makes a new
    # one: the same frames, rewards and ends, episode after episode on one env object
    env = make_env(PixelConfig(env_id="MinAtar/Breakout-v1", algo="dqn"))
    minimal = Environment("breakout").minimal_action_set()
    actions = np.random.default_rng(0).integers(0, 3, 400)
    for seed in (5, 17, 5):
        reference = Environment("breakout")
        reference.seed(seed)
        reference.reset()
        obs, _ = env.reset(seed=seed)
        np.testing.assert_array_equal(obs, reference.state())
        for a in actions:
            obs, reward, terminated, _, _ = env.step(int(a))
            ref_reward, ref_done = reference.act(minimal[a])
            np.testing.assert_array_equal(obs, reference.state())
            assert (reward, terminated) == (ref_reward, ref_done)
            if ref_done:
                break
