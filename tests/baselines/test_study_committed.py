"""The paper's study as committed (``docs/study/study.sqlite.gz``, 300 runs) still loads,
reports and resumes with this version of the study: its settings, its runs and what they
learned read back, ``study status`` counts it, its report's efficacy table and verdicts
come out as committed, and ``study run`` with its settings finds every run done."""

import csv
import gzip
import shutil
from pathlib import Path

import numpy as np
import pytest

from baselines.frameworks import DEFAULT_FRAMEWORKS
from baselines.study import __main__ as cli
from baselines.study.data import load, load_replays
from baselines.study.database import SCHEMA_VERSION, Database
from baselines.study.report import write_report
from baselines.study.runner import StudySettings, run_study
from modbot_gym import SUITE

DOCS = Path(__file__).resolve().parents[2] / "docs" / "study"
#: The settings the committed study was run with (its meta table says the same).
SETTINGS = StudySettings(evaluations=1000, physics="paper", timestep=0.001, integrator="euler")
REPETITIONS = 5


@pytest.fixture
def committed(tmp_path):
    """A copy of the committed study, uncompressed."""
    db = tmp_path / "study.sqlite"
    with gzip.open(DOCS / "study.sqlite.gz") as source, open(db, "wb") as target:
        shutil.copyfileobj(source, target)
    return db


def test_the_committed_study_reads_back(committed):
    with Database(committed, readonly=True) as db:
        settings = db.settings()
        runs = db.done_runs()
        key = ("drl-ppo", "spider", 3)
        controller = db.controller(key)
        table = db.run_table()
        loads = db.done_loads()  # its runs were done before the load was recorded
    assert loads == []
    assert settings["schema_version"] == SCHEMA_VERSION
    assert (settings["evaluations"], settings["physics"], settings["max_episode_steps"]) == (
        1000, "paper", 150,
    )  # fmt: skip
    assert (settings["integrator"], settings["timestep"], settings["episode_seconds"]) == (
        "euler", 0.001, 30.0,
    )  # fmt: skip
    bodies = sorted(k.removeprefix("body/") for k in settings if k.startswith("body/"))
    assert bodies == sorted(SUITE)
    assert {f"hyperparameters/{f}" for f in DEFAULT_FRAMEWORKS} <= set(settings)
    assert len(table) == len(runs) == len(DEFAULT_FRAMEWORKS) * len(SUITE) * REPETITIONS
    assert {row[3] for row in table} == {"done"}
    assert all(len(run.fitness) == 1000 and run.seconds > 0 for run in runs)
    ppo = next(r for r in runs if (r.framework, r.robot, r.repetition) == key)
    assert controller is not None and len(controller) == ppo.num_params


def test_study_status_counts_the_committed_study(committed, capsys):
    assert cli.main(["status", "--db", str(committed)]) == 0
    line = capsys.readouterr().out
    assert line.startswith(
        f"{committed}: 300 of 300 runs done (cpg-revde 100, ann-revde 100, drl-ppo 100), "
        "0 running, 0 failed; repetitions complete: 5 of 5; "
    )
    assert "replayed: 300 under euler:0.001, 300 under rk4:0.0005" in line


def test_the_committed_study_reports_its_committed_efficacy(committed):
    data = load(committed)
    assert data.budget == 1000 and data.frameworks == list(DEFAULT_FRAMEWORKS)
    assert data.robots == list(SUITE) and data.left_out == []
    with open(DOCS / "efficacy.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(DEFAULT_FRAMEWORKS) * len(SUITE)
    for row in rows:
        assert data.efficacy(row["framework"], row["robot"]) == pytest.approx(
            float(row["mean_cm_s"]), rel=1e-12
        )
    replayed = load_replays(committed, "rk4:0.0005")
    assert replayed is not None and replayed.robots == list(SUITE)


def test_the_committed_studys_verdicts_come_out_as_committed(committed, tmp_path):
    """It stored no checkpoints, so its verdicts at a glance have no column "honest, at
    the checkpoints", and every reading's verdicts are those committed."""
    report = write_report(committed, tmp_path / "report")  # the committed n_boot and seed
    for name in ("verdicts_summary", "verdicts", "verdicts_without", "replay_verdicts"):
        for ext in ("md", "csv"):
            made = (report.parent / f"{name}.{ext}").read_text()
            assert made == (DOCS / f"{name}.{ext}").read_text(), f"{name}.{ext}"
    assert "honest, at the checkpoints" not in report.read_text()


def test_the_committed_study_resumes_with_every_run_done(committed):
    with Database(committed, readonly=True) as db:
        before = {(r.framework, r.robot, r.repetition): r.fitness for r in db.done_runs()}
    summary = run_study(
        committed, DEFAULT_FRAMEWORKS, "all", REPETITIONS, SETTINGS, workers=1, progress=False
    )
    assert (summary.planned, summary.done_before, summary.done_now, summary.failed) == (
        300, 300, 0, 0,
    )  # fmt: skip
    with Database(committed, readonly=True) as db:
        after = {(r.framework, r.robot, r.repetition): r.fitness for r in db.done_runs()}
        assert db.checkpoint_counts() == (0, 0)  # tables added on opening, no rows
    assert after.keys() == before.keys()
    for key, fitness in before.items():
        np.testing.assert_array_equal(after[key], fitness)
