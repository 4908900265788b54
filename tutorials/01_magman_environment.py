"""Tutorial 1 — the Magman environment.

Goal: meet the benchmark of [dB20] sec. 5: its spaces, its physics and its
scale of returns. We compare a uniform random policy, all magnets off and a
simple PD-like controller, and save the rgb_array picture.

Paper: [dB20] sec. 5 (Magman, de Bruin et al. JMLR 2018). Runtime: ~2 s
(``--fast``: about a second). Output to expect: the spaces, three returns
(random ≈ −4.5, off = −3.5, PD ≈ −1.9) and ``runs/tutorials/magman.png`` (if
matplotlib is installed; ``--out`` chooses the folder). The script checks what
it teaches: all magnets off scores exactly −3.5 (the ball stays 0.035 m from
the target for 100 steps), and the PD controller beats both others by far.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os

import gymnasium as gym
import numpy as np

from mini_drlcma.evaluate import evaluate
from mini_drlcma.study.cli import Parser, out_folder
from mini_drlcma.study.experiment import BEST_KNOWN_MAGMAN
from mini_drlcma.study.progress import stop_cleanly


def pd_controller(obs):
    """Magnet 2 (x = 0.05 m) pulls the ball in; velocity feedback brakes it."""
    a = -np.ones(4)
    a[1] = np.clip(-0.5 - 5 * obs[0] - 20 * obs[1], -1, 1)
    return a


def save_picture(picture, path):
    """The rendered frame with a key: magnets (darker blue = more current), ball, target.
    Returns the saved image's (width, height) in pixels."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch
    fig, ax = plt.subplots(figsize=(8, 2.6))
    ax.imshow(picture)
    ax.set_axis_off()
    ax.legend(handles=[Patch(color=(0.1, 0.1, 1.0), label="magnet (darker: more current)"),
                       Patch(color=(0.78, 0.12, 0.12), label="ball"),
                       Patch(color=(0.12, 0.63, 0.12), label="target x* = 0.035 m"),
                       Patch(color=(0.35, 0.35, 0.35), label="track")],
              loc="upper center", bbox_to_anchor=(0.5, -0.02), ncol=4, fontsize=7, frameon=False)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    height, width = plt.imread(path).shape[:2]
    return width, height


def main(fast=False, out="runs/tutorials"):
    env = gym.make("mini_drlcma/Magman-v0", render_mode="rgb_array")
    print("observation space:", env.observation_space)
    print("action space:     ", env.action_space)
    episodes = 3 if fast else 20
    rng = np.random.default_rng(0)
    returns = {}
    for name, act in (("uniform random", lambda obs: rng.uniform(-1, 1, 4)),
                      ("all magnets off", lambda obs: -np.ones(4)),
                      ("PD-like controller", pd_controller)):
        res = evaluate(env, act, episodes=episodes, seed=0)
        returns[name] = res.mean
        print(f"{name:<20} return {res.mean:8.3f} ± {res.std:.3f} over {episodes} episodes")
    # what this tutorial teaches, checked: the scale of Magman's returns
    assert abs(returns["all magnets off"] - (-0.035 * 100)) < 1e-9, returns
    assert returns["PD-like controller"] > max(returns["uniform random"],
                                               returns["all magnets off"]) + 1.0, returns
    obs, _ = env.reset()
    for _ in range(40):
        obs, *_ = env.step(pd_controller(obs))
    x, v = env.unwrapped.true_state
    print(f"after 0.8 s of PD control: x = {x:.4f} m (target 0.035), v = {v:.4f} m/s")
    picture = env.render()          # (80, 320, 3): the env's own rgb_array frame
    try:
        os.makedirs(out, exist_ok=True)
        width, height = save_picture(picture, os.path.join(out, "magman.png"))
        print(f"saved {os.path.join(out, 'magman.png')}: the rendered frame with a key, "
              f"{width} × {height} pixels")
    except ImportError:
        print("matplotlib not installed: no picture (the rendered frame is an "
              f"{picture.shape[1]} × {picture.shape[0]} rgb_array)")
    print(f"shown: Magman's scale of returns (2 s episodes): random actions "
          f"{returns['uniform random']:.1f}, all magnets off {returns['all magnets off']:.1f}, "
          f"a simple PD controller {returns['PD-like controller']:.1f}; the best return known "
          f"is {BEST_KNOWN_MAGMAN}")


if __name__ == "__main__":
    parser = Parser(description=__doc__)
    parser.add_argument("--fast", action="store_true",
                        help="3 episodes per controller instead of 20: seconds")
    parser.add_argument("--out", type=out_folder, default="runs/tutorials", help="folder for the picture")
    args = parser.parse_args()
    stop_cleanly(lambda: main(args.fast, args.out))
