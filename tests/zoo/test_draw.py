"""zoo.draw renders headless from a bare command line."""

import os
import subprocess
import sys
from pathlib import Path

from PIL import Image

REPO = Path(__file__).resolve().parents[2]


def test_draw_picks_a_headless_back_end_before_mujoco_loads(tmp_path):
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "tiny.txt").write_text("C[F:H0-B0]")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "MUJOCO_GL")}
    out = tmp_path / "sheet.png"
    result = subprocess.run(
        [sys.executable, "-m", "zoo.draw", "--suite", str(suite), "--out", str(out)],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    image = Image.open(out)
    assert image.size[0] > 100 and len(set(image.convert("L").getdata())) > 10  # not blank
