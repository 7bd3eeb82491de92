"""No command writes through a link: a symbolic link planted where an output goes is
refused in one line naming it (exit status 2), and the file it points to stays as it was.

The first table runs each command with a link at each of its outputs that a folder given
to it can hold beforehand; the second calls each writer of a run folder (which
``baselines.train`` creates new, so only a process racing it could plant a link there)
with a link at its file.
"""

from __future__ import annotations

import importlib
from types import SimpleNamespace

import numpy as np
import pytest

import baselines
from baselines import train
from baselines.callbacks import FitnessLogger
from baselines.study.database import Database
from baselines.video import write_video
from modbot_gym.files import RefusedFileError, save_figure
from tests.command_lines import COMMANDS, TINY

STUDY_TINY = ["--frameworks", "cpg-revde", "--robots", "spider", "--repetitions", "1", *TINY]
GENERATE_TINY = ["--population", "4", "--generations", "0", "--select", "2", "--offspring", "2"]
GENERATE_TINY += ["--speed-seconds", "0.2", "--random-cpgs", "1", "--neighbours", "1", "--quiet"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A finished run folder of baselines.train, and a study database of no runs."""
    root = tmp_path_factory.mktemp("links")
    with Database(root / "study.sqlite") as db:
        db.check_settings({"evaluations": 1})
    return train.main(["--algo", "revde", "--log-dir", str(root / "logs"), *TINY])


# (command, argv with {out} for the folder that holds the link, the link's name in it)
OUTPUTS = [
    ("train", ["--algo", "revde", *TINY, "--log-dir", "{out}"], "revde_cpg"),
    ("enjoy", ["--run", "{run}", "--video", "{out}/gait.gif"], "gait.gif"),
    ("enjoy", ["--run", "{run}", "--video", "{out}/gait.mp4"], "gait.mp4"),
    ("plot", ["{run}", "--out", "{out}/curve.png"], "curve.png"),
    ("study", ["report", "--db", "{db}", "--out", "{out}"], "report.md"),
    ("study", ["report", "--db", "{db}", "--out", "{out}/report"], "report"),
    ("study", ["gaits", "--robot", "spider", "--out", "{out}/g.png"], "g.png"),
    ("study", ["gaits", "--robot", "spider", "--video", "{out}/g.mp4"], "g.mp4"),
    ("study", ["status", "--db", "{out}/s.sqlite"], "s.sqlite"),
    ("study", ["run", "--db", "{out}/s.sqlite", *STUDY_TINY], "s.sqlite"),
    ("study", ["run", "--db", "{out}/s.sqlite", *STUDY_TINY], "s.sqlite-wal"),
    ("study", ["run", "--db", "{out}/s.sqlite", *STUDY_TINY], "s.sqlite-journal"),
    ("generate", ["--out", "{out}", *GENERATE_TINY], "evolution.csv"),
    ("generate", ["--out", "{out}", *GENERATE_TINY], "suite.csv"),
    ("generate", ["--out", "{out}", *GENERATE_TINY], "suite.png"),
    ("generate", ["--out", "{out}/suite", *GENERATE_TINY], "suite"),
    ("draw", ["--out", "{out}/zoo.png"], "zoo.png"),
]


@pytest.mark.parametrize(
    ("command", "argv", "name"), OUTPUTS, ids=[f"{c}-{n}" for c, _, n in OUTPUTS]
)
def test_a_link_at_an_output_of_a_command_is_refused(run, tmp_path, capsys, command, argv, name):
    victim = tmp_path / "victim"
    victim.write_text("victim")
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(victim)
    values = {"{out}": str(out), "{run}": str(run), "{db}": str(run.parents[2] / "study.sqlite")}
    for key, value in values.items():
        argv = [arg.replace(key, value) for arg in argv]
    with pytest.raises(SystemExit) as caught:
        importlib.import_module(COMMANDS[command]).main(argv)
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert caught.value.code == 2, err
    assert len(lines) == 1 and f"{out / name} is a symbolic link" in lines[0], err
    assert victim.read_text() == "victim"
    assert sorted(p.name for p in out.iterdir()) == [name]  # nothing written beside it


def _logger(path):
    """evaluations.csv opened as training starts."""
    log = FitnessLogger(path, 30.0)
    model = SimpleNamespace(logger=SimpleNamespace(output_formats=[]), num_timesteps=0)
    log.init_callback(model)
    log.on_training_start({}, {})


# What writes each file of a run folder, given the run folder and the model.
WRITERS = {
    "config.json": lambda run, model: train.write_config(run, model.config, {}, {}),
    "model.zip": lambda run, model: model.save(run / "model.zip"),
    "best_params.npy": lambda run, model: train.write_best_params(run, np.zeros(18)),
    "population.npz": lambda run, model: train.write_population(run, model),
    "checkpoints/evaluation_1.npy": lambda run, model: train.write_checkpoint(run, 1, np.zeros(18)),
    "evaluations.csv": lambda run, model: _logger(run / "evaluations.csv"),
    "best_gait.gif": lambda run, model: write_video(
        [np.zeros((4, 4, 3), np.uint8)], run / "best_gait.gif", fps=5
    ),
    "figure.png": lambda run, model: save_figure(_figure(), run / "figure.png"),
}


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    return Figure()


@pytest.mark.parametrize("name", WRITERS)
def test_a_link_in_a_run_folder_is_refused_by_its_writer(run, tmp_path, name):
    model = baselines.RevDE.load(run / "model.zip")
    model.config = train.TrainArgs(
        algo="revde", body="C[F:H0-B0]", evaluations=1, physics="fast", max_episode_steps=1
    ).config()
    victim = tmp_path / "victim"
    victim.write_text("victim")
    folder = tmp_path / "run"
    (folder / "checkpoints").mkdir(parents=True)
    (folder / name).symlink_to(victim)
    with pytest.raises(RefusedFileError, match="is a symbolic link"):
        WRITERS[name](folder, model)
    assert victim.read_text() == "victim"
