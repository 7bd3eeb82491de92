"""A study whose frameworks learn under different integrations (``--physics as-run`` with
``study run --integration``): each run is replayed, and its checkpoints scored, under its
own framework's integration and stored under that integration's name; every reader of
the own reading reads each framework's replays so, under one name for them all."""

import csv
import sqlite3

import numpy as np
import pytest

from baselines.study import __main__ as cli
from baselines.study.data import load_checkpoint_scores, load_replayed_runs, load_replays
from baselines.study.database import Database
from baselines.study.episodes import (
    integration_label,
    own_integration,
    own_integrations,
    own_reading,
)
from baselines.study.gaits import trace_gaits
from baselines.study.replay import plan, replay_study
from baselines.study.report import readings, write_report
from baselines.study.runner import StudySettings, run_study
from modbot_gym.cli import FieldError

CPG, ANN = "cpg-revde", "ann-revde"
STUDY, OWN_CPG = "euler:0.001", "euler:0.0005"  # the ANN's (the study's) and the CPG's
LABEL = f"{STUDY} ({CPG} {OWN_CPG})"
OTHER = "implicitfast:0.001"  # replayed under for every run alike
AGAINST = [OTHER]
SETTINGS = StudySettings(
    evaluations=10, physics="as-run", max_episode_steps=5, integrator="euler",
    timestep=0.001, integrations={CPG: OWN_CPG},
)  # fmt: skip


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    db = tmp_path_factory.mktemp("own") / "study.sqlite"
    run_study(db, [CPG, ANN], ["gecko"], 2, SETTINGS, workers=2, progress=False)
    replay_study(db, AGAINST, draws=3, progress=False)
    return db


def test_the_label_is_the_integration_where_every_framework_shares_it():
    assert integration_label({CPG: STUDY, ANN: STUDY}, STUDY) == STUDY
    assert integration_label({CPG: OWN_CPG, ANN: OWN_CPG}, STUDY) == OWN_CPG
    assert integration_label({CPG: OWN_CPG, ANN: STUDY}, STUDY) == LABEL
    assert integration_label({CPG: OWN_CPG, ANN: STUDY, "drl-ppo": STUDY}) == LABEL
    assert integration_label({}, STUDY) == STUDY
    with pytest.raises(FieldError, match=r"^integrations is empty"):
        integration_label({})


def test_each_run_is_replayed_under_its_frameworks_own_integration(replayed):
    with Database(replayed, readonly=True) as db:
        settings = db.settings()
        counts = db.replay_counts()[0]
        own = db.replays(own_integrations(settings, [CPG, ANN]))
        cpg_alone = db.replays({CPG: OWN_CPG})
        runs = {(r.framework, r.robot, r.repetition): r for r in db.done_runs()}
        checkpoints = db.conn.execute(
            "SELECT DISTINCT r.framework, p.integration FROM checkpoint_replays p "
            "JOIN runs r ON r.id = p.run_id ORDER BY 1"
        ).fetchall()
    assert own_integration(settings) == STUDY
    assert own_integrations(settings, [CPG, ANN]) == {CPG: OWN_CPG, ANN: STUDY}
    assert own_reading(settings, [CPG, ANN]) == (LABEL, {CPG: OWN_CPG, ANN: STUDY})
    assert own_reading(settings, [ANN]) == (STUDY, STUDY)  # one shared: the integration
    # stored under the real integrations, the CPG's at its own only, the ANN's at the study's
    assert counts == {OWN_CPG: 2, STUDY: 2, OTHER: 4}
    assert set(own) == set(runs) and set(cpg_alone) == {k for k in runs if k[0] == CPG}
    for key, run in runs.items():
        fitness, _ = own[key]
        assert len(fitness) == 4  # draw 0 and 3 perturbed
        # draw 0 is the learned best again: the run replayed under what it learned under
        assert fitness[0] == pytest.approx(run.fitness.max(), abs=1e-12)
    assert checkpoints == [(ANN, STUDY), (CPG, OWN_CPG)]
    with Database(replayed) as db:
        again = plan(db, AGAINST, 3)
    assert again.steps == 0  # resumes: nothing left
    assert again.own == {CPG: OWN_CPG, ANN: STUDY} and again.label == LABEL
    assert again.integrations == [STUDY, OWN_CPG, *AGAINST]


def test_the_own_readings_load_both_frameworks_under_their_own(replayed):
    own = own_integrations(load_replays(replayed, STUDY).settings, [CPG, ANN])
    reading = load_replays(replayed, own)
    assert reading.frameworks == [CPG, ANN] and reading.robots == ["gecko"]
    assert reading.measure.startswith(f"replayed speed ({LABEL}, mean of 3 perturbed")
    assert load_replays(replayed, STUDY).frameworks == [ANN]  # the CPG was not run there
    scores = load_checkpoint_scores(replayed)
    assert scores.integration == LABEL and scores.evaluations == (10,)
    assert set(scores.honest) == {(CPG, "gecko"), (ANN, "gecko")}
    assert readings.honest_draws(replayed, own) == 3
    data = reading  # the frameworks and settings the readings take
    found = readings.replay_integrations(replayed, data)
    assert found == {LABEL: own, OTHER: OTHER}  # none of one framework's alone
    runs = load_replayed_runs(replayed, found, 10)
    assert len(runs) == 4 and all(set(r.under) == set(found) for r in runs)
    cpg = next(r for r in runs if r.framework == CPG)
    assert cpg.under[LABEL].draw0_cm_s == pytest.approx(cpg.best_cm_s, abs=1e-9)


def test_the_report_names_both_integrations_of_the_own_reading(replayed, tmp_path):
    write_report(replayed, tmp_path, n_boot=50)
    text = (tmp_path / "report.md").read_text()
    assert f"the frameworks' own integrations, {LABEL}, and others" in text
    assert f"replayed speed ({LABEL}, mean of 3 perturbed starts" in text
    with open(tmp_path / "replays.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    assert all(np.isfinite(float(row[f"{LABEL} replayed_cm_s"])) for row in rows)
    assert f"{STUDY} replayed_cm_s" not in rows[0]  # no reading of the ANN's alone


def test_the_gaits_run_each_under_its_own_integration(replayed):
    gaits, integration = trace_gaits(replayed, "gecko", draws=1)
    assert {g.framework: g.integration for g in gaits} == {CPG: OWN_CPG, ANN: STUDY}
    assert integration == LABEL
    for gait in gaits:
        assert gait.draw0_cm_s == pytest.approx(gait.best_cm_s, abs=1e-9)
    gaits, integration = trace_gaits(replayed, "gecko", integration=OTHER, draws=1)
    assert integration == OTHER and {g.integration for g in gaits} == {OTHER}


def test_an_against_integration_that_is_one_frameworks_own_replays_the_others_only(
    replayed, tmp_path
):
    db = tmp_path / "study.sqlite"
    with sqlite3.connect(replayed) as source, sqlite3.connect(db) as copy:
        source.backup(copy)
    done = replay_study(db, [OWN_CPG], draws=3, progress=False)
    assert [key[0] for key, _ in done.missing] == [ANN, ANN]  # the CPG's are its own
    data = load_replays(db, OWN_CPG)
    assert data.frameworks == [CPG, ANN]  # now a reading of every framework
    found = readings.replay_integrations(db, data)
    assert list(found) == [LABEL, OWN_CPG, *AGAINST]


def test_a_replay_of_some_frameworks_replays_their_runs_only(replayed, tmp_path, capsys):
    db = tmp_path / "study.sqlite"
    db.write_bytes(replayed.read_bytes())  # the module's database stays as it was
    other = "implicitfast:0.002"  # as RK4 for the ANN and PPO runs of the as-run study
    done = replay_study(db, [other], draws=3, progress=False, frameworks=[ANN])
    assert {key[0] for key, _ in done.missing} == {ANN} and done.integrations[-1] == other
    with Database(db, readonly=True) as opened:
        assert {key[0] for key in opened.replays(other)} == {ANN}
    with pytest.raises(FieldError, match=r"frameworks.*no runs of 'drl-ppo'; it has cpg-revde"):
        replay_study(db, [other], draws=3, progress=False, frameworks=["drl-ppo"])
    argv = ["replay", "--db", str(db), "--against", other, "--draws", "3", "--quiet"]
    assert cli.main([*argv, "--frameworks", ANN]) == 0  # done already: nothing to replay
    assert f"replayed 0 run(s) under {STUDY}, {other}" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exit_info:
        cli.main([*argv, "--frameworks", "drl-ppo"])
    assert exit_info.value.code == 2 and "--frameworks" in capsys.readouterr().err
