"""benchmarks.kept_share: the best in learning, the honest score and their ratio, as the
database holds them; a robot filter; a bad database ends in one line."""

import sqlite3

import numpy as np
import pytest

from baselines.study.replay import replay_study
from baselines.study.runner import StudySettings, run_study
from benchmarks import kept_share

SETTINGS = StudySettings(evaluations=10, physics="fast", max_episode_steps=5)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    db = tmp_path_factory.mktemp("kept") / "study.sqlite"
    run_study(db, ["cpg-revde", "ann-revde"], ["gecko", "snake"], 1, SETTINGS, workers=2,
              progress=False)  # fmt: skip
    replay_study(db, [], draws=3, progress=False)
    return db


def sql_kept(db, framework, robots):
    """The means of the best and of the perturbed draws, straight from the tables."""
    runs = "SELECT id, robot FROM runs WHERE framework = ? AND status = 'done'"
    top = "SELECT MAX(fitness) FROM evaluations WHERE run_id = ?"
    draws = "SELECT fitness FROM replays WHERE run_id = ? AND draw > 0"
    with sqlite3.connect(db) as conn:
        ids = [i for i, robot in conn.execute(runs, (framework,)) if robot in robots]
        best = [conn.execute(top, (i,)).fetchone()[0] for i in ids]
        honest = [np.mean([f for (f,) in conn.execute(draws, (i,))]) for i in ids]
    return len(ids), 100 * np.mean(best), 100 * np.mean(honest)  # 1 s episodes: m -> cm/s


def test_the_shares_are_the_tables_means_and_the_robots_filter_them(study, capsys):
    (found,) = kept_share.main([str(study)])
    assert found["physics"] == "fast" and found["integration"] == "implicitfast:0.002"
    for framework in ("cpg-revde", "ann-revde"):
        runs, best, honest, kept = found["frameworks"][framework]
        expected = sql_kept(study, framework, {"gecko", "snake"})
        assert (runs, best, honest) == pytest.approx(expected)
        assert kept == pytest.approx(honest / best)
    (only,) = kept_share.main([str(study), "--robots", "snake"])
    assert only["frameworks"]["cpg-revde"][:3] == pytest.approx(
        sql_kept(study, "cpg-revde", {"snake"})
    )
    out = capsys.readouterr().out
    assert "share kept on snake:" in out and "CPG+RevDE" in out and "kept " in out


def test_a_missing_database_ends_in_one_line_with_status_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        kept_share.main([str(tmp_path / "none.sqlite")])
    assert exit_info.value.code == 2
    assert "no database" in capsys.readouterr().err
