"""A CMA-ES generation's rollouts: one candidate after another against all in lockstep.

For MinAtar Breakout (the pixel experiment's CMA-ES phase: the frozen conv
encoder with the distilled hidden layer, a 128 → 3 head, λ = 21) and Magman
(all 4868 actor parameters, λ = 29), one process, one BLAS thread: env frames
per second of ``Trial.score`` (one by one) and ``lockstep_episodes``, on the same
candidates and seeds. The two modes take turns, generation by generation, so
that a change in the machine's speed during the run touches both alike; the
ratio of each generation's two times is printed as its median and range. Then
the episodes' lengths and how many episodes a lockstep step plays on average (a
generation's episodes end at different frames, so its last steps play few).

    python tests/benchmarks/bench_lockstep.py [--generations 10] [--minatar-frames 50000]

DQN is trained for ``--minatar-frames`` frames first, so that the candidates
play episodes of a realistic length (an untrained policy loses the ball within
a few frames, and the resets then dominate).
"""

import argparse
import dataclasses
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import mini_drlcma  # noqa: E402,F401
from mini_drlcma.config import FinetuneConfig  # noqa: E402
from mini_drlcma.ddpg import DDPGConfig  # noqa: E402
from mini_drlcma.finetune import make_env  # noqa: E402
from mini_drlcma.study.lockstep import lockstep_episodes  # noqa: E402
from mini_drlcma.study.runtime import PRESETS, make_trial  # noqa: E402
from mini_drlcma.finetune import rollout_seeds  # noqa: E402


def at_switch(cfg):
    t = make_trial(cfg, seed=0)
    agent = t.make_agent()
    t.drl_phase(agent)
    t.switch(agent)
    return t


def measure(name, t, generations):
    envs = [make_env(t.cfg) for _ in range(t.es.popsize)]
    counting = [0]

    def count_steps(env):
        step = env.step

        def counted(a):
            counting[0] += 1
            return step(a)
        env.step = counted
        return env
    t.env = count_steps(t.env)
    envs = [count_steps(e) for e in envs]
    populations = []
    for _ in range(generations):
        populations.append(t.es.ask())
        t.es.pending = None
    modes = {"one by one": t.score,
             "lockstep": lambda X, s: lockstep_episodes(envs, t.policy, X, s)}
    seconds, frames_played, lengths = {m: [] for m in modes}, {m: 0 for m in modes}, []
    for g, X in enumerate(populations):
        for mode, play in modes.items():
            counting[0], start = 0, time.perf_counter()
            _, frames = play(X, rollout_seeds(0, g, len(X)).reshape(len(X), 1))
            seconds[mode].append(time.perf_counter() - start)
            frames_played[mode] += counting[0]
        lengths.append(frames.ravel())   # both modes play the same episodes
    fps = {m: frames_played[m] / sum(seconds[m]) for m in modes}
    ratios = np.array(seconds["one by one"]) / np.array(seconds["lockstep"])
    print(f"{name}: one by one {fps['one by one']:,.0f} frames/s, lockstep "
          f"{fps['lockstep']:,.0f} frames/s; lockstep / one by one: "
          f"{fps['lockstep'] / fps['one by one']:.2f}x (per generation: median "
          f"{np.median(ratios):.2f}x, {ratios.min():.2f}x to {ratios.max():.2f}x)")
    # a lockstep step plays every episode still running: as episodes end, fewer share a pass
    batch = np.mean([f.sum() / f.max() for f in lengths])
    print(f"  episode lengths: median {np.median(np.concatenate(lengths)):.0f}, longest "
          f"{max(f.max() for f in lengths)} frames; episodes per lockstep step on average "
          f"{batch:.1f} of {len(lengths[0])}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=10)
    parser.add_argument("--minatar-frames", type=int, default=50_000)
    args = parser.parse_args()
    magman = FinetuneConfig(switch_episode=3, test_episodes=1, ddpg=DDPGConfig(warmup_steps=100))
    measure("Magman, n = 4868, lambda = 29", at_switch(magman), args.generations)
    if mini_drlcma.MINATAR_INSTALLED:
        base = PRESETS["minatar"]
        pixels = dataclasses.replace(base, distill_steps=200, test_stages=False,
                                     dqn=dataclasses.replace(base.dqn,
                                                             max_steps=args.minatar_frames))
        measure("MinAtar Breakout, distilled head 128 -> 3, lambda = 21", at_switch(pixels),
                args.generations)
