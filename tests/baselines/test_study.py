"""The study: a killed run resumes without duplicates, the report matches the database,
Ray gives the local fitness, a database with other settings is refused."""

import csv
import json
import os
import re
import signal
import socket
import sqlite3
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as scipy_stats

from baselines import train
from baselines.study import __main__ as cli
from baselines.study import report as report_module
from baselines.study import stats
from baselines.study.database import Database, driver_id
from baselines.study.episodes import own_integration
from baselines.study.report.numbers import busy_seconds
from baselines.study.runner import (
    StudySettings,
    plan_runs,
    run_seed,
    run_study,
    study_settings,
    train_config,
)
from modbot_gym import speed_cm_s
from modbot_gym.model import resolve_physics
from modbot_gym.task import CONTROL_PERIOD

TINY = ["--evaluations", "10", "--max-episode-steps", "5", "--physics", "fast"]
TINY_SETTINGS = StudySettings(evaluations=10, physics="fast", max_episode_steps=5)


def query(db, sql, *args):
    with sqlite3.connect(db) as conn:
        return conn.execute(sql, args).fetchall()


def test_run_seeds_are_a_stable_hash_of_framework_robot_and_repetition():
    assert run_seed("cpg-revde", "spider", 0) == 1697464585  # sha256, not the salted hash()
    seeds = {run_seed(f, r, k) for f in ("cpg-revde", "drl-ppo") for r in "ab" for k in range(3)}
    assert len(seeds) == 12 and all(0 <= s < 2**31 for s in seeds)


def test_a_killed_study_resumes_with_every_run_done_exactly_once(tmp_path):
    db = tmp_path / "study.sqlite"
    argv = [sys.executable, "-m", "baselines.study", "run", "--frameworks", "cpg-revde",
            "--robots", "spider,gecko", "--repetitions", "2", "--workers", "1", "--db", str(db),
            "--quiet", *TINY]  # fmt: skip
    first = subprocess.Popen(argv, start_new_session=True, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    done = 0
    while first.poll() is None and time.monotonic() < deadline:
        if db.exists():
            try:
                done = query(db, "SELECT COUNT(*) FROM runs WHERE status = 'done'")[0][0]
            except sqlite3.OperationalError:  # the schema is being made
                done = 0
            if done >= 1:
                os.killpg(first.pid, signal.SIGKILL)  # the driver and its workers
                break
        time.sleep(0.02)
    first.wait()
    assert first.returncode == -signal.SIGKILL, first.stderr.read().decode()
    statuses = dict(query(db, "SELECT status, COUNT(*) FROM runs GROUP BY status"))
    assert 1 <= statuses["done"] < 4 and sum(statuses.values()) == 4
    kept = query(db, "SELECT e.* FROM evaluations e JOIN runs r ON r.id = e.run_id ORDER BY 1, 2")
    unfinished_rows = query(
        db, "SELECT COUNT(*) FROM evaluations e JOIN runs r ON r.id = e.run_id "
        "WHERE r.status != 'done'"
    )  # fmt: skip
    assert unfinished_rows == [(0,)]  # evaluations land only with the 'done' status

    second = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert second.returncode == 0, second.stderr
    assert "4 of 4 runs done" in second.stdout
    runs = query(db, "SELECT framework, robot, repetition, status, seed FROM runs ORDER BY 2, 3")
    assert [r[1:4] for r in runs] == [
        ("gecko", 0, "done"), ("gecko", 1, "done"), ("spider", 0, "done"), ("spider", 1, "done")
    ]  # fmt: skip
    assert all(seed == run_seed(f, r, k) for f, r, k, _, seed in runs)
    counts = query(
        db, "SELECT COUNT(*), COUNT(DISTINCT evaluation), MIN(evaluation), MAX(evaluation) "
        "FROM evaluations GROUP BY run_id"
    )  # fmt: skip
    assert counts == [(10, 10, 1, 10)] * 4  # RevDE: one generation of 10
    after = query(db, "SELECT e.* FROM evaluations e JOIN runs r ON r.id = e.run_id ORDER BY 1, 2")
    assert set(kept) <= set(after)  # the runs done before the kill were kept, not redone


def make_database(path, budget=30, frameworks=("cpg-revde", "ann-revde", "drl-ppo")):
    """3 frameworks (or those of ``frameworks``) x 3 robots x 4 repetitions of invented
    fitness; one run overshoots the budget, one diverged once, one failed run has none."""
    rng = np.random.default_rng(1)
    with Database(path) as db:
        db.check_settings(
            {"evaluations": budget, "physics": "fast", "max_episode_steps": 5,
             "episode_seconds": 1.0}
        )  # fmt: skip
        scales = {"cpg-revde": 0.05, "ann-revde": 0.15, "drl-ppo": 0.1}
        frameworks = {f: scales[f] for f in frameworks}
        robots = ["gecko", "snake", "spider"]
        db.plan(
            (f, r, k, run_seed(f, r, k), "{}") for f in frameworks for r in robots for k in range(5)
        )
        for f, scale in frameworks.items():
            for i, r in enumerate(robots):
                for k in range(4):
                    n = budget + (10 if (f, r, k) == ("ann-revde", "snake", 0) else 0)
                    fitness = rng.gamma(2.0, scale * (1 + i), n)
                    if (f, r, k) == ("cpg-revde", "gecko", 0):
                        fitness[0] = 0.0  # a diverged evaluation
                    assert db.claim((f, r, k), "test", 60.0) == "claimed"
                    db.record_done(
                        (f, r, k), "test", fitness=fitness,
                        timesteps=5 * np.arange(1, n + 1), num_params=100 * (i + 1) * len(f),
                        hyperparameters={}, versions={"numpy": np.__version__}, host="test",
                        started_at=0.0, finished_at=1.0,
                    )  # fmt: skip
                db.claim((f, r, 4), "test", 60.0)
                db.record_failed((f, r, 4), "test", "RuntimeError: invented", retry=False)
    return path


REPORT_FILES = [
    "report.md", "best_so_far.png", "best_so_far_per_robot.png", "boxplots.png",
    "aggregate.png", "params_vs_fitness.png",
    *(f"{name}.{ext}" for ext in ("csv", "md") for name in (
        "checkpoints", "efficacy", "pairwise_tests", "friedman", "iqm",
        "probability_of_improvement", "efficiency", "robustness", "interval_widths",
        "regression", "verdicts", "cost",
    )),
]  # fmt: skip


def test_the_report_writes_every_file_and_its_efficacy_is_the_sql_mean_best(tmp_path):
    db = make_database(tmp_path / "study.sqlite")
    out = tmp_path / "report"
    assert cli.main(["report", "--db", str(db), "--out", str(out), "--bootstrap", "200"]) == 0
    for name in REPORT_FILES:
        assert (out / name).is_file() and (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    for name in REPORT_FILES:
        if name.endswith((".png", ".csv")):
            assert f"({name})" in report, name

    with open(out / "efficacy.csv") as f:
        table = {(row["framework"], row["robot"]): row for row in csv.DictReader(f)}
    expected = query(
        db, "SELECT r.framework, r.robot, COUNT(*), AVG(best), MAX(r.num_params) FROM runs r "
        "JOIN (SELECT run_id, 100.0 * MAX(fitness) / 1.0 AS best FROM evaluations "
        "WHERE evaluation <= 30 GROUP BY run_id) b ON b.run_id = r.id "
        "WHERE r.status = 'done' GROUP BY r.framework, r.robot"
    )  # fmt: skip
    assert len(table) == len(expected) == 9
    for framework, robot, n, mean, num_params in expected:
        row = table[framework, robot]
        assert int(row["repetitions"]) == n == 4
        assert float(row["mean_cm_s"]) == pytest.approx(mean, rel=1e-12)
        assert int(row["num_params"]) == num_params
        means = {f: float(table[f, r]["mean_cm_s"]) for f, r in table if r == robot}
        assert (row["best"] == "True") == (framework == max(means, key=means.get))
    with open(out / "iqm.csv") as f:
        for row in csv.DictReader(f):
            assert 0 <= float(row["ci95_low"]) <= float(row["iqm"]) <= float(row["ci95_high"]) <= 1
    with open(out / "cost.csv") as f:  # every run took its worker 1 s
        cost = {row["framework"]: row for row in csv.DictReader(f)}
    assert {f: (int(r["runs"]), float(r["core_hours"])) for f, r in cost.items()} == {
        f: (12, 12 / 3600) for f in ("cpg-revde", "ann-revde", "drl-ppo")
    }
    assert "0.0 h, 36.00 runs at a time on average" in report  # all 36 ran from 0 s to 1 s
    assert "The machine's load was not recorded" in report  # its runs stored none
    with open(out / "verdicts.csv") as f:
        found = list(csv.DictReader(f))
    assert [int(v["number"]) for v in found] == list(range(1, 9))
    assert {v["verdict"] for v in found} == {"cannot tell (budget)"}  # 30 of 1000 evaluations
    with open(out / "verdicts_summary.csv") as f:  # no replays: the learning's best alone
        glance = list(csv.DictReader(f))
    assert [(r["number"], r["learning's best"]) for r in glance] == [
        (v["number"], v["verdict"]) for v in found
    ]
    assert list(glance[0]) == ["number", "claim", "learning's best"]
    assert report.startswith("# Controller") and "\n## Verdicts at a glance\n" in report
    assert "CPG+RevDE 1 of 360, ANN+RevDE 0 of 360, DRL+PPO 0 of 360 (on gecko)." in report
    assert "Preliminary: 3 of 20 robots, 4 repetitions a robot (under 5), 30 of 1000" in report


def test_status_counts_the_runs_and_projects_the_rest_from_their_own_times(tmp_path, capsys):
    db = make_database(tmp_path / "study.sqlite")
    assert cli.main(["status", "--db", str(db), "--workers", "3"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith(f"{db}: 36 of 45 runs done (")
    assert "cpg-revde 12, ann-revde 12, drl-ppo 12), 0 running, 9 failed" in line
    assert "repetitions complete: 4 of 5, repetition 4: 0 of 3 robots complete, 0 of 9 runs" in line
    assert "(1 s a run); to go: about 0.0 core-hours, 3 s on 3 workers." in line
    with sqlite3.connect(db) as conn:  # repetition 4 part-way: gecko's 3 runs and 1 more
        conn.execute(
            "UPDATE runs SET status = 'done', started_at = 0, finished_at = 1 WHERE "
            "repetition = 4 AND (robot = 'gecko' OR (robot = 'snake' AND framework = 'drl-ppo'))"
        )
    assert cli.main(["status", "--db", str(db), "--workers", "3"]) == 0
    line = capsys.readouterr().out.strip()
    assert "repetition 4: 1 of 3 robots complete, 4 of 9 runs done;" in line
    with sqlite3.connect(db) as conn:  # every run done: the cost in all, nothing to go
        conn.execute("UPDATE runs SET status = 'done', started_at = 0, finished_at = 1")
    assert cli.main(["status", "--db", str(db), "--workers", "3"]) == 0
    line = capsys.readouterr().out.strip()
    assert "0 failed; repetitions complete: 5 of 5; 0.0 core-hours in all (1 s a run)." in line
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["status", "--db", str(tmp_path / "none.sqlite")])
    assert exit_info.value.code == 2 and "no database" in capsys.readouterr().err


def test_status_tells_the_runs_whose_driver_is_gone(tmp_path, capsys):
    db = make_database(tmp_path / "study.sqlite")
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    owners = {
        "gecko": (driver_id(), 600.0),  # this live process
        "snake": (f"{socket.gethostname()}:{gone}:dead", 600.0),  # a dead driver of this host
        "spider": ("elsewhere:1:lapsed", -1.0),  # another host's, its lease run out
    }
    with Database(db) as opened:
        keys = [("cpg-revde", robot, 4) for robot in owners]
        opened.restart_failed(keys)
        for key in keys:
            assert opened.claim(key, *owners[key[1]]) == "claimed"
        assert opened.abandoned() == 2
    cli.main(["status", "--db", str(db)])
    line = capsys.readouterr().out
    assert "3 running (2 of them abandoned: `study run` takes them over), 6 failed" in line


def test_the_wall_time_is_the_union_of_the_runs_spans():
    assert busy_seconds([(5.0, 6.0), (0.0, 2.0), (1.0, 3.0)]) == 4.0
    assert busy_seconds([(0.0, 10.0), (1.0, 2.0)]) == 10.0
    assert busy_seconds([]) == 0.0


def test_statistics_agree_with_their_textbook_definitions():
    np.testing.assert_allclose(stats.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    x, y = np.array([3.0, 1.0, 4.0, 1.5]), np.array([1.0, 2.0, 0.5])
    u = scipy_stats.mannwhitneyu(x, y).statistic
    assert stats.mann_whitney(x, y)[0] == u and stats.mann_whitney(x[:1], x[:1]) == (0.5, 1.0)
    point, low, high = stats.probability_of_improvement([x, x], [y, y], n_boot=100)
    assert point == pytest.approx(u / (len(x) * len(y))) and low <= point <= high
    assert stats.iqm(np.arange(8.0)) == pytest.approx(3.5)  # the mean of 2, 3, 4, 5
    assert stats.nemenyi_critical_difference(3, 20) == pytest.approx(
        2.343 * np.sqrt(12 / 120), 1e-3
    )
    assert stats.evaluations_to_reach(np.array([1.0, 2.0, 3.0]), 2.0) == 2


def test_the_tests_on_rows_give_what_each_row_alone_gives():
    rng = np.random.default_rng(0)
    x, y = rng.integers(0, 6, (200, 5)).astype(float), rng.integers(0, 6, (200, 4)).astype(float)
    x[:50] += rng.random((50, 5))  # rows without ties: scipy's exact p, not the asymptotic
    y[:50] += rng.random((50, 4))
    x[-1], y[-1] = 2.0, 2.0  # all equal
    u, p = stats.mann_whitney_rows(x, y)
    alone = [scipy_stats.mannwhitneyu(a, b) for a, b in zip(x[:-1], y[:-1])]
    assert u[:-1].tolist() == [r.statistic for r in alone] and u[-1] == 10.0
    assert p[:-1].tolist() == [r.pvalue for r in alone] and p[-1] == 1.0
    batch = scipy_stats.mannwhitneyu(x[[0, 60]], y[[0, 60]], axis=1).pvalue  # row 60 has ties
    assert batch[0] != p[0]  # so one batch gives row 0 the asymptotic p
    rows = np.array([[0.01, 0.04, 0.03], [0.5, 0.01, 0.2]])
    np.testing.assert_allclose(stats.holm(rows), [stats.holm(r) for r in rows])


def test_ray_gives_the_same_fitness_as_local_worker_processes(tmp_path):
    pytest.importorskip("ray")
    args = (["cpg-revde", "drl-ppo"], ["spider"], 1, StudySettings(20, "fast", 5))
    local, ray = tmp_path / "local.sqlite", tmp_path / "ray.sqlite"
    run_study(local, *args, workers=1, progress=False)
    run_study(ray, *args, workers=2, backend="ray", progress=False)
    sql = ("SELECT r.framework, r.robot, r.repetition, r.seed, e.evaluation, e.fitness "
           "FROM evaluations e JOIN runs r ON r.id = e.run_id ORDER BY 1, 2, 3, 5")  # fmt: skip
    rows = query(local, sql)
    assert {r[0] for r in rows} == {"cpg-revde", "drl-ppo"} and len(rows) == 20 + 20
    assert query(ray, sql) == rows


def test_a_study_joins_the_callers_ray_and_leaves_it_running(tmp_path):
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=1, include_dashboard=False, logging_level="WARNING")
    try:
        db = tmp_path / "study.sqlite"
        summary = run_study(db, ["cpg-revde"], ["gecko"], 1, TINY_SETTINGS, backend="ray",
                            progress=False)  # fmt: skip
        assert summary.done_now == 1 and summary.failed == 0
        assert ray.is_initialized()
        assert ray.get(ray.remote(lambda: 7).remote()) == 7  # the caller's Ray still works
    finally:
        ray.shutdown()


def test_a_run_stores_what_it_learned_and_the_best_controller_replays_its_best(tmp_path):
    db = tmp_path / "study.sqlite"
    run_study(db, ["cpg-revde", "drl-ppo"], ["gecko"], 1, TINY_SETTINGS, workers=1,
              progress=False)  # fmt: skip
    with Database(db, readonly=True) as opened:
        runs = {run.framework: run for run in opened.done_runs()}
        vectors = {f: opened.controller((f, "gecko", 0)) for f in runs}
        assert opened.controller(("cpg-revde", "spider", 0)) is None
    for framework, run in runs.items():
        assert vectors[framework].dtype == np.float64 and len(vectors[framework]) == run.num_params
    config = train_config("cpg-revde", "gecko", run_seed("cpg-revde", "gecko", 0), TINY_SETTINGS)
    model = train.build_model(config)
    replayed = train.deterministic_speed(model, config, vectors["cpg-revde"])
    seconds = TINY_SETTINGS.max_episode_steps * CONTROL_PERIOD
    assert replayed == pytest.approx(speed_cm_s(runs["cpg-revde"].fitness.max(), seconds))


def test_the_first_starts_projection_is_kept_and_the_reports_cost_is_set_against_it(
    tmp_path, capsys
):
    db = tmp_path / "study.sqlite"
    argv = ["run", "--frameworks", "cpg-revde", "--robots", "gecko", "--repetitions", "2",
            *TINY, "--workers", "1", "--quiet", "--db", str(db)]  # fmt: skip
    assert cli.main(argv) == 0
    with Database(db, readonly=True) as opened:
        first = opened.settings()["projection"]
    assert first["runs"] == {"cpg-revde": 2} and first["workers"] == 1
    assert first["core_hours"]["cpg-revde"] > 0 and len(first["load"]) == 3
    printed = capsys.readouterr().out.splitlines()[0]
    assert f"cpg-revde {first['core_hours']['cpg-revde']:.1f};" in printed
    assert cli.main(argv) == 0  # a later start keeps the first start's projection
    with Database(db, readonly=True) as opened:
        assert opened.settings()["projection"] == first
    out = tmp_path / "report"
    assert cli.main(["report", "--db", str(db), "--out", str(out), "--bootstrap", "50"]) == 0
    text = (out / "report.md").read_text()
    assert "`study run` projected" in text and "for its 2 runs when started on " in text
    with open(out / "cost.csv", newline="") as f:
        (row,) = list(csv.DictReader(f))
    projected = first["core_hours"]["cpg-revde"] * 3600 / 2
    assert float(row["projected_s"]) == pytest.approx(projected)
    ratio = float(row["mean_s"]) / projected
    assert float(row["taken_over_projected"]) == pytest.approx(ratio)
    assert f"took {ratio:.2f} times their projected time" in text


def test_each_run_records_the_load_it_ran_under_and_the_report_gives_it(tmp_path):
    db = tmp_path / "study.sqlite"
    run_study(db, ["cpg-revde"], ["gecko"], 2, TINY_SETTINGS, workers=1, progress=False)
    with Database(db, readonly=True) as opened:
        loads = opened.done_loads()
    assert len(loads) == 2
    for load in loads:
        assert load["cores"] == os.cpu_count()
        assert len(load["start"]) == len(load["end"]) == 3
        assert all(value >= 0 for value in load["start"] + load["end"])
    out = tmp_path / "report"
    assert cli.main(["report", "--db", str(db), "--out", str(out), "--bootstrap", "50"]) == 0
    ends = sorted(load["end"][0] for load in loads)
    assert (
        f"on the workers ({os.cpu_count()} cores), recorded by 2 of the 2 runs"
        in (out / "report.md").read_text()
    )
    assert f"({ends[0]:.2f}-{ends[1]:.2f})." in (out / "report.md").read_text()


def test_a_database_with_other_settings_is_refused_in_one_line_with_status_2(tmp_path, capsys):
    db = tmp_path / "study.sqlite"
    with Database(db) as made:
        made.check_settings(study_settings(["cpg-revde"], "spider", TINY_SETTINGS))
    other = ["--evaluations", "20", "--max-episode-steps", "5", "--physics", "fast"]
    with pytest.raises(SystemExit) as exit_info:
        cli.main(
            ["run", "--frameworks", "cpg-revde", "--robots", "spider", "--db", str(db), *other]
        )
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "other settings" in err and "evaluations" in err
    assert query(db, "SELECT COUNT(*) FROM runs") == [(0,)]  # refused before planning


def test_a_study_resumed_with_another_integration_of_one_framework_is_refused(tmp_path, capsys):
    base = ["run", "--frameworks", "cpg-revde", "ann-revde", "--robots", "spider", *TINY]
    own = ["--integration", "cpg-revde=euler:0.001"]
    for made, resumed in ((own, []), ([], own), (own, ["--integration", "cpg-revde=euler:0.002"])):
        db = tmp_path / f"study{len(made)}{len(resumed)}{resumed[-1:]}.sqlite".replace("=", "")
        made_args = cli.build_parser().parse_args([*base, *made, "--db", str(db)])
        settings = cli.from_args(StudySettings, made_args, made_args.run_parser)
        with Database(db) as opened:
            opened.check_settings(study_settings(["cpg-revde", "ann-revde"], "spider", settings))
        with pytest.raises(SystemExit) as exit_info:
            cli.main([*base, *resumed, "--db", str(db)])
        assert exit_info.value.code == 2
        err = capsys.readouterr().err
        assert "other settings (integrations" in err and len(err.strip().splitlines()) == 1
        assert query(db, "SELECT COUNT(*) FROM runs") == [(0,)]  # refused before planning
    # a new database takes it, and the same command resumes
    db = tmp_path / "new.sqlite"
    again = [*base, *own, "--repetitions", "1", "--workers", "1", "--quiet", "--db", str(db)]
    assert cli.main(again) == 0
    assert cli.main(again) == 0
    assert query(db, "SELECT COUNT(*) FROM runs WHERE status = 'done'") == [(2,)]


def test_a_dry_run_prints_each_frameworks_core_hours_and_writes_no_database(tmp_path, capsys):
    db = tmp_path / "study.sqlite"
    # the paper's budget, so that the hours are not all 0.0 (only one step is timed)
    argv = ["run", "--frameworks", "cpg-revde,drl-ppo", "--robots", "gecko", "--repetitions",
            "2", "--physics", "fast", "--workers", "1", "--db", str(db), "--dry-run"]  # fmt: skip
    assert cli.main(argv) == 0
    line = capsys.readouterr().out
    assert line.startswith("estimated wall time: ") and "for 4 runs on 1 workers" in line
    total, each = re.search(r"\(([\d.]+) core-hours: (.*?); simulation only", line).groups()
    hours = dict(part.split() for part in each.split(", "))
    assert list(hours) == ["cpg-revde", "drl-ppo"]
    assert all(float(h) > 0 for h in hours.values())
    assert sum(map(float, hours.values())) == pytest.approx(float(total), abs=0.11)
    assert not db.exists()


def test_a_study_runs_on_a_generated_suite_folder(tmp_path, capsys):
    from baselines.study.__main__ import main

    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "tripod.txt").write_text("C[F:H0-B0,L:H90-B0,R:H90-B0]\n")
    db = tmp_path / "suite.sqlite"
    argv = ["run", "--frameworks", "cpg-revde", "--suite", str(suite), "--repetitions", "1",
            "--evaluations", "10", "--max-episode-steps", "5", "--physics", "fast",
            "--workers", "1", "--quiet", "--db", str(db),
            "--env-kwargs", "torque_limit:0.948"]  # fmt: skip
    assert main(argv) == 0
    assert "estimated wall time" in capsys.readouterr().out
    rows = query(db, "SELECT robot, status FROM runs")
    assert rows == [("tripod", "done")]
    assert query(db, "SELECT COUNT(*) FROM evaluations")[0][0] == 10
    settings = dict(query(db, "SELECT key, value FROM meta"))
    assert json.loads(settings["env_kwargs"]) == {"torque_limit": 0.948}
    argv = argv[:-2]
    with pytest.raises(SystemExit) as caught:
        main([*argv[:-2], "--robots", "spider", "--db", str(tmp_path / "other.sqlite")])
    assert caught.value.code == 2
    assert "--robots: unknown robot 'spider'; choose one of tripod" in capsys.readouterr().err


def study_argv(db, *extra):
    return [sys.executable, "-m", "baselines.study", "run", "--frameworks", "cpg-revde",
            "--db", str(db), "--quiet", *TINY, *extra]  # fmt: skip


def test_two_drivers_on_one_database_compute_every_run_once(tmp_path):
    db = tmp_path / "study.sqlite"
    argv = study_argv(db, "--robots", "spider,gecko", "--repetitions", "2", "--workers", "1")
    drivers = [subprocess.Popen(argv, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = [driver.communicate(timeout=300)[0] for driver in drivers]
    assert [driver.returncode for driver in drivers] == [0, 0], outputs
    assert all("4 of 4 runs done" in out for out in outputs)
    rows = query(db, "SELECT status, attempts, lease_owner FROM runs")
    assert rows == [("done", 1, None)] * 4  # each run handed to a worker exactly once
    assert query(db, "SELECT COUNT(*) FROM evaluations") == [(40,)]


def test_a_lease_keeps_a_run_from_other_drivers_until_it_expires(tmp_path):
    key = ("cpg-revde", "spider", 0)
    with Database(tmp_path / "study.sqlite") as db:
        db.plan([(*key, 1, "{}")])
        assert db.claim(key, "elsewhere:1:a", lease_s=0.5) == "claimed"
        assert db.claim(key, "here:2:b", lease_s=60.0) == "held"
        time.sleep(0.6)  # the first driver went silent: its lease ran out
        assert db.claim(key, "here:2:b", lease_s=60.0) == "claimed"
        result = {"fitness": np.ones(2), "timesteps": np.arange(1, 3), "num_params": 1,
                  "hyperparameters": {}, "versions": {}, "host": "h", "started_at": 0.0,
                  "finished_at": 1.0}  # fmt: skip
        assert not db.record_done(key, "elsewhere:1:a", **result)  # late: not stored
        assert db.record_done(key, "here:2:b", **result)
    assert query(tmp_path / "study.sqlite", "SELECT status, attempts FROM runs") == [("done", 2)]


def test_a_dead_drivers_lease_on_this_host_is_taken_over_at_once(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    owner = f"{socket.gethostname()}:{dead.stdout.strip()}:gone"
    key = ("cpg-revde", "spider", 0)
    with Database(tmp_path / "study.sqlite") as db:
        db.plan([(*key, 1, "{}")])
        assert db.claim(key, owner, lease_s=3600.0) == "claimed"
        assert db.claim(key, "here:2:b", lease_s=60.0) == "claimed"


def descendants(pid: int) -> dict[int, int]:
    """Every process below ``pid`` with its depth, from /proc (Linux)."""
    parents = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        parents[int(stat.parent.name)] = int(fields[1])
    depth = {pid: 0}
    changed = True
    while changed:
        changed = False
        for child, parent in parents.items():
            if parent in depth and child not in depth:
                depth[child] = depth[parent] + 1
                changed = True
    return {p: d for p, d in depth.items() if d > 0}


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_killed_worker_fails_only_its_run_which_is_retried(tmp_path):
    db = tmp_path / "study.sqlite"
    argv = study_argv(db, "--robots", "spider,gecko,snake", "--repetitions", "1", "--workers", "2")
    argv[argv.index("10")] = "40"  # --evaluations, and the paper's physics: runs long
    argv[argv.index("fast")] = "paper"  # enough (seconds) to be caught running
    driver = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline, killed = time.monotonic() + 120, None
    while killed is None and time.monotonic() < deadline and driver.poll() is None:
        # workers are the fork server's children: two levels below the driver
        workers = sorted(p for p, d in descendants(driver.pid).items() if d == 2)
        if len(workers) == 2:
            time.sleep(0.5)  # both runs under way
            try:
                os.kill(workers[0], signal.SIGKILL)
            except ProcessLookupError:  # that run ended meanwhile: catch the next pair
                continue
            killed = workers[0]
        time.sleep(0.05)
    out, err = driver.communicate(timeout=300)
    assert killed is not None and driver.returncode == 0, err
    assert "3 of 3 runs done" in out and "Traceback" not in err
    assert "killed by signal SIGKILL" in err and "retrying" in err
    rows = query(db, "SELECT status, attempts, error FROM runs ORDER BY attempts")
    assert [r[:2] for r in rows] == [("done", 1), ("done", 1), ("done", 2)]
    assert "SIGKILL" in rows[2][2]


def sqlite_file_of_something_else(path):
    with sqlite3.connect(path) as conn:
        conn.execute("CREATE TABLE people (name TEXT)")
        conn.execute("INSERT INTO people VALUES ('ada')")
    return path


def damaged_study(path):
    with Database(path) as db:
        db.check_settings({"evaluations": 1, "filler": "x" * 20000})
    data = bytearray(path.read_bytes())
    data[4096 : 4096 + 200] = b"\xff" * 200  # a page of the database overwritten
    path.write_bytes(bytes(data))
    return path


def older_study(path):
    with Database(path) as db:
        db.conn.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    return path


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (sqlite_file_of_something_else, "an SQLite file of something else (tables people)"),
        (damaged_study, "is damaged"),
        (older_study, "another version of the study (schema 1"),
        (lambda path: path.write_bytes(b"not a database at all" * 10) and path, "not an SQLite"),
    ],
)
def test_a_foreign_damaged_or_older_database_is_refused_untouched(tmp_path, capsys, make, message):
    db = make(tmp_path / "study.sqlite")
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    for argv in (
        ["run", "--frameworks", "cpg-revde", "--robots", "spider", "--db", str(db), *TINY],
        ["report", "--db", str(db), "--out", str(tmp_path / "report")],
    ):
        with pytest.raises(SystemExit) as caught:
            cli.main(argv)
        err = capsys.readouterr().err.strip()
        assert caught.value.code == 2 and len(err.splitlines()) == 1 and message in err, err
    after = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    assert after == before  # not a byte written, no journal or report left behind


def test_a_suite_file_changed_after_the_study_started_is_refused(tmp_path, capsys):
    suite = tmp_path / "suite"
    suite.mkdir()
    (suite / "tripod.txt").write_text("C[F:H0-B0,L:H90-B0,R:H90-B0]\n")
    db = tmp_path / "suite.sqlite"
    argv = ["run", "--frameworks", "cpg-revde", "--suite", str(suite), "--repetitions", "1",
            "--workers", "1", "--quiet", "--db", str(db), *TINY]  # fmt: skip
    assert cli.main(argv) == 0
    (suite / "tripod.txt").write_text("C[F:H0-B0,L:H90-B0]\n")
    with pytest.raises(SystemExit) as caught:
        cli.main(argv)
    assert caught.value.code == 2
    assert "body/tripod" in capsys.readouterr().err


# What plan_runs made for these runs before the study built its configs through the
# library rather than train's parser: the same seed must give the same runs.
SPIDER = "C[F:H90-B-90[F:H0-B0],R:H90-B-90[F:H0-B0],Bk:H90-B-90[F:H0-B0],L:H90-B-90[F:H0-B0]]"
GECKO = "C[R:H0-B0,Bk:H90-B-90[F:H90-B-90[R:H0-B0,L:H0-B0]],L:H0-B0]"
SNAKE = "C[L:H0-B0[F:H90-B-90[F:H0-B0[F:H90-B-90[F:H0-B0[F:H90-B-90[F:H0-B0[F:H90]]]]]]]]"
PLANNED = [
    (("cpg-revde", "spider", 0, StudySettings(physics="fast")),
     {"algo": "revde", "policy": "cpg", "robot": "spider", "body": SPIDER, "evaluations": 1000,
      "seed": 1697464585, "physics": "fast", "max_episode_steps": 150, "total_timesteps": 150000,
      "params": {"nthread": 1}, "env_kwargs": {"physics": "fast"}, "name": None}),
    (("drl-ppo", "gecko", 3, StudySettings(20, "revolve2", 5)),
     {"algo": "ppo", "policy": "drl", "robot": "gecko", "body": GECKO, "evaluations": 20,
      "seed": 628272098, "physics": "revolve2", "max_episode_steps": 5, "total_timesteps": 100,
      "params": {"nthread": 1}, "env_kwargs": {"physics": "revolve2"}, "name": None}),
    (("ann-cmaes", "snake", 1, StudySettings(10, "paper", 150, None, ("torque_limit:0.948",
                                                                       "kp:5"))),
     {"algo": "cmaes", "policy": "ann", "robot": "snake", "body": SNAKE, "evaluations": 10,
      "seed": 1124028740, "physics": "paper", "max_episode_steps": 150, "total_timesteps": 1500,
      "params": {"nthread": 1}, "env_kwargs": {"physics": "paper", "torque_limit": 0.948, "kp": 5},
      "name": None}),
]  # fmt: skip


@pytest.mark.parametrize(("run", "expected"), PLANNED)
def test_the_study_plans_the_runs_it_always_planned(run, expected):
    (spec,) = plan_runs([run[0]], [run[1]], run[2] + 1, run[3])[run[2] :]
    assert spec.config.seed == run_seed(*run[:3])
    assert_planned_as_before(spec.config, expected)


def assert_planned_as_before(config, expected):
    """``config`` is the run of ``expected``, its configuration as the study wrote it
    before the configuration held objects (the physics among ``env_kwargs``)."""
    assert config == train.TrainConfig.from_dict(expected)
    written = config.to_dict()
    assert {k: v for k, v in written.items() if k not in ("physics_settings", "env_kwargs")} == {
        k: v for k, v in expected.items() if k != "env_kwargs"
    }


def test_a_suite_run_is_planned_as_before(tmp_path):
    (tmp_path / "tripod.txt").write_text("C[F:H0-B0,L:H90-B0,R:H90-B0]\n")
    settings = StudySettings(physics="fast", suite=str(tmp_path))
    (spec,) = plan_runs(["cpg-revde"], ["tripod"], 1, settings)
    assert_planned_as_before(spec.config, {
        "algo": "revde", "policy": "cpg", "robot": "tripod", "body": "C[F:H0-B0,R:H90-B0,L:H90-B0]",
        "evaluations": 1000, "seed": run_seed("cpg-revde", "tripod", 0), "physics": "fast",
        "max_episode_steps": 150, "total_timesteps": 150000, "params": {"nthread": 1},
        "env_kwargs": {"physics": "fast"}, "name": None,
    })  # fmt: skip


def test_run_study_refuses_bad_arguments_with_a_value_error_not_an_exit(tmp_path):
    db = tmp_path / "study.sqlite"
    for args, message in (
        ((["cpg-revde"], ["spidr"], 1, TINY_SETTINGS), "did you mean 'spider'"),
        ((["cpg-revd"], ["spider"], 1, TINY_SETTINGS), "unknown framework 'cpg-revd'"),
        ((["cpg-revde"], "spider", 0, TINY_SETTINGS), r"repetitions must be in \[1, 1000\]"),
    ):
        with pytest.raises(ValueError, match=message):
            run_study(db, *args, progress=False)
    assert not db.exists()  # refused before the database is opened
    with pytest.raises(ValueError, match=r"^evaluations must be in \[1, 1000000\]"):
        StudySettings(evaluations=0)
    with pytest.raises(ValueError, match=r"^unknown integrator 'verlet'"):
        StudySettings(integrator="verlet")


def test_the_settings_hold_the_environment_arguments_parsed_once():
    # a dict as the library takes it, or the key:value strings of the command line
    given = StudySettings(env_kwargs={"torque_limit": 0.948, "self_collision": False})
    typed = StudySettings(env_kwargs=("torque_limit:0.948", "self_collision:False"))
    assert given.env_kwargs == typed.env_kwargs == {"torque_limit": 0.948, "self_collision": False}
    assert given.environment_arguments() is not given.env_kwargs  # a copy for each run
    for bad, message in (
        ("torque_limit:0.9", "must be a dict, or a sequence of key:value strings"),
        (("torque_limit",), "wants key:value, got 'torque_limit'"),
        ((1,), "must be key:value strings"),
        ({1: 2}, "must map argument names to values"),
    ):
        with pytest.raises(ValueError, match=f"^env_kwargs.*{message}"):
            StudySettings(env_kwargs=bad)


def test_the_integration_overrides_are_recorded_in_the_settings_only_when_given():
    plain = study_settings(["cpg-revde"], "spider", TINY_SETTINGS)
    assert "timestep" not in plain and "integrator" not in plain
    args = cli.build_parser().parse_args(
        ["run", *TINY, "--timestep", "0.004", "--integrator", "euler"]
    )
    settings = cli.from_args(StudySettings, args, args.run_parser)
    assert settings == StudySettings(10, "fast", 5, timestep=0.004, integrator="euler")
    meta = study_settings(["cpg-revde"], "spider", settings)
    assert meta["timestep"] == 0.004 and meta["integrator"] == "euler"
    assert meta["physics_settings"] == {**plain["physics_settings"], "integrator": "euler",
                                        "timestep": 0.004}  # fmt: skip
    (spec,) = plan_runs(["cpg-revde"], ["spider"], 1, settings)
    assert spec.config.preset == "fast" and spec.config.env_kwargs == {}
    assert spec.config.physics == resolve_physics("fast", timestep=0.004, integrator="euler")


def test_one_framework_gets_an_integration_of_its_own_over_the_studys():
    # the as-run study: ANN and PPO at Euler 0.5 ms, the CPG at its model's Euler 0.25 ms
    args = cli.build_parser().parse_args(
        ["run", *TINY, "--integrator", "euler", "--timestep", "0.0005",
         "--integration", "cpg-revde=euler:0.00025"]
    )  # fmt: skip
    settings = cli.from_args(StudySettings, args, args.run_parser)
    assert settings.integrations == {"cpg-revde": "euler:0.00025"}
    assert settings == StudySettings(10, "fast", 5, timestep=0.0005, integrator="euler",
                                     integrations={"cpg-revde": "euler:2.5e-4"})  # fmt: skip
    cpg, ann = plan_runs(["cpg-revde", "ann-revde"], ["spider"], 1, settings)
    assert (cpg.config.physics.integrator, cpg.config.physics.timestep) == ("euler", 0.00025)
    assert (ann.config.physics.integrator, ann.config.physics.timestep) == ("euler", 0.0005)
    meta = study_settings(["cpg-revde", "ann-revde"], "spider", settings)
    assert meta["integrations"] == {"cpg-revde": "euler:0.00025"}
    assert meta["physics_settings"]["timestep"] == 0.0005
    assert meta["physics_settings/cpg-revde"]["timestep"] == 0.00025
    assert "physics_settings/ann-revde" not in meta
    assert own_integration(meta, "cpg-revde") == "euler:0.00025"
    assert own_integration(meta, "ann-revde") == own_integration(meta) == "euler:0.0005"
    heading = report_module.prose.heading("study.sqlite", types.SimpleNamespace(
        settings={**meta, "max_episode_steps": 5}, curves={}, frameworks=[], diverged={},
        budget=10, robots=[], left_out=[], versions=[]))  # fmt: skip
    assert "integrator euler, timestep 0.0005, cpg-revde's runs at euler:0.00025, " in heading
    # no --integration: nothing recorded, so a study made before the flag still matches
    assert "integrations" not in study_settings(["cpg-revde"], "spider", TINY_SETTINGS)


def test_one_framework_gets_hyperparameters_of_its_own(tmp_path, capsys):
    args = cli.build_parser().parse_args(
        ["run", *TINY, "--params", "cpg-revde=population_size:12",
         "cpg-revde=policy_kwargs:dict(output='clip')"]
    )  # fmt: skip
    settings = cli.from_args(StudySettings, args, args.run_parser)
    given = {"population_size": 12, "policy_kwargs": {"output": "clip"}}
    assert settings.params == {"cpg-revde": given}
    cpg, ann = plan_runs(["cpg-revde", "ann-revde"], ["spider"], 1, settings)
    assert cpg.config.params == {**given, "nthread": 1}  # one MuJoCo thread a run still
    assert ann.config.params == {"nthread": 1}
    meta = study_settings(["cpg-revde", "ann-revde"], "spider", settings)
    assert meta["params"] == {"cpg-revde": given}
    assert meta["hyperparameters/cpg-revde"]["population_size"] == 12
    assert meta["hyperparameters/ann-revde"]["population_size"] == 10
    assert "params" not in study_settings(["cpg-revde"], "spider", TINY_SETTINGS)
    for bad, message in (
        (("cpg-revde:population_size:12",), "write framework=key:value"),
        (("cpg-revd=population_size:12",), "unknown framework 'cpg-revd'"),
        (("cpg-revde=population_size",), "wants key:value"),
        ({"cpg-revde": 12}, "must map framework names to dicts"),
    ):
        with pytest.raises(ValueError, match=f"^params.*{message}"):
            StudySettings(params=bad)
    db = tmp_path / "study.sqlite"
    with pytest.raises(ValueError, match="population_size"):  # the learner's own check
        run_study(db, ["cpg-revde"], ["spider"], 1,
                  StudySettings(10, "fast", 5, params={"cpg-revde": {"population_size": 2}}),
                  progress=False)  # fmt: skip
    with pytest.raises(ValueError, match=r"params.*names drl-ppo, which the study does not run"):
        run_study(db, ["cpg-revde"], ["spider"], 1,
                  StudySettings(10, "fast", 5, params={"drl-ppo": {"n_steps": 10}}),
                  progress=False)  # fmt: skip
    assert not db.exists()
    # resumed without them, or with others, it is refused; with the same, it resumes
    base = ["run", "--frameworks", "cpg-revde", "--robots", "spider", *TINY, "--repetitions",
            "1", "--workers", "1", "--quiet", "--db", str(db)]  # fmt: skip
    own = ["--params", "cpg-revde=population_size:12"]
    assert cli.main([*base, *own]) == 0
    for other in ([], ["--params", "cpg-revde=population_size:14"]):
        with pytest.raises(SystemExit) as exit_info:
            cli.main([*base, *other])
        assert exit_info.value.code == 2 and "other settings (params" in capsys.readouterr().err
    assert cli.main([*base, *own]) == 0
    assert query(db, "SELECT COUNT(*) FROM runs WHERE status = 'done'") == [(1,)]


def test_a_bad_integration_of_one_framework_is_refused_naming_it(tmp_path):
    for bad, message in (
        (("cpg-revde:euler:0.001",), "write framework=integrator:timestep"),
        (("cpg-revd=euler:0.001",), "unknown framework 'cpg-revd'"),
        (("cpg-revde=euler:0.001", "cpg-revde=rk4:0.001"), "cpg-revde is named twice"),
        (("cpg-revde=euler",), "write integrator:timestep"),
        (("cpg-revde=verlet:0.001",), "unknown integrator 'verlet'"),
        (("cpg-revde=euler:0.001:iterations=5",), "integrator:timestep only, no options"),
        ("cpg-revde=euler:0.001", "must be a dict, or a sequence"),
    ):
        with pytest.raises(ValueError, match=f"^integrations.*{message}"):
            StudySettings(integrations=bad)
    settings = StudySettings(10, "fast", 5, integrations={"drl-ppo": "euler:0.001"})
    with pytest.raises(ValueError, match="names drl-ppo, which the study does not run"):
        run_study(tmp_path / "study.sqlite", ["cpg-revde"], ["spider"], 1, settings,
                  progress=False)  # fmt: skip
    assert not (tmp_path / "study.sqlite").exists()


def test_the_report_says_what_the_verdicts_without_the_diverging_robots_measured(tmp_path):
    db = make_database(tmp_path / "study.sqlite", budget=1000)  # the claims' budget
    with sqlite3.connect(db) as conn:  # 49 more zeros: 50 of gecko's 4000 CPG evaluations
        conn.execute(
            "UPDATE evaluations SET fitness = 0 WHERE evaluation BETWEEN 2 AND 50 AND run_id = "
            "(SELECT id FROM runs WHERE framework = 'cpg-revde' AND robot = 'gecko' "
            "AND repetition = 0)"
        )
    out = tmp_path / "report"
    report_module.write_report(db, out, n_boot=200)
    with open(out / "verdicts_without.csv") as f:
        without = list(csv.DictReader(f))
    with open(out / "verdicts.csv") as f:
        found = {row["number"]: row for row in csv.DictReader(f)}
    assert [row["number"] for row in without] == [str(n) for n in range(1, 9)]
    assert all(row["without"] == "gecko" for row in without)
    text = (out / "report.md").read_text()
    assert "*Without gecko* (2 robots): " in text and "(verdicts_without.csv)" in text
    differing = 0
    for row in without:
        differs = row["verdict"] != found[row["number"]]["verdict"]
        line = f"**{row['number']}, without gecko.** Verdict: **{row['verdict']}** (with them: "
        assert (line in text) == differs
        if differs:
            differing += 1
            assert row["measured"] in text
    assert ("every verdict is the same" in text) == (differing == 0)
    assert differing  # claim 7 here: the lines of the verdicts that differ are tested


def test_as_run_gives_each_framework_the_model_and_cpg_of_its_own_runs(tmp_path):
    db = tmp_path / "study.sqlite"
    settings = StudySettings(evaluations=20, physics="as-run", max_episode_steps=5)
    run_study(db, ["cpg-revde", "ann-revde", "drl-ppo"], ["gecko"], 1, settings, workers=1,
              progress=False)  # fmt: skip
    with Database(db, readonly=True) as opened:
        rows = opened.conn.execute("SELECT framework, config, status FROM runs").fetchall()
        stored = opened.settings()
    assert {status for *_, status in rows} == {"done"}
    configs = {framework: json.loads(config) for framework, config, _ in rows}
    assert configs["cpg-revde"]["physics"] == "as-run-cpg"
    assert configs["cpg-revde"]["params"]["policy_kwargs"]["output"] == "clip"
    assert configs["ann-revde"]["physics"] == configs["drl-ppo"]["physics"] == "as-run"
    # the study's settings hold the CPG's own model beside the study's preset
    assert stored["physics_settings"]["root_stiffness"] == 1.0
    assert stored["physics_settings/cpg-revde"]["root_damping"] == 1.0
    # and its own integration, the one that converged under that model: Euler at 0.25 ms
    assert stored["physics_settings/cpg-revde"]["timestep"] == 0.00025
    assert own_integration(stored, "cpg-revde") == "euler:0.00025"
    assert own_integration(stored, "ann-revde") == "rk4:0.0005"
    assert "physics_settings/ann-revde" not in stored
