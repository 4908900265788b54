"""The classroom exercises: each FAILs as shipped, PASSes with the lecturer's solution
(tests/exercise_solutions/, written out in plain NumPy), and FAILs on every wrong answer
in its catalogue; checking.run_check turns any exception into one FAIL line; grade.py
grades folders of copies in subprocesses."""

import importlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"
EXERCISES = ROOT / "tutorials" / "exercises"
GRADER = EXERCISES / "grade.py"
NAMES = sorted(p.stem for p in EXERCISES.glob("ex*.py"))


def load(name):
    """An exercise module (or ``checking``) from tutorials/exercises."""
    sys.path.insert(0, str(EXERCISES))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(EXERCISES))


def solution(name):
    return importlib.import_module(f"exercise_solutions.{name}")


WRONG = [(name, what) for name in NAMES for what in solution(name).WRONG]


def test_every_exercise_has_a_solution_and_at_least_three_wrong_answers():
    assert len(NAMES) >= 17
    solved = {p.stem for p in (TESTS / "exercise_solutions").glob("ex*.py")}
    assert solved == set(NAMES)
    for name in NAMES:
        assert len(solution(name).WRONG) >= 3, name


def test_the_solutions_do_not_import_the_package():
    for path in (TESTS / "exercise_solutions").glob("*.py"):
        text = path.read_text()
        assert "from mini_drlcma" not in text and "import mini_drlcma" not in text, path.name


def test_the_new_exercises_do_not_import_the_package():
    for name in NAMES:
        text = (EXERCISES / f"{name}.py").read_text()
        imports = "from mini_drlcma" in text or "import mini_drlcma" in text
        assert not imports or name == "ex05_actor_gradient", name      # ex05 builds MLPs
        assert "# ---- your code here" in text and "raise NotImplementedError" in text, name


@pytest.mark.parametrize("name", NAMES)
def test_exercise_fails_as_shipped_and_passes_when_solved(name, capsys):
    module = load(name)
    assert module.check() is False
    assert capsys.readouterr().out.startswith("FAIL")
    assert module.check(*solution(name).SOLUTION) is True
    assert capsys.readouterr().out.startswith("PASS")


@pytest.mark.parametrize("name, what", WRONG, ids=[f"{n[:4]}: {w}" for n, w in WRONG])
def test_a_wrong_answer_fails(name, what, capsys):
    assert load(name).check(*solution(name).WRONG[what]) is False
    out = capsys.readouterr().out
    assert out.startswith("FAIL") and "Traceback" not in out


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
    module = load("ex10_action_distances")
    assert module.check(lambda a, b: {}["rms"], lambda q, p: 1 / 0) is False
    assert capsys.readouterr().out.startswith("FAIL action-space distances: KeyError: 'rms'")


def test_a_fail_message_is_cut_at_a_line_end_not_inside_a_number():
    checking = load("checking")
    lines = [f"row {i}: 0.{'7' * 40}" for i in range(20)]       # 20 lines of 48 characters
    short = checking.shorten("\n".join(lines))
    kept = short.split("\n")
    assert len(short) <= 300 + len("\n  [...]") and kept[-1] == "  [...]"
    assert kept[:-1] == lines[:len(kept) - 1]                     # whole lines only
    assert checking.shorten("one line") == "one line"


def test_an_unsolved_exercise_exits_1_for_graders():
    done = subprocess.run([sys.executable, "ex08_adaptive_sigma.py"], cwd=EXERCISES,
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and done.stdout.startswith("FAIL")


# --- checks that reach every term ---------------------------------------------------

def test_every_batch_of_the_td_target_check_catches_the_classic_mistakes():
    module, answers = load("ex03_td_target"), solution("ex03_td_target")
    for args in module.check_batches():
        expected = module.reference(*args)
        np.testing.assert_allclose(answers.td_target(*args), expected)
        for what, (wrong,) in answers.WRONG.items():
            assert not np.allclose(wrong(*args), expected), (what, len(args[0]))


def test_the_csa_check_reaches_the_cap():
    module = load("ex07_csa_step_size")
    s = module.SimpleNamespace(c_sigma=0.4, d_sigma=1.3, chi_n=1.0)
    long_path = np.array([12.0, 0.0])                      # exponent 0.4/1.3 · 11 > 1
    assert module.reference(2.0, long_path, s) == pytest.approx(2.0 * np.e)


def test_the_calibration_check_stops_by_oscillation_and_by_the_cap():
    module = load("ex11_calibrate_sigma0")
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


def test_the_bootstrap_check_uses_data_where_pairing_matters():
    module, answers = load("ex17_paired_bootstrap_ci"), solution("ex17_paired_bootstrap_ci")
    a, b = module.results(np.random.default_rng(3), 12)
    paired = answers.paired_bootstrap_ci(a, b, np.random.default_rng(4))
    unpaired = answers.WRONG["unpaired: A and B resampled independently"][0](
        a, b, np.random.default_rng(4))
    assert 0 < paired[0] < paired[1] < 1                         # A − B ≈ 0.3, tight
    assert unpaired[1] - unpaired[0] > 5 * (paired[1] - paired[0])


# --- the grader ---------------------------------------------------------------------

def run_grader(*args, cwd=ROOT):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), str(ROOT)]))
    return subprocess.run([sys.executable, str(GRADER), "--jobs", "2", *map(str, args)],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def solved_copy(name, folder):
    """The exercise copied to ``folder`` with the lecturer's functions imported right
    before ``check`` (so that both the module's names and check's defaults are them)."""
    names = [f.__name__ for f in load(name).check.__defaults__]
    line = f"from exercise_solutions.{name} import {', '.join(names)}  # solved\n\n\n"
    text = (EXERCISES / f"{name}.py").read_text().replace("\ndef check(", "\n" + line + "def check(", 1)
    (folder / f"{name}.py").write_text(text)


def table_rows(out):
    return [line.split() for line in out.splitlines() if line.split()[1:2] in (["PASS"], ["FAIL"])]


@pytest.mark.slow
def test_grader_fails_the_shipped_set_and_passes_a_folder_of_solved_copies(tmp_path):
    solved = tmp_path / "students" / "solved"
    solved.mkdir(parents=True)
    for name in NAMES:
        solved_copy(name, solved)
    done = run_grader(EXERCISES, "students/solved", cwd=tmp_path)     # as in students/*/
    rows = table_rows(done.stdout)
    assert len(rows) == 2 * len(NAMES), done.stdout + done.stderr
    shipped, copies = rows[:len(NAMES)], rows[len(NAMES):]
    assert all(row[1] == "FAIL" and "not implemented" in " ".join(row) for row in shipped)
    assert [row[0] for row in copies] == [f"students/solved/{n}.py" for n in NAMES]
    assert all(row[1] == "PASS" for row in copies), done.stdout
    assert done.returncode == len(NAMES)                   # the number of failures
    assert f"{len(NAMES)} of {2 * len(NAMES)} passed" in done.stdout


@pytest.mark.slow
def test_grader_fails_crashes_hangs_and_edited_checks_with_one_line_each(tmp_path):
    source = (EXERCISES / "ex08_adaptive_sigma.py").read_text()
    (tmp_path / "ex08_adaptive_sigma.py").write_text(    # an edited check cannot pass a stub
        source.replace("    return run_check(", "    return True or run_check("))
    (tmp_path / "ex03_td_target.py").write_text("def td_target(:\n")              # syntax error
    (tmp_path / "ex04_soft_update.py").write_text("import numpy\n")               # no function
    (tmp_path / "ex07_csa_step_size.py").write_text(
        "def csa_step_size(sigma, p_sigma, s):\n    return {}['sigma']\n")      # KeyError
    (tmp_path / "ex10_action_distances.py").write_text(
        "def ddpg_distance(a, b):\n    while True:\n        pass\n\n"
        "def dqn_distance(q, p):\n    return 0.0\n")                             # hangs
    done = run_grader(tmp_path, "--timeout", "2")
    rows = {row[0].rsplit("/", 1)[-1]: " ".join(row[1:]) for row in table_rows(done.stdout)}
    assert done.returncode == 5 and len(rows) == 5, done.stdout + done.stderr
    assert all(detail.startswith("FAIL") for detail in rows.values())
    assert "not implemented" in rows["ex08_adaptive_sigma.py"]
    assert "SyntaxError" in rows["ex03_td_target.py"]
    assert "defines no function soft_update" in rows["ex04_soft_update.py"]
    assert "KeyError: 'sigma'" in rows["ex07_csa_step_size.py"]
    assert "timed out after 2 s" in rows["ex10_action_distances.py"]
    assert "Traceback" not in done.stdout
