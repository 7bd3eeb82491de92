import subprocess
import sys
import zipfile
from pathlib import Path

import modbot_gym

ROOT = Path(__file__).resolve().parents[2]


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
