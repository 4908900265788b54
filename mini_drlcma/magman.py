"""Magman: a steel ball on a 1-D track above electromagnets, simulated with pymunk.

Read :func:`rhs` (the equations of motion) and :meth:`MagmanEnv._integrate` (how
pymunk integrates them) first; the class docstring is the spec sheet.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pymunk
from pymunk._chipmunk import lib as chipmunk  # Chipmunk's C functions, as pymunk binds them

ALPHA = 5.52e-10   # magnetic force constant [N m⁵ / A²]
BETA = 1.75e-4     # magnetic force offset [m²]
FRICTION = 0.0161  # viscous friction b [N s / m]
MASS = 0.032       # ball mass m [kg]
U_MAX = 0.6        # largest squared coil current [A²]
DT = 0.02          # sampling time [s] (50 Hz)
X_MIN, X_MAX = -0.035, 0.105  # position domain [m]
TARGET = 0.035     # target position x* [m]
SUBSTEPS = 16      # pymunk steps per env step (leapfrog: ~3e-6 m per step, see _integrate)
REWARD_TYPES = ("absolute", "quadratic", "binary")


def magnetic_force(x: float, u, magnet_x) -> float:
    """F(x, u) = Σ_i u_i · (−α (x − x_i)) / ((x − x_i)² + β)³  [N]."""
    force = 0.0
    for u_i, x_i in zip(u, magnet_x):
        d = x - x_i
        s = d * d + BETA
        force -= u_i * ALPHA * d / (s * s * s)
    return force


def rhs(x: float, v: float, u, magnet_x) -> tuple:
    """The equations of motion: dx/dt = v, dv/dt = (−b v + F(x, u)) / m."""
    return v, (-FRICTION * v + magnetic_force(x, u, magnet_x)) / MASS


def max_speed(magnets: int) -> float:
    """A speed the ball can never exceed: terminal velocity under the largest force.

    One magnet pulls hardest at distance sqrt(β/5), so |F| ≤ magnets · U_MAX ·
    α sqrt(β/5) / (6β/5)³ and dv/dt = (−b v + F)/m keeps |v| ≤ F_max / b.
    """
    d = math.sqrt(BETA / 5)
    return magnets * U_MAX * ALPHA * d / (6 * BETA / 5) ** 3 / FRICTION


class MagmanEnv(gym.Env):
    """Magman: position a magnetic ball with electromagnets (de Bruin et al., JMLR 2018).

    Description
    -----------
    A steel ball of mass m = 0.032 kg rolls on a 1-D track above ``magnets``
    electromagnets at x_i = 0.025·i m (i = 1..magnets). The agent sets the
    squared coil currents u_i ∈ [0, 0.6] A² and must bring the ball to
    x* = 0.035 m and hold it there::

        F(x, u) = Σ_i u_i · (−α (x − x_i)) / ((x − x_i)² + β)³     [N]
        dx/dt = v,   dv/dt = (−b v + F(x, u)) / m

    with α = 5.52e-10, β = 1.75e-4, b = 0.0161 N s/m. Actions are held for
    0.02 s (50 Hz). pymunk integrates the motion: the ball is a body without
    shapes in a zero-gravity space whose damping gives the viscous friction;
    the force is recomputed before each of 16 sub-steps (leapfrog, see
    :meth:`_integrate`). After each env step the position is kept inside
    [−0.035, 0.105] m: a ball that left it is put on the edge with v = 0.

    Action Space
    ------------
    ``continuous=True``: Box(−1, 1, (magnets,), float32); u_i = 0.3·a_i + 0.3.
    Actions outside [−1, 1] are clipped (NaN/inf raise ValueError).
    ``continuous=False``: Discrete(2**magnets); action k switches magnet i fully
    on (u_i = 0.6) when bit i of k is set, off otherwise.

    Observation Space
    -----------------
    Box(2,) float32:

    ====  ==================  =====================  ======================
    idx   observation         formula                bounds
    ====  ==================  =====================  ======================
    0     position            (x − 0.035) / 0.07     [−1, 1]
    1     velocity            v / 0.4                ±max_speed(magnets)/0.4
    ====  ==================  =====================  ======================

    The velocity bound is the terminal speed under the largest possible force
    (:func:`max_speed`, ≈ 52 m/s for 4 magnets), which the physics cannot exceed;
    in practice |v| stays below about 1.5 m/s.

    Rewards
    -------
    In true units, of the state after the step: ``"absolute"`` −|x − x*| (the
    paper's), ``"quadratic"`` −(x − x*)², ``"binary"`` 1 if |x − x*| < 0.01 m
    and |v| < 0.01 m/s, else 0.

    Starting State
    --------------
    x = 0, v = 0; ``reset(options={"true_state": (x, v)})`` starts elsewhere
    (x inside the domain, |v| ≤ max_speed).

    Episode End
    -----------
    Never terminated. Truncated after ``max_seconds`` (default 2.0 s = 100
    steps); the registered id also has ``max_episode_steps=100`` (pass
    ``max_episode_steps`` to ``gymnasium.make`` for longer episodes).

    Arguments
    ---------
    ``magnets`` (1–4, default 4), ``max_seconds`` (default 2.0),
    ``reward_type`` (default "absolute"), ``continuous`` (default True),
    ``render_mode`` (None or "rgb_array").

    Version History
    ---------------
    v0: first version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(self, magnets=4, max_seconds=2.0, reward_type="absolute",
                 continuous=True, render_mode=None):
        if magnets not in (1, 2, 3, 4):
            raise ValueError(f"magnets must be 1, 2, 3 or 4, got {magnets!r}")
        if reward_type not in REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {REWARD_TYPES}, got {reward_type!r}")
        if not max_seconds >= DT:
            raise ValueError(f"max_seconds must be at least {DT}, got {max_seconds}")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.magnets, self.reward_type, self.continuous = magnets, reward_type, continuous
        self.render_mode = render_mode
        self.max_steps = round(max_seconds / DT)
        self.magnet_x = tuple(0.025 * i for i in range(1, magnets + 1))
        self.v_max = max_speed(magnets)
        high = np.array([1.0, self.v_max / 0.4], dtype=np.float32)
        self.observation_space = gym.spaces.Box(-high, high, dtype=np.float32)
        if continuous:
            self.action_space = gym.spaces.Box(-1.0, 1.0, (magnets,), dtype=np.float32)
        else:
            self.action_space = gym.spaces.Discrete(2 ** magnets)
        self._x, self._v, self._u, self._steps = 0.0, 0.0, (0.0,) * magnets, 0
        self._new_space()

    # --- physics ----------------------------------------------------------

    def _new_space(self) -> None:
        """A fresh pymunk world: one shapeless ball, no gravity, viscous damping."""
        self._space = pymunk.Space()
        self._space.gravity = (0.0, 0.0)
        # the fraction of velocity kept per second: v(t) = v(0)·exp(−(b/m) t)
        self._space.damping = math.exp(-FRICTION / MASS)
        self._body = pymunk.Body(MASS, math.inf)
        self._space.add(self._body)
        self._space.step(0.0)  # pymunk's checks of the new body, once (see _integrate)

    def _currents(self, action) -> tuple:
        """Squared currents u (A²) for an action, validated; continuous actions clipped."""
        if not self.continuous:
            if not (np.ndim(action) == 0 and float(action) == int(action)
                    and 0 <= int(action) < 2 ** self.magnets):
                raise ValueError(f"action must be an integer in [0, {2 ** self.magnets}), "
                                 f"got {action!r}")
            k = int(action)
            return tuple(U_MAX * ((k >> i) & 1) for i in range(self.magnets))
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (self.magnets,):
            raise ValueError(f"action must have shape ({self.magnets},), got {a.shape}")
        values = a.tolist()
        if not all(map(math.isfinite, values)):
            raise ValueError(f"action must be finite, got {a}")
        return tuple(0.3 * min(max(v, -1.0), 1.0) + 0.3 for v in values)  # u = 0.3 a + 0.3

    def _integrate(self, u) -> None:
        """Advance (x, v) by DT with pymunk, leapfrog style.

        ``Space.step(h)`` first moves the body with its current velocity, then
        kicks the velocity: v ← d·v + h·f/m with d = exp(−(b/m) h) from the
        space's damping. So the body's velocity is kept at half steps, v_{k+½},
        and the force set before each sub-step is F at the position the body is
        about to move to, x_{k+1} = x_k + h v_{k+½}, scaled by sqrt(d): friction
        and force then split symmetrically (half damping, kick, half damping),
        which keeps the scheme second order. A half kick at each end converts
        between v_k and v_{k+½}. With 16 sub-steps the position after one env
        step is within 3.0e-6 m of a fine RK4 solution, from 200 random states
        (the original library's two RK4 steps: 1.5e-5 m on the same states;
        ``tests/benchmarks/bench_magman.py``).

        The loop calls Chipmunk's functions through pymunk's own binding: the
        Python-level ``Space.step``, ``Body.force`` and ``Body.velocity``
        check and convert their arguments at each call, which costs several
        times the C step itself, for a body and space made and checked in
        :meth:`_new_space`.
        """
        h = DT / SUBSTEPS
        half_decay = math.exp(-FRICTION / MASS * h / 2)
        space, body, magnets = self._space._space, self._body._body, self.magnet_x
        x = self._x
        v_half = half_decay * self._v + magnetic_force(x, u, magnets) / MASS * h / 2  # v_0 → v_½
        chipmunk.cpBodySetPosition(body, (x, 0.0))
        chipmunk.cpBodySetVelocity(body, (v_half, 0.0))
        for _ in range(SUBSTEPS):
            x += h * v_half                              # where pymunk is about to move the ball
            force = magnetic_force(x, u, magnets)        # F(x_{k+1}, u)
            chipmunk.cpBodySetForce(body, (half_decay * force, 0.0))  # kick between half-dampings
            chipmunk.cpSpaceStep(space, h)               # pymunk's Space.step(h)
            v_half = chipmunk.cpBodyGetVelocity(body).x
        x = chipmunk.cpBodyGetPosition(body).x
        v = v_half / half_decay - force / MASS * h / 2   # v_{N+½} → v_N
        if x < X_MIN or x > X_MAX:  # left the track: put on the edge, stopped
            x, v = min(max(x, X_MIN), X_MAX), 0.0
        self._x, self._v = x, v

    # --- gymnasium API ----------------------------------------------------------

    @property
    def true_state(self) -> tuple:
        """(x [m], v [m/s]) in true units."""
        return self._x, self._v

    def _obs(self) -> np.ndarray:
        return np.array([(self._x - TARGET) / 0.07, self._v / 0.4], dtype=np.float32)

    def _reward(self) -> float:
        err = self._x - TARGET
        if self.reward_type == "absolute":
            return -abs(err)
        if self.reward_type == "quadratic":
            return -err * err
        return float(abs(err) < 0.01 and abs(self._v) < 0.01)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        x, v = (options or {}).get("true_state", (0.0, 0.0))
        x, v = float(x), float(v)
        if not (X_MIN <= x <= X_MAX and abs(v) <= self.v_max):
            raise ValueError(f"true_state must have x in [{X_MIN}, {X_MAX}] m and "
                             f"|v| <= {self.v_max:.1f} m/s, got {(x, v)}")
        self._new_space()  # pymunk keeps hidden caches: start from a fresh space
        self._x, self._v, self._u, self._steps = x, v, (0.0,) * self.magnets, 0
        return self._obs(), {}

    def step(self, action):
        self._u = self._currents(action)
        self._integrate(self._u)
        self._steps += 1
        return self._obs(), self._reward(), False, self._steps >= self.max_steps, {}

    def render(self):
        """An (80, 320, 3) uint8 picture: track, magnets (darker = more current), ball."""
        if self.render_mode != "rgb_array":
            return None
        height, width = 80, 320
        img = np.full((height, width, 3), 255, dtype=np.uint8)
        to_px = lambda x: int(round((x - X_MIN) / (X_MAX - X_MIN) * (width - 1)))  # noqa: E731
        img[50:53, :] = 90  # the track
        for x_i, u_i in zip(self.magnet_x, self._u):
            shade = int(220 - 200 * u_i / U_MAX)
            c = to_px(x_i)
            img[56:76, max(c - 8, 0):c + 9] = (shade, shade, 255)
        rows, cols = np.mgrid[:height, :width]
        ball = (rows - 42) ** 2 + (cols - to_px(self._x)) ** 2 <= 64
        img[ball] = (200, 30, 30)
        img[30:50, to_px(TARGET)] = (30, 160, 30)  # the target
        return img

    def __getstate__(self):
        state = self.__dict__.copy()
        del state["_space"], state["_body"]  # rebuilt on load; (x, v) is the true state
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._new_space()
