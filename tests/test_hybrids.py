"""The tighter combinations of [dB20] sec. 6 and their anchor, on tiny budgets: CMA-ES
shapes DDPG's exploration, DPG gradients guide CMA-ES's samples, CEM-RL."""

import numpy as np
import pytest

from mini_drlcma.ddpg import DDPGConfig
from mini_drlcma.mlp import unflatten
from mini_drlcma.study.runtime import VARIANTS, config_from_json, config_to_json, run_trial
from mini_drlcma.variants.cem_rl import CEM, CEMRLConfig, CEMRLTrial
from mini_drlcma.variants.guided_cmaes import GuidedCMAES, GuidedConfig, GuidedTrial, subspace
from mini_drlcma.variants.shaped_exploration import ShapedConfig, ShapedDDPG, ShapedTrial
from test_finetune import check_told_is_played, replayed_fitness, told_in_one_generation
from trial_steps import run_to_switch

# 20-step episodes (0.4 s), an 8x8 actor, two warm-up episodes
TINY = dict(ddpg=DDPGConfig(hidden=(8, 8), warmup_steps=40, batch_size=16),
            env_kwargs=(("max_seconds", 0.4),), test_episodes=2)
STEPS = 20


def shaped_cfg(**kw):
    return ShapedConfig(**{**dict(episodes=30, switch_episode=30, shaping_popsize=4), **TINY, **kw})


def guided_cfg(**kw):
    return GuidedConfig(**{**dict(episodes=10 + 4 * 5, switch_episode=10, popsize=4), **TINY, **kw})


def cem_cfg(**kw):
    return CEMRLConfig(**{**dict(episodes=5 * 6, popsize=6), **TINY, **kw})


def run_all(trial):
    """:func:`~mini_drlcma.finetune.run_method`'s steps; returns the DRL agent."""
    agent = run_to_switch(trial)
    while trial.generation_fits():
        trial.run_generation()
    trial.test()
    return agent


# --- 1. CMA-ES shapes DDPG's exploration ------------------------------------------------

def test_shaped_exploration_tells_cmaes_every_perturbed_episode_and_learns_by_dpg():
    t = ShapedTrial(shaped_cfg(), seed=0)
    agent = run_all(t)
    history, es = agent.history, agent.es
    assert len(t.result.returns) == 30                       # the budget, exactly
    assert history.updates > 0 and es.generation > 0
    perturbed = [r for r, s in zip(history.returns, history.sigmas) if s > 0]
    assert len(perturbed) == 28                              # all but the two warm-up episodes
    assert es.evaluations == len(perturbed) and not agent.pending   # 7 generations of λ = 4
    # each generation's best told fitness is −(the best return of its λ episodes)
    for g, f in enumerate(es.f_history):
        assert f == -max(perturbed[4 * g:4 * g + 4])


def test_shaped_noise_has_the_covariance_sigma_squared_c_around_the_actor():
    import gymnasium as gym
    env = gym.make("mini_drlcma/Magman-v0")
    agent = ShapedDDPG(env, DDPGConfig(hidden=(3,)), np.random.default_rng(0), es_seed=1)
    es, n = agent.es, agent.actor.vector.size
    A = np.random.default_rng(2).standard_normal((n, n))
    es.C, es.sigma = A @ A.T / n + 0.5 * np.eye(n), 0.3      # a C far from I
    es.eigen_generation = -es.strategy.eigen_every           # decomposed at the next ask
    agent.actor.vector += 0.1                                # the actor learned: m follows it
    noise = np.vstack([agent.draw_generation() for _ in range(3000)])   # (3000 λ, n)
    assert np.array_equal(es.mean, agent.actor.vector.astype(np.float64))
    expected = es.sigma ** 2 * es.C
    error = np.abs(np.cov(noise.T) - expected).max()
    assert error < 0.05 * np.abs(expected).max()
    assert np.abs(es.sigma ** 2 * np.eye(n) - expected).max() > 10 * error  # N(0, σ² I) fails


def test_each_perturbed_episode_plays_its_own_direction_of_the_generation():
    import gymnasium as gym
    cfg = DDPGConfig(hidden=(8, 8), warmup_steps=0, batch_size=1000, dtype="float64")
    agent = ShapedDDPG(gym.make("mini_drlcma/Magman-v0"), cfg, np.random.default_rng(0),
                       es_seed=1, popsize=4)
    for seed in range(3):              # 3 of the generation's 4 episodes: none told yet
        agent.run_episode(seed)        # and no update (batch 1000): the actor does not move
    assert len(agent.pending) == 3
    for k in range(3):                 # episode k: θ_a + σ y_k, its actions in the buffer
        noisy = unflatten(agent.actor.vector + agent.noise[k], like=agent.actor.views)
        steps = slice(100 * k, 100 * (k + 1))
        np.testing.assert_allclose(agent.buffer.actions[steps],
                                   agent.actor_net.predict(noisy, agent.buffer.obs[steps]),
                                   rtol=0, atol=1e-12)


# --- 2. DPG gradients guide CMA-ES ----------------------------------------------------

def test_guided_samples_have_guided_es_covariance_on_u_and_its_complement():
    n, k, alpha, sigma = 40, 3, 0.3, 0.2
    es = GuidedCMAES(np.zeros(n), sigma, seed=0)
    U = subspace(list(np.random.default_rng(1).standard_normal((k, n))), n)   # (n, k)
    V = np.linalg.qr(np.hstack([U, np.random.default_rng(2).standard_normal((n, n - k))]))[0][:, k:]
    X = np.vstack([es.ask_guided(U, alpha) for _ in range(2000)])            # (2000 λ, n)
    S = np.cov(X.T)
    sigma_g2 = sigma ** 2 * n                                # Guided ES's σ² (see the module)
    on_u = np.diag(U.T @ S @ U)                              # (k,)
    off_u = np.diag(V.T @ S @ V)                             # (n − k,)
    assert np.allclose(U.T @ U, np.eye(k))
    assert np.allclose(on_u, sigma_g2 * (alpha / n + (1 - alpha) / k), rtol=0.06)
    assert np.allclose(off_u, sigma_g2 * alpha / n, rtol=0.06)
    assert np.abs(U.T @ S @ V).max() < 0.2 * sigma_g2 * alpha / n     # U and V uncorrelated


def test_guided_ask_without_gradients_is_cmaes_ask():
    a, b = GuidedCMAES(np.ones(5), 0.5, seed=3), GuidedCMAES(np.ones(5), 0.5, seed=3)
    assert np.array_equal(a.ask_guided(np.zeros((5, 0)), 0.5), b.ask())


def test_guided_trial_critic_learns_from_the_population_and_guides():
    t = GuidedTrial(guided_cfg(), seed=0)
    agent = run_to_switch(t)
    updates, buffered = agent.history.updates, len(agent.buffer)
    critic = agent.critic.vector.copy()
    while t.generation_fits():
        t.run_generation()
    frames = 4 * 5 * STEPS
    assert len(t.result.returns) == 30 and t.result.phases.count("cmaes") == 20
    assert t.es.evaluations == 20 and t.result.cmaes_frames[-1] == frames
    assert len(agent.buffer) - buffered == frames            # every episode stored
    assert agent.history.updates - updates == frames         # one critic step per env step
    assert not np.array_equal(agent.critic.vector, critic)
    assert len(t.gradients) == 2 and subspace(t.gradients, t.es.mean.size).shape == (t.es.mean.size, 2)


# --- 3. CEM-RL ----------------------------------------------------------------------

def test_cem_update_is_the_weighted_elite_mean_and_variance_plus_noise():
    cfg = cem_cfg(popsize=4, cem_noise_init=0.1, cem_noise_end=0.0, cem_noise_tau=0.5)
    cem = CEM(np.zeros(2), cfg, np.random.default_rng(0))
    X = np.array([[1.0, 0.0], [3.0, 2.0], [9.0, 9.0], [2.0, 4.0]])
    cem.tell(X, np.array([1.0, 0.0, 5.0, 2.0]))              # elites: rows 1, then 0
    w = np.log(3) - np.log([1, 2])
    w /= w.sum()
    assert np.allclose(cem.mean, w[0] * X[1] + w[1] * X[0])
    assert np.allclose(cem.variances, w[0] * X[1] ** 2 + w[1] * X[0] ** 2 + 0.1)
    assert cem.noise == 0.05 and cem.evaluations == 4
    with pytest.raises(ValueError, match="finite"):
        cem.tell(X, np.array([1.0, np.nan, 0.0, 0.0]))


def test_cem_rl_compute_matched_steps_half_the_population_and_spends_the_budget():
    t = CEMRLTrial(cem_cfg(gradient_steps="compute-matched"), seed=0)
    agent = run_all(t)
    assert len(t.result.returns) == 30 and t.es.generation == 5
    assert len(agent.buffer) == 30 * STEPS                   # one buffer for all episodes
    # generations 2..5: N/2 = 3 actors, 2 S / N = 40 DDPG updates each (S = 6 · 20)
    assert agent.history.updates == 4 * 3 * (2 * 6 * STEPS // 6)
    assert t.critic_steps == t.actor_steps == agent.history.updates
    assert np.isfinite(t.result.test_mean)


def test_cem_rl_compute_matched_reproduces_the_numbers_it_shipped_with():
    """The compute-matched form's numbers as the package computed them before the
    published form was added (commit a1281e1, when it was CEM-RL's only form)."""
    got = run_trial(cem_cfg(gradient_steps="compute-matched"), seed=0)
    assert got.returns[-6:] == [-0.45361118866002814, -0.4477746034874407, -0.4439221321131236,
                                -0.44369329438926725, -0.45420204749526655, -0.45084444332302187]
    assert got.test_mean == -0.44369329438926725
    assert got.cmaes_sha256 == "47dde46d6453d084a97ff2b67a0ed9bbad36714cfd98e8353a3cdc3e7da88cc5"


def count_steps(agent) -> list:
    """Wrap the agent's steps to record, per call, (kind, the actor's Adam, what it saw):
    for a critic step whether the TD target's actor is the actor itself, for an actor
    step the Adam's step count and whether its moments were still zero."""
    calls, critic_step, actor_step, update = [], agent.critic_step, agent.actor_step, agent.update

    def counted_critic(b):
        same = np.array_equal(agent.actor_target.vector, agent.actor.vector)
        calls.append(("critic", agent.actor_opt, same))
        return critic_step(b)

    def counted_actor(obs):
        opt = agent.actor_opt
        calls.append(("actor", opt, (opt.t, not opt.m.any() and not opt.v.any())))
        return actor_step(obs)

    def counted_update():
        calls.append(("update", agent.actor_opt, None))
        return update()

    agent.critic_step, agent.actor_step, agent.update = counted_critic, counted_actor, counted_update
    return calls


def test_cem_rl_published_takes_es_grads_steps_per_gradient_actor():
    """es_grad.py's counts at N = 6, S = 6 · 20 = 120 (20-step episodes): in each
    generation after the first, for each of the N/2 = 3 gradient actors in turn, the
    critic S / (N/2) = 40 minibatches with that actor as its target's, then the actor
    S = 120 minibatches, from a fresh Adam; the critic's Adam kept throughout."""
    t = CEMRLTrial(cem_cfg(), seed=0)
    assert t.cfg.gradient_steps == "published"               # the default
    agent = run_to_switch(t)
    calls, critic_opt = count_steps(agent), agent.critic_opt
    per_generation = []
    while t.generation_fits():
        before = len(calls)
        t.run_generation()
        per_generation.append(calls[before:])
    assert len(per_generation) == 5 and per_generation[0] == []   # the buffer was empty
    S, n_grad = 6 * STEPS, 3
    actor_opts = []
    for steps in per_generation[1:]:
        assert [kind for kind, _, _ in steps] == (["critic"] * (S // n_grad) + ["actor"] * S) * n_grad
        for i in range(n_grad):
            block = steps[i * (S // n_grad + S):(i + 1) * (S // n_grad + S)]
            critic, actor = block[:S // n_grad], block[S // n_grad:]
            assert all(same for _, _, same in critic)        # y = r + γ Q⁻(o', x(o'))
            opt = actor[0][1]
            assert all(o is opt for _, o, _ in block)        # one Adam for the actor's steps,
            assert [seen for _, _, seen in actor] == [(k, k == 0) for k in range(S)]  # fresh
            actor_opts.append(opt)
    assert len({id(o) for o in actor_opts}) == 4 * n_grad    # a new one for every actor
    assert agent.critic_opt is critic_opt and critic_opt.t == 4 * n_grad * (S // n_grad)
    assert (t.critic_steps, t.actor_steps) == (4 * n_grad * (S // n_grad), 4 * n_grad * S)
    assert agent.history.updates == 0 and len(t.result.returns) == 30


@pytest.mark.parametrize("name", ["guided-cmaes", "cem-rl"])
def test_the_population_told_is_the_population_played(name):
    if name == "guided-cmaes":         # a short σ₀ loop: ε₀ 0.05 on 32 observations
        t = GuidedTrial(guided_cfg(episodes=3 + 2 * 4, switch_episode=3, exploration=0.05,
                                   calibration_obs=32), seed=0)
    else:
        t = CEMRLTrial(cem_cfg(), seed=0)
    run_to_switch(t)
    check_told_is_played(t)


def test_cem_rl_plays_and_tells_the_gradient_stepped_actors():
    t = CEMRLTrial(cem_cfg(), seed=0)
    run_to_switch(t)
    t.run_generation()                 # the first generation: no steps (an empty buffer)
    ask, asked = t.es.ask, []

    def recorded_ask():
        asked.append(ask())
        return asked[-1].copy()
    t.es.ask = recorded_ask
    X, f, generation = told_in_one_generation(t)
    half = t.es.popsize // 2
    assert all(not np.allclose(X[i], asked[0][i]) for i in range(half))   # stepped …
    np.testing.assert_array_equal(X[half:], asked[0][half:])               # … the rest as drawn
    np.testing.assert_allclose(f, replayed_fitness(t, X, generation), rtol=0, atol=1e-9)


# --- all three ------------------------------------------------------------------------

CONFIGS = {"shaped-exploration": lambda: shaped_cfg(switch_episode=10, popsize=4),
           "guided-cmaes": guided_cfg, "cem-rl": cem_cfg}


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_same_seed_same_numbers_other_seed_other_numbers(name):
    cfg = CONFIGS[name]()
    assert VARIANTS[name][0] is type(cfg) and config_from_json(config_to_json(cfg)) == cfg
    a, b, c = run_trial(cfg, seed=4), run_trial(cfg, seed=4), run_trial(cfg, seed=5)
    assert a.returns == b.returns and a.cmaes_sha256 == b.cmaes_sha256 != ""
    assert a.test_mean == b.test_mean
    assert a.returns != c.returns


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="guide_alpha"):
        guided_cfg(guide_alpha=0.0)
    with pytest.raises(ValueError, match="head_layers"):
        guided_cfg(head_layers=1)
    with pytest.raises(ValueError, match="popsize"):
        cem_cfg(popsize=None)
    with pytest.raises(ValueError, match="gradient_steps"):
        cem_cfg(gradient_steps="paper")
    with pytest.raises(ValueError, match="shaping_popsize"):
        shaped_cfg(shaping_popsize=1)


@pytest.mark.parametrize("name", ["guided-cmaes", "cem-rl"])
def test_variants_whose_critic_learns_on_write_no_checkpoint(name, tmp_path):
    path = tmp_path / "trial_0.checkpoint.npz"
    run_trial(CONFIGS[name](), seed=0, checkpoint=str(path), checkpoint_every=1)
    assert not path.exists()          # a resume would have lost the critic and its buffer
