"""Tutorial 1 — the Magman environment.

Goal: meet the benchmark of [dB20] sec. 5: its spaces, its physics and its
scale of returns. We compare a uniform random policy, all magnets off and a
simple PD-like controller, and save the rgb_array picture.

Paper: [dB20] sec. 5 (Magman, de Bruin et al. JMLR 2018). Runtime: ~2 s
(``--fast``: under a second). Output to expect: the spaces, three returns
(random ≈ −4.3, off = −3.5, PD ≈ −1.9) and ``magman.png`` (if matplotlib is
installed).
"""

import argparse

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401  (registers mini_drlcma/Magman-v0)
from mini_drlcma.evaluate import evaluate


def pd_controller(obs):
    """Magnet 2 (x = 0.05 m) pulls the ball in; velocity feedback brakes it."""
    a = -np.ones(4)
    a[1] = np.clip(-0.5 - 5 * obs[0] - 20 * obs[1], -1, 1)
    return a


def main(fast=False):
    env = gym.make("mini_drlcma/Magman-v0", render_mode="rgb_array")
    print("observation space:", env.observation_space)
    print("action space:     ", env.action_space)
    episodes = 3 if fast else 20
    rng = np.random.default_rng(0)
    for name, act in (("uniform random", lambda obs: rng.uniform(-1, 1, 4)),
                      ("all magnets off", lambda obs: -np.ones(4)),
                      ("PD-like controller", pd_controller)):
        res = evaluate(env, act, episodes=episodes, seed=0)
        print(f"{name:<20} return {res.mean:8.3f} ± {res.std:.3f} over {episodes} episodes")
    obs, _ = env.reset()
    for _ in range(40):
        obs, *_ = env.step(pd_controller(obs))
    x, v = env.unwrapped.true_state
    print(f"after 0.8 s of PD control: x = {x:.4f} m (target 0.035), v = {v:.4f} m/s")
    picture = env.render()
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        plt.imsave("magman.png", picture)
        print("picture saved to magman.png", picture.shape)
    except ImportError:
        print("matplotlib not installed; picture shape", picture.shape)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--fast", action="store_true")
    main(parser.parse_args().fast)
