"""The check of ex12: θ* by undiscounted return Σ_t r_t (ties keep the earlier; one float
spacing replaces), copied (a float32 array stays float32); the fitness and its sign, also of
returns × 1e-20 and × 1e300 (no rounding, no clipping)."""

import math

import numpy as np

from checking import assert_allclose, assert_close, call_again_changed, same_bits

NAME = "θ* and the fitness sign"
FUNCTIONS = ("keep_theta_star", "cmaes_fitness")
SEED = 12
CASES = (1, 3, 8)                               # K, the rollouts a fitness averages


ABOVE_13 = math.nextafter(13.0, math.inf)        # 5 · (ABOVE_13 / 5) rounds one spacing up


def episodes(rng):
    """Rewards of a run of episodes, each with the index of the episode that holds θ*
    after it. Episode 2's early rewards beat episode 1 when discounted (γ = 0.99) but not
    undiscounted; episode 3 ties the best (it must not replace it); episode 5 wins late;
    episode 7 beats episode 6 by 1e-11 only, episode 8 beats episode 7 by one float spacing
    (1.8e-15) only, and episode 10 beats episode 9 by one spacing, where 5 · mean(r) of
    episode 9 is one spacing above its Σ_t r_t (strictly greater: each replaces θ*; every sum
    of these rewards is exact)."""
    long_late = np.r_[np.zeros(199), 10.0]           # G = 10, discounted ≈ 1.35
    short_early = np.r_[9.0, np.zeros(9)]            # G = 9,  discounted = 9
    return [(rng.normal(-5, 1, 50), 0), (long_late, 1), (short_early, 1),
            (long_late[::-1].copy(), 1),             # G = 10 again: a tie, θ* stays episode 1
            (rng.normal(-1, 0.1, 30), 1), (np.r_[np.full(99, 0.1), 1.5], 5),
            (np.r_[12.0, np.zeros(4)], 6), (np.r_[np.zeros(4), 12.0 + 1e-11], 7),
            (np.r_[math.nextafter(12.0 + 1e-11, math.inf), np.zeros(3)], 8),
            (np.r_[np.zeros(4), ABOVE_13], 9),               # mean · T: one spacing too high
            (np.r_[math.nextafter(ABOVE_13, math.inf), np.zeros(4)], 10)]


def compare(keep_theta_star, cmaes_fitness, seed=SEED, cases=CASES):
    rng = np.random.default_rng(seed)
    best_return, best_params, kept = -math.inf, None, []
    run = episodes(rng)
    returns = [sum(float(r) for r in rewards) for rewards, _ in run]   # G = Σ_t r_t
    # a network's order, not sorted (sorted: W0, W1, b0, b1); b1 in float32 (a copy keeps it);
    # a 0-d gain (a scalar parameter, which v[:] cannot index)
    theta_tilde = {"W0": rng.standard_normal((3, 2)), "b0": rng.standard_normal(2),
                   "W1": rng.standard_normal((2, 2)), "b1": rng.standard_normal(2).astype(np.float32),
                   "gain": np.array(1.5)}
    for i, (rewards, holder) in enumerate(run):
        theta_tilde = {k: np.array(v + 0.1 * rng.standard_normal(v.shape), dtype=v.dtype)
                       for k, v in theta_tilde.items()}
        theta_tilde["b0"][0] = -0.0                       # a copy keeps its sign
        kept.append({k: v.copy() for k, v in theta_tilde.items()})
        earlier = best_params
        earlier_kept = None if earlier is None else {k: v.copy() for k, v in earlier.items()}
        args = (best_return, best_params, rewards, theta_tilde)
        best_return, best_params = keep_theta_star(*args)
        call_again_changed(keep_theta_star, args)       # θ̃ changed in place: a copy of it now
        if earlier is not None and holder == i:           # replaced: the earlier θ* stays as it was
            assert all(same_bits(earlier[k], v) for k, v in earlier_kept.items()), \
                f"the earlier θ* changed after episode {i}: return new copies, do not write " \
                "into the arrays of the θ* it replaces"
        for v in theta_tilde.values():
            v += 100.0      # the learner goes on changing the arrays it played with
        assert_close(best_return, returns[holder], f"best return after episode {i}")
        assert isinstance(best_params, dict) and list(best_params) == list(kept[holder]), \
            f"θ* after episode {i}: a dict with the keys of θ̃, in θ̃'s order"
        win = f" (its return beats the best by {returns[i] - returns[i - 1]:.2g}: strictly " \
            "greater replaces, with no tolerance)" if i >= 7 else ""
        for k in kept[holder]:
            dtype = np.asarray(best_params[k]).dtype
            assert dtype == kept[holder][k].dtype, (f"θ*[{k!r}] after episode {i} has dtype "
                                                    f"{dtype}: copy θ̃'s arrays as they are "
                                                    f"({kept[holder][k].dtype} here)")
            assert_close(best_params[k], kept[holder][k],
                         f"θ*[{k!r}] after episode {i} (episode {holder}'s θ̃, copied){win}")
            assert same_bits(best_params[k], kept[holder][k]), \
                f"θ*[{k!r}] after episode {i} is not θ̃'s bit for bit (a −0.0 became +0.0: copy, " \
                "do not add 0)"
    for K in cases:
        returns = rng.normal(-2, 3, K)
        f = cmaes_fitness(returns)
        assert isinstance(f, (float, np.floating)), \
            f"cmaes_fitness must return a float, got {type(f).__name__} {np.shape(f)}"
        assert_close(f, -(sum(returns) / K), f"fitness of {K} returns")
        better = returns + 1.0
        assert cmaes_fitness(better) < cmaes_fitness(returns), \
            "a higher return must be a smaller fitness"
        for scale in (1e-20, 1e300):                  # no rounding, no clipping of f
            scaled = returns * scale
            assert_allclose(cmaes_fitness(scaled), -(sum(scaled) / K), 1e-9, 0.0,
                            f"fitness of {K} returns × {scale:g} (f as it comes: no rounding, "
                            "no clipping)")
