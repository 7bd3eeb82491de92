import importlib
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import modbot_gym

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = None

ROOT = Path(__file__).resolve().parents[2]
#: pyproject.toml's [project] table ({} without tomllib).
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"] if tomllib else {}


def test_the_wheel_ships_the_twenty_body_specs(tmp_path):
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(tmp_path),
            str(ROOT),
        ],
        check=True,
        capture_output=True,
    )
    (wheel,) = tmp_path.glob("modbot_gym-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    shipped = sorted(
        Path(n).stem for n in names if n.startswith("modbot_gym/bodies/") and n.endswith(".txt")
    )
    assert shipped == sorted(modbot_gym.load_suite())
    assert len(shipped) == 20
    for package in ("modbot_gym/env.py", "baselines/black_box.py", "zoo/draw.py"):
        assert package in names
    for algo in ("ppo", "paper_ppo", "revde", "cmaes"):  # RL Zoo's hyperparameter files
        assert f"baselines/hyperparams/{algo}.yml" in names
    for package in ("modbot_gym", "baselines", "zoo"):  # PEP 561: the packages are typed
        assert f"{package}/py.typed" in names
    (entry_points,) = (n for n in names if n.endswith(".dist-info/entry_points.txt"))
    scripts = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "modbot-train = baselines.console:train" in scripts
    assert "modbot-zoo-draw = zoo.console:draw" in scripts


@pytest.mark.parametrize("name", sorted(PROJECT.get("scripts", {})))
def test_every_console_script_runs_its_command_line(name):
    """Each ``[project.scripts]`` entry imports, takes no arguments, and runs the command
    line of its ``python -m`` form (``--help``: that form's usage, exit status 0)."""
    module, _, function = PROJECT["scripts"][name].partition(":")
    assert callable(getattr(importlib.import_module(module), function))
    code = f"import sys; sys.argv = [{name!r}, '--help']; from {module} import {function}; "
    code += f"sys.exit({function}())"
    result = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "usage:" in result.stdout


def test_the_project_names_its_python_versions():
    # No [project.urls]: the repository has no public address yet, and a made-up one
    # would send PyPI's readers nowhere.
    if not PROJECT:
        pytest.skip("tomllib is Python 3.11's")
    project = PROJECT
    versions = [c.rpartition(":: ")[2] for c in project["classifiers"] if "Python :: 3." in c]
    assert versions == ["3.10", "3.11", "3.12", "3.13"]
