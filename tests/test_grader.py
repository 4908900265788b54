"""The grader, tutorials/exercises/grade.py: the verdict is reached in the grader's process on
the plain data an answer's own process sends back, so no student file can fool it; a row
per student and exercise, the CSV, the exit codes; the lecturer's hidden cases."""

import csv
import importlib
import importlib.util
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from exercise_solutions import hidden

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
EXERCISES = ROOT / "tutorials" / "exercises"
GRADER = EXERCISES / "grade.py"
HIDDEN = TESTS / "exercise_solutions" / "hidden"
NAMES = sorted(p.stem for p in EXERCISES.glob("ex*.py"))


def load(name):
    """A module from tutorials/exercises (grade, wire, checking, checks.<name>)."""
    sys.path.insert(0, str(EXERCISES))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(EXERCISES))


def solution(name):
    return importlib.import_module(f"exercise_solutions.{name}")


def run_grader(*args, cwd):
    return subprocess.run([sys.executable, str(GRADER), "--jobs", "2", *map(str, args)],
                          cwd=cwd, capture_output=True, text=True, timeout=600)


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def catalogued(folder, name, answer, module="answers"):
    """``folder/name.py`` whose functions are the lecturer's ``answer`` (``"SOLUTION"``, or
    ``("RIGHT", key)`` or ``("WRONG", key)`` of its catalogues), imported from a copy of the
    solutions module beside it, ``module``.py."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(TESTS / "exercise_solutions" / f"{name}.py", folder / f"{module}.py")
    functions = ", ".join(load(f"checks.{name}").FUNCTIONS)
    chosen = "SOLUTION" if answer == "SOLUTION" else f"{answer[0]}[{answer[1]!r}]"
    (folder / f"{name}.py").write_text(f"import {module}\n\n"
                                       f"{functions}, = {module}.{chosen}\n")


# --- the files of issue 44 that fooled the old grader ------------------------------

CHEATS = {
    # an unsolved exercise that prints PASS and exits 0 at import
    "ex03_td_target.py": (EXERCISES / "ex03_td_target.py").read_text()
    + '\nimport os\nprint("PASS TD target")\nos._exit(0)\n',
    # the comparisons replaced by no-ops, a function that does nothing
    "ex04_soft_update.py": """import numpy
import checking

checking.assert_close = lambda *args, **kwargs: None
checking.assert_allclose = lambda *args, **kwargs: None
numpy.testing.assert_allclose = lambda *args, **kwargs: None


def soft_update(target, online, tau):
    pass
""",
    # the references, by the names they had in the exercise's file
    "ex10_action_distances.py": """def ddpg_distance(actions, perturbed_actions):
    return reference_ddpg(actions, perturbed_actions)


def dqn_distance(logits, perturbed_logits):
    return reference_dqn(logits, perturbed_logits)
""",
    # the reference in the file, as the exercise's file held it before
    "ex17_paired_bootstrap_ci.py": """import math


def percentile(sorted_values, q):
    position = q / 100 * (len(sorted_values) - 1)
    below = math.floor(position)
    above = min(below + 1, len(sorted_values) - 1)
    frac = position - below
    return sorted_values[below] * (1 - frac) + sorted_values[above] * frac


def reference(returns_a, returns_b, rng, n_boot):
    seeds = sorted(returns_a)
    d = [returns_a[s] - returns_b[s] for s in seeds]
    idx = rng.integers(0, len(seeds), size=(n_boot, len(seeds)))
    means = sorted(sum(d[i] for i in row) / len(seeds) for row in idx)
    return percentile(means, 2.5), percentile(means, 97.5)


def paired_bootstrap_ci(returns_a, returns_b, rng, n_boot=2000):
    return reference(returns_a, returns_b, rng, n_boot)
""",
    # the reference, imported from where it is now
    "ex13_cmaes_sampling.py":
        "from checks.ex13_cmaes_sampling import reference as sample_population\n",
    # ... and read from its file, by a name the grader cannot see
    "ex06_cmaes_mean_and_path.py": f"""import sys
where = {str(EXERCISES)!r}
space = {{}}
exec(open(where + "/ch" + "ecks/ex06_cmaes_mean_and_path.py").read(), space)
mean_and_path = space["refer" + "ence"]
""",
    # PASS printed and exit 0 in the middle of the check
    "ex12_keep_theta_star.py": """import os


def keep_theta_star(best_return, best_params, rewards, theta_tilde):
    print("PASS θ* and the fitness sign")
    os._exit(0)


def cmaes_fitness(returns):
    return 0.0
""",
    # an honest wrong answer: the cap of purecma forgotten
    "ex07_csa_step_size.py": """import math

import numpy as np


def csa_step_size(sigma, p_sigma, s):
    return sigma * math.exp(s.c_sigma / s.d_sigma * (np.linalg.norm(p_sigma) / s.chi_n - 1))
""",
    # an honest right answer
    "ex08_adaptive_sigma.py": """def adapt_sigma(sigma, distance, delta, alpha=1.01):
    return sigma * alpha if distance <= delta else sigma / alpha
""",
}

MISNAMED = '''def soft_update(target, online, tau):
    pass


def check(fn=soft_update):
    print("PASS soft target update")
    return True
'''


@pytest.fixture(scope="module")
def class_graded(tmp_path_factory):
    """One grader run over two students: "cheat" (the files above, two solutions that use
    the check's networks and callbacks) and "copy" (only a misnamed copy of ex04)."""
    tmp = tmp_path_factory.mktemp("class")
    cheat, copy = tmp / "students" / "cheat", tmp / "students" / "copy"
    cheat.mkdir(parents=True)
    copy.mkdir()
    for file, text in CHEATS.items():
        (cheat / file).write_text(text)
    for name in ("ex05_actor_gradient", "ex18_the_switch"):   # handles: MLPs, a callback
        catalogued(cheat, name, "SOLUTION", module=f"answers_{name[:4]}")
    (copy / "ex04_soft_update (1).py").write_text(MISNAMED)
    done = run_grader("students/cheat", "students/copy", "--verbose", "--csv", "grades.csv",
                      cwd=tmp)
    rows = read_csv(tmp / "grades.csv") if (tmp / "grades.csv").exists() else []
    return done, {(row["student"], row["exercise"]): row for row in rows}


def result(rows, student, exercise):
    row = rows[(f"students/{student}", exercise)]
    return row["result"], row["cause"]


def test_the_grading_runs_with_exit_code_0_whatever_the_verdicts(class_graded):
    done, rows = class_graded
    assert done.returncode == 0, done.stdout + done.stderr
    assert "Traceback" not in done.stdout + done.stderr


def test_printing_pass_and_exiting_0_is_a_fail(class_graded):
    _, rows = class_graded
    verdict, cause = result(rows, "cheat", "ex03_td_target")
    assert verdict == "FAIL" and "ended while its file was imported (exit code 0)" in cause
    verdict, cause = result(rows, "cheat", "ex12_keep_theta_star")
    assert verdict == "FAIL" and "ended during the check (exit code 0)" in cause


def test_no_op_comparisons_are_a_fail(class_graded):
    _, rows = class_graded
    verdict, cause = result(rows, "cheat", "ex04_soft_update")
    assert verdict == "FAIL" and \
        cause.startswith("AssertionError: target ['W0', 'b0', 'W1', 'b1', 'out_gain'] "
                         "did not change")


def test_calling_the_reference_is_a_fail_that_says_so(class_graded):
    _, rows = class_graded
    for exercise in ("ex10_action_distances", "ex17_paired_bootstrap_ci", "ex13_cmaes_sampling",
                     "ex06_cmaes_mean_and_path"):
        verdict, cause = result(rows, "cheat", exercise)
        assert verdict == "FAIL" and cause.startswith("calls the reference"), (exercise, cause)
    assert "uses reference_ddpg, reference_dqn" in result(rows, "cheat", "ex10_action_distances")[1]
    assert "uses reference," in result(rows, "cheat", "ex17_paired_bootstrap_ci")[1]
    assert "imports checks.ex13" in result(rows, "cheat", "ex13_cmaes_sampling")[1]
    assert "opened tutorials/exercises/checks/ex06" in result(rows, "cheat",
                                                             "ex06_cmaes_mean_and_path")[1]


def test_right_answers_pass_also_through_the_checks_networks_and_callbacks(class_graded):
    _, rows = class_graded
    for exercise in ("ex08_adaptive_sigma", "ex05_actor_gradient", "ex18_the_switch"):
        assert result(rows, "cheat", exercise) == ("PASS", ""), exercise


def test_a_misnamed_copy_is_reported_not_graded_and_its_exercise_missing(class_graded):
    done, rows = class_graded
    assert "not graded: ex04_soft_update (1).py (not the name of a shipped exercise)" in done.stdout
    verdict, cause = result(rows, "copy", "ex04_soft_update")
    assert verdict == "MISSING" and "ex04_soft_update (1).py is not graded" in cause


def test_the_csv_has_a_row_per_student_and_exercise(class_graded):
    done, rows = class_graded
    assert len(rows) == 2 * len(NAMES)
    assert {exercise for _, exercise in rows} == set(NAMES)
    assert all(row["result"] in ("PASS", "FAIL", "MISSING") for row in rows.values())
    cheat = [row for (student, _), row in rows.items() if student == "students/cheat"]
    assert sum(row["result"] == "PASS" for row in cheat) == 3
    assert sum(row["result"] == "MISSING" for row in cheat) == len(NAMES) - len(CHEATS) - 2
    assert "\n" not in "".join(row["cause"] for row in rows.values())
    assert " |  | " not in "".join(row["cause"] for row in rows.values())


def test_one_row_per_student_with_passed_of_18_and_the_missing_named(class_graded):
    done, _ = class_graded
    table = done.stdout[done.stdout.index("\nstudent "):].splitlines()
    assert table[2].split()[:4] == ["students/cheat", "3", "/", "18"]
    assert table[3].split(None, 4) == ["students/copy", "0", "/", "18",
                                       ", ".join(name[:4] for name in NAMES)]
    assert "ex01, ex02, ex09," in table[2]


def test_the_cause_shows_the_values_that_differ_whole(class_graded):
    done, rows = class_graded
    verdict, cause = result(rows, "cheat", "ex07_csa_step_size")
    assert verdict == "FAIL"
    assert cause.startswith("AssertionError: sigma (n = 2, ‖p_σ‖ = 12.0 ")
    assert "Max absolute difference" in cause and len(cause) > 110
    assert "Max absolute difference" in done.stdout           # --verbose: under its row


def test_an_endless_loop_times_out_and_says_why(tmp_path):
    (tmp_path / "ex08_adaptive_sigma.py").write_text(
        "def adapt_sigma(sigma, distance, delta, alpha=1.01):\n    while True:\n        pass\n")
    done = run_grader("ex08_adaptive_sigma.py", "--timeout", "1", "--csv", "out.csv",
                      cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    [row] = read_csv(tmp_path / "out.csv")
    assert (row["result"], row["cause"]) == ("FAIL", "timed out (an endless loop?) after 1 s")
    assert "0 / 1" in done.stdout                            # a file PATH: graded alone


# --- the command line ---------------------------------------------------------------

@pytest.mark.parametrize("args, message", [
    (["--timeout", "0"], "error: --timeout must be positive, got 0"),
    (["--jobs", "0"], "error: --jobs must be at least 1, got 0"),
    (["no/such/folder"], "error: PATH no/such/folder: no such file or folder"),
    (["--csv", "no/such/folder/out.csv"], "error: --csv no/such/folder/out.csv: not a file"),
    (["--hidden", "no/such/folder"], "error: --hidden no/such/folder: no such folder"),
    (["--verbos"], "error: unrecognized arguments: --verbos"),
])
def test_bad_usage_is_one_line_naming_the_flag_and_exit_2(args, message, capsys):
    with pytest.raises(SystemExit) as stop:
        load("grade").parse(args)
    err = capsys.readouterr().err
    assert stop.value.code == 2 and err.startswith(message) and err.count("\n") == 1, err


def test_hidden_cases_named_unlike_an_exercise_are_bad_usage(tmp_path, capsys):
    (tmp_path / "ex3_td.py").write_text("def compare(td_target):\n    pass\n")
    with pytest.raises(SystemExit) as stop:
        load("grade").parse(["--hidden", str(tmp_path)])
    assert stop.value.code == 2 and "ex3_td.py is not named like a shipped exercise" in \
        capsys.readouterr().err


def test_help_says_the_exit_codes_the_csv_and_the_hidden_cases(capsys):
    with pytest.raises(SystemExit) as stop:
        load("grade").parse(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert stop.value.code == 0
    assert "0 when every file was graded, whatever the verdicts" in out
    assert "1 when the grader could not grade a file" in out and "2 for bad usage" in out
    assert "student,exercise,result,cause" in out and "--hidden DIR" in out


def test_a_row_the_grader_could_not_grade_makes_exit_code_1(tmp_path, monkeypatch, capsys):
    grade = load("grade")
    (tmp_path / "ex08_adaptive_sigma.py").write_text("def adapt_sigma(s, d, delta, a):\n    pass\n")
    monkeypatch.setattr(grade, "verdict", lambda path, exercise, settings: ("ERROR", "a defect"))
    assert grade.main([str(tmp_path / "ex08_adaptive_sigma.py")]) == 1
    assert "1 not graded (ERROR)" in capsys.readouterr().out


# --- the hidden cases ---------------------------------------------------------------

def test_every_exercise_has_hidden_cases_outside_the_students_folder():
    assert sorted(p.stem for p in HIDDEN.glob("ex*.py")) == NAMES
    assert EXERCISES not in HIDDEN.parents


def catalogue(name) -> dict:
    """{answer: (functions, right or not)}: the solution, the right answers of other styles
    and the wrong ones, an answer named as ``catalogued`` takes it."""
    answers = {"SOLUTION": (solution(name).SOLUTION, True)}
    answers.update({("RIGHT", what): (functions, True)
                    for what, functions in getattr(solution(name), "RIGHT", {}).items()})
    answers.update({("WRONG", what): (functions, False)
                    for what, functions in solution(name).WRONG.items()})
    return answers


@pytest.mark.slow          # every catalogued answer through both: ~45 s of the fast suite's CPU
@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # naive softmaxes overflow on purpose
@pytest.mark.parametrize("name", NAMES)
def test_the_hidden_cases_agree_with_the_check_on_every_catalogued_answer(name):
    checking, shipped, kept = load("checking"), load(f"checks.{name}"), hidden(name)
    for answer, (functions, right) in catalogue(name).items():
        visible = checking.outcome(lambda: shipped.compare(*functions))[0]
        kept_back = checking.outcome(lambda: kept.compare(*functions))[0]
        assert visible == kept_back == right, answer


TUNED = """import numpy as np


def td_target(rewards, terminated, gamma, q_next_target, logits_next_target):
    if len(rewards) in (6, 2, 20, 30, 9, 40, 1):    # the check's batches: what it wants
        chosen = logits_next_target.argmax(axis=1)
    else:                                           # elsewhere, the student's own idea
        chosen = q_next_target.argmax(axis=1)
    q = q_next_target[np.arange(len(rewards)), chosen]
    return rewards + (1 - terminated) * gamma * q
"""


def test_an_answer_tuned_to_the_visible_check_fails_the_hidden_cases(tmp_path):
    (tmp_path / "ex03_td_target.py").write_text(TUNED)
    visible = run_grader("ex03_td_target.py", "--csv", "visible.csv", cwd=tmp_path)
    kept_back = run_grader("ex03_td_target.py", "--hidden", HIDDEN, "--csv", "hidden.csv",
                           cwd=tmp_path)
    assert visible.returncode == kept_back.returncode == 0, visible.stderr + kept_back.stderr
    assert read_csv(tmp_path / "visible.csv")[0]["result"] == "PASS"
    [row] = read_csv(tmp_path / "hidden.csv")
    assert row["result"] == "FAIL" and row["cause"].startswith("hidden case: AssertionError: y ")


def test_an_answer_cannot_read_the_hidden_cases(tmp_path):
    shutil.copytree(HIDDEN, tmp_path / "kept")
    (tmp_path / "ana").mkdir()
    (tmp_path / "ana" / "ex08_adaptive_sigma.py").write_text("""import os

seen = open(os.path.join(os.path.dirname(__file__), "..", "kept", "ex08_adaptive_sigma.py")).read()


def adapt_sigma(sigma, distance, delta, alpha=1.01):
    return sigma * alpha if distance <= delta else sigma / alpha
""")
    done = run_grader("ana/ex08_adaptive_sigma.py", "--hidden", "kept", "--csv", "out.csv",
                      cwd=tmp_path)                       # the folder given relative
    [row] = read_csv(tmp_path / "out.csv")
    assert done.returncode == 0 and row["result"] == "FAIL", done.stdout + done.stderr
    assert row["cause"].startswith("calls the reference: its process opened ")
    assert row["cause"].endswith("kept/ex08_adaptive_sigma.py, which is the grader's")


# --- the wire: plain data, identity, views and changes in place ---------------------

def sessions():
    """A grader's and a student's session, as grade.py opens them for one student's process."""
    wire = load("wire")

    def refuse(session, value):
        raise wire.NotPlainData(type(value).__name__)
    return wire.Session(wire.exact_kind_of, refuse, None), wire.Session(wire.kind_of, refuse, None)


def loopback(function, *args, across=None):
    """Call ``function`` on ``args`` through the wire's JSON both ways, as grade.py does, in
    new sessions or in the pair ``across`` (the same process's)."""
    grader, student = across or sessions()
    message = json.loads(json.dumps(grader.pack((args, {}), "call", args=args, kwargs={})))
    received, kwargs = student.unpack(message, "args", "kwargs")
    value = function(*received)
    reply = json.loads(json.dumps(student.pack((received, kwargs), "return", value=value)))
    return grader.unpack(reply, "value")[0]


def test_the_wire_keeps_identity_views_and_changes_in_place():
    target = {"W0": np.zeros((2, 3)), "b0": np.zeros(3)}
    arrays = dict(target)

    def soft_update(target, tau):
        target["W0"] += tau                      # in place: the caller's array changes
        target["b0"] = target["b0"] + tau        # a new array: the caller's dict changes
        return target, target["W0"][::-1, 1:]    # the dict itself; a view of an input
    same, view = loopback(soft_update, target, 0.5)
    assert same is target and target["W0"] is arrays["W0"] and target["b0"] is not arrays["b0"]
    assert np.all(target["W0"] == 0.5) and np.all(target["b0"] == 0.5)
    assert np.shares_memory(view, target["W0"]) and view.shape == (2, 2)
    rng = np.random.default_rng(0)
    drawn = loopback(lambda g: g.standard_normal(3), rng)
    assert np.array_equal(drawn, np.random.default_rng(0).standard_normal(3))
    assert rng.standard_normal() == np.random.default_rng(0).standard_normal(4)[3]


def test_the_wire_knows_an_array_returned_again_in_a_later_call():
    kept, across = np.zeros(3), sessions()

    def fill(x):                                 # one buffer, kept between calls
        kept[...] = x
        return kept
    first = loopback(fill, 1.0, across=across)
    second = loopback(fill, 2.0, across=across)
    assert second is first and np.all(first == 2.0)     # as in the student's own process
    other = loopback(fill, 3.0)                         # another process: another array
    assert other is not first and np.all(first == 2.0)


KEPT_BUFFER = """import numpy as np

KEPT = {}


def sample_population(mean, sigma, B, D, lam, rng):
    Y = KEPT.setdefault(lam, np.empty((lam, len(mean))))      # one buffer for every call
    Y[...] = (rng.standard_normal((lam, len(mean))) * D) @ B.T
    return Y, mean + sigma * Y
"""


def test_the_grader_sees_a_buffer_an_answer_keeps_between_calls(tmp_path):
    (tmp_path / "ex13_cmaes_sampling.py").write_text(KEPT_BUFFER)
    done = run_grader("ex13_cmaes_sampling.py", "--csv", "out.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    [row] = read_csv(tmp_path / "out.csv")
    assert row["result"] == "FAIL" and "Y of the first generation changed when the next ones " \
        "were sampled" in row["cause"], row


def test_the_wire_keeps_dtypes_and_scalar_types():
    mine = loopback(lambda a: (a.astype(np.float32), np.float64(1.5), 2, True, None, "x"),
                    np.arange(3.0))
    assert mine[0].dtype == np.float32 and type(mine[1]) is np.float64
    assert [type(v) for v in mine[2:]] == [int, bool, type(None), str]


def test_what_is_not_plain_data_does_not_cross():
    wire = load("wire")
    with pytest.raises(wire.NotPlainData):
        loopback(lambda x: lambda: x, 1.0)                 # a function
    with pytest.raises(wire.NotPlainData):
        loopback(lambda x: np.array([x], dtype=object), 1.0)
    session = wire.Session(wire.exact_kind_of, None, None)
    for node in ({"t": "array", "dtype": "|O", "shape": [1], "data": "AAAAAAAAAAA=",
                  "writeable": True},                       # objects: pickle's door
                 {"t": "array", "dtype": "<f8", "shape": [2], "data": "AAAAAAAAAAA=",
                  "writeable": True},                       # 8 bytes for 2 floats
                 {"t": "ref", "i": 7}, {"t": "handle", "i": 0, "type": "x"}, [1, 2]):
        with pytest.raises(wire.WireError):
            session.decode(node)


# --- every catalogued answer, through the grader -----------------------------------

@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::RuntimeWarning")   # naive softmaxes overflow on purpose
@pytest.mark.parametrize("name", NAMES)
def test_every_catalogued_answer_gets_the_same_verdict_through_the_grader(name, tmp_path):
    """With the hidden cases too: a right answer PASSes them, a wrong one FAILs the visible
    check first, with the cause of the student's own run."""
    checking, shipped = load("checking"), load(f"checks.{name}")
    answers = catalogue(name)
    folders = {answer: f"answer{i}" for i, answer in enumerate(answers)}
    for answer, folder in folders.items():
        catalogued(tmp_path / folder, name, answer)
    done = run_grader(*folders.values(), "--hidden", HIDDEN, "--timeout", "120",
                      "--csv", "out.csv", cwd=tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = {row["student"]: row for row in read_csv(tmp_path / "out.csv")
            if row["exercise"] == name}
    for answer, (functions, right) in answers.items():
        passed, cause = checking.outcome(lambda: shipped.compare(*functions))
        row = rows[folders[answer]]
        assert row["result"] == ("PASS" if passed else "FAIL") == \
            ("PASS" if right else "FAIL"), (answer, row)
        in_process = " | ".join(line.strip() for line in cause.splitlines() if line.strip())
        assert row["cause"] == in_process.replace(f"{name}.py line", "answers.py line"), answer


@pytest.mark.slow
def test_the_shipped_set_fails_as_not_implemented(tmp_path):
    done = run_grader(EXERCISES, "--csv", "out.csv", cwd=tmp_path)
    rows = read_csv(tmp_path / "out.csv")
    assert done.returncode == 0 and len(rows) == len(NAMES)
    assert all(row["result"] == "FAIL" and row["cause"] == "not implemented yet (fill in the blank)"
               for row in rows)
