"""Tutorial 13 — Magman's limit: dynamic programming with the model known.

Goal: learn how good a Magman controller can be, so that the learners' returns
can be read against it. The task is the default one: the ball starts at rest
at x = 0, 100 steps of 0.02 s, reward −|x − x*| after each step (x* = 0.035 m).
The tutorial solves it by finite-horizon dynamic programming, plays the
solution in the package's env, and prints its realised return beside the best
known return (−0.3229, ``BEST_KNOWN_MAGMAN``: the tuned PD controller's, from
de Bruin et al.) and the learners' best (DDPG alone: mean maximum return
−0.3367 over 10 seeds of 2000 episodes, docs/results.md).

What a model buys. Knowing the equations of motion (``mini_drlcma.magman``)
turns control into computation. Bellman's recursion runs backwards from the
end of the episode, over every state at once:

    V_100(x, v) = 0
    V_t(x, v)   = max_u [ r(x') + V_{t+1}(x', v') ],   (x', v') = f(x, v, u),
    r(x')       = −|x' − x*|

and the controller at step t plays the u that attains the max. Nothing is
sampled, nothing explores, no return is noisy: every state, every action, every
step ahead is looked at once, and the answer is the optimum up to the
discretisation (of the states into a grid, of the actions into levels), which
refining shrinks. What model-free RL must discover is all of this from
episodes alone: DDPG does not know f or r; it must find by trial that the ball
should be pulled with every magnet for the first 0.16 s, braked hard, and
stopped at x* with v = 0 to within micrometres, and it learns that from a
critic's estimate of the return and a gradient through it. The distance
between its −0.3367 and the limit below is what 2000 episodes of trial and
error leave undiscovered; the DP pays instead with exponential cost in the
state's dimension (a 2-D grid here; an image would be hopeless), and with the
model itself, which RL never needs.

How it is computed:

- *The model*, :func:`model_step`, is :meth:`MagmanEnv._integrate` written for
  arrays: the same leapfrog sub-steps, the same operations in the same order,
  so it gives the env's numbers bit for bit (tested, and checked at every step
  the controller plays).
- *The grid* holds V_t at nodes on (x, v) and interpolates it bilinearly in
  between. The value changes fastest at the target: a ball resting 30 µm
  short of x* costs 0.003 over the remaining steps, and a grid that cannot
  tell it from x* (a 0.5 mm spacing does not) parks it there. So the nodes
  are stretched, x = x* + a sinh(k Δξ): about 10 µm apart at x*, 1 mm at the
  start (and likewise in v around 0). The grid covers x in [−5, 45] mm and v
  in [−0.2, 0.4] m/s; successors outside it take the value at its edge (the
  played trajectory stays well inside).
- *The actions*: L levels of u_i in [0, 0.6] A² per magnet, L⁴ actions
  (81 for L = 3, 625 for L = 5). Each (node, action) successor and its
  interpolation weights are computed once; each of the 100 backups is then a
  gather and a max.
- *The controller* looks one step ahead with the model from the true state
  (not from the nearest node): u_t = argmax_u r(x') + V_{t+1}(x', v'), and
  plays u_t in the env.
- *Refinement*: each row of the table refines the grid (spacings halved) or
  the action set of another row; the limit has settled when the last row's
  realised return is within 0.001 of the rows it refines.
- *Beyond the grid*: the start is fixed and the env deterministic, so a
  sequence of actions played open loop is a controller too. CMA-ES
  (``mini_drlcma.cmaes``) tunes the first 16 actions of the best DP
  controller continuously, the DP controller playing the rest. Not the whole
  sequence: held between two magnets the ball is unstable (a deviation grows
  1.7 times per step), so an open-loop tail cannot hold it; feedback must.

Modes:

    python tutorials/13_magman_limit_by_dynamic_programming.py --fast   # seconds: coarse grids
    python tutorials/13_magman_limit_by_dynamic_programming.py --lab    # a few minutes
    python tutorials/13_magman_limit_by_dynamic_programming.py          # the limit (~15 min CPU)

``--fast`` asserts what any grid shows: the model is the env (every played
step lands on the state the model predicted, bit for bit), and the DP
controller is far above all magnets off (−3.5). ``--lab`` also asserts that
the DP controller, computed in about a minute, is above DDPG alone's −0.3367;
the full run prints whether the limit has settled. Files in ``--out``:
``limit.json`` (the table, and the action sequence the best controller played:
replayed open loop in the env it gives the same return) and ``magman_limit.png``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import itertools
import json
import math
import os
import time

import gymnasium as gym
import numpy as np

from mini_drlcma import MAGMAN_ID
from mini_drlcma.cmaes import CMAES
from mini_drlcma.magman import (DT, FRICTION, MASS, SUBSTEPS, TARGET, X_MAX, X_MIN, MagmanEnv,
                                magnetic_force)
from mini_drlcma.study.cli import Parser, out_folder, write_text
from mini_drlcma.study.folders import refuse_other_run
from mini_drlcma.study.experiment import BEST_KNOWN_MAGMAN

STEPS = 100                          # the default task: 2.0 s at 50 Hz
MAGNET_X = MagmanEnv().magnet_x      # the env's own floats (0.025 * 3 is 0.07500000000000001)
DDPG_ALONE = -0.3367                 # DDPG alone's mean max return, 10 seeds (docs/results.md)
ALL_OFF = -0.035 * STEPS             # all magnets off: the ball stays 0.035 m from x*
PREFIX = 16                          # the actions CMA-ES tunes (the run-up and the braking)
LADDERS = {  # (grid refinement, levels per magnet) of each row
    "fast": [(0.25, 2), (0.5, 2), (0.25, 3)],
    "lab": [(1, 3), (2, 3), (1, 5)],
    "full": [(1, 3), (2, 3), (1, 5), (2, 5)],
}
CMAES_GENERATIONS = {"fast": 2, "lab": 30, "full": 400}
TOLERANCE = 0.001                    # the limit has settled when a refinement moves less


# --- the model --------------------------------------------------------------------

def model_step(x, v, u):
    """The env's step for arrays of states: :meth:`MagmanEnv._integrate` with pymunk's
    ``cpSpaceStep`` written out (move by v·h, then v ← d·v + (f/m)·h with d = damping^h).

    x, v : (N,) positions [m] and velocities [m/s]; u : (4, N) or (4, 1) squared currents.
    Returns the (N,) x and v one env step (DT) later, bit for bit the env's.
    """
    h = DT / SUBSTEPS
    half_decay = math.exp(-FRICTION / MASS * h / 2)
    decay = math.exp(-FRICTION / MASS) ** h            # pymunk: space.damping ** h
    v_half = half_decay * v + magnetic_force(x, u, MAGNET_X) / MASS * h / 2  # v_0 → v_½
    position = x
    for _ in range(SUBSTEPS):
        x = x + h * v_half                              # where the ball is about to move
        force = magnetic_force(x, u, MAGNET_X)          # F(x_{k+1}, u)
        position = position + v_half * h                # pymunk moves the body first,
        v_half = v_half * decay + (half_decay * force * (1.0 / MASS)) * h  # then kicks it
    v = v_half / half_decay - force / MASS * h / 2      # v_{N+½} → v_N
    outside = (position < X_MIN) | (position > X_MAX)   # off the track: on the edge, stopped
    return np.clip(position, X_MIN, X_MAX), np.where(outside, 0.0, v)


def action_set(levels: int) -> np.ndarray:
    """(levels⁴, 4) env actions a_i in [−1, 1], every combination of ``levels`` levels
    per magnet (the env's u_i = 0.3 a_i + 0.3: 0 … 0.6 A²)."""
    return np.array(list(itertools.product(np.linspace(-1.0, 1.0, levels), repeat=4)))


def currents(actions) -> np.ndarray:
    """(4, N) squared currents of (N, 4) actions, clipped and scaled as the env does."""
    return (0.3 * np.clip(actions, -1.0, 1.0) + 0.3).T


# --- the grid ---------------------------------------------------------------------

class Axis:
    """Nodes c + a sinh(k Δξ), k = k_lo … k_hi, covering [lo, hi]: a spacing of about
    a·Δξ at c that grows to about |z − c|·Δξ far from it; c itself is a node."""

    def __init__(self, centre, lo, hi, a, step):
        self.centre, self.a, self.step = centre, a, step
        self.k_lo = math.ceil(math.asinh((lo - centre) / a) / step)
        k_hi = math.floor(math.asinh((hi - centre) / a) / step)
        self.nodes = centre + a * np.sinh(np.arange(self.k_lo, k_hi + 1) * step)

    def locate(self, z):
        """The cell of each z (index of its lower node) and the weight of its upper node;
        z outside the nodes is moved onto the nearest edge."""
        k = np.floor(np.arcsinh((z - self.centre) / self.a) / self.step) - self.k_lo
        i = np.clip(k, 0, len(self.nodes) - 2).astype(np.int32)
        lower, upper = self.nodes[i], self.nodes[i + 1]
        return i, np.clip((z - lower) / (upper - lower), 0.0, 1.0).astype(np.float32)


class Grid:
    """The (x, v) grid: V is a flat array over nodes, index = ix · (number of v nodes) + iv."""

    def __init__(self, refine: float):
        self.x = Axis(TARGET, -0.005, 0.045, 4e-4, 0.025 / refine)   # 10 µm at x*, 1 mm far
        self.v = Axis(0.0, -0.2, 0.4, 0.01, 0.05 / refine)           # 0.5 mm/s at 0, 0.02 far
        self.shape = (len(self.x.nodes), len(self.v.nodes))
        self.size = self.shape[0] * self.shape[1]

    def states(self) -> tuple:
        """(x, v) of every node, each (size,)."""
        x, v = np.meshgrid(self.x.nodes, self.v.nodes, indexing="ij")
        return x.ravel(), v.ravel()

    def locate(self, x, v) -> tuple:
        """Where states (N,) fall: lower-left node index (N,) and weights (N,), (N,)."""
        ix, wx = self.x.locate(x)
        iv, wv = self.v.locate(v)
        return ix * self.shape[1] + iv, wx, wv

    def interpolate(self, values, cell) -> np.ndarray:
        """Bilinear interpolation of ``values`` (size,) at located states."""
        i, wx, wv = cell
        n = self.shape[1]
        low = values[i] + wv * (values[i + 1] - values[i])           # at the lower x node
        high = values[i + n] + wv * (values[i + n + 1] - values[i + n])
        return low + wx * (high - low)


# --- dynamic programming ----------------------------------------------------------

def transitions(grid: Grid, actions, block: int = 2 ** 20) -> list:
    """For every (node, action): the reward and where the successor falls on the grid,
    in blocks of whole actions: [(reward (n·size,), cell, n), ...]."""
    x, v = grid.states()
    per_block = max(1, block // grid.size)
    blocks = []
    for start in range(0, len(actions), per_block):
        chunk = actions[start:start + per_block]
        x2, v2 = model_step(np.tile(x, len(chunk)), np.tile(v, len(chunk)),
                            np.repeat(currents(chunk), grid.size, axis=1))
        reward = (-np.abs(x2 - TARGET)).astype(np.float32)
        blocks.append((reward, grid.locate(x2, v2), len(chunk)))
    return blocks


def solve(grid: Grid, actions, steps: int = STEPS) -> np.ndarray:
    """Bellman's recursion backwards: values[t] is V_t at the nodes, (steps + 1, size)."""
    blocks = transitions(grid, actions)
    values = np.zeros((steps + 1, grid.size), np.float32)
    V = np.zeros(grid.size)                                          # V_steps = 0
    for t in range(steps - 1, -1, -1):
        best = np.full(grid.size, -np.inf)
        for reward, cell, n in blocks:                               # V_t = max_u r + V_{t+1}
            q = reward + grid.interpolate(V, cell)                   # (n·size,)
            np.maximum(best, q.reshape(n, grid.size).max(axis=0), out=best)
        V = best
        values[t] = V
    return values


def greedy(grid: Grid, next_values, actions, x, v) -> tuple:
    """The DP controller for states (N,): the action of each maximising r + V_{t+1} by a
    one-step lookahead with the model; returns action indices (N,) and next x, v (N,)."""
    n, m = len(x), len(actions)
    x2, v2 = model_step(np.repeat(x, m), np.repeat(v, m), np.tile(currents(actions), n))
    q = -np.abs(x2 - TARGET) + grid.interpolate(next_values.astype(np.float64),
                                                grid.locate(x2, v2))
    best = q.reshape(n, m).argmax(axis=1)
    chosen = best + np.arange(n) * m
    return best, x2[chosen], v2[chosen]


def value_estimate(grid: Grid, values) -> float:
    """V_0 at the start (0, 0), interpolated: the return the DP expects."""
    return float(grid.interpolate(values[0].astype(np.float64),
                                  grid.locate(np.zeros(1), np.zeros(1)))[0])


# --- playing in the env -----------------------------------------------------------

def play(controller) -> tuple:
    """One episode of the package's env, ``controller(t, x, v)`` → (action (4,), predicted
    next (x, v)); checks that the env lands where the model said. Returns (return, the
    (STEPS, 4) actions played, the (STEPS, 2) states)."""
    env = gym.make(MAGMAN_ID)
    env.reset(seed=0)
    total, played, states = 0.0, [], []
    for t in range(STEPS):
        x, v = env.unwrapped.true_state
        action, predicted = controller(t, x, v)
        _, reward, _, _, _ = env.step(action)
        assert env.unwrapped.true_state == predicted, (t, env.unwrapped.true_state, predicted)
        total += reward
        played.append(action)
        states.append(predicted)
    env.close()
    return total, np.array(played), np.array(states)


def dp_controller(grid, values, actions):
    """The DP's greedy controller as a ``play`` controller."""
    def act(t, x, v):
        i, x2, v2 = greedy(grid, values[t + 1], actions, np.array([x]), np.array([v]))
        return actions[i[0]], (float(x2[0]), float(v2[0]))
    return act


def prefixed_controller(prefix, grid, values, actions):
    """The actions ``prefix`` (K, 4) open loop, then the DP controller."""
    dp = dp_controller(grid, values, actions)

    def act(t, x, v):
        if t >= len(prefix):
            return dp(t, x, v)
        x2, v2 = model_step(np.array([x]), np.array([v]), currents(prefix[t:t + 1]))
        return np.clip(prefix[t], -1.0, 1.0), (float(x2[0]), float(v2[0]))
    return act


# --- beyond the grid: CMA-ES on the first actions ---------------------------------

def prefixed_returns(prefixes, grid, values, actions) -> np.ndarray:
    """The returns (λ,) of (λ, K·4) action prefixes, each followed by the DP controller,
    all episodes stepped together with the model."""
    lam, k = len(prefixes), prefixes.shape[1] // 4
    prefixes = prefixes.reshape(lam, k, 4)
    x, v, total = np.zeros(lam), np.zeros(lam), np.zeros(lam)
    for t in range(STEPS):
        if t < k:
            x, v = model_step(x, v, currents(prefixes[:, t]))
        else:
            _, x, v = greedy(grid, values[t + 1], actions, x, v)
        total -= np.abs(x - TARGET)
    return total


def refine_prefix(played, grid, values, actions, generations: int, seed: int = 0) -> tuple:
    """CMA-ES (minimising −return) on the first PREFIX actions of the sequence ``played``,
    from it, σ₀ = 0.05. Returns (the best prefix (PREFIX, 4), its return, the start's)."""
    start = played[:PREFIX].ravel()
    start_return = float(prefixed_returns(start[None], grid, values, actions)[0])
    es = CMAES(start, 0.05, seed=seed, tolfun=None, tolx=None)
    for _ in range(generations):
        X = es.ask()
        es.tell(X, -prefixed_returns(X, grid, values, actions))
    if -es.best_f <= start_return:
        return played[:PREFIX], start_return, start_return
    return np.clip(es.best_x.reshape(PREFIX, 4), -1.0, 1.0), -es.best_f, start_return


# --- the refinement table ---------------------------------------------------------

def run_row(refine, levels) -> dict:
    """Solve one (grid, actions) and play its controller in the env."""
    start, clock = time.process_time(), time.perf_counter()
    grid, actions = Grid(refine), action_set(levels)
    values = solve(grid, actions)
    realised, played, states = play(dp_controller(grid, values, actions))
    return dict(refine=refine, levels=levels, nodes=grid.shape, actions=len(actions),
                spacing=(float(np.diff(grid.x.nodes).min()), float(np.diff(grid.x.nodes).max())),
                table_mb=grid.size * len(actions) * 16 / 1e6,
                estimate=value_estimate(grid, values), realised=realised,
                cpu=time.process_time() - start, wall=time.perf_counter() - clock,
                played=played, states=states, grid=grid, values=values, action_set=actions)


def coarser(rows, row) -> list:
    """The rows ``row`` refines: the same actions on a coarser grid, or the same grid
    with fewer levels (the nearest of each)."""
    grids = [r for r in rows if r["levels"] == row["levels"] and r["refine"] < row["refine"]]
    levels = [r for r in rows if r["refine"] == row["refine"] and r["levels"] < row["levels"]]
    return ([max(grids, key=lambda r: r["refine"])] if grids else []) + \
           ([max(levels, key=lambda r: r["levels"])] if levels else [])


def moved(rows, row):
    """The largest change of the realised return from the rows ``row`` refines (None: none)."""
    parents = coarser(rows, row)
    return max(abs(row["realised"] - p["realised"]) for p in parents) if parents else None


def print_row(rows, row) -> None:
    change = moved(rows, row)
    lo, hi = row["spacing"]
    print(f"{row['nodes'][0]:>5} x {row['nodes'][1]:<4} {lo * 1e6:>5.1f} µm … {hi * 1e3:.2f} mm "
          f"{row['actions']:>7} {row['estimate']:>14.5f} {row['realised']:>16.5f} "
          f"{'-' if change is None else f'{change:.5f}':>10} {row['table_mb']:>9.0f} "
          f"{row['cpu']:>7.1f} {row['wall']:>7.1f}", flush=True)


def draw(best, refined, out) -> None:
    """magman_limit.png: x(t) − x* of the DP controller and the CMA-ES-refined one, and
    V_0 on the grid with the played trajectory."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return
    fig, (ax, ax_v) = plt.subplots(1, 2, figsize=(11, 4))
    t = np.arange(1, STEPS + 1) * DT
    for label, states in (("DP controller", best["states"]), ("CMA-ES prefix + DP", refined)):
        ax.plot(t, np.maximum(np.abs(states[:, 0] - TARGET), 1e-9), lw=1, label=label)
    ax.set(xlabel="time [s]", ylabel="|x − x*| [m]", yscale="log",
           title="the ball's distance to the target (the reward's −)")
    ax.legend(fontsize=8)
    grid = best["grid"]
    mesh = ax_v.pcolormesh(grid.x.nodes * 1e3, grid.v.nodes, best["values"][0].reshape(grid.shape).T,
                           shading="auto", cmap="viridis", vmin=-1.0)
    ax_v.plot(best["states"][:, 0] * 1e3, best["states"][:, 1], "w.-", ms=2, lw=0.5)
    ax_v.set(xlabel="x [mm]", ylabel="v [m/s]", title="V_0(x, v) and the played trajectory")
    fig.colorbar(mesh, ax=ax_v)
    fig.tight_layout()
    path = os.path.join(out, "magman_limit.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"plot: {path}")


def main():
    parser = Parser(description=__doc__)
    parser.add_argument("--out", type=out_folder, default=None,
                        help="output folder (default runs/magman_limit; runs/tutorials/limit_fast "
                             "or _lab with --fast or --lab)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--fast", action="store_true", help="coarse grids, 16 and 81 actions: seconds")
    mode.add_argument("--lab", action="store_true", help="three rows up to 625 actions: minutes")
    args = parser.parse_args()
    kind = "fast" if args.fast else "lab" if args.lab else "full"
    if args.out is None:
        args.out = os.path.join("runs", "tutorials", f"limit_{kind}") if kind != "full" \
            else "runs/magman_limit"
    refuse_other_run(parser, args.out, "tutorial 13", args.fast or args.lab)

    print(f"{'grid x × v':<12} {'spacing in x':<18} {'actions':>7} {'value estimate':>14} "
          f"{'realised return':>16} {'Δ coarser':>10} {'tables MB':>9} {'CPU s':>7} {'wall s':>7}")
    rows = []
    for refine, levels in LADDERS[kind]:
        rows.append(run_row(refine, levels))
        print_row(rows, rows[-1])
    last = moved(rows, rows[-1])
    settled = last is not None and last < TOLERANCE
    print(f"the last refinement moved the realised return by {last:.5f}: "
          + ("settled" if settled else f"not settled (tolerance {TOLERANCE})"))
    if kind == "full" and not settled:
        print("the next rows (spacings halved again, or 9 levels: 6561 actions) need 4 and 10 "
              "times the tables of the last row: memory stops the refinement here")

    best = max(rows, key=lambda r: r["realised"])
    clock = time.process_time()
    prefix, refined_return, _ = refine_prefix(best["played"], best["grid"], best["values"],
                                              best["action_set"], CMAES_GENERATIONS[kind])
    refined, refined_played, refined_states = play(prefixed_controller(
        prefix, best["grid"], best["values"], best["action_set"]))
    assert abs(refined - refined_return) < 1e-12, (refined, refined_return)  # the model is the env
    print(f"CMA-ES on the first {PREFIX} actions ({CMAES_GENERATIONS[kind]} generations, "
          f"{time.process_time() - clock:.0f} CPU s), then the DP controller: {refined:.5f}")

    limit = max(best["realised"], refined)
    print(f"\nrealised returns on the default task ({STEPS} steps from rest at x = 0):")
    print(f"  the best DP controller ({best['nodes'][0]} x {best['nodes'][1]} grid, "
          f"{best['actions']} actions)  {best['realised']:.5f}")
    print(f"  CMA-ES's first {PREFIX} actions, then that controller   {refined:.5f}")
    print(f"  best known (BEST_KNOWN_MAGMAN)                     {BEST_KNOWN_MAGMAN:.5f}  "
          f"(the best here minus it: {limit - BEST_KNOWN_MAGMAN:+.5f})")
    print(f"  DDPG alone's mean max return, 10 seeds             {DDPG_ALONE:.5f}  "
          f"({limit - DDPG_ALONE:.5f}, {100 * (limit - DDPG_ALONE) / abs(limit):.1f} % of the "
          f"best here, below it)")
    if kind == "fast":
        print("fast mode: coarse grids; these returns are not the limit")
    witness = refined_played if refined >= best["realised"] else best["played"]
    write_text(os.path.join(args.out, "limit.json"), json.dumps({
        "rows": [{k: r[k] for k in ("nodes", "actions", "spacing", "estimate", "realised",
                                    "cpu", "wall")} for r in rows],
        "settled": settled, "cmaes_return": refined, "limit": limit,
        "actions_played": witness.tolist()}))
    draw(best, refined_states, args.out)

    # what this tutorial teaches, checked (the model's bit-exactness is checked in play)
    assert all(r["realised"] > ALL_OFF + 3.0 for r in rows), [r["realised"] for r in rows]
    if kind != "fast":
        assert best["realised"] > DDPG_ALONE, best["realised"]
        print("as documented: the DP controller is above DDPG alone's mean max return")


if __name__ == "__main__":
    main()
