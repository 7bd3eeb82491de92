"""Every Python block of the README and of the documentation's pages runs as pasted (on
small budgets)."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import zoo

REPO = Path(__file__).resolve().parents[1]
#: The README and the site's own pages (``docs/*.md``; the study's generated tables have
#: no code).
SOURCES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
#: (file, index of the block in it, the block)
BLOCKS = [
    (source.relative_to(REPO).as_posix(), index, block)
    for source in SOURCES
    for index, block in enumerate(re.findall(r"```python\n(.*?)```", source.read_text(), re.S))
]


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
    small = '"max_episode_steps": 3, "integrator": "euler", "timestep": 0.002'
    code = re.sub(  # a call with env_kwargs={...} gets the small budget in its dict
        r"(make_vec_env\([^()]*env_kwargs=\{)", rf"\1{small}, ", code
    )
    code = re.sub(  # and one without gets its own
        r"make_vec_env\(((?:(?!env_kwargs)[^()])*)\)",
        rf"make_vec_env(\1, env_kwargs={{{small}}})",
        code,
    )
    return re.sub(r"\.learn\(([^(),]*)([^()]*)\)", r".learn(min(\1, 30)\2)", code)


def test_the_readme_and_the_docs_have_their_python_blocks():
    assert sum(source == "README.md" for source, _, _ in BLOCKS) >= 2
    assert len(BLOCKS) >= 8
    assert any(".learn(" in block for _, _, block in BLOCKS)


@pytest.mark.parametrize(
    ("source", "index", "code"), BLOCKS, ids=[f"{source}:{index}" for source, index, _ in BLOCKS]
)
def test_every_python_block_runs(tmp_path, source, index, code):
    # suites/s0, as the README's zoo.generate command leaves it: body specs by name
    suite = tmp_path / "suites" / "s0"
    suite.mkdir(parents=True)
    specs = zoo.load_suite()
    (suite / "gen000.txt").write_text(specs["gecko"])
    (suite / "gen001.txt").write_text(specs["spider"])
    script = tmp_path / "block.py"
    script.write_text(small_budgets(code))
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    result = subprocess.run(
        [sys.executable, str(script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, f"{source}, block {index}:\n{code}\n{result.stderr[-3000:]}"
