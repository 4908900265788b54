"""The cost per frame of the SRL objectives: DQN + SRL against the plain pixel DQN on
MinAtar Breakout, both timed in turns in one process.

Both learners have ``--preset minatar``'s DQN (one update per frame, batch 32,
float32); the SRL one adds the objectives of ``--srl`` (default: all six at
weight 1, as ``--preset minatar-srl``). Each first plays the 5000 warm-up
frames (no updates, not timed); then, round after round, each plays
``--frames`` more frames, learning, the two taking turns, so that a slower
or faster moment of a shared machine falls on both. Prints frames/s per round
and overall, and their ratio. One BLAS thread (``OPENBLAS_NUM_THREADS=1``), as
the experiments' workers run.

    python tests/benchmarks/bench_srl.py [--rounds 6] [--frames 3000] [--srl reward=1,...]
"""

import argparse
import dataclasses
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before NumPy loads
os.environ.setdefault("OMP_NUM_THREADS", "1")

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels; registers the MinAtar ids)
from mini_drlcma.learner import episode_seed
from mini_drlcma.study.cli import weights
from mini_drlcma.variants.pixels import MINATAR, PixelDQN
from mini_drlcma.variants.srl import MINATAR_BREAKOUT_SRL, SRL_ALL, WEIGHTS, SRLDQN, with_srl


def play_to(agent, frames, seeds) -> float:
    """Play (and learn) until the agent has taken ``frames`` env steps; the wall seconds."""
    agent.cfg = dataclasses.replace(agent.cfg, max_steps=frames)
    start = time.perf_counter()
    while agent.run_episode(episode_seed(seeds)) is not None:
        pass
    return time.perf_counter() - start


def main():
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--rounds", type=int, default=6)
    p.add_argument("--frames", type=int, default=3000, help="frames per learner per round")
    p.add_argument("--srl", type=weights(WEIGHTS, "SRL objective"), default=SRL_ALL)
    p.add_argument("--env", default="MinAtar/Breakout-v1")
    a = p.parse_args()
    srl_cfg = with_srl(MINATAR_BREAKOUT_SRL, a.srl).dqn
    env_plain, env_srl = gym.make(a.env), gym.make(a.env)
    agents = {"PixelDQN": PixelDQN(env_plain, MINATAR, np.random.default_rng([0, 1])),
              "SRLDQN": SRLDQN(env_srl, srl_cfg, np.random.default_rng([0, 1]))}
    seeds = {name: np.random.default_rng([0, 2]) for name in agents}
    active = {k: w for k, w in srl_cfg.srl_weights.items() if w}
    print(f"{a.env}, MinAtar's DQN, batch {MINATAR.batch_size}, {MINATAR.dtype}, "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; SRL weights {active}")
    for name, agent in agents.items():
        play_to(agent, MINATAR.warmup_steps, seeds[name])
    seconds = {name: 0.0 for name in agents}
    for r in range(1, a.rounds + 1):
        line = []
        for name, agent in agents.items():
            took = play_to(agent, MINATAR.warmup_steps + r * a.frames, seeds[name])
            seconds[name] += took
            line.append(f"{name} {a.frames / took:7.1f} frames/s")
        print(f"round {r}: " + ", ".join(line), flush=True)
    frames = a.rounds * a.frames
    rate = {name: frames / s for name, s in seconds.items()}
    ratio = rate["PixelDQN"] / rate["SRLDQN"]
    print(f"overall ({frames} learning frames each): PixelDQN {rate['PixelDQN']:.1f} frames/s, "
          f"SRLDQN {rate['SRLDQN']:.1f} frames/s; SRL costs {ratio:.2f}x the time per frame")
    assert all(agent.history.updates == frames for agent in agents.values())


if __name__ == "__main__":
    main()
