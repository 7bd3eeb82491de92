"""A study's checkpoints: stored at the right evaluation counts, replayed with the honest
score per (run, checkpoint), read for the report; a database made before they existed
(the committed study) opens, reports and resumes."""

import gzip
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from baselines import evaluate
from baselines.frameworks import DEFAULT_FRAMEWORKS
from baselines.study import __main__ as cli
from baselines.study.data import load, load_checkpoint_scores, load_replays
from baselines.study.database import Database
from baselines.study.replay import (
    learned_model,
    plan,
    policy_model,
    replay_controller,
    replay_env,
    replay_study,
    run_config,
)
from baselines.study.report import write_report
from baselines.study.report.numbers import honest_scores
from baselines.study.report.tables import Folder, honest_table
from baselines.study.runner import StudySettings, run_study
from modbot_gym import speed_cm_s

SETTINGS = StudySettings(evaluations=120, physics="fast", max_episode_steps=5)
OWN = "implicitfast:0.002"  # the fast preset's integration
ROBOT = "snake"  # whose RevDE run of this seed betters its best after evaluation 100
REVDE, PPO = ("cpg-revde", ROBOT, 0), ("drl-ppo", ROBOT, 0)
SECONDS = 5 * 0.2
#: Six runs of the paper's study (gecko and spider, repetition 0, each framework) as
#: they were committed before checkpoints and honest replays existed: the study's own
#: database of then, cut down to those runs (its schema, settings and rows untouched).
COMMITTED = Path(__file__).resolve().parents[1] / "data" / "study_before_checkpoints.sqlite.gz"
ROBOTS = ["gecko", "spider"]


def copy(db: Path, to: Path) -> Path:
    with sqlite3.connect(db) as source, sqlite3.connect(to) as target:
        source.backup(target)
    return to


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    db = tmp_path_factory.mktemp("checkpoints") / "study.sqlite"
    run_study(db, ["cpg-revde", "drl-ppo"], [ROBOT], 1, SETTINGS, workers=2, progress=False)
    return db


@pytest.fixture(scope="module")
def replayed(study, tmp_path_factory):
    db = copy(study, tmp_path_factory.mktemp("replayed") / "study.sqlite")
    replay_study(db, [], draws=3, progress=False)
    return db


def test_a_run_stores_its_controller_at_the_checkpoints(study):
    with Database(study, readonly=True) as db:
        runs = {(r.framework, r.robot, r.repetition): r.fitness for r in db.done_runs()}
        stored = {key: db.checkpoints(key) for key in (REVDE, PPO)}
        controllers = {key: db.controller(key) for key in (REVDE, PPO)}
        populations = {key: db.population(key) for key in (REVDE, PPO)}
        config, model = learned_model(db, REVDE)
    for key in (REVDE, PPO):
        assert list(stored[key]) == [100, 120]
        np.testing.assert_array_equal(stored[key][120], controllers[key])  # the final one
    # RevDE's at 100 is the best of the first 100 evaluations, which a later one beat
    fitness = runs[REVDE]
    assert fitness[:100].max() < fitness.max()
    model.policy.load_from_vector(stored[REVDE][100])
    replays, _ = replay_controller(model, config, OWN, draws=2)
    assert replays[0] == fitness[:100].max()
    # PPO's at 100 is the policy after its 10th update, the final one after the 11th
    assert not np.array_equal(stored[PPO][100], stored[PPO][120])
    members, kept = populations[REVDE]
    assert members.shape == (10, len(controllers[REVDE])) and kept[0] == fitness.max()
    assert (np.diff(kept) <= 0).all()  # best first
    np.testing.assert_array_equal(members[0], controllers[REVDE])
    assert populations[PPO] is None


def test_every_checkpoint_is_replayed_with_the_honest_score(replayed):
    with Database(replayed, readonly=True) as db:
        found = db.checkpoint_replays(OWN)
        own = db.replays(OWN)
        starts = db.replay_starts(OWN)
        config = run_config(db, REVDE)
        early = db.checkpoints(REVDE)[100]
        best_at_100 = db.done_runs()[0].fitness[:100].max()
    assert sorted(found) == [(*k, e) for k in (REVDE, PPO) for e in (100, 120)]
    for (*key, evaluation), (fitness, diverged, noise, seed) in found.items():
        assert len(fitness) == 4 and (noise, seed) == (0.01, 0) and not diverged.any()
        if evaluation == 120:  # the learned controller: its replay, reused
            np.testing.assert_array_equal(fitness, own[tuple(key)][0])
    assert starts == {REVDE: (0.01, 0), PPO: (0.01, 0)}
    fitness = found[(*REVDE, 100)][0]
    assert fitness[0] == best_at_100  # draw 0: the learned episode
    model = policy_model(config)
    model.policy.load_from_vector(early)
    score = evaluate(model, replay_env(config, OWN), 3, episode_steps=5, nthread=1)
    np.testing.assert_array_equal(speed_cm_s(fitness[1:], SECONDS), score.speeds)


def test_checkpoint_replays_resume(replayed, tmp_path):
    db_path = copy(replayed, tmp_path / "study.sqlite")
    with Database(db_path) as db:
        assert plan(db, [OWN], 3).steps == 0
        assert plan(db, [OWN], 4).checkpoints == [(REVDE, [100, 120]), (PPO, [100, 120])]
        db.conn.execute("DELETE FROM checkpoint_replays WHERE evaluation = 100 AND draw = 3")
        assert plan(db, [OWN], 3).checkpoints == [(REVDE, [100]), (PPO, [100])]
        before = db.checkpoint_replays(OWN)
    done = replay_study(db_path, [], draws=3, progress=False)
    assert done.missing == [] and done.steps == 2
    with Database(db_path, readonly=True) as db:
        after = db.checkpoint_replays(OWN)
    np.testing.assert_array_equal(after[(*PPO, 100)][0][:3], before[(*PPO, 100)][0])
    assert replay_study(db_path, [], draws=3, progress=False).steps == 0


def test_the_report_reads_the_honest_scores_at_the_checkpoints(replayed, study, tmp_path):
    scores = load_checkpoint_scores(replayed)
    assert scores.evaluations == (100, 120) and scores.draws == 3 and scores.integration == OWN
    with Database(replayed, readonly=True) as db:
        fitness = db.done_runs()[0].fitness
        stored = db.checkpoint_replays(OWN)
    honest = scores.honest["cpg-revde", ROBOT]
    assert honest.shape == (1, 2)
    expected = [speed_cm_s(stored[(*REVDE, e)][0][1:].mean(), SECONDS) for e in (100, 120)]
    np.testing.assert_allclose(honest[0], expected, rtol=1e-12)
    learned = [speed_cm_s(fitness[:100].max(), SECONDS), speed_cm_s(fitness.max(), SECONDS)]
    np.testing.assert_allclose(scores.learned["cpg-revde", ROBOT][0], learned, rtol=1e-12)
    assert load_checkpoint_scores(study) is None  # not replayed yet
    table = honest_table(honest_scores(scores), scores.draws, scores.noise)
    header, rows, md_rows = table.header, table.rows, table.md_rows
    assert [row[:3] for row in rows] == [
        [e, f, 1] for e in (100, 120) for f in ("cpg-revde", "drl-ppo")
    ]
    assert rows[0][header.index("honest_cm_s")] == pytest.approx(expected[0])
    assert md_rows[0][-1] == "0 of 3"
    report = write_report(replayed, tmp_path / "report", n_boot=20).read_text()
    assert "## Honest scores at the checkpoints" in report
    assert (tmp_path / "report" / "checkpoint_scores.csv").exists()
    # the claims judged on them: one more column of the verdicts at a glance
    summary = (tmp_path / "report" / "verdicts_summary.md").read_text().splitlines()
    assert summary[0].endswith("| replayed, implicitfast:0.002 | honest, at the checkpoints |")
    # no ANN+RevDE runs: every claim needs them; 2, 3 and 4 no replay can judge
    assert [row.split(" | ")[-2:] for row in summary[2:]] == [
        [replayed, "cannot tell |"]
        for replayed in ["cannot tell", "—", "—", "—", "cannot tell", "cannot tell",
                         "cannot tell", "cannot tell"]
    ]  # fmt: skip
    assert "**2, honest at the checkpoints.** Verdict: **cannot tell**. — the study has no " in (
        report
    )
    assert "each run's best-so-far controller at the checkpoints ([Honest scores" in report
    verdicts = (tmp_path / "report" / "checkpoint_verdicts.csv").read_text().splitlines()
    assert verdicts[0] == "number,measured,verdict,why" and len(verdicts) == 9
    # what the report calls, in one line
    text = Folder(tmp_path).table(table)
    assert "| honest score (3 starts ±0.01 rad) |" in text
    assert (tmp_path / "checkpoint_scores.csv").read_text().startswith("evaluation,framework")


# ------------------------------------------------------------- databases made before


@pytest.fixture
def committed(tmp_path):
    """Six runs of the paper's study, as committed before checkpoints were kept."""
    db = tmp_path / "committed.sqlite"
    with gzip.open(COMMITTED) as source, open(db, "wb") as target:
        shutil.copyfileobj(source, target)
    return db


def schema(db: Path) -> dict[str, str]:
    """Every table's and view's SQL, whitespace collapsed."""
    with sqlite3.connect(db) as conn:
        rows = conn.execute("SELECT name, sql FROM sqlite_master WHERE sql IS NOT NULL")
        return {name: " ".join(sql.split()) for name, sql in rows}


def test_the_committed_study_opens_reports_and_resumes(committed, tmp_path, capsys):
    before = schema(committed)
    assert "checkpoints" not in before and "noise" not in before["replays"]
    old = load_replays(committed, "euler:0.001")
    assert old.measure.endswith("(euler:0.001, mean of 4 perturbed starts, k × 1e-06 rad off)")
    settings = StudySettings(evaluations=1000, physics="paper", timestep=0.001, integrator="euler")
    summary = run_study(committed, DEFAULT_FRAMEWORKS, ROBOTS, 1, settings, progress=False)
    assert (summary.planned, summary.done_before, summary.done_now, summary.failed) == (
        6, 6, 0, 0,
    )  # fmt: skip
    after = schema(committed)
    assert {"checkpoints", "populations", "checkpoint_replays"} <= set(after)
    assert {k: v for k, v in after.items() if k not in ("replays", "runs")} == {
        **{k: v for k, v in before.items() if k not in ("replays", "runs")},
        **{k: after[k] for k in ("checkpoints", "populations", "checkpoint_replays")},
    }
    # runs gains one column at the end, its worker's load: NULL in the rows already there
    assert after["runs"] == before["runs"].replace(
        "error TEXT, UNIQUE", "error TEXT, load TEXT, UNIQUE"
    )
    again = load_replays(committed, "euler:0.001")
    for key in old.curves:  # old rows keep their meaning
        np.testing.assert_array_equal(again.curves[key], old.curves[key])
    assert again.measure == old.measure
    with Database(committed) as db:
        key = ("ann-revde", "spider", 0)
        assert db.replay_starts("euler:0.001")[key] == (None, None)
        assert db.checkpoints(key) == {} and db.population(key) is None
        todo = plan(db, ["euler:0.001", "rk4:0.0005"], 20)
        assert len(todo.missing) == 6 and todo.checkpoints == []  # old replays: redone
    assert load(committed).budget == 1000 and load_checkpoint_scores(committed) is None
    report = write_report(committed, tmp_path / "report", n_boot=20).read_text()
    assert "## Learned controllers replayed" in report
    assert cli.main(["status", "--db", str(committed), "--workers", "2"]) == 0
    line = capsys.readouterr().out.strip()
    assert "6 of 6 runs done" in line and "checkpoints:" not in line


def test_a_database_of_the_schema_before_resumes_its_runs_with_checkpoints(
    committed, tmp_path, capsys
):
    tiny = StudySettings(evaluations=10, physics="fast", max_episode_steps=5)
    db_path = tmp_path / "study.sqlite"
    run_study(db_path, ["cpg-revde"], ["gecko"], 2, tiny, workers=1, progress=False)
    # back to the schema of before: no checkpoint tables, replays without noise and seed,
    # repetition 0 replayed the old way (draw k k × 1e-6 rad off), repetition 1 not done
    with sqlite3.connect(db_path) as conn:
        for table in ("checkpoint_replays", "checkpoints", "populations"):
            conn.execute(f"DROP TABLE {table}")
        for column in ("noise", "seed"):
            conn.execute(f"ALTER TABLE replays DROP COLUMN {column}")
        conn.execute("ALTER TABLE runs DROP COLUMN load")  # added after checkpoints
        (first,) = conn.execute("SELECT id FROM runs WHERE repetition = 0").fetchone()
        (second,) = conn.execute("SELECT id FROM runs WHERE repetition = 1").fetchone()
        conn.executemany(
            "INSERT INTO replays (run_id, integration, draw, fitness, diverged) "
            "VALUES (?, ?, ?, ?, 0)",
            [(first, OWN, draw, 0.1 * draw) for draw in range(5)],
        )
        conn.execute("DELETE FROM evaluations WHERE run_id = ?", (second,))
        conn.execute("DELETE FROM controllers WHERE run_id = ?", (second,))
        conn.execute("UPDATE runs SET status = 'pending' WHERE id = ?", (second,))
    assert schema(db_path) == schema(committed)  # the committed study's, as it was made
    summary = run_study(db_path, ["cpg-revde"], ["gecko"], 2, tiny, workers=1, progress=False)
    assert (summary.done_before, summary.done_now) == (1, 1)
    with Database(db_path, readonly=True) as db:
        keys = [("cpg-revde", "gecko", k) for k in (0, 1)]
        assert [list(db.checkpoints(k)) for k in keys] == [[], [10]]
        assert db.population(keys[0]) is None and db.population(keys[1]) is not None
        assert db.replay_starts(OWN) == {keys[0]: (None, None)}
    reading = load_replays(db_path, OWN)
    assert reading.final("cpg-revde", "gecko")[0] == pytest.approx(speed_cm_s(0.25, SECONDS))
    assert cli.main(["replay", "--db", str(db_path), "--against", "rk4:0.001", "--draws", "2",
                     "--quiet"]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "replayed 2 run(s) under implicitfast:0.002, rk4:0.001, 1 checkpoint(s) of 1 " in out
    with Database(db_path, readonly=True) as db:
        assert db.replay_starts(OWN) == {key: (0.01, 0) for key in keys}  # the old ones redone
        assert list(db.checkpoint_replays(OWN)) == [(*keys[1], 10)]
