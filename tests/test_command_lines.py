"""Every command line: a mistaken invocation is one line naming the flag or file, exit 2.

The table runs each command's ``main(argv)`` in this process and catches its
``SystemExit``, within :data:`SECONDS` (nothing is refused after the work has begun);
its doctored run folders are FIFOs, oversized or deeply nested files, and config values
out of bounds. Three cases run a real ``python -m`` subprocess, to see that no
traceback reaches the terminal and that a would-be hang is not one.
"""

from __future__ import annotations

import gzip
import importlib
import json
import os
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from baselines import enjoy, train
from baselines.archive import MAX_STATE_BYTES
from baselines.study.database import Database
from tests.command_lines import COMMANDS, TINY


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
    train.main(["--algo", "ppo", "--log-dir", str(root / "logs"), *TINY[:-1], "10"])
    for name, damage in DAMAGED_RUNS.items():
        copy = root / name
        copy.mkdir()
        for path in run.iterdir():
            if path.is_file():
                (copy / path.name).write_bytes(path.read_bytes())
        damage(copy)
    return root


def _edit_config(edit):
    """A damage that rewrites config.json by ``edit(written)``."""

    def damage(run):
        written = json.loads((run / "config.json").read_text())
        edit(written)
        (run / "config.json").write_text(json.dumps(written))

    return damage


def _fifo(name):
    """A damage that puts a FIFO, which blocks whoever opens it, in place of ``name``."""

    def damage(run):
        (run / name).unlink()
        os.mkfifo(run / name)

    return damage


def _model_state(state: bytes):
    """A damage that replaces model.zip's state.json by ``state`` (compressed)."""

    def damage(run):
        with zipfile.ZipFile(run / "model.zip") as archive:
            params = archive.read("params.npz")
        with zipfile.ZipFile(run / "model.zip", "w", zipfile.ZIP_DEFLATED) as archive:
            archive.writestr("state.json", state)
            archive.writestr("params.npz", params)

    return damage


DAMAGED_RUNS = {
    "truncated_config": lambda run: (run / "config.json").write_text('{"config": {"al'),
    "no_best_params": lambda run: (run / "best_params.npy").unlink(),
    "nan_best_params": lambda run: np.save(run / "best_params.npy", np.full(18, np.nan)),
    "no_evaluations_rows": lambda run: (run / "evaluations.csv").write_text("evaluation\n"),
    "ran_5": _edit_config(lambda written: written.update(ran=5)),
    "ran_status": _edit_config(lambda written: written.update(ran={"status": ["x"]})),
    "long_episodes": _edit_config(
        lambda written: written["config"].update(max_episode_steps=1_000_000_000)
    ),
    "deep_config": lambda run: (run / "config.json").write_text("[" * 100_000),
    "deep_state": _model_state(b"[" * 100_000),
    "huge_state": _model_state(b" " * (MAX_STATE_BYTES + 1)),
    "fifo_config": _fifo("config.json"),
    "fifo_model": _fifo("model.zip"),
    "fifo_best_params": _fifo("best_params.npy"),
}
#: The longest a mistaken invocation may take, s: each is refused before any work.
SECONDS = 10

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
    ("train", ["--algo", "revde", *TINY, "--robot", ""], "--robot: unknown robot ''"),
    ("train", ["--algo", "revde", *TINY, "--suite", "{root}/afile"], "--suite"),
    ("train", ["--algo", "revde", *TINY, "--suite", "{root}/bad_suite"], "a.txt"),
    ("train", ["--algo", "revde", *TINY, "--body", "C" + "[F:B0" * 100], "MAX_DEPTH"),
    ("train", ["--algo", "revde", "--evaluations", "1e3"], "--evaluations"),
    ("train", ["--algo", "revde", *TINY, "-params", "f:1e999"], "f:inf must be finite"),
    ("train", ["--algo", "revde", *TINY, "-params", "bounds:(1,-1)"], "low < high"),
    ("train", ["--algo", "revde", *TINY, "-params", "bounds:('a','b')"], "two finite numbers"),
    ("train", ["--algo", "revde", *TINY, "-params", "device:'bogus'"], "no torch device"),
    ("train", ["--algo", "revde", *TINY, "-params", "verbose:'x'"], "verbose:'x' must be an int"),
    ("train", ["--algo", "revde", *TINY, "-params", "population_size:100000000"], "<= 10000"),
    (
        "train",
        [
            "--algo",
            "revde",
            "--policy",
            "ann",
            *TINY,
            "-params",
            "policy_kwargs:dict(hidden_width=-1)",
        ],
        "RevDE refuses them: Trying to create tensor with negative dimension",
    ),
    (
        "train",
        ["--algo", "revde", *TINY, "-params", "policy_kwargs:dict(integrator='bogus')"],
        "integrator must be 'expm' or 'rk4', got 'bogus'",
    ),
    (
        "train",
        ["--algo", "ppo", *TINY[:-1], "10", "-params", "policy_kwargs:dict(hidden_width=-1)"],
        "PaperPPO refuses them",
    ),
    (
        "train",
        ["--algo", "cmaes", *TINY, "-params", "cma_options:dict(popsize=-3)"],
        "cma_options popsize: set it with -params popsize:",
    ),
    ("train", ["--algo", "cmaes", *TINY, "-params", "popsize:2"], "popsize:2 must be >= 3"),
    (
        "train",
        ["--algo", "cmaes", *TINY, "-params", "cma_options:dict(CMA_mu=-5)"],
        "CMAES refuses them: number of weights must be >=2",
    ),
    (
        "train",
        ["--algo", "revde", *TINY, "--max-episode-steps", "100000000000000"],
        "--max-episode-steps must be in [1, 18000]",
    ),
    ("train", ["--algo", "revde", "--evaluations", "10000000"], "[1, 1000000]"),
    ("train", ["--algo", "revde", *TINY, "--suite", ""], "--suite '' names no folder"),
    ("train", ["--algo", "revde", *TINY, "--name", "a\nb"], "--name 'a\\nb' must be a plain"),
    ("train", ["--algo", "revde", *TINY, "--name", ".hidden"], "must be a plain folder name"),
    ("enjoy", ["--run", "{root}/truncated_config"], "config.json"),
    ("enjoy", ["--run", "{root}/no_best_params"], "best_params.npy"),
    ("enjoy", ["--run", "{root}/nan_best_params"], "best_params.npy has non-finite"),
    ("enjoy", ["--run", "{root}/folder"], "--run"),
    ("enjoy", ["--run", "{root}/no_best_params", "--video", "x.avi"], "--video"),
    ("enjoy", ["--run", "{root}/no_best_params", "--video", ""], "--video must end in"),
    ("enjoy", ["--run", "{root}/no_best_params", "--video", "/proc/g.gif"], "cannot write in"),
    ("enjoy", ["--run", "{root}/no_best_params", "--draws", "100000000"], "[2, 10000]"),
    ("enjoy", ["--run", "{root}/ran_5"], "'ran' must be a JSON object, got 5"),
    ("enjoy", ["--run", "{root}/ran_status"], "'ran' status ['x'] is not one of"),
    ("enjoy", ["--run", "{root}/long_episodes"], "max_episode_steps must be in [1, 18000]"),
    ("enjoy", ["--run", "{root}/deep_config"], "nests deeper than 32 levels"),
    ("enjoy", ["--run", "{root}/deep_state"], "state.json nests deeper than 32 levels"),
    ("enjoy", ["--run", "{root}/huge_state"], "more than a model's 16777216"),
    ("enjoy", ["--run", "{root}/fifo_config"], "config.json is not a regular file"),
    ("enjoy", ["--run", "{root}/fifo_model"], "model.zip is not a regular file"),
    ("enjoy", ["--run", "{root}/fifo_best_params"], "best_params.npy is not a regular file"),
    ("plot", [], "runs"),
    ("plot", ["{root}/folder"], "evaluations.csv"),
    ("plot", ["{root}/no_evaluations_rows"], "evaluations.csv holds no evaluation"),
    ("plot", ["{root}/truncated_config", "--out", "{root}/curve.png"], "config.json"),
    ("plot", ["{root}/no_best_params", "--out", "{root}/curve.xyz"], "--out"),
    ("study", ["report", "--db", "{root}/study.sqlite", "--bootstrap", "0"], "--bootstrap"),
    (
        "study",
        ["report", "--db", "{root}/study.sqlite", "--bootstrap", "1000000000"],
        "--bootstrap must be in [1, 1000000]",
    ),
    ("study", ["replay", "--db", "{root}/study.sqlite", "--threads", "100000000"], "[1, 1024]"),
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
    ("study", ["run", "--repetitions", "100000000"], "--repetitions must be in [1, 1000]"),
    ("study", ["run", "--workers", "100000000"], "--workers must be in [1, 4096]"),
    ("study", ["run", "--max-episode-steps", "100000000000000"], "[1, 18000]"),
    ("study", ["run", "--evaluations", "100000000000000"], "[1, 1000000]"),
    ("study", ["run", "--suite", "{root}/bad_suite"], "a.txt"),
    ("generate", ["--out", "{root}/afile"], "--out"),
    ("generate", ["--out", ""], "--out '' names no folder"),
    ("generate", ["--out", "{root}/g", "--population", "100000000"], "[2, 20000]"),
    ("generate", ["--out", "{root}/g", "--random-cpgs", "100000000"], "--random-cpgs"),
    ("generate", ["--out", "/proc/suite"], "cannot write in /proc"),
    ("generate", ["--out", "{root}/g", "--max-modules", "1000"], "--max-modules"),
    ("generate", ["--out", "{root}/g", "--speed-seconds", "1e308"], "--speed-seconds"),
    ("draw", ["--suite", "{root}/nowhere"], "--suite"),
    ("draw", ["--suite", "{root}/bad_suite", "--out", "{root}/z.png"], "a.txt"),
    ("draw", ["--columns", "0"], "--columns"),
    ("draw", ["--columns", "1000000"], "--columns must be in [1, 20]"),
    ("draw", ["--out", "/proc/x.png"], "cannot write in /proc"),
    ("draw", ["--out", ""], "--out  must end in"),
    ("plot", ["{root}/no_best_params", "--out", "/proc/x.png"], "cannot write in /proc"),
    ("study", ["report", "--db", "{root}/study.sqlite", "--out", ""], "names no folder"),
    ("study", ["gaits", "--robot", "spider", "--out", "/proc/g.png"], "cannot write in /proc"),
    (
        "study",
        ["gaits", "--db", "{root}/study.sqlite", "--robot", "spider", "--draws", "100000000"],
        "--draws must be in [1, 10000]",
    ),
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
    start = time.perf_counter()
    with pytest.raises(SystemExit) as caught:
        main([arg.replace("{root}", str(places)) for arg in argv])
    seconds = time.perf_counter() - start
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert caught.value.code == 2, err
    assert len(lines) == 1 and "error:" in lines[0] and named in lines[0], err
    assert seconds < SECONDS, f"{seconds:.1f} s before the refusal"


def test_every_command_prints_its_exit_as_it_ends():
    # an ArgumentError or Interrupted prints nothing where it is raised: the @command
    # wrapper of main prints its line
    root = Path(__file__).resolve().parents[1]
    packages = ("modbot_gym", "baselines", "zoo", "benchmarks", "docs_hooks")
    for path in sorted(p for package in packages for p in (root / package).rglob("*.py")):
        source = path.read_text()
        if "from modbot_gym.cli import" in source and "\ndef main(" in source:
            assert "\n@command\ndef main(" in source, path


def test_a_run_of_one_step_episodes_is_replayed(places):
    # PPO learned it with 10 environments; a replay has one, whose rollout of one step
    # no PPO takes (its batch_size must be > 1): the replay's model has a rollout of its own.
    run = places / "logs" / "ppo_drl" / "Spider_1"
    assert enjoy.main(["--run", str(run)]) == pytest.approx(
        json.loads((run / "config.json").read_text())["ran"]["deterministic_speed_cm_s"]
    )


def test_the_real_command_line_prints_no_traceback():
    argv = ["--algo", "revde", *TINY, "-params", "population_size:2"]
    done = subprocess.run(
        [sys.executable, "-m", "baselines.train", *argv], capture_output=True, text=True
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr
    message = "train: error: -params population_size:2 must be >= 3 and <= 10000"
    assert done.stderr.strip() == message


@pytest.mark.parametrize(
    ("module", "argv", "named"),
    [
        ("baselines.enjoy", ["--run", "{root}/fifo_model"], "not a regular file"),
        ("zoo.draw", ["--columns", "1000000"], "--columns"),
    ],
    ids=["enjoy-fifo", "draw-columns"],
)
def test_a_would_be_hang_is_one_line_from_the_real_command_line(places, module, argv, named):
    argv = [arg.replace("{root}", str(places)) for arg in argv]
    done = subprocess.run(
        [sys.executable, "-m", module, *argv], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and named in done.stderr
