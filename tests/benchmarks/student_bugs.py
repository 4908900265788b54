"""Plant plausible one-line bugs, one at a time, and see whether the test suite catches each.

Each bug is applied to a fresh copy of the repository (``git worktree``-free: a plain copy
of ``mini_drlcma/``, ``tests/`` and ``tutorials/`` in a temporary folder), then
``python -m pytest -x -q`` runs there; a bug is *caught* when the suite fails.

    python tests/benchmarks/student_bugs.py            # the 11 bugs of issue 15
    python tests/benchmarks/student_bugs.py --further  # a further set across all modules

The suite's files run quick unit tests first (``FAST_FIRST``), so a caught bug
stops the run early; ``FAST_FIRST`` must list every test file.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

LISTED = [  # (name, file, correct line(s), buggy line(s))
    ("replay never samples its newest transition", "replay.py",
     "idx = rng.integers(0, self.size, batch_size)",
     "idx = rng.integers(0, max(self.size - 1, 1), batch_size)"),
    ("DQN noise on the Q head", "dqn.py",
     "noisy = perturb(pi, self.adaptive_sigma.sigma, self.rng)",
     "noisy = perturb(self.params['q'].views, self.adaptive_sigma.sigma, self.rng)"),
    ("DQN θ* keeps the current head", "dqn.py",
     "history.keep_if_best(total, lambda: self.policy(noisy))",
     "history.keep_if_best(total, lambda: self.policy())"),
    ("DDPG target applies γ twice", "ddpg.py",
     "return rewards + (1 - terminated) * gamma * q_next",
     "return rewards + (1 - terminated) * gamma * gamma * q_next"),
    ("DDPG stores truncation as terminal", "ddpg.py",
     "self.buffer.add(obs, a, r, next_obs, terminated)  # bootstrap on terminated only",
     "self.buffer.add(obs, a, r, next_obs, terminated or truncated)"),
    ("soft update with τ and 1 − τ swapped", "ddpg.py",
     "target.vector *= 1 - tau\n    target.vector += tau * online.vector",
     "target.vector *= tau\n    target.vector += (1 - tau) * online.vector"),
    ("head_distance swaps the DQN and DDPG distances", "param_noise.py",
     "return dqn_distance(clean, noisy) if discrete else ddpg_distance(clean, noisy)",
     "return ddpg_distance(clean, noisy) if discrete else dqn_distance(clean, noisy)"),
    ("σ₀ calibrated to σ_a instead of ε₀", "finetune.py",
     "cfg.exploration, self.rng)",
     "cfg.ddpg.sigma_a, self.rng)"),
    ("CMA-ES negative weights set to 0", "cmaes.py",
     "alpha_neg * w_prime / -neg[neg < 0].sum())",
     "0.0 * w_prime)"),
    ("CMA-ES h_σ always 1", "cmaes.py",
     "        self.p_c = ((1 - s.c_c) * self.p_c",
     "        h_sigma = 1.0\n        self.p_c = ((1 - s.c_c) * self.p_c"),
    ("CMA-ES p_c without μ_eff", "cmaes.py",
     "h_sigma * math.sqrt(s.c_c * (2 - s.c_c) * s.mu_eff) * y_w",
     "h_sigma * math.sqrt(s.c_c * (2 - s.c_c)) * y_w"),
]

FURTHER = [
    ("tanh backward uses 1 − a", "mlp.py", "return da * (1 - a * a)", "return da * (1 - a)"),
    ("layer norm without ε", "mlp.py", "/ n + LN_EPS) ** -0.5", "/ n) ** -0.5"),
    ("layer norm backward drops the ẑ term", "mlp.py",
     "    dz -= z_hat * ((dz_hat * z_hat).sum(axis=1, keepdims=True) / n)\n", ""),
    ("bias gradient is a mean", "mlp.py", "grads[layer.b] = dz.sum(axis=0)",
     "grads[layer.b] = dz.mean(axis=0)"),
    ("Huber gradient not divided by the count", "losses.py",
     "return loss, np.clip(err, -delta, delta) / err.size",
     "return loss, np.clip(err, -delta, delta)"),
    ("Adam without bias correction of m", "optim.py",
     "step = self.lr * math.sqrt(1 - b2 ** self.t) / (1 - b1 ** self.t)",
     "step = self.lr * math.sqrt(1 - b2 ** self.t)"),
    ("clipping uses the global norm", "optim.py",
     "clipped[key] = g * (max_norm / norm) if norm > max_norm else g",
     "clipped[key] = g * (max_norm / norm) if norm > 10 * max_norm else g"),
    ("eq. 2 with the comparison reversed", "param_noise.py",
     "if distance <= self.delta:", "if distance >= self.delta:"),
    ("perturbation ignores σ", "param_noise.py",
     "return {k: v + sigma * rng.standard_normal(v.shape, dtype=v.dtype) for k, v in head.items()}",
     "return {k: v + rng.standard_normal(v.shape, dtype=v.dtype) for k, v in head.items()}"),
    ("DQN target uses max Q⁻ instead of Q⁻ at argmax π⁻", "dqn.py",
     "chosen = np.argmax(logits_next_target, axis=1)",
     "chosen = np.argmax(q_next_target, axis=1)"),
    ("DQN copies targets every step", "dqn.py",
     "if history.steps % cfg.target_every == 0:", "if True:"),
    ("DDPG actor gradient ascends −Q", "ddpg.py",
     "_, dx = critic.backward(critic_params, cache, np.full_like(q, -1.0 / len(q)),",
     "_, dx = critic.backward(critic_params, cache, np.full_like(q, 1.0 / len(q)),"),
    ("DDPG σ never adapts", "ddpg.py",
     "sigma.update(d)                                             # eq. 2 with δ = σ_a", "pass"),
    ("DDPG updates during warm-up", "ddpg.py",
     "if history.steps > cfg.warmup_steps and len(self.buffer) >= cfg.batch_size:",
     "if history.steps >= 0 and len(self.buffer) >= cfg.batch_size:"),
    ("CMA-ES mean moves with the worst half", "cmaes.py",
     "y_w = w[:mu] @ Y[:mu]", "y_w = w[:mu] @ Y[-mu:]"),
    ("CMA-ES sorts worst first", "cmaes.py",
     'order = np.argsort(f, kind="stable")', 'order = np.argsort(-f, kind="stable")'),
    ("CMA-ES σ update without d_σ", "cmaes.py",
     "s.c_sigma / s.d_sigma * (norm_ps / s.chi_n - 1)", "s.c_sigma * (norm_ps / s.chi_n - 1)"),
    ("CMA-ES rank-one term dropped", "cmaes.py",
     "coefs = np.append(s.c_mu * w_circ, s.c_1)", "coefs = np.append(s.c_mu * w_circ, 0.0)"),
    ("fitness is +return", "finetune.py", "return -float(np.mean(returns))",
     "return float(np.mean(returns))"),
    ("best candidate by argmin", "finetune.py",
     "res.best_policy = self.policy.with_head(X[int(np.argmax(means))])",
     "res.best_policy = self.policy.with_head(X[int(np.argmin(means))])"),
    ("evaluation discounts", "evaluate.py", "total += float(reward)",
     "total = 0.99 * total + float(reward)"),
    ("Magman force sign flipped in the step", "magman.py",
     "force -= u_i * ALPHA * d / (s * s * s)", "force += u_i * ALPHA * d / (s * s * s)"),
    ("split_head keeps one layer too many in the encoder", "policy.py",
     "cut = net.n_layers - head_layers  # layers 0..cut-1 form the encoder",
     "cut = net.n_layers - head_layers + 1"),
    ("action scaling ignores the lower bound", "policy.py",
     "return (high + low) / 2, (high - low) / 2",
     "return high / 2, (high - low) / 2"),
]


# the whole suite, its quick unit tests first so that a caught bug stops the run early
FAST_FIRST = [f"tests/{name}.py" for name in (
    "test_mlp", "test_optim_replay", "test_cmaes", "test_student_bugs", "test_released_code",
    "test_agents", "test_magman", "test_finetune", "test_tutorials", "test_cli")]


def plant(bug, workdir) -> None:
    name, module, good, bad = bug
    path = os.path.join(workdir, "mini_drlcma", module)
    with open(path) as f:
        text = f.read()
    if good not in text:
        raise SystemExit(f"{name}: the correct line is not in {module} any more; update the list")
    with open(path, "w") as f:
        f.write(text.replace(good, bad, 1))


def run(bugs) -> None:
    caught = 0
    for bug in bugs:
        with tempfile.TemporaryDirectory() as tmp:
            for part in ("mini_drlcma", "tests", "tutorials"):
                shutil.copytree(os.path.join(ROOT, part), os.path.join(tmp, part),
                                ignore=shutil.ignore_patterns("__pycache__"))
            shutil.copy(os.path.join(ROOT, "pyproject.toml"), tmp)
            plant(bug, tmp)
            start = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p",
                                   "no:cacheprovider", *FAST_FIRST], cwd=tmp, capture_output=True,
                                  text=True, env=dict(os.environ, PYTHONPATH=tmp, MPLBACKEND="Agg"))
            failed = done.returncode != 0
            caught += failed
            print(f"{'caught ' if failed else 'MISSED '} {time.perf_counter() - start:5.0f} s  "
                  f"{bug[1]:<15} {bug[0]}", flush=True)
    print(f"{caught} of {len(bugs)} caught")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--further", action="store_true")
    parser.add_argument("--match", default="", help="only the bugs whose name contains this")
    args = parser.parse_args()
    run([b for b in (FURTHER if args.further else LISTED) if args.match in b[0]])
