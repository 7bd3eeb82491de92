"""Every command line: a mistaken invocation is one line naming the flag or file, exit 2.

The table runs each command's ``main(argv)`` in this process and catches its
``SystemExit``; one case runs a real ``python -m`` subprocess, to see that no traceback
reaches the terminal.
"""

from __future__ import annotations

import gzip
import importlib
import subprocess
import sys

import numpy as np
import pytest

from baselines import train
from baselines.study.database import Database

TINY = ["--physics", "fast", "--max-episode-steps", "1", "--evaluations", "1"]
COMMANDS = {
    "train": "baselines.train",
    "enjoy": "baselines.enjoy",
    "plot": "baselines.plot",
    "study": "baselines.study.__main__",
    "generate": "zoo.generate",
    "draw": "zoo.draw",
    "descriptors": "zoo.descriptors",
    "cost_table": "benchmarks.cost_table",
    "convergence": "benchmarks.convergence",
    "env_overhead": "benchmarks.env_overhead",
    "population": "benchmarks.population",
}


@pytest.fixture(scope="module")
def places(tmp_path_factory):
    """A file, a folder, a broken suite, a study database and a run folder to damage."""
    root = tmp_path_factory.mktemp("cli")
    (root / "afile").write_text("x")
    (root / "folder").mkdir()
    (root / "bad_suite").mkdir()
    (root / "bad_suite" / "a.txt").write_text("C[F:X0]")
    with Database(root / "study.sqlite") as db:
        db.check_settings({"evaluations": 1})
    (root / "study.sqlite.gz").write_bytes(gzip.compress((root / "study.sqlite").read_bytes()))
    run = train.main(["--algo", "revde", "--log-dir", str(root / "logs"), *TINY])
    for name, damage in DAMAGED_RUNS.items():
        copy = root / name
        copy.mkdir()
        for path in run.iterdir():
            if path.is_file():
                (copy / path.name).write_bytes(path.read_bytes())
        damage(copy)
    return root


DAMAGED_RUNS = {
    "truncated_config": lambda run: (run / "config.json").write_text('{"config": {"al'),
    "no_best_params": lambda run: (run / "best_params.npy").unlink(),
    "nan_best_params": lambda run: np.save(run / "best_params.npy", np.full(18, np.nan)),
    "no_evaluations_rows": lambda run: (run / "evaluations.csv").write_text("evaluation\n"),
}

# (command, argv with {root} for the fixture's folder, what the line must name)
MISTAKES = [
    ("train", ["--algo", "revde", *TINY, "-params", "population_size:2"], "population_size"),
    ("train", ["--algo", "ppo", *TINY, "-params", "n_envs:0"], "n_envs"),
    ("train", ["--algo", "revde", *TINY, "--log-dir", "{root}/afile"], "--log-dir"),
    ("train", ["--algo", "revde", *TINY, "--body", "C"], "has no hinge"),
    ("train", ["--algo", "revde", *TINY, "-params", "cr:2"], "cr"),
    ("train", ["--algo", "revde", *TINY, "-params", "f:'x'"], "f:'x'"),
    ("train", ["--algo", "revde", *TINY, "-params", "bounds:5"], "bounds"),
    ("train", ["--algo", "revde", *TINY, "-params", "batched:'no'"], "batched"),
    ("train", ["--algo", "revde", *TINY, "-params", "nthread:-5"], "nthread"),
    ("train", ["--algo", "cmaes", *TINY, "-params", "sigma0:-1"], "sigma0"),
    ("train", ["--algo", "cmaes", *TINY, "-params", "cma_options:5"], "cma_options"),
    ("train", ["--algo", "cmaes", *TINY, "-params", "cma_options:{'bogus':1}"], "bogus"),
    ("train", ["--algo", "ppo", *TINY, "-params", "batch_size:1"], "batch_size"),
    ("train", ["--algo", "ppo", *TINY, "-params", "gamma:'x'"], "gamma"),
    ("train", ["--algo", "revde", *TINY, "--timestep", "1e-300"], "timestep"),
    ("train", ["--algo", "revde", *TINY, "--timestep", "0.003"], "0.003"),
    ("train", ["--algo", "revde", *TINY, "--timestep", "nan"], "timestep"),
    ("train", ["--algo", "revde", *TINY, "--seed", "-1"], "--seed"),
    ("train", ["--algo", "revde", *TINY, "--robot", ""], "unknown robot ''"),
    ("train", ["--algo", "revde", *TINY, "--suite", "{root}/afile"], "--suite"),
    ("train", ["--algo", "revde", *TINY, "--suite", "{root}/bad_suite"], "a.txt"),
    ("train", ["--algo", "revde", *TINY, "--body", "C" + "[F:B0" * 100], "MAX_DEPTH"),
    ("train", ["--algo", "revde", "--evaluations", "1e3"], "--evaluations"),
    ("enjoy", ["--run", "{root}/truncated_config"], "config.json"),
    ("enjoy", ["--run", "{root}/no_best_params"], "best_params.npy"),
    ("enjoy", ["--run", "{root}/nan_best_params"], "best_params.npy has non-finite"),
    ("enjoy", ["--run", "{root}/folder"], "--run"),
    ("enjoy", ["--run", "{root}/no_best_params", "--video", "x.avi"], "--video"),
    ("plot", [], "runs"),
    ("plot", ["{root}/folder"], "evaluations.csv"),
    ("plot", ["{root}/no_evaluations_rows"], "evaluations.csv holds no evaluation"),
    ("plot", ["{root}/truncated_config", "--out", "{root}/curve.png"], "config.json"),
    ("plot", ["{root}/no_best_params", "--out", "{root}/curve.xyz"], "--out"),
    ("study", ["report", "--db", "{root}/study.sqlite", "--bootstrap", "0"], "--bootstrap"),
    ("study", ["report", "--db", "{root}/study.sqlite", "--out", "{root}/afile"], "--out"),
    ("study", ["report", "--db", "{root}/study.sqlite"], "no done runs"),
    ("study", ["report", "--db", "{root}/afile"], "afile is not an SQLite database"),
    ("study", ["status", "--db", "{root}/afile"], "afile is not an SQLite database"),
    ("study", ["gaits", "--db", "{root}/afile", "--robot", "spider"], "not an SQLite database"),
    ("study", ["gaits", "--db", "{root}/study.sqlite.gz", "--robot", "spider"], "gunzip -k"),
    ("study", ["gaits", "--db", "{root}/nothing.sqlite", "--robot", "spider"], "no database"),
    ("study", ["gaits", "--robot", "spider", "--out", "{root}/afile/g.png"], "on its way is a"),
    ("study", ["status", "--db", "{root}/study.sqlite.gz"], "gzip-compressed: `gunzip -k"),
    ("study", ["status", "--db", "{root}/study.sqlite", "--workers", "0"], "--workers"),
    ("study", ["run", "--db", "{root}/folder", "--robots", "spider"], "folder is not a file"),
    ("study", ["run", "--db", "{root}/no/such/dir.sqlite", "--robots", "spider"], "cannot be"),
    ("study", ["run", "--workers", "0"], "--workers"),
    ("study", ["run", "--suite", "{root}/bad_suite"], "a.txt"),
    ("generate", ["--out", "{root}/afile"], "--out"),
    ("generate", ["--out", "{root}/g", "--max-modules", "1000"], "--max-modules"),
    ("generate", ["--out", "{root}/g", "--speed-seconds", "1e308"], "--speed-seconds"),
    ("draw", ["--suite", "{root}/nowhere"], "--suite"),
    ("draw", ["--suite", "{root}/bad_suite", "--out", "{root}/z.png"], "a.txt"),
    ("draw", ["--columns", "0"], "--columns"),
    ("draw", ["--out", "{root}/z.xyz"], "--out"),
    ("descriptors", ["--suite", "{root}/bad_suite"], "--suite"),
    ("descriptors", ["--max-modules", "2"], "max_modules"),
    ("study", ["run", "--robots", "spider", "--timestep", "-1"], "--timestep must be in"),
    ("study", ["run", "--robots", "spider", "gekko"], "--robots: unknown robot 'gekko'; did you"),
    ("study", ["run", "--frameworks", "cpg-revde,ppo"], "unknown framework 'ppo'"),
    ("study", ["run", "--env-kwargs", "timestep:0.001"], "set it with --timestep"),
    ("generate", ["--out", "{root}/g", "--integrator", "verlet"], "unknown --integrator"),
    ("cost_table", ["--robots", "gecko,spidr"], "did you mean 'spider'?"),
    ("cost_table", ["--physics", "warp"], "--physics: unknown physics preset 'warp'"),
    ("convergence", ["--candidates", "rk4"], "--candidates: 'rk4'"),
    ("env_overhead", ["--timestep", "0"], "--timestep must be in"),
    ("population", ["--robot", "Spidr"], "--robot: unknown robot 'Spidr'"),
]


@pytest.mark.parametrize(
    ("command", "argv", "named"), MISTAKES, ids=[f"{c}-{i}" for i, (c, *_) in enumerate(MISTAKES)]
)
def test_a_mistaken_invocation_is_one_line_and_exit_status_2(places, capsys, command, argv, named):
    main = importlib.import_module(COMMANDS[command]).main
    with pytest.raises(SystemExit) as caught:
        main([arg.replace("{root}", str(places)) for arg in argv])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert caught.value.code == 2, err
    assert len(lines) == 1 and "error:" in lines[0] and named in lines[0], err


def test_the_real_command_line_prints_no_traceback():
    argv = ["--algo", "revde", *TINY, "-params", "population_size:2"]
    done = subprocess.run(
        [sys.executable, "-m", "baselines.train", *argv], capture_output=True, text=True
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip() == "train: error: -params population_size:2 must be >= 3"
