"""benchmarks.replay_chaos: draw 0 is the learned episode at every scale, a bad run name
ends in one line."""

import pytest

from baselines.study.database import Database
from baselines.study.runner import StudySettings, run_study
from benchmarks import replay_chaos
from modbot_gym import speed_cm_s

SETTINGS = StudySettings(evaluations=10, physics="fast", max_episode_steps=5)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    db = tmp_path_factory.mktemp("chaos") / "study.sqlite"
    run_study(db, ["cpg-revde"], ["gecko"], 1, SETTINGS, workers=1, progress=False)
    return db


def test_every_scale_replays_the_learned_episode_as_draw_0(study, capsys):
    flags = ["--runs", "cpg-revde/gecko/0", "--scales", "1e-9", "1e-3", "--draws", "3"]
    found = replay_chaos.main(["--db", str(study), *flags])
    with Database(study, readonly=True) as db:
        best = speed_cm_s(db.done_runs()[0].fitness.max(), 1.0)
    row = found["cpg-revde/gecko/0"]
    assert set(row) == {1e-9, 1e-3} and all(len(speeds) == 3 for speeds in row.values())
    assert row[1e-9][0] == pytest.approx(best) and row[1e-3][0] == pytest.approx(best)
    assert row[1e-3][1] != row[1e-3][0]  # a start 1e-3 rad off is another episode
    out = capsys.readouterr().out
    assert "cpg-revde/gecko/0" in out and "mean of the runs" in out


@pytest.mark.parametrize(
    ("runs", "message"),
    [
        ("cpg-revde/gecko", "write framework/robot/repetition"),
        ("ann-revde/gecko/0", "no stored controller"),
    ],
)
def test_a_bad_run_ends_in_one_line(study, runs, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        replay_chaos.main(["--db", str(study), "--runs", runs])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err
