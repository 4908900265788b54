"""mini_drlcma: fine-tuning deep RL with gradient-free optimisation, in NumPy.

A teaching implementation of [dB20]. A deep policy π(o) = h(g(o; θ_s); θ_a) is
first trained by DQN or DDPG with parameter-space noise; then the encoder θ_s is
frozen and CMA-ES fine-tunes the action-selection parameters θ_a on the true,
undiscounted return.

Reading order. The paper's path, in the order data flows (it holds the
method as the paper states it and nothing else):

1. ``magman``       the Magman environment: its equations of motion, pymunk, gymnasium API
2. ``mlp``, ``losses``  MLP with manual backprop, layer norm, activations; losses
3. ``optim``        Adam and per-tensor gradient clipping
4. ``policy``       the split π = h(g(o)): encoder θ_s and head θ_a
5. ``replay``       the experience replay buffer
6. ``param_noise``  parameter-space noise (eq. 1) and the adaptive σ of eq. 2
7. ``learner``      what DDPG and DQN share: History (θ*), config checks, the DRL loop
8. ``ddpg``         DDPG (the main job's learner)
9. ``dqn``          DQN with an explicit policy head
10. ``cmaes``       CMA-ES (ask/tell) from scratch, after [H16]
11. ``evaluate``    rollouts and test evaluation
12. ``config``      the configuration of one run
13. ``finetune``    the method: DRL → switch → CMA-ES → test (``run_method``)

The variants (``mini_drlcma.variants``), each extending the paper's classes
by subclasses that override whole steps of the method:

14. ``variants.additions``     sep-CMA-ES, a fixed σ₀, a zero head, the re-scored pick (not in the paper)
15. ``variants.sep_cmaes``     sep-CMA-ES: a diagonal covariance
16. ``variants.released_code`` what the authors' released code does differently
17. ``variants.conv``          a convolution (im2col) for image observations
18. ``variants.distill``       the distilled policy head ([dB20] sec. 5, Atari)
19. ``variants.pixels``        the pixel variant: DQN on images, the distilled head, MinAtar
20. ``variants.shaped_exploration``  DDPG's parameter noise shaped by a CMA-ES ([dB20] sec. 6)
21. ``variants.guided_cmaes``  CMA-ES sampling guided by the DPG ([dB20] sec. 6)
22. ``variants.cem_rl``        CEM-RL, the anchor of the tighter combinations
23. ``variants.srl``           state representation learning objectives on s̄ ([dB18b]), DQN + SRL

The study machinery (``mini_drlcma.study``), which runs trials and keeps their files:

24. ``study.results``     a trial's result and policy files
25. ``study.lockstep``    a CMA-ES generation's episodes played together
26. ``study.runtime``     variants by name, worker processes, checkpoints, presets
27. ``study.branching``   several switch points (episodes or frames) from one DRL run
28. ``study.intervals``   the interval of a mean over seeds: bootstrap, Student's t, or none
29. ``study.experiment``  trials in worker processes, their tables and plots
30. ``study.cli``         the flags and file checks shared by the main job and the tutorials
31. ``__main__``          ``python -m mini_drlcma``: the main job and the experiments

No module of the paper's path imports from ``variants`` or ``study``.

References (the keys cited in comments throughout the code):

[dB20] T. de Bruin, J. Kober, K. Tuyls, R. Babuška. Fine-tuning deep RL with
       gradient-free optimization. IFAC World Congress, 2020.
[M15]  V. Mnih et al. Human-level control through deep reinforcement learning.
       Nature 518, 2015.
[L16]  T. Lillicrap et al. Continuous control with deep reinforcement learning.
       ICLR, 2016.
[dB18b] T. de Bruin, J. Kober, K. Tuyls, R. Babuška. Integrating state representation
       learning into deep reinforcement learning. IEEE Robotics and Automation
       Letters 3(3), 2018.
[P18]  M. Plappert et al. Parameter space noise for exploration. ICLR, 2018.
[H16]  N. Hansen. The CMA evolution strategy: a tutorial. arXiv:1604.00772, 2016.
[YT19] K. Young, T. Tian. MinAtar: an Atari-inspired testbed for thorough and
       reproducible reinforcement learning experiments. arXiv:1903.03176, 2019.
[Pa15] E. Parisotto, J. Ba, R. Salakhutdinov. Actor-mimic: deep multitask and
       transfer reinforcement learning. arXiv:1511.06342, 2015.
"""

import importlib.util
import os
import platform
import sys

# The same seed gives the same bits on every x86-64 CPU with AVX2 (Intel since 2013, AMD
# since 2015): OpenBLAS and NumPy otherwise pick their kernels by the CPU they find
# (AVX-512 ones where it has AVX-512), and those sum in another order. Pinned to the
# AVX2 kernels here, before NumPy loads; worker processes inherit the pins. A value the
# user set is kept. KERNELS_PINNED says whether NumPy loaded after the pins (a script
# that imports NumPy before mini_drlcma computes with the CPU's own kernels in its own
# process; its trials' worker processes are still pinned).
PINNED_KERNELS = {"OPENBLAS_CORETYPE": "Haswell",
                  "NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}
if platform.machine().lower() in ("x86_64", "amd64"):
    for _name, _value in PINNED_KERNELS.items():
        os.environ.setdefault(_name, _value)
KERNELS_PINNED = "numpy" not in sys.modules and all(
    os.environ.get(k) == v for k, v in PINNED_KERNELS.items())

import gymnasium  # noqa: E402  (after the pins: it loads NumPy)

__version__ = "0.1.0"

MAGMAN_ID = "mini_drlcma/Magman-v0"
MAGMAN_DISCRETE_ID = "mini_drlcma/MagmanDiscrete-v0"  # on/off magnets, for DQN

# Since gymnasium 1.0 the "gymnasium.envs" entry-point group is no longer read:
# importing the package registers the environment.
for env_id, kwargs in ((MAGMAN_ID, {}), (MAGMAN_DISCRETE_ID, {"continuous": False})):
    if env_id not in gymnasium.envs.registry:
        gymnasium.register(id=env_id, entry_point="mini_drlcma.magman:MagmanEnv",
                           max_episode_steps=100, kwargs=kwargs)  # 100 steps = 2.0 s at 50 Hz

# MinAtar (Young & Tian 2019; the optional extra ``pip install 'mini_drlcma[minatar]'``):
# its games with the minimal action set, registered only when the package is installed.
# MinAtar's Breakout has no time limit of its own (an episode ends when the ball is
# lost); every id here gets one of MINATAR_MAX_STEPS frames, long enough that the
# policies trained here lose the ball well before it (Freeway ends itself at 2500).
MINATAR_GAMES = {"Asterix": "asterix", "Breakout": "breakout", "Freeway": "freeway",
                 "Seaquest": "seaquest", "SpaceInvaders": "space_invaders"}
MINATAR_MAX_STEPS = 10_000
MINATAR_INSTALLED = importlib.util.find_spec("minatar") is not None


def make_minatar(game: str):
    """A MinAtar game (minimal action set) whose ``reset`` also forgets the last action.

    MinAtar repeats the previous action with probability 0.1 (sticky actions),
    and keeps that action across ``reset``: an episode's first frame could
    repeat the last action of whatever episode the env object played before.
    Cleared at every reset, each episode depends on its seed alone, whichever
    env plays it (one by one, in lockstep, in a worker, in a branch).

    A seed reseeds the game's generator in place: MinAtar's own ``seed`` builds a
    new ``RandomState`` (about 0.1 ms, the time of a few frames of play), and
    reseeding the one it has gives the same numbers (tests/test_lockstep.py checks)."""
    from minatar.gym import BaseEnv

    class FreshStickyAction(BaseEnv):
        def reset(self, seed=None, options=None):
            self.game.last_action = 0
            return super().reset(seed=seed, options=options)

        def seed(self, seed=None):          # BaseEnv.reset calls it for a seeded reset
            if seed is not None:
                self.game.random.seed(seed)
                self.game.env.random = self.game.random   # as MinAtar's seed: one generator
    return FreshStickyAction(game, use_minimal_action_set=True)


if MINATAR_INSTALLED:
    for name, game in MINATAR_GAMES.items():
        if f"MinAtar/{name}-v1" not in gymnasium.envs.registry:
            gymnasium.register(id=f"MinAtar/{name}-v1", entry_point="mini_drlcma:make_minatar",
                               max_episode_steps=MINATAR_MAX_STEPS, kwargs={"game": game})


def check_minatar(env_id: str) -> None:
    """Raise ModuleNotFoundError, saying how to install it, for a MinAtar id without MinAtar."""
    if env_id.startswith("MinAtar/") and not MINATAR_INSTALLED:
        raise ModuleNotFoundError(
            f"{env_id} needs MinAtar, an optional extra: pip install 'mini_drlcma[minatar]' "
            f"(from a clone: pip install '.[minatar]')")
