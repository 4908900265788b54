"""Tutorial 0 — the method in one file: DDPG with parameter noise on Magman, θ*, the
switch, σ₀, CMA-ES and the test, in one function read top to bottom.

Goal: read all of [dB20] sec. 4 in one sitting. :func:`the_method` is one trial of
the method written out, in the order it runs, from the package's building blocks:
the Magman env, ``MLP``, ``Adam``, the replay buffer, ``CMAES``, parameter noise's
``perturb`` and ``AdaptiveSigma``, DDPG's target, actor gradient and soft update.
Each block names the module (and the method of the package's own classes) that
holds the same step, so that a reader can jump there for the details.

It gives the same numbers as :func:`mini_drlcma.finetune.run_method` with the same
configuration and seed, to the last bit (tests/test_tutorials.py checks every DRL
return, θ*, σ₀, every CMA-ES generation's fitnesses, CMA-ES's final state and the
test on three small configurations): the package's classes add the variants' hooks,
the checks and the logs, not another method.

Paper: [dB20] secs. 4.2–4.4 and sec. 5 (Magman). Output to expect: the main job's
trial 0 (``python -m mini_drlcma``, seed 0: DDPG for 50 episodes, CMA-ES to 1000
episodes, 100 test episodes), θ*'s training return −1.0895 and the tested policy's
−0.9455, compared with those documented values (``--fast``: 120 short episodes of a
16x16 actor, seconds, its returns compare with nothing). Runtime and the CPU it was
measured on: docs/results.md, "The tutorials' numbers".
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
from dataclasses import replace
from typing import NamedTuple

import gymnasium as gym
import numpy as np

from mini_drlcma.cmaes import CMAES
from mini_drlcma.config import FinetuneConfig
from mini_drlcma.ddpg import DDPGConfig, actor_gradient, soft_update, td_targets
from mini_drlcma.evaluate import EvalResult, evaluate, rollout
from mini_drlcma.losses import huber
from mini_drlcma.mlp import MLP, ParamVector, flatten
from mini_drlcma.optim import Adam, clip_flat_by_norm
from mini_drlcma.param_noise import AdaptiveSigma, ddpg_distance, perturb
from mini_drlcma.policy import Policy
from mini_drlcma.replay import ReplayBuffer
from mini_drlcma.study.cli import Parser, compare_with_documented


class MethodRun(NamedTuple):
    """What one trial of :func:`the_method` produced."""
    drl_returns: list        # the undiscounted return of every DDPG episode
    theta_star_return: float  # θ*'s training return (−inf: every episode was warm-up)
    sigma0: float            # CMA-ES's σ₀ from the eq. 2 loop
    fitnesses: list          # per CMA-ES generation, the (λ,) fitnesses told
    cmaes_returns: list      # per CMA-ES generation, the (λ, K) returns played
    best_return: float       # the best training return (an episode or a candidate's mean)
    best_policy: Policy      # the policy tested
    es: CMAES                # CMA-ES as it ended
    test: EvalResult         # the test of the best policy


def check(cfg: FinetuneConfig) -> None:
    """The paper's DDPG → CMA-ES run is what this file writes out: refuse anything else."""
    if type(cfg) is not FinetuneConfig or cfg.algo != "ddpg":
        raise ValueError("the_method runs the paper's FinetuneConfig with algo 'ddpg' only")
    if not 1 <= cfg.switch_episode < cfg.episodes:
        raise ValueError(f"switch_episode must lie in 1..episodes-1 (DDPG, then CMA-ES), "
                         f"got {cfg.switch_episode}")
    for name in ("head_layers", "cmaes_episodes", "cmaes_frames"):
        if getattr(cfg, name) is not None:
            raise ValueError(f"{name} must be None here (finetune.run_method runs it)")
    if cfg.ddpg.max_steps is not None:
        raise ValueError("ddpg.max_steps must be None here (the DRL phase is switch_episode "
                         "episodes)")


def the_method(cfg: FinetuneConfig, seed: int = 0, log=print) -> MethodRun:
    """One trial of [dB20] sec. 4 with DDPG: DRL → switch → CMA-ES → test.

    The same numbers as ``finetune.run_method(finetune.Trial(cfg, seed))``. ``log``
    is called with a line of progress now and then (None: quiet)."""
    check(cfg)
    log = log or (lambda line: None)
    d = cfg.ddpg

    # --- the environment (mini_drlcma.magman; finetune.make_env) -------------------
    env = gym.make(cfg.env_id, **dict(cfg.env_kwargs))   # one env for every episode
    n_obs, n_act = env.observation_space.shape[0], env.action_space.shape[0]
    low, high = env.action_space.low, env.action_space.high
    mid, half = (high + low) / 2, (high - low) / 2       # policy.action_scale

    # --- the random numbers: one generator per kind (learner.stream, finetune) -----
    rng = np.random.default_rng([seed, 1])           # AGENT_STREAM: weights, batches, noise, σ₀
    episode_seeds = np.random.default_rng([seed, 2])  # EPISODE_SEED_STREAM: DDPG's env seeds

    # --- DDPG's networks, optimisers, replay buffer, σ (ddpg.DDPG.__init__) ---------
    actor_net = MLP([n_obs, *d.hidden, n_act], "tanh", True, "tanh", out_init=3e-3)  # π
    critic_net = MLP([n_obs + n_act, *d.hidden, 1], "tanh", True, "identity", out_init=3e-3)
    actor = ParamVector(actor_net.init(rng), d.dtype)    # θ_a: on Magman all of π is the head
    critic = ParamVector(critic_net.init(rng), d.dtype)  # θ_Q
    actor_target, critic_target = actor.copy(), critic.copy()   # θ⁻
    actor_opt = Adam(actor.vector, d.actor_lr, eps=d.adam_eps)
    critic_opt = Adam(critic.vector, d.critic_lr, eps=d.adam_eps)
    buffer = ReplayBuffer(d.buffer_size, n_obs, (n_act,), dtype=d.dtype)
    sigma = AdaptiveSigma(d.sigma_init, d.sigma_a, d.noise_alpha)   # eq. 2 with δ = σ_a

    def greedy(actor_params) -> Policy:
        """The greedy policy with copies of these actor parameters (ddpg.DDPG.policy)."""
        return Policy(None, {}, actor_net, {k: v.copy() for k, v in actor_params.items()},
                      low, high)

    # === phase 1: DDPG with parameter-space noise (ddpg.DDPG.run_episode) ===========
    drl_returns, steps = [], 0
    theta_star, theta_star_return = None, -np.inf       # learner.History.keep_if_best
    for episode in range(cfg.switch_episode):
        counts = steps >= d.warmup_steps                 # begun after warm-up: θ* and eq. 2
        noisy = perturb(actor.views, sigma.sigma, rng)   # eq. 1: θ_ā ~ N(θ_a, σ² I)
        obs, _ = env.reset(seed=int(episode_seeds.integers(0, 2**31 - 1)))  # learner.episode_seed
        total, done = 0.0, False
        while not done:
            if steps < d.warmup_steps:                   # uniform random warm-up
                a = rng.uniform(-1.0, 1.0, n_act)
            else:                                        # the perturbed actor π̃
                a = actor_net.predict(noisy, np.asarray(obs, d.dtype))
            next_obs, r, terminated, truncated, _ = env.step(mid + half * a)  # a ∈ [−1, 1]
            buffer.add(obs, a, r, next_obs, terminated)  # T: bootstrap on terminated only
            steps += 1
            total += float(r)
            if steps > d.warmup_steps and len(buffer) >= d.batch_size:
                # one DDPG update per env step (ddpg.DDPG.update)
                b = buffer.sample(d.batch_size, rng)
                # target y = r + (1 − T) γ Q⁻(o', π⁻(o'))   [dB20 sec. 4.2]
                next_a = actor_net.predict(actor_target.views, b.next_obs)
                q_next = critic_net.predict(critic_target.views,
                                            np.hstack([b.next_obs, next_a]))  # Q⁻(o', π⁻(o'))
                y = td_targets(b.rewards, b.terminated, d.gamma, q_next[:, 0])
                # critic: minimise Huber(Q(o, a) − y) + c‖W_Q‖²; each tensor's step clipped
                q, cache = critic_net.forward(critic.views, np.hstack([b.obs, b.actions]))
                _, dq = huber(q[:, 0], y)
                grads, _ = critic_net.backward(critic.views, cache, dq[:, None])
                weights = critic.vector * critic.weight_mask                 # the W entries
                grad = critic.flat(grads) + (2 * d.critic_l2) * weights   # + ∂(c‖W‖²) = 2cW
                critic_opt.step(critic.vector, clip_flat_by_norm(grad, critic, d.clip_norm))
                # actor: ascend Q(o, π(o)), the deterministic policy gradient   [L16]
                _, grads = actor_gradient(actor_net, critic_net, actor.views, critic.views, b.obs)
                actor_opt.step(actor.vector,
                               clip_flat_by_norm(actor.flat(grads), actor, d.clip_norm))
                # targets: θ⁻ ← τ θ + (1 − τ) θ⁻
                soft_update(actor_target, actor, d.tau)
                soft_update(critic_target, critic, d.tau)
            obs, done = next_obs, terminated or truncated
        drl_returns.append(total)
        # θ*: the perturbed parameters θ_ā of the best episode so far   [dB20 sec. 4.4]
        if counts and total > theta_star_return and all(np.all(np.isfinite(v))
                                                        for v in noisy.values()):
            theta_star, theta_star_return = greedy(noisy), total
        # eq. 2: d(π, π̃), the RMS action change of a fresh perturbation of the current
        # actor on replay observations; σ grows while d ≤ δ = σ_a, shrinks otherwise
        obs_batch = buffer.sample(d.distance_batch, rng).obs
        fresh = perturb(actor.views, sigma.sigma, rng)
        distance = ddpg_distance(actor_net.predict(actor.views, obs_batch),
                                 actor_net.predict(fresh, obs_batch))
        if counts:
            sigma.update(distance)
        if (episode + 1) % 10 == 0:
            log(f"DDPG episode {episode + 1}: return {total:.4f}, θ* {theta_star_return:.4f}, "
                f"noise sigma {sigma.sigma:.4g}, d {distance:.3f}")

    # === the switch [dB20 sec. 4.4] (finetune.Trial.switch) ==========================
    # restore θ* (the final actor if every episode was warm-up); the critic is done
    policy = theta_star or greedy(actor.views)
    theta_a = policy.head_params                         # θ_a*: every actor parameter
    # σ₀: the eq. 2 loop against the desired initial exploration ε₀ = σ_a0, on replay
    # observations, until σ oscillates (param_noise.calibrate_sigma with its defaults:
    # σ from 1e-2, α = 1.01, at most 3000 steps, 4 moves each way among the last 10)
    observations = buffer.sample(cfg.calibration_obs, rng).obs
    clean = actor_net.forward(theta_a, observations)[0]   # π(o) of θ_a*, (B, n_act)
    calibration, moves = AdaptiveSigma(1e-2, cfg.exploration, 1.01), []
    for _ in range(3000):
        perturbed = perturb(theta_a, calibration.sigma, rng)         # eq. 1 around θ_a*
        distance = ddpg_distance(clean, actor_net.forward(perturbed, observations)[0])
        moves.append(distance <= cfg.exploration)
        calibration.update(distance)                                 # eq. 2, δ = ε₀
        recent = moves[-10:]
        if len(recent) == 10 and 4 <= sum(recent) <= 6:
            break
    sigma0 = calibration.sigma
    # CMA-ES at μ₀ = θ_a*, σ₀, C₀ = I; λ = 4 + ⌊3 ln n⌋ unless cfg.popsize is given
    cmaes_seed = int(np.random.default_rng([seed, 3]).integers(2**31))  # CMAES_STREAM
    es = CMAES(flatten(theta_a), sigma0, popsize=cfg.popsize, seed=cmaes_seed)
    log(f"switch after {len(drl_returns)} episodes: θ* {theta_star_return:.4f}, "
        f"n = {es.mean.size}, lambda = {es.popsize}, sigma0 = {sigma0:.4g}")

    # === phase 2: CMA-ES on θ_a (finetune.Trial.run_generation) ======================
    best_return, best_policy = theta_star_return, policy
    episodes_used, generation, fitnesses, cmaes_returns = len(drl_returns), 0, [], []
    lam, k = es.popsize, cfg.rollouts
    while episodes_used + lam * k <= cfg.episodes:     # whole generations within the budget
        X = es.ask()                                   # (λ, n): x_k ~ N(m, σ² C) [H16 eq. 40]
        # each candidate plays K episodes on env seeds fixed per generation
        # (finetune.rollout_seeds, ROLLOUT_STREAM = 7)
        seeds = np.random.SeedSequence([seed, 7, generation]).generate_state(lam * k)
        seeds = (seeds % (2**31 - 1)).reshape(lam, k)
        returns = np.array([[rollout(env, policy.with_head(x).act, int(s)) for s in row]
                            for x, row in zip(X, seeds)])           # (λ, K), undiscounted
        f = [-float(np.mean(r)) for r in returns]      # fitness: −(mean of K), minimised
        es.tell(X, f)                                  # m, σ, C   [H16 eqs. 41–47]
        means = returns.mean(axis=1)
        if means.max() >= best_return:                 # the best so far (a tie: the candidate)
            best_return = float(means.max())
            best_policy = policy.with_head(X[int(np.argmax(means))])
        episodes_used += returns.size
        generation += 1
        fitnesses.append(np.array(f))
        cmaes_returns.append(returns)
        if generation % 4 == 0:
            log(f"CMA-ES generation {generation} ({episodes_used} episodes): mean return "
                f"{means.mean():.4f}, best {best_return:.4f}, step size {es.sigma:.4g}")

    # === the test: the best policy, greedy (finetune.Trial.test, evaluate.evaluate) ==
    test_seed = int(np.random.default_rng([seed, 4]).integers(2**31))  # TEST_STREAM
    test = evaluate(env, best_policy.act, cfg.test_episodes, seed=test_seed)
    log(f"test over {cfg.test_episodes} episodes: {test.mean:.4f} ± {test.std:.4f}")
    env.close()
    return MethodRun(drl_returns, theta_star_return, sigma0, fitnesses, cmaes_returns,
                     best_return, best_policy, es, test)


# The main job's first trial: python -m mini_drlcma, trial 0 (seed 0), 1000 episodes
MAIN_JOB_TRIAL = FinetuneConfig(episodes=1000)
# --fast: a 16x16 actor, 120 episodes of 0.4 s (as tutorial 6's --fast)
FAST = replace(MAIN_JOB_TRIAL, episodes=120, switch_episode=10, test_episodes=10,
               env_kwargs=(("max_seconds", 0.4),), ddpg=DDPGConfig(hidden=(16, 16),
                                                                   warmup_steps=40))

if __name__ == "__main__":
    DOCUMENTED_THETA_STAR, DOCUMENTED_TESTED = -1.0895, -0.9455
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="a 16x16 actor, 120 episodes of 0.4 s: seconds, to check the "
                             "file runs; its returns are not comparable with a full run's")
    args = parser.parse_args()
    cfg = FAST if args.fast else MAIN_JOB_TRIAL
    run = the_method(cfg, seed=0)
    cmaes_episodes = sum(r.size for r in run.cmaes_returns)
    print(f"\nDDPG: {len(run.drl_returns)} episodes ({cfg.ddpg.warmup_steps} warm-up steps), "
          f"θ*'s training return {run.theta_star_return:.4f}")
    print(f"switch: sigma0 = {run.sigma0:.4g} for an initial exploration of "
          f"{cfg.exploration} in action space")
    print(f"CMA-ES: {len(run.fitnesses)} generations of {run.es.popsize} candidates × "
          f"{cfg.rollouts} episode(s), {cmaes_episodes} episodes; best training return "
          f"{run.best_return:.4f}")
    print(f"test of the best policy over {cfg.test_episodes} episodes: "
          f"{run.test.mean:.4f} ± {run.test.std:.4f}")
    if args.fast:
        print("fast mode: 0.4 s episodes and a 16x16 actor; these returns compare with nothing")
    else:
        compare_with_documented("θ*'s training return", run.theta_star_return,
                                DOCUMENTED_THETA_STAR)
        compare_with_documented("the tested policy's return", run.test.mean, DOCUMENTED_TESTED)
    assert run.best_return >= run.theta_star_return, "the best policy seen is below θ*"
