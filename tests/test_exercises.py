"""The classroom exercises: each FAILs as shipped, PASSes with the lecturer's solution
(tests/exercise_solutions/, written out in plain NumPy) and with every right answer of
another style in its catalogue, and FAILs on every wrong answer in it; the checks
(tutorials/exercises/checks/) sit outside the files the students fill in;
checking.run_check turns any exception into one FAIL line. The grader:
tests/test_grader.py."""

import ast
import importlib
import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from exercise_solutions import hidden

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
EXERCISES = ROOT / "tutorials" / "exercises"
NAMES = sorted(p.stem for p in EXERCISES.glob("ex*.py"))


def load(name):
    """A module from tutorials/exercises: an exercise, ``checking``, or ``checks.<name>``."""
    sys.path.insert(0, str(EXERCISES))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(EXERCISES))


def solution(name):
    return importlib.import_module(f"exercise_solutions.{name}")


def check(name, *functions):
    """The exercise's shipped check run on ``functions``, as ``python exNN_*.py`` runs it."""
    shipped = load(f"checks.{name}")
    return load("checking").run_check(shipped.NAME, lambda: shipped.compare(*functions))


def stubs(name):
    """The functions of the exercise's file as shipped (the blanks)."""
    return [getattr(load(name), function) for function in load(f"checks.{name}").FUNCTIONS]


WRONG = [(name, what) for name in NAMES for what in solution(name).WRONG]
RIGHT = [(name, what) for name in NAMES for what in getattr(solution(name), "RIGHT", {})]
TWICE_CATALOGUED = NAMES          # a blind round's answers are in every catalogue


def test_every_exercise_has_a_solution_and_at_least_three_wrong_answers():
    assert len(NAMES) >= 17
    solved = {p.stem for p in (TESTS / "exercise_solutions").glob("ex*.py")}
    assert solved == set(NAMES)
    for name in NAMES:
        assert len(solution(name).WRONG) >= 3, name


@pytest.mark.parametrize("name", TWICE_CATALOGUED)
def test_a_catalogue_holds_seven_wrong_answers_and_two_right_ones_of_other_styles(name):
    assert len(solution(name).WRONG) >= 7 and len(solution(name).RIGHT) >= 2


def test_the_solutions_do_not_import_the_package():
    for path in (TESTS / "exercise_solutions").glob("*.py"):
        text = path.read_text()
        assert "from mini_drlcma" not in text and "import mini_drlcma" not in text, path.name


def test_the_exercises_do_not_import_the_package():
    for name in NAMES:
        text = (EXERCISES / f"{name}.py").read_text()
        assert "from mini_drlcma" not in text and "import mini_drlcma" not in text, name
        assert "# ---- your code here" in text and "raise NotImplementedError" in text, name


GIVEN = {"ex02_layer_norm_backward": {"EPS"},                     # what the task hands out
         "ex15_frozen_encoder_policy": {"encode", "head_logits"}}


def test_the_files_the_students_fill_in_hold_no_reference_and_no_check():
    for name in NAMES:
        tree = ast.parse((EXERCISES / f"{name}.py").read_text())
        defined = {node.name for node in tree.body if isinstance(node, ast.FunctionDef)} | \
            {target.id for node in tree.body if isinstance(node, ast.Assign)
             for target in node.targets}
        assert defined == set(load(f"checks.{name}").FUNCTIONS) | GIVEN.get(name, set()), name
        assert hasattr(load(f"checks.{name}"), "compare"), name


@pytest.mark.parametrize("name", NAMES)
def test_exercise_fails_as_shipped_and_passes_when_solved(name, capsys):
    assert check(name, *stubs(name)) is False
    assert capsys.readouterr().out.startswith("FAIL")
    assert check(name, *solution(name).SOLUTION) is True
    assert capsys.readouterr().out.startswith("PASS")


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # naive softmaxes overflow on purpose
@pytest.mark.parametrize("name, what", WRONG, ids=[f"{n[:4]}: {w}" for n, w in WRONG])
def test_a_wrong_answer_fails(name, what, capsys):
    assert check(name, *solution(name).WRONG[what]) is False
    out = capsys.readouterr().out
    assert out.startswith("FAIL") and "Traceback" not in out


@pytest.mark.parametrize("name, what", RIGHT, ids=[f"{n[:4]}: {w}" for n, w in RIGHT])
def test_a_right_answer_of_another_style_passes_and_passes_the_hidden_cases(name, what, capsys):
    assert check(name, *solution(name).RIGHT[what]) is True
    assert capsys.readouterr().out.startswith("PASS")
    hidden(name).compare(*solution(name).RIGHT[what])


# what the FAIL line says of a mistake the check can tell (issue 46, item 3)
SAYS = {
    ("ex03_td_target", "y squeezed (B = 1: 0-d)"):
        "y has shape (), the reference (1,)",
    ("ex14_cmaes_covariance", "μ taken as λ // 2, not s.mu"):
        "μ = s.mu = 3, not λ // 2 = 4)",
    ("ex14_cmaes_covariance", "p_c and C squeezed (n = 1: 0-d)"):
        "p_c (n = 1, g = 10, ‖p_σ‖ = 0.7 E‖N(0, I)‖) has shape (), the reference (1,)",
    ("ex06_cmaes_mean_and_path", "σ taken as 0.7 whatever the sigma given"):
        "σ = 0.3; its added term is 2.333 × c_m σ ⟨y⟩_w",
    ("ex18_the_switch", "C₀ one identity per n, kept between switches"):
        "build C0 at every switch",
    ("ex18_the_switch", "the restored head's keys sorted"):
        "the restored head's keys are ['W0', 'b0']: keep θ*'s order ['b0', 'W0']",
    ("ex17_paired_bootstrap_ci", "the bounds rounded to 10 decimals"):
        "the interval (9 seeds, returns × 1e-300: the bounds as they come, no rounding)",
    ("ex16_distilled_head_gradient", "the loss an array of shape (1,)"):
        "the loss has shape (1,): return it as a number",
    ("ex16_distilled_head_gradient", "the log-probabilities floored at −1e5"):
        "loss (the student's logits 1e300 apart within a row: log-probabilities down to "
        "−3e300, no floor)",
    ("ex16_distilled_head_gradient", "∂L/∂z below 1e-9 flushed to 0"):
        "of actions 1–3 (probabilities of about e^−600: ∂L/∂z of about 1e-261, every value as it "
        "comes, no small values flushed to 0)",
    ("ex15_frozen_encoder_policy", "act: the first logit within 1e-18 of the row's max (a "
                                    "tolerance on ties)"):
        "actions (W0 = 0, b0 = [5e-324, 1e-323, −1, ...]): 40 of 40 wrong; equal means "
        "equal: no tolerance on the maxima",
    ("ex15_frozen_encoder_policy", "act: the logits squeezed (a head of one action loses its "
                                    "axis)"):
        "act on a head of one action",
    ("ex14_cmaes_covariance", "h_σ's correction written (1 − c_σ) ** 2 ** g, that is (1 − "
                               "c_σ)^(2^g)"):
        "g = 5, ‖p_σ‖ / sqrt(1 − (1 − c_σ)^(2g)) a factor 1 + 0.001 above the threshold: the "
        "correction at every g, its exponent 2g",
    ("ex14_cmaes_covariance", "h_σ's correction dropped after generation 20"):
        "g = 30, ‖p_σ‖ / sqrt(1 − (1 − c_σ)^(2g)) a factor 1 + 1e-11 above the threshold: the "
        "correction at every g, its exponent 2g",
    ("ex13_cmaes_sampling", "Y and X written into buffers kept between calls"):
        "Y of the first generation changed when the next ones were sampled",
    ("ex13_cmaes_sampling", "Z squeezed (λ = 1 or n = 1 loses an axis)"):
        "Y and X must be (λ, n) = (1, 3), got (3,) and (3,)",
    ("ex12_keep_theta_star", "G as mean(r) · T (Σ_t r_t only up to rounding)"):
        "θ*['W0'] after episode 10 (episode 10's θ̃, copied) (its return beats the best by "
        "1.8e-15",
    ("ex12_keep_theta_star", "the fitness rounded to 12 decimals"):
        "returns × 1e-20 (f as it comes: no rounding, no clipping)",
    ("ex11_calibrate_sigma0", "d ≤ δ + 1e-17 (a tolerance below the check's 1e-13 × d at σ = "
                               "0.01)"):
        "sigma (one step from σ = 1e-150, δ 1e-13 × d below its d",
    ("ex11_calibrate_sigma0", "the loop also stops once σ exceeds 1e12 (\"diverged\")"):
        "steps (δ = 5.0, σ start 0.01, α = 2.0, cap 100, window 10, min_moves 4): 47, expected "
        "100",
    ("ex10_action_distances", "DDPG: the actions clipped to [−1, 1] first"):
        "actions × 3: the actions as given (no clipping, no small distances flushed to 0)",
    ("ex10_action_distances", "DDPG: a distance below 1e-12 returned as 0"):
        "actions × 1e-150: the actions as given",
    ("ex10_action_distances", "DQN: the greedy action the first within 1e-18 of the row's max (a "
                               "tolerance on ties)"):
        "actions 0 and 1 one float spacing apart at 1e-322, their order flipped in some rows: "
        "equal means equal, no tolerance",
    ("ex10_action_distances", "DQN: float32 above 150 actions"):
        "DQN distance (B = 10, 300 actions, actions 0 and 1 1e-9 apart",
    ("ex09_flatten_head", "unflatten's pieces made read-only"):
        "unflatten: 'W0' is read-only: a head's arrays are ordinary, writable arrays",
    ("ex09_flatten_head", "unflatten's pieces views of one buffer kept between calls"):
        "a later call changed what this one returned (a buffer kept between calls)",
    ("ex09_flatten_head", "flatten's vector one buffer kept between calls"):
        "a later call changed what this one returned (a buffer kept between calls)",
    ("ex08_adaptive_sigma", "σ kept within [1e-303, 1e303] (an overflow guard)"):
        "sigma (σ = 1e-307, d = 0.3, δ = 0.1: eq. 2 has no floor and no cap)",
    ("ex08_adaptive_sigma", "d ≤ δ + 1e-18 (an absolute tolerance on the tie)"):
        "sigma (δ = 1e-300, d one float above δ: d ≤ δ exactly, no tolerance)",
    ("ex07_csa_step_size", "the exponent clamped to [−5, 1] (a lower cap as well)"):
        "the exponent -300, under the cap of 1 and below −1: there is no lower cap",
    ("ex06_cmaes_mean_and_path", "the first μ weights renormalised when their sum is within 0.1 "
                                  "of 1"):
        "the first μ weights summing to 0.95: use them as they are, do not renormalise",
    ("ex05_actor_gradient", "∂Q/∂a by finite differences of critic.forward (critic.backward's "
                             "result unused)"):
        "∂Q/∂a comes from critic.backward (one forward pass for it), not from finite differences "
        "of the critic",
    ("ex05_actor_gradient", "each gradient's norm clipped at 100"):
        "W0 (Q × 1e+300: no clipping, no small values flushed to 0)",
    ("ex04_soft_update", "no update for τ < 1e-7"):
        "did not change (τ = 1e-300: a small step is a step too)",
    ("ex03_td_target", "argmax π⁻ the first logit within 1e-18 of the row's max (a tolerance on "
                        "ties)"):
        "y (only at the rows whose two leading logits are one float spacing apart at 5e-324: "
        "compare the logits as they are, no tolerance)",
    ("ex03_td_target", "y clipped to ±1e6"):
        "y (at some of the rows whose r and Q⁻ are near 1e308 or 1e-310: no clipping, no small "
        "values flushed to 0)",
    ("ex02_layer_norm_backward", "dz of a constant row (ẑ = 0) set to 0"):
        "dz (constant rows: var = 0, ẑ = 0, and dz = inv_std (g − mean g), not 0)",
    ("ex02_layer_norm_backward", "|dz| below 1e-8 flushed to 0"):
        "dz for dh × 1e-30 (linear in dh: no clipping, no small values flushed to 0)",
    ("ex01_dense_backward", "float32 from a batch of 64 rows on, cast back"):
        "dW (a batch of 300, x near 1e8) is off the exact sums",
    ("ex01_dense_backward", "gradients below 1e-20 flushed to 0"):
        "dW (dz of about 1e-306) is off the exact sums by 0.83 × the sum of the terms' sizes, more "
        "than float64's rounding (1e-12): keep every value: no clipping, no small values flushed "
        "to 0",
    ("ex01_dense_backward", "gradients clipped at ±1e12"):
        "dW (dz of about 1e306) is off the exact sums",
    ("ex01_dense_backward", "db kept as (1, n_out)"): "db has shape (1, 4), the reference (4,)",
    ("ex01_dense_backward", "db squeezed (0-d for n_out = 1)"): "db has shape (), the reference (1,)",
    ("ex01_dense_backward", "dW squeezed ((n_in,) for n_out = 1)"):
        "dW has shape (4,), the reference (4, 1)",
    ("ex02_layer_norm_backward", "dgain and dshift squeezed (0-d for a layer of width 1)"):
        "dgain has shape (), the reference (1,)",
    ("ex01_dense_backward", "computed in float32"): "dW has dtype float32: the inputs are float64",
    ("ex01_dense_backward", "computed in float32, the gradients cast back to float64"):
        "dW (normal values) is off the exact sums by",
    ("ex01_dense_backward", "dx in float32 (dz and W cast), cast back to float64"):
        "dx (normal values) is off the exact sums by",
    ("ex01_dense_backward", "db summed in a float32 accumulator, cast back to float64"):
        "db (normal values) is off the exact sums by",
    ("ex01_dense_backward", "dW as x's mean ⊗ Σ dz plus the centred part in float32"):
        "dW (normal values) is off the exact sums by",
    ("ex01_dense_backward", "dW and db divided by the batch size"):
        "dW (0.2 × the reference: a mean over the batch",
    ("ex02_layer_norm_backward", "1/sqrt(var) for 1/sqrt(var + ε) in dz"):
        "dz, against the closed form (to 1e-6 of its largest value, which float32 meets: inv_std "
        "as given, no ε of your own)",
    ("ex02_layer_norm_backward", "dh scaled by the gain in place"): "changes dh in place",
    ("ex03_td_target", "γ hard-coded at 0.97"): "y (with γ = 0.97, not the gamma given, 0.9",
    ("ex03_td_target", "argmax π⁻ of the logits / 1.5 (a temperature)"):
        "one float spacing apart (at 0.2–3), beside logits of −13",
    ("ex03_td_target", "argmax π⁻ of the logits divided by each row's L2 norm"):
        "y (only at row 1, whose logits are about 1e300: compare the logits as they are",
    ("ex03_td_target", "argmax π⁻ of the logits less their row's mean"):
        "one float spacing apart (at 0.2–3), beside logits of −13",
    ("ex03_td_target", "argmax π⁻ of the logits divided by the row's largest |logit|"):
        "one float spacing apart (at 0.2–3), beside logits of −13",
    ("ex03_td_target", "max Q⁻ instead of Q⁻ at argmax π⁻"):
        "y (only at the samples whose argmax π⁻ is not argmax Q⁻",
    ("ex03_td_target", "bootstraps from terminal states"): "y (only at the terminal samples",
    ("ex03_td_target", "the terminal rows of the caller's q_next_target zeroed in place"):
        "changes q_next_target in place",
    ("ex03_td_target", "y accumulated into the caller's rewards"): "changes rewards in place",
    ("ex03_td_target", "Q⁻ picked by the mask logits == the row's max (a tied row gives every "
                       "tied action)"): "rows of logits_next_target tie here",
    ("ex03_td_target", "argmax π⁻ as the first of np.argsort(−logits) (its default sort is not "
                       "stable)"):
        "y (at some of the rows of tied logits: argmax π⁻ is the first of the maxima, as "
        "np.argmax takes it (a sort that is not stable need not put it first)",
    ("ex03_td_target", "argmax π⁻ of the logits cast to float32 (near-ties go to the first)"):
        "y (only at the rows whose two leading logits are 1e-9 apart",
    ("ex03_td_target", "argmax π⁻ of the softmax exp(l)/Σ exp(l), not shifted by the row's max "
                       "(nan beyond ~709)"):
        "y (only at the rows whose logits lie near 800–900: exp overflows there",
    ("ex03_td_target", "argmax π⁻ of the softmax shifted by the row's max (logits 1e-17 apart "
                       "near 0 tie)"):
        "y (only at the rows whose two leading logits are 1e-17 apart near 0: exp of them ties",
    ("ex04_soft_update", "written through ravel(), a copy of a non-contiguous array"):
        "target ['W0', 'W1'] did not change, the other arrays did: these are not contiguous",
    ("ex04_soft_update", "target's sorted keys zipped with online's values"):
        "pair target[k] with online[k] by key, not by position",
    ("ex04_soft_update", "online scaled by τ in place"): "changes online in place",
    ("ex04_soft_update", "written through target[k][:] (a 0-d array has no axis to slice)"):
        "target ['out_gain'] is 0-d (a scalar parameter), which [:] cannot index",
    ("ex05_actor_gradient", "no backprop: central finite differences of the loss"):
        "the gradients were not backpropagated (critic.backward called 0 times",
    ("ex05_actor_gradient", "sum over the batch instead of the mean (1/B forgotten)"):
        "W0 (10 × the reference: the batch's sum, not its mean)",
    ("ex05_actor_gradient", "the gradient's sign flipped (the loss right)"):
        "W0 (-1 × the reference: the sign",
    ("ex05_actor_gradient", "the loss as a (1,) array (the mean over axis 0 of Q's (B, 1))"):
        "the loss has shape (1,): return it as a number",
    ("ex06_cmaes_mean_and_path", "p_σ updated in place"): "changes p_sigma in place",
    ("ex06_cmaes_mean_and_path", "c_σ recomputed as [H16]'s default (μ_eff + 2)/(n + μ_eff + 5), "
                                 "not s.c_sigma"):
        "p_sigma (n = 4, c_m = 1.2, σ = 0.3, c_σ = s.c_sigma = 0.3, not [H16]'s default "
        "(μ_eff + 2)/(n + μ_eff + 5) = 0.3966;",
    ("ex06_cmaes_mean_and_path", "μ taken as λ // 2, not s.mu"):
        "mean (n = 3, c_m = 0.8, σ = 0.7, μ = s.mu = 3, not λ // 2 = 4;",
    ("ex06_cmaes_mean_and_path", "the path not decayed by 1 − c_σ"):
        "p_σ is not decayed by 1 − c_σ",
    ("ex06_cmaes_mean_and_path", "the first μ weights renormalised to sum to 1"):
        "the first μ weights summing to 0.8: use them as they are, do not renormalise; its added "
        "term is 1.25 × c_m σ ⟨y⟩_w",
    ("ex06_cmaes_mean_and_path", "sqrt(μ_eff) forgotten"):
        "its added term is 0.5933 × sqrt(c_σ (2 − c_σ) μ_eff) C^-1/2 ⟨y⟩_w",
    ("ex07_csa_step_size", "the exponent capped at e, not 1"): "the exponent 3.385 is capped at 1",
    ("ex07_csa_step_size", "the exponent clipped to [−1, 1] (a lower cap the rule has not)"):
        "c_σ = 0.9 > d_σ = 0.5, ‖p_σ‖ = 0.2 E‖N(0, I)‖, the exponent -1.44, under the cap of 1 "
        "and below −1: there is no lower cap",
    ("ex07_csa_step_size", "E‖N(0, I)‖ recomputed by [H16]'s approximation, s.chi_n not read"):
        "is σ with [H16]'s approximation 1.25427 of E‖N(0, I)‖, not s.chi_n = 1.25331",
    ("ex07_csa_step_size", "E‖N(0, I)‖ recomputed exactly (from Γ), s.chi_n not read"):
        "is σ with the exact value 1.25331 of E‖N(0, I)‖, not s.chi_n = 1.22474 (sqrt(n − ½), "
        "another approximation here)",
    ("ex08_adaptive_sigma", "< instead of ≤ (d = δ shrinks σ)"): "(d = δ = 0.4943, the tie",
    ("ex08_adaptive_sigma", "a tolerance on the tie (d ≤ δ (1 + 1e-6))"): "(d just above δ",
    ("ex08_adaptive_sigma", "d = 0 counted as no measurement (σ shrinks)"): "(d = 0 ≤ δ: σ grows)",
    ("ex04_soft_update", "no update for τ ≤ 1e-4"): "did not change",
    ("ex04_soft_update", "returns the target after updating it"):
        "soft_update returns a dict: update target in place and return nothing (None)",
    ("ex14_cmaes_covariance", "h_σ returned as a NumPy bool"):
        "h_sigma is a bool: return the number 0 or 1",
    ("ex15_frozen_encoder_policy", "the new head's dict in sorted key order (each array cut right)"):
        "the new head's keys are ['W0', 'b0']: keep policy['head']'s order ['b0', 'W0']",
    ("ex08_adaptive_sigma", "σ floored at 1e-3"): "eq. 2 has no floor and no cap",
    ("ex08_adaptive_sigma", "σ capped at 5"): "eq. 2 has no floor and no cap",
    ("ex08_adaptive_sigma", "σ clipped to [1e-12, 1e5]"): "eq. 2 has no floor and no cap",
    ("ex08_adaptive_sigma", "α's default changed to 1.1"): "(α not given: its default, 1.01)",
    ("ex09_flatten_head", "unflatten writes vec into like and returns it"): "changes like in place",
    ("ex09_flatten_head", "unflatten clears vec after copying it"): "changes vec in place",
    ("ex09_flatten_head", "keys sorted instead of in dict order"):
        "flat vector (the keys sorted, not in the dict's order)",
    ("ex09_flatten_head", "the flat vector in float32"): "flat vector (float32",
    ("ex09_flatten_head", "each array in memory order (ravel(order='K'))"):
        "flat vector (each array in memory order (ravel(order='K')): ['W1'] held column by column",
    ("ex09_flatten_head", "a head of one array flattened to its ravel(), a view"):
        "flatten: the vector is a view of params['W0'] (the head's only array)",
    ("ex09_flatten_head", "unflatten casts each piece to like's dtype (float32 like: vec's digits "
                          "lost)"):
        "unflatten: 'W0' is float32 on a float32 like and a float64 vec: keep vec's dtype",
    ("ex09_flatten_head", "unflatten sizes each piece by np.prod(v.shape) (the float 1.0 for a "
                          "0-d array)"):
        "like ['out_gain'] is 0-d (a scalar parameter), whose size np.prod(()) is the float 1.0",
    ("ex09_flatten_head", "unflatten casts each piece to float64 (a float32 vec's dtype lost)"):
        "unflatten: 'W0' is float64 on a float64 like and a float32 vec: keep vec's dtype",
    ("ex09_flatten_head", "unflatten copies by adding 0.0 (a 0-d piece comes back a NumPy scalar)"):
        "is not vec's piece bit for bit (a −0.0 became +0.0: copy, do not add 0)",
    ("ex10_action_distances", "DQN: the argmax of the logits divided by each row's largest |logit|"):
        "actions 0 and 1 one float spacing apart (at 0.2–3), the rest −13",
    ("ex10_action_distances", "DQN: the greedy action the first of np.argsort(−q) (its default "
                              "sort is not stable)"):
        "each row's later equal maxima lowered by 1 or not in the copy of half the rows: the "
        "first of equal maxima is the greedy action (a sort that is not stable",
    ("ex10_action_distances", "DQN: the argmax of the logits / 1.5 (a temperature)"):
        "actions 0 and 1 one float spacing apart (at 0.2–3), the rest −13",
    ("ex10_action_distances", "DDPG: the mean square expanded as mean(a²) + mean(ã²) − "
                              "2 mean(a ã) (cancellation)"):
        "DDPG distance (B = 32, N = 2, ã − a ~ 1e-06: square the differences",
    ("ex10_action_distances", "DQN: the argmax of float32 copies of the logits (near-ties go to "
                              "the first)"):
        "actions 0 and 1 1e-9 apart, their order flipped in some rows: float64 tells them apart",
    ("ex10_action_distances", "DQN: the argmax of the softmax exp(q)/Σ exp(q), not shifted by "
                              "the row's max (nan beyond ~709)"):
        "DQN distance (B = 14, 3 actions, actions 0 and 1 near 0, their order flipped",
    ("ex10_action_distances", "DQN: row loop, argmax of the softmax shifted by the row's max "
                              "(logits 1e-17 apart near 0 tie)"):
        "near 0, their order flipped in some rows: logits 1e-17 apart near 0: exp of them ties",
    ("ex11_calibrate_sigma0", "steps counted by the for loop's variable (unbound at a cap of 0)"):
        "a cap of 0: no step, σ as it started): return (σ start, 0)",
    ("ex13_cmaes_sampling", "Z drawn for an even λ (λ + λ % 2 rows), the first λ kept"):
        "the next generation from the same rng: draw exactly rng.standard_normal((λ, n))",
    ("ex14_cmaes_covariance", "h_σ threshold with E‖N(0, I)‖ recomputed by [H16]'s "
                              "approximation, s.chi_n not read"):
        "h_sigma (n = 2, g = 100, ‖p_σ‖ = 2.0675 E‖N(0, I)‖): 1, expected 0: s.chi_n = 1.25331 "
        "(the exact E‖N(0, I)‖ here), not [H16]'s approximation 1.25427",
    ("ex14_cmaes_covariance", "h_σ threshold with E‖N(0, I)‖ recomputed exactly (from Γ), "
                              "s.chi_n not read"):
        "h_sigma (n = 2, g = 100, ‖p_σ‖ = 2.07 E‖N(0, I)‖): 1, expected 0: s.chi_n = 1.22474 "
        "(sqrt(n − ½), another approximation here), not the exact E‖N(0, I)‖ 1.25331",
    ("ex14_cmaes_covariance", "the caller's C and p_c updated in place (and returned)"):
        "changes C in place",
    ("ex15_frozen_encoder_policy", "act: np.squeeze of the actions (0-d for B = 1)"):
        "act on one observation (B = 1) must return (1,), got () (a 0-d array: keep the batch "
        "axis, do not squeeze it)",
    ("ex15_frozen_encoder_policy", "act: the head cast to the encoder's float32 (near-ties flip)"):
        "actions (actions 0 and 1 are 1e-9 apart, 1 the higher): 40 of 40 wrong",
    ("ex15_frozen_encoder_policy", "act: W0 cast to float32 for the matmul, b0 added in float64 "
                                   "(near-ties by the weights flip)"):
        "actions (W0[:, 1] = W0[:, 0] (1 + 1e-8), equal biases): 14 of 40 wrong",
    ("ex15_frozen_encoder_policy", "act: the first of np.argsort(−logits) (its default sort is "
                                   "not stable)"):
        "actions (logits of small integers over 200 actions, a few equal at each row's maximum)"
        ": 5 of 40 wrong; the first of equal maxima, as np.argmax takes it (a sort that is not "
        "stable",
    ("ex15_frozen_encoder_policy", "act's actions as int8 (compact: wraps past 127 actions)"):
        "an array of dtype int8 (a smaller integer type wraps past its range)",
    ("ex15_frozen_encoder_policy", "act: argmax of the softmax shifted by the row's max (logits "
                                   "1e-17 apart near 0 tie)"):
        "logits 1e-17 apart near 0: exp of them ties; compare the logits themselves",
    ("ex16_distilled_head_gradient", "the student's logits shifted by the batch-wide maximum (its "
                                     "rows far below it: 0/0)"):
        "the student's logits of row b shifted by 400·b: subtract each row's own maximum",
    ("ex16_distilled_head_gradient", "row loop in the log domain, the student's logits shifted "
                                     "by the batch-wide max (its rows far below it: 0/0)"):
        "the student's logits of row b shifted by 400·b: subtract each row's own maximum",
    ("ex16_distilled_head_gradient", "the caller's q_teacher shifted by its rows' maxima in "
                                     "place"):
        "changes q_teacher in place",
    ("ex16_distilled_head_gradient", "np.log of the teacher's softmax (its Q/τ over 745 apart: "
                                     "0 · −inf)"):
        "Q/τ over 745 apart within a row): np.log of a softmax is log 0 = −inf",
    ("ex16_distilled_head_gradient", "np.log of the student's softmax (its logits over 745 apart: "
                                     "log 0)"):
        "the student's logits over 745 apart within a row): np.log of a softmax is log 0 = −inf",
    ("ex17_paired_bootstrap_ci", "the percentile at position q/100 · n_boot (no − 1)"):
        "the bounds are those of the percentile at position q/100 · n_boot (no − 1) or "
        "np.percentile's method 'higher' (step 5",
    ("ex17_paired_bootstrap_ci", "the ranks round(q/100 · (n_boot − 1)), not interpolated"):
        "the bounds are those of the ranks round(q/100 · (n_boot − 1)) (the nearest, not "
        "interpolated) or the ranks int(0.025 n_boot) and int(0.975 n_boot) − 1 or "
        "np.percentile's method 'nearest' (step 5",
    ("ex11_calibrate_sigma0", "d ≤ δ + 1e-12 (a tolerance)"):
        "sigma (one step from σ = 0.01, δ 1e-13 × d below its d = ",
    ("ex11_calibrate_sigma0", "window's default changed to 20"):
        "max_steps, window, min_moves not given: the defaults 0.01, 1.01, 3000, 10, 4)",
    ("ex11_calibrate_sigma0", "d from the actions cast to float32"):
        "its d = 0.0108: d ≤ δ with no tolerance, d in float64",
    ("ex12_keep_theta_star", "θ̃ copied with astype(float) (a float32 array made float64)"):
        "θ*['b1'] after episode 0 has dtype float64: copy θ̃'s arrays as they are (float32 here)",
    ("ex12_keep_theta_star", "strictly greater by more than a tolerance of 1e-13"):
        "after episode 8 (episode 8's θ̃, copied) (its return beats the best by 1.8e-15: strictly "
        "greater replaces, with no tolerance)",
    ("ex17_paired_bootstrap_ci", "mean(A) − mean(B) of each resample, not the mean of the "
                                 "differences (they cancel near 1e15)"):
        "returns near 1e+15: average the differences by seed, the means of A and of B cancel",
    ("ex17_paired_bootstrap_ci", "n_boot's default changed to 1000"):
        "the interval (8 seeds, n_boot not given: its default, 2000)",
    ("ex18_the_switch", "μ₀ from the episode's own arrays in memory order (ravel(order='K'))"):
        "row by row; θ*'s W0 is held column by column: read it row by row, not in memory order",
    ("ex18_the_switch", "a later return replaces the best only if higher by more than 1e-14"):
        "(episode 2's return beats the earlier best by 2.2e-16 only: strictly greater replaces, "
        "with no tolerance)",
    ("ex18_the_switch", "μ₀ the restored head's one array reshaped (a view of it)"):
        "mean0 shares memory with the restored head['W0'] (a head of one array: its reshape is a "
        "view of it)",
    ("ex18_the_switch", "θ* restored as v + 0.0 (a −0.0 becomes +0.0)"):
        "is not θ*'s bit for bit (a −0.0 became +0.0: copy, do not add 0)",
    ("ex18_the_switch", "the running best started at a sentinel −1e308, not −inf"):
        "(every return below −1e6, the highest -1.79769e+308: start the running best at −inf",
    ("ex18_the_switch", "the caller's episodes sorted by return in place, θ* the first"):
        "changes episodes in place",
    ("ex18_the_switch", "the running best started at a sentinel −1e6, not −inf"):
        "(every return below −1e6, the highest -2.54673e+307: start the running best at −inf",
    ("ex18_the_switch", "the running best started at a sentinel −1e300, not −inf"):
        "(every return below −1e6, the highest -2.54673e+307: start the running best at −inf",
    ("ex18_the_switch", "the running best started at the lowest float −sys.float_info.max, "
                        "not −inf"):
        "(every return below −1e6, the highest -1.79769e+308: start the running best at −inf",
}


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # naive softmaxes overflow on purpose
@pytest.mark.parametrize("name, what", SAYS, ids=[f"{n[:4]}: {w}" for n, w in SAYS])
def test_the_fail_line_names_the_mistake(name, what, capsys):
    assert check(name, *solution(name).WRONG[what]) is False
    assert SAYS[name, what] in capsys.readouterr().out


# --- run_check: any exception is one FAIL line ------------------------------------

@pytest.mark.parametrize("error", [KeyError("W0"), AttributeError("'dict' has no attribute 'T'"),
                                   ZeroDivisionError("division by zero"), RuntimeError(),
                                   np.linalg.LinAlgError("Singular matrix")])
def test_run_check_turns_any_exception_into_one_fail_line(error, capsys):
    checking = load("checking")

    def student():
        raise error
    assert checking.run_check("demo", student) is False
    out = capsys.readouterr().out
    assert out.count("\n") == 1 and out.startswith(f"FAIL demo: {type(error).__name__}")
    assert "test_exercises.py line" in out          # where it was raised


def test_an_exercise_reports_a_students_exception_as_fail(capsys):
    assert check("ex10_action_distances", lambda a, b: {}["rms"], lambda q, p: 1 / 0) is False
    assert capsys.readouterr().out.startswith("FAIL action-space distances: KeyError: 'rms'")


def test_a_fail_message_is_cut_at_a_line_end_not_inside_a_number():
    checking = load("checking")
    lines = [f"row {i}: 0.{'7' * 40}" for i in range(20)]       # 20 lines of 48 characters
    short = checking.shorten("\n".join(lines))
    kept = short.split("\n")
    assert len(short) <= 300 + len("\n  [...]") and kept[-1] == "  [...]"
    assert kept[:-1] == lines[:len(kept) - 1]                     # whole lines only
    assert checking.shorten("one line") == "one line"


def test_an_unsolved_exercise_exits_1_and_a_solved_one_0():
    done = subprocess.run([sys.executable, "ex08_adaptive_sigma.py"], cwd=EXERCISES,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and done.stdout.startswith("FAIL eq. 2 sigma rule")
    solved = (EXERCISES / "ex08_adaptive_sigma.py").read_text().replace(
        "    raise NotImplementedError",
        "    return sigma * alpha if distance <= delta else sigma / alpha")
    done = subprocess.run([sys.executable, "-c", solved], cwd=EXERCISES, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0 and done.stdout == "PASS eq. 2 sigma rule\n", done.stderr


# --- checks that reach every term ---------------------------------------------------

# the batches (batch, n_actions) whose rows show a mistake that not every batch shows
REACHED_BY = {
    "argmax π⁻ of the logits cast to float32 (near-ties go to the first)": lambda b, k: b >= 4,
    "argmax π⁻ of the softmax exp(l)/Σ exp(l), not shifted by the row's max (nan beyond ~709)":
        lambda b, k: b >= 5,                                         # row 4: logits near 800
    "argmax π⁻ of the softmax shifted by the row's max (logits 1e-17 apart near 0 tie)":
        lambda b, k: b >= 7,                                         # row 6: 1e-17 apart
    "argmax π⁻ of the logits less their row's mean": lambda b, k: b >= 8,     # row 7
    "argmax π⁻ of the logits divided by the row's largest |logit|": lambda b, k: b >= 8,
    "argmax π⁻ of the logits / 1.5 (a temperature)": lambda b, k: b >= 30 and k < 100,
    "argmax π⁻ of the logits divided by each row's L2 norm": lambda b, k: b >= 30 and k < 100,
    "Q⁻ at argmax π⁻ by np.choose (64 actions at most)": lambda b, k: False,
    "argmax π⁻ as the first of np.argsort(−logits) (its default sort is not stable)":
        lambda b, k: b >= 9 and k >= 100,                            # rows 8 on: integers
    "argmax π⁻ the first logit within 1e-18 of the row's max (a tolerance on ties)":
        lambda b, k: b >= 6 and k >= 100,                            # row 5: at 5e-324
    "equal maxima within 1e-320 (a tolerance on ties)": lambda b, k: b >= 6 and k >= 100,
    "the logits clipped to ±1e10 first": lambda b, k: b >= 9,        # row 1: 1e300 and more
    "y clipped to ±1e306": lambda b, k: 9 <= b < 30 and k < 100,     # rows 8 on: to 0.85e308
    "argmax π⁻ in float32 from 200 actions on": lambda b, k: b >= 4 and k >= 200,
    "y clipped to ±1e6": lambda b, k: 9 <= b < 30 and k < 100,       # rows 8 on: to 0.85e308
    "y squeezed (B = 1: 0-d)": lambda b, k: b == 1,
    "y clipped to ±1e305": lambda b, k: 9 <= b < 30 and k < 100,     # rows 8 on: to 0.85e308
    "subnormal y flushed to 0": lambda b, k: 9 <= b < 30 and k < 100,   # and × 1e-310
}


@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # the unshifted softmax overflows on purpose
def test_every_batch_of_the_td_target_check_catches_every_catalogued_mistake():
    """Every batch, except that a mistake only some rows show (its near tie in row 3, its
    logits near 800–900 in row 4, ...) needs the batches REACHED_BY says."""
    module, answers = load("checks.ex03_td_target"), solution("ex03_td_target")
    checking = load("checking")
    for i, (batch, n_act) in enumerate(module.CASES):
        args = module.check_batches()[i]
        module.compare_batch(answers.td_target, args)
        for what, (wrong,) in answers.WRONG.items():
            reached = REACHED_BY.get(what, lambda b, k: b > 1)        # B = 1: one terminal row
            if not reached(batch, n_act) or (
                    what == "γ hard-coded at 0.97" and module.GAMMAS[i % 3] == 0.97):
                continue
            args = module.check_batches()[i]                 # fresh: some change their inputs
            assert not checking.outcome(lambda: module.compare_batch(wrong, args))[0], (what, i)


def test_the_csa_check_reaches_the_cap():
    module = load("checks.ex07_csa_step_size")
    s = module.SimpleNamespace(c_sigma=0.4, d_sigma=1.3, chi_n=1.0)
    long_path = np.array([12.0, 0.0])                      # exponent 0.4/1.3 · 11 > 1
    assert module.reference(2.0, long_path, s) == pytest.approx(2.0 * np.e)


def test_the_calibration_check_stops_by_oscillation_and_by_the_cap():
    module = load("checks.ex11_calibrate_sigma0")
    rng = np.random.default_rng(0)
    params = {"W0": rng.standard_normal((3, 4)), "b0": np.zeros(4),
              "W1": rng.standard_normal((4, 2)), "b1": np.zeros(2)}
    features = rng.standard_normal((8, 3))
    settled = module.reference(module.tiny_head, params, features, 0.2, np.random.default_rng(1),
                               0.01, 1.05, 3000, 10, 4)
    capped = module.reference(module.tiny_head, params, features, 5.0, np.random.default_rng(1),
                              0.01, 1.01, 150, 10, 4)
    assert 10 <= settled[1] < 3000
    assert capped == (pytest.approx(0.01 * 1.01 ** 150), 150)   # δ out of reach: σ only grows
    assert module.reference(module.tiny_head, params, features, 0.2, np.random.default_rng(1),
                            0.01, 1.05, 0, 10, 4) == (0.01, 0)     # a cap of 0: no step


def test_the_bootstrap_check_uses_data_where_pairing_matters():
    module, answers = load("checks.ex17_paired_bootstrap_ci"), solution("ex17_paired_bootstrap_ci")
    a, b = module.results(np.random.default_rng(3), 12)
    paired = answers.paired_bootstrap_ci(a, b, np.random.default_rng(4))
    unpaired = answers.WRONG["unpaired: A and B resampled independently"][0](
        a, b, np.random.default_rng(4))
    assert 0 < paired[0] < paired[1] < 1                         # A − B ≈ 0.3, tight
    assert unpaired[1] - unpaired[0] > 5 * (paired[1] - paired[0])


def columns_drawn(returns_a, returns_b, rng, n_boot=2000):
    """ex17 right in every step but 3: idx drawn as (T, n_boot), sample j in column j."""
    seeds = sorted(returns_a)
    d = np.array([returns_a[s] - returns_b[s] for s in seeds])
    idx = rng.integers(0, len(d), size=(len(d), n_boot))
    low, high = np.percentile(d[idx].mean(axis=0), [2.5, 97.5])
    return float(low), float(high)


def test_the_bootstrap_check_tells_other_draws_from_a_pairing_mistake(capsys):
    name, answers = "ex17_paired_bootstrap_ci", solution("ex17_paired_bootstrap_ci")
    assert check(name, columns_drawn) is False
    drawn = capsys.readouterr().out
    assert "the answer's random draws differ from the prescribed calls" in drawn
    assert "size=(n_boot, T)" in drawn and "lower bound" not in drawn
    assert check(name, answers.WRONG["paired by position in the dicts, not by seed"][0]) is False
    pairing = capsys.readouterr().out
    assert "lower bound" in pairing and "random draws" not in pairing


# ex14 and ex17: the FAIL line names the term of C, or the step of the bootstrap, that is off

def cause(name, functions, check=None):
    """The FAIL cause of the visible check ("" on PASS)."""
    check = check or load(f"checks.{name}")
    return load("checking").outcome(lambda: check.compare(*functions))[1]


def test_ex14_names_the_term_of_c_that_differs():
    name = "ex14_cmaes_covariance"
    answers = solution(name)
    for what, term in answers.TERM_OF.items():
        first = cause(name, answers.WRONG[what]).split("\n", 1)[0]
        assert f": the {term} " in first and "differs from the reference" in first, (what, first)


def test_ex17_names_the_step_that_is_off():
    name = "ex17_paired_bootstrap_ci"
    answers = solution(name)
    for what, kind in answers.KIND_OF.items():
        first = cause(name, answers.WRONG[what]).split("\n", 1)[0]
        assert f": {kind} is off, the bounds are those of" in first, (what, first)
