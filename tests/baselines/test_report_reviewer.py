"""The report's "What a reviewer would check": its figures are the database's, and a
partial study (short, unreplayed, without PPO) says what is not reached or recorded."""

import csv
import sqlite3

import numpy as np
import pytest

from baselines.study.database import Database
from baselines.study.report import write_report
from baselines.study.report.reviewer import AUTHORS_EARLY, EARLY
from tests.baselines.test_study import make_database

HEADING = "## What a reviewer would check\n"


def section(report: str) -> str:
    """The reviewer's section of report.md, up to the next section."""
    start = report.index(HEADING)
    end = report.find("\n## ", start + len(HEADING))
    return report[start:] if end < 0 else report[start:end]


def best_so_far(db, framework, robot, evaluation):
    """The runs' mean best-so-far speed (cm/s; 1 s episodes) at ``evaluation``, by SQL."""
    with sqlite3.connect(db) as conn:
        rows = conn.execute(
            "SELECT e.run_id, e.fitness FROM evaluations e JOIN runs r ON r.id = e.run_id "
            "WHERE r.status = 'done' AND r.framework = ? AND r.robot = ? AND e.evaluation <= ? "
            "ORDER BY e.run_id, e.evaluation",
            (framework, robot, evaluation),
        ).fetchall()
    runs = {}
    for run, fitness in rows:
        runs.setdefault(run, []).append(fitness)
    return 100.0 * np.mean([max(f) for f in runs.values()])


def test_a_short_study_has_no_scale_check_and_names_the_initialisation_evaluations(tmp_path):
    db = make_database(tmp_path / "study.sqlite", budget=30)
    with Database(db) as opened:  # as a study stores them: a model's hyperparameters
        opened.check_settings(
            {"hyperparameters/cpg-revde": {"population_size": 10, "f": 0.5, "cr": 0.9},
             "hyperparameters/ann-revde": {"population_size": 6, "f": 0.5, "cr": 0.9},
             "hyperparameters/drl-ppo": {"n_steps": 10, "n_envs": 2, "batch_size": 10}}
        )  # fmt: skip
    text = section(write_report(db, tmp_path / "report", n_boot=50).read_text())
    assert "Not reached: this study's runs have 30 evaluations, fewer than the 580" in text
    assert "1–10: random initial population" in text and "1–6: random initial" in text
    assert (
        "1–4: initial policy's episodes (its first update after n_steps × n_envs = 10 × 2 = "
        "20 steps, 4 episodes of 5 steps)" in text
    )
    assert (
        "By then ANN+RevDE has learned for 4 evaluation(s) past its first 6, DRL+PPO has "
        "learned for 6 evaluation(s) past its first 4, so the order at evaluation 10 is "
        "partly set by learning." in text
    )
    with open(tmp_path / "report" / "reviewer_early.csv") as f:
        rows = {row["framework"]: row for row in csv.DictReader(f)}
    assert {f: int(r["initial_evaluations"]) for f, r in rows.items()} == {
        "cpg-revde": 10, "ann-revde": 6, "drl-ppo": 4
    }  # fmt: skip
    robots = ["gecko", "snake", "spider"]
    for framework, row in rows.items():
        expected = np.mean([best_so_far(db, framework, r, EARLY) for r in robots])
        assert float(row["best_so_far_cm_s"]) == pytest.approx(expected, rel=1e-12)
        with sqlite3.connect(db) as conn:
            means = [
                conn.execute(
                    "SELECT 100.0 * AVG(e.fitness) FROM evaluations e JOIN runs r ON "
                    "r.id = e.run_id WHERE r.status = 'done' AND r.framework = ? AND "
                    "r.robot = ? AND e.evaluation <= ?",
                    (framework, robot, EARLY),
                ).fetchone()[0]
                for robot in robots
            ]
        assert float(row["mean_cm_s"]) == pytest.approx(np.mean(means), rel=1e-12)
    assert "no learned controller of this study is replayed yet" in text
    assert "`python -m baselines.study replay --db <database>`" in text
    assert "Not recorded for DRL+PPO: none of its 12 done runs stored its final policy" in text
    assert "`python -m benchmarks.ppo_sampling --db <database>`" in text


def test_a_study_of_580_evaluations_is_set_beside_the_authors_plots(tmp_path):
    db = make_database(tmp_path / "study.sqlite", budget=600, frameworks=("cpg-revde", "ann-revde"))
    report = write_report(db, tmp_path / "report", n_boot=50).read_text()
    text = section(report)
    assert report.index(HEADING) < report.index("## Cost")
    with open(tmp_path / "report" / "reviewer_scale.csv") as f:
        rows = {row["framework"]: row for row in csv.DictReader(f)}
    assert list(rows) == ["cpg-revde", "ann-revde"]
    at = AUTHORS_EARLY.evaluation
    for framework, row in rows.items():
        over = np.mean([best_so_far(db, framework, r, at) for r in ("gecko", "snake", "spider")])
        gecko = best_so_far(db, framework, "gecko", at)
        assert float(row["over_robots_cm_s"]) == pytest.approx(over, rel=1e-12)
        assert float(row["gecko_cm_s"]) == pytest.approx(gecko, rel=1e-12)
    cpg = rows["cpg-revde"]
    assert float(cpg["ratio"]) == pytest.approx(float(cpg["over_robots_cm_s"]) / 9.0)
    assert float(cpg["gecko_ratio"]) == pytest.approx(float(cpg["gecko_cm_s"]) / 9.0)
    assert rows["ann-revde"]["authors_over_robots"] == ""  # the authors' plots show none
    expected_row = f"| CPG+RevDE | {float(cpg['over_robots_cm_s']):.2f} | 9.00 |"
    assert expected_row in text and "DRL+PPO ≈ 18.4" in text
    assert "Not reached" not in text.split("**The early order")[0]
    # no hyperparameters stored, no PPO run
    assert "How much of it is initialisation is not recorded for CPG+RevDE, ANN+RevDE" in text
    assert "Not reached: this study has no done PPO run." in text
