"""The folders show the architecture: the paper's path imports neither the variants nor
the study machinery."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "mini_drlcma"
PAPER = ["magman", "mlp", "losses", "optim", "policy", "replay", "param_noise", "learner",
         "ddpg", "dqn", "cmaes", "evaluate", "config", "finetune"]


def imported_modules(path: Path) -> set:
    """Every module ``path`` imports, relative imports resolved inside the package."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = "mini_drlcma" if node.level else ""
            module = f"{base}.{node.module}" if node.level and node.module else (node.module or base)
            names.add(module)
            names |= {f"{module}.{alias.name}" for alias in node.names}
    return names


def test_the_paper_modules_are_at_the_top_of_the_package():
    top = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__", "__main__"}
    assert top == set(PAPER)
    assert {p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"} \
        == {"variants", "study"}


def test_no_paper_module_imports_a_variant_or_the_study_machinery():
    for name in PAPER + ["__init__"]:
        reached = {m for m in imported_modules(PACKAGE / f"{name}.py")
                   if m.startswith(("mini_drlcma.variants", "mini_drlcma.study"))}
        assert not reached, (name, reached)


def test_the_import_check_sees_a_relative_import_of_a_sub_package(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("from .study.results import save_result\nfrom . import variants\n")
    assert {"mini_drlcma.study.results", "mini_drlcma.variants"} <= imported_modules(probe)
