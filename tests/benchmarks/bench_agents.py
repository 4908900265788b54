"""Agent benchmarks: DQN on CartPole-v1, DDPG on Pendulum-v1 and Magman, DDPG speed.

Run one of:
    python tests/benchmarks/bench_agents.py cartpole [--seeds 3]
    python tests/benchmarks/bench_agents.py pendulum [--seeds 3]
    python tests/benchmarks/bench_agents.py magman   [--seeds 3] [--episodes 2000]
    python tests/benchmarks/bench_agents.py speed [--torch-python PATH/TO/venv/bin/python]

Training is interrupted every ``--eval-every`` env steps for a greedy
evaluation (10 episodes); the best and the final evaluation are printed.
"""

import argparse
import json
import os
import subprocess
import time

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401
from mini_drlcma.ddpg import DDPG, DDPGConfig
from mini_drlcma.learner import episode_seed
from mini_drlcma.dqn import CARTPOLE, DQN
from mini_drlcma.evaluate import evaluate


def train_with_evals(agent, env, eval_every, seed):
    seeds, evals = np.random.default_rng([seed, 1]), []
    next_eval = eval_every
    while agent.run_episode(episode_seed(seeds)) is not None:
        if agent.history.steps >= next_eval:
            evals.append((agent.history.steps, evaluate(env, agent.policy().act, 10, seed).mean))
            next_eval += eval_every
    evals.append((agent.history.steps, evaluate(env, agent.policy().act, 20, seed).mean))
    return evals  # the last entry: the final policy, 20 greedy episodes



# Settings for Pendulum-v1 (DDPGConfig's defaults are the Magman ones):
PENDULUM = DDPGConfig(episodes=10**6, max_steps=20_000, gamma=0.99, tau=0.005, actor_lr=1e-3,
                      warmup_steps=1000, sigma_a=0.2)



def run(name, make_agent, env_id, seeds, eval_every):
    for seed in range(seeds):
        env = gym.make(env_id)
        agent = make_agent(env, np.random.default_rng(seed))
        start = time.perf_counter()
        evals = train_with_evals(agent, env, eval_every, seed)
        best = max(evals, key=lambda e: e[1])
        print(f"{name} seed {seed}: {agent.history.steps} steps, {agent.history.updates} updates, "
              f"{time.perf_counter() - start:.0f} s; greedy eval best {best[1]:.1f} "
              f"(at {best[0]} steps), final {evals[-1][1]:.1f}", flush=True)


def magman(seeds, episodes):
    for seed in range(seeds):
        env = gym.make("mini_drlcma/Magman-v0")
        agent = DDPG(env, DDPGConfig(episodes=episodes), np.random.default_rng(seed))
        rng, start = np.random.default_rng([seed, 1]), time.perf_counter()
        for _ in range(episodes):
            agent.run_episode(episode_seed(rng))
        r = np.array(agent.history.returns)
        curve = " ".join(f"{r[i:i + episodes // 10].mean():.2f}" for i in range(0, episodes, episodes // 10))
        print(f"Magman DDPG seed {seed}: {time.perf_counter() - start:.0f} s; mean return per "
              f"tenth of training: {curve}; best training return {r.max():.4f}", flush=True)


def our_pendulum_rate(steps, dtype="float32"):
    """Env steps per second of DDPG on Pendulum-v1 while learning: 64×64 networks, batch 64,
    one update per step after 1,000 uniform-random steps; timed over ``steps`` after those."""
    env = gym.make("Pendulum-v1")
    agent = DDPG(env, DDPGConfig(warmup_steps=1000, max_steps=1000 + steps, dtype=dtype),
                 np.random.default_rng(0))
    seeds = np.random.default_rng(1)
    while agent.history.steps < 1000:
        agent.run_episode(episode_seed(seeds))
    start, first = time.perf_counter(), agent.history.steps
    while agent.run_episode(episode_seed(seeds)) is not None:
        pass
    return (agent.history.steps - first) / (time.perf_counter() - start)


def speed(steps, torch_python):
    """Ours, SB3's DDPG (in ``torch_python``, a venv with torch and SB3), ours again."""
    ours = [our_pendulum_rate(steps)]
    line = f"DDPG on Pendulum-v1 while learning: mini_drlcma {ours[0]:.0f} env steps/s"
    if torch_python:
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "torch_reference.py")
        out = subprocess.run([torch_python, script, "sb3", "--steps", str(steps)], check=True,
                             capture_output=True, text=True).stdout
        sb3 = json.loads(out.strip().splitlines()[-1])["sb3_steps_per_s"]
        ours.append(our_pendulum_rate(steps))
        line += (f", SB3 {sb3:.0f}, mini_drlcma again {ours[1]:.0f}; "
                 f"ratio {np.mean(ours) / sb3:.2f}x")
    print(line)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("what", choices=["cartpole", "pendulum", "magman", "speed"])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--eval-every", type=int, default=5000)
    parser.add_argument("--steps", type=int, default=5000, help="speed: timed env steps")
    parser.add_argument("--torch-python", help="speed: an interpreter with torch and SB3")
    args = parser.parse_args()
    if args.what == "cartpole":
        run("CartPole DQN", lambda env, rng: DQN(env, CARTPOLE, rng), "CartPole-v1",
            args.seeds, args.eval_every)
    elif args.what == "pendulum":
        run("Pendulum DDPG", lambda env, rng: DDPG(env, PENDULUM, rng), "Pendulum-v1",
            args.seeds, args.eval_every)
    elif args.what == "magman":
        magman(args.seeds, args.episodes)
    else:
        speed(args.steps, args.torch_python)
