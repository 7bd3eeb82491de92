"""Imports run one way between the packages: modbot_gym <- baselines <- zoo."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Each package and the project packages it must never import, even inside a function.
FORBIDDEN = {"modbot_gym": {"baselines", "zoo", "benchmarks"}, "baselines": {"zoo", "benchmarks"}}


def imported_packages(path: Path) -> set[str]:
    """The top-level names of every module ``path`` imports, anywhere in the file."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name.partition(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.partition(".")[0])
    return names


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_no_module_of_a_lower_package_imports_a_higher_one(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files
    wrong = {
        str(path.relative_to(ROOT)): sorted(imported_packages(path) & FORBIDDEN[package])
        for path in files
    }
    assert {path: names for path, names in wrong.items() if names} == {}


@pytest.mark.parametrize(
    ("statement", "absent"),
    [
        ("import modbot_gym, modbot_gym.vector, modbot_gym.batch", ("zoo", "baselines")),
        ("import baselines, baselines.train, baselines.study.__main__", ("zoo",)),
    ],
)
def test_importing_a_package_loads_none_above_it(statement, absent):
    check = f"import sys; {statement}; print(sorted(m for m in {absent!r} if m in sys.modules))"
    out = subprocess.run(
        [sys.executable, "-c", check], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "[]"


def test_the_paper_suite_is_package_data_of_modbot_gym_and_zoo_re_exports_it():
    import modbot_gym
    import zoo

    assert modbot_gym.SUITE_DIR.parent == Path(modbot_gym.__file__).parent
    assert zoo.SUITE_DIR == modbot_gym.SUITE_DIR and zoo.load_suite is modbot_gym.load_suite
    assert modbot_gym.load_suite() == modbot_gym.SUITE_SPECS and len(modbot_gym.SUITE) == 20


HELP_CHECK = """
import runpy, sys
sys.argv = ["{command}", "--help"]
try:
    runpy.run_module("{command}", run_name="__main__", alter_sys=True)
except SystemExit:
    pass
print(sorted(m for m in ("torch", "stable_baselines3", "matplotlib", "scipy", "cma", "ray")
             if m in sys.modules), file=sys.stderr)
"""


@pytest.mark.parametrize(
    "command", ["baselines.train", "baselines.enjoy", "baselines.study", "zoo.generate", "zoo.draw"]
)
def test_a_commands_help_imports_no_learner_nor_plotting(command):
    # what --help needs is the command's options: torch, SB3 and matplotlib wait for a run
    out = subprocess.run(
        [sys.executable, "-c", HELP_CHECK.format(command=command)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.startswith("usage: python -m ")
    assert out.stderr.strip().splitlines()[-1] == "[]"
