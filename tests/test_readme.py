"""Every Python block of the README runs as pasted (on small budgets)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import zoo

REPO = Path(__file__).resolve().parents[1]
BLOCKS = re.findall(r"```python\n(.*?)```", (REPO / "README.md").read_text(), re.S)


def small_budgets(code: str) -> str:
    """The block with 3-step episodes under Euler at 2 ms (for ``gym.make`` and
    ``make_vec_env``) and at most 30 timesteps of learning, where it learns; as printed
    otherwise."""
    if ".learn(" not in code:
        return code
    code = re.sub(
        r'gym\.make\("(ModBot-[^"]*)"',
        r'gym.make("\1", max_episode_steps=3, integrator="euler", timestep=0.002',
        code,
    )
    code = re.sub(
        r"make_vec_env\(([^()]*)\)",
        r'make_vec_env(\1, env_kwargs=dict(max_episode_steps=3, integrator="euler", '
        r"timestep=0.002))",
        code,
    )
    return re.sub(r"\.learn\(([^()]*)\)", r".learn(min(\1, 30))", code)


def test_the_readme_has_its_python_blocks():
    assert len(BLOCKS) >= 4
    assert any(".learn(" in block for block in BLOCKS)


@pytest.mark.parametrize("index", range(len(BLOCKS)))
def test_every_python_block_of_the_readme_runs(tmp_path, index):
    # suites/s0, as the README's zoo.generate command leaves it: body specs by name
    suite = tmp_path / "suites" / "s0"
    suite.mkdir(parents=True)
    specs = zoo.load_suite()
    (suite / "gen000.txt").write_text(specs["gecko"])
    (suite / "gen001.txt").write_text(specs["spider"])
    script = tmp_path / "block.py"
    script.write_text(small_budgets(BLOCKS[index]))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, f"block {index}:\n{BLOCKS[index]}\n{result.stderr[-3000:]}"
