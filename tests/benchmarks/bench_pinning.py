"""What pinning the CPU kernels costs: the DDPG update and the main job, pinned against the
CPU's own kernels, in turns in fresh processes (the pins act only before NumPy loads).

    python tests/benchmarks/bench_pinning.py                 # 5 turns of 2000 DDPG updates
    python tests/benchmarks/bench_pinning.py --main-job      # and the main job, 2 turns

Each turn runs the pinned process and the unpinned one (OPENBLAS_CORETYPE and
NPY_DISABLE_CPU_FEATURES set empty, so that OpenBLAS and NumPy pick by the CPU)
one after the other; the ratio is unpinned time / pinned time (below 1: pinning
costs). Prints which kernels each ran (read with threadpoolctl: `pip install threadpoolctl`
in the benchmark venv; it is not a dependency of the package).
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time

UPDATES = """
import mini_drlcma, time, numpy as np, gymnasium as gym, threadpoolctl
from numpy._core._multiarray_umath import __cpu_features__ as f
from mini_drlcma.ddpg import DDPG, DDPGConfig
agent = DDPG(gym.make("mini_drlcma/Magman-v0"), DDPGConfig(), np.random.default_rng(0))
agent.run_episode(0); agent.run_episode(1); agent.run_episode(2); agent.run_episode(3); agent.run_episode(4); agent.run_episode(5)
start = time.perf_counter()
for _ in range({n}):
    agent.update()
print((time.perf_counter() - start) / {n} * 1e3, threadpoolctl.threadpool_info()[0]["architecture"],
      "X86_V4" if f["X86_V4"] else "X86_V3" if f["X86_V3"] else "older")
"""


def run(pinned: bool, code: str) -> str:
    env = dict(os.environ)
    if not pinned:
        env.update(OPENBLAS_CORETYPE="", NPY_DISABLE_CPU_FEATURES="")
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                          check=True)
    return done.stdout.split()


def main_job(pinned: bool) -> float:
    env = dict(os.environ, MPLBACKEND="Agg")
    if not pinned:
        env.update(OPENBLAS_CORETYPE="", NPY_DISABLE_CPU_FEATURES="")
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "mini_drlcma", "--quiet", "--out", out + "/r"],
                       env=env, capture_output=True, check=True)
        return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--turns", type=int, default=5)
    parser.add_argument("--updates", type=int, default=2000)
    parser.add_argument("--main-job", action="store_true")
    args = parser.parse_args()
    code = UPDATES.format(n=args.updates)
    ratios = []
    for turn in range(args.turns):
        pinned, native = run(True, code), run(False, code)
        ratios.append(float(native[0]) / float(pinned[0]))
        print(f"turn {turn}: DDPG update pinned {float(pinned[0]):.3f} ms ({pinned[1]}, "
              f"{pinned[2]}), unpinned {float(native[0]):.3f} ms ({native[1]}, {native[2]}): "
              f"{ratios[-1]:.3f}x", flush=True)
    print(f"DDPG update, unpinned / pinned: median {sorted(ratios)[len(ratios) // 2]:.3f}x "
          f"(range {min(ratios):.3f}x to {max(ratios):.3f}x)")
    if args.main_job:
        for turn in range(2):
            pinned, native = main_job(True), main_job(False)
            print(f"main job turn {turn}: pinned {pinned:.1f} s, unpinned {native:.1f} s: "
                  f"{native / pinned:.3f}x", flush=True)


if __name__ == "__main__":
    main()
