"""Replaying a study's learned controllers: draw 0 is the learned episode again, the
replays resume, a run without a controller is learned again exactly, the report judges
the final-speed claims on the replays."""

import csv
import re
import sqlite3
from dataclasses import replace

import numpy as np
import pytest

from baselines import train
from baselines.study import __main__ as cli
from baselines.study.data import load_replays
from baselines.study.database import Database, DatabaseError
from baselines.study.gaits import gait_figure, gait_video, trace_gaits
from baselines.study.replay import (
    learned_model,
    plan,
    replay_controller,
    replay_study,
    trace_controller,
)
from baselines.study.report import write_report
from baselines.study.report.readings import HONEST
from baselines.study.runner import StudySettings, run_study
from modbot_gym import speed_cm_s
from modbot_gym.env import ModBotEnv

SETTINGS = StudySettings(evaluations=10, physics="fast", max_episode_steps=5)
FRAMEWORKS = ["cpg-revde", "ann-revde", "drl-ppo"]
OWN = "implicitfast:0.002"  # the fast preset's integration
AGAINST = ["rk4:0.001"]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    db = tmp_path_factory.mktemp("replay") / "study.sqlite"
    run_study(db, FRAMEWORKS, ["gecko"], 2, SETTINGS, workers=2, progress=False)
    return db


@pytest.fixture(scope="module")
def replayed(study, tmp_path_factory):
    db = tmp_path_factory.mktemp("replayed") / "study.sqlite"
    with sqlite3.connect(study) as source, sqlite3.connect(db) as copy:
        source.backup(copy)
    replay_study(db, AGAINST, draws=3, progress=False)
    return db


def test_draw_0_under_the_own_integration_is_the_learned_episode_for_cpg_and_ann(replayed):
    with Database(replayed, readonly=True) as db:
        own = db.replays(OWN)
        other = db.replays(AGAINST[0])
        runs = {(r.framework, r.robot, r.repetition): r for r in db.done_runs()}
    assert set(own) == set(other) == set(runs)
    for key, run in runs.items():
        fitness, diverged = own[key]
        assert len(fitness) == 4 and not diverged.any()  # draw 0 and 3 perturbed
        if key[0] != "drl-ppo":  # a RevDE run's controller is its best episode's
            assert fitness[0] == pytest.approx(run.fitness.max(), abs=1e-12)
        assert len(other[key][0]) == 4 and np.isfinite(other[key][0]).all()


def test_a_batched_replay_is_the_single_environment_episode(study):
    with Database(study, readonly=True) as db:
        key = ("drl-ppo", "gecko", 1)
        config, model = learned_model(db, key)
        vector = db.controller(key)
    fitness, _ = replay_controller(model, config, OWN, draws=2)
    alone = train.deterministic_speed(model, config, vector)
    assert speed_cm_s(fitness[0], config.max_episode_steps * 0.2) == pytest.approx(alone)
    assert fitness[1] != fitness[0]  # the perturbed start is another episode


def test_replays_resume_and_a_second_call_replays_nothing(replayed):
    with Database(replayed) as db:
        done = plan(db, [OWN, *AGAINST], 3)
        assert done.missing == [] and done.checkpoints == [] and done.steps == 0
        more = plan(db, [OWN, *AGAINST], 4)  # one draw more for each
        assert len(more.missing) == 6 and len(more.checkpoints) == 6 and more.steps == 18
        assert len(plan(db, [OWN, *AGAINST], 3, noise=0.02).missing) == 6  # other starts
    assert replay_study(replayed, AGAINST, draws=3, progress=False).missing == []


def test_a_run_without_a_controller_is_left_out_or_learned_again_exactly(study, tmp_path, capsys):
    db = tmp_path / "study.sqlite"
    with sqlite3.connect(study) as source, sqlite3.connect(db) as copy:
        source.backup(copy)
    key = ("ann-revde", "gecko", 0)
    with Database(db) as opened:
        learned = opened.controller(key)
    with sqlite3.connect(db) as conn:
        conn.execute(
            "DELETE FROM controllers WHERE run_id = (SELECT id FROM runs WHERE framework = ? "
            "AND robot = ? AND repetition = ?)",
            key,
        )
    assert cli.main(["replay", "--db", str(db), "--against", "rk4:0.001", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "replayed 5 run(s)" in out and "1 done run(s) stored no controller" in out
    assert re.search(r"; took \d+ s, load average [\d.]+ at the start and [\d.]+ at the end", out)
    with Database(db, readonly=True) as opened, pytest.raises(DatabaseError, match="no control"):
        learned_model(opened, key)
    done = replay_study(db, AGAINST, relearn_missing=True, progress=False)
    assert [k for k, _ in done.missing] == [key] and done.without_controller == []
    with Database(db, readonly=True) as opened:
        np.testing.assert_array_equal(opened.controller(key), learned)
        assert len(opened.replays(OWN)) == 6


def test_a_relearned_run_that_differs_from_the_stored_one_is_refused(study, tmp_path):
    db = tmp_path / "study.sqlite"
    with sqlite3.connect(study) as source, sqlite3.connect(db) as copy:
        source.backup(copy)
        copy.execute("DELETE FROM controllers")
        copy.execute("UPDATE evaluations SET fitness = fitness + 1 WHERE evaluation = 3")
    with pytest.raises(DatabaseError, match=r"run \(first at evaluation 3\)"):
        replay_study(db, AGAINST, relearn_missing=True, progress=False)
    with Database(db, readonly=True) as opened:
        assert opened.controller(("cpg-revde", "gecko", 0)) is None


def test_the_report_judges_the_final_speed_claims_on_the_replays(replayed, tmp_path):
    reading = load_replays(replayed, AGAINST[0])
    assert reading.budget == 1 and reading.robots == ["gecko"]
    with Database(replayed, readonly=True) as db:
        fitness, _ = db.replays(AGAINST[0])[("cpg-revde", "gecko", 1)]
    expected = speed_cm_s(float(np.mean(fitness[1:])), 1.0)  # 5 steps of 0.2 s
    assert reading.final("cpg-revde", "gecko")[1] == pytest.approx(expected)
    report = write_report(replayed, tmp_path / "report", n_boot=50).read_text()
    assert "## Learned controllers replayed" in report and "![replays](replays.png)" in report
    assert (tmp_path / "report" / "replays.png").stat().st_size > 0
    assert "judged again on the learned controllers' replayed speeds" in report
    with open(tmp_path / "report" / "replays.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6 and {r["framework"] for r in rows} == set(FRAMEWORKS)
    for row in rows:
        assert float(row[f"{OWN} replayed_cm_s"]) >= 0 and row[f"{AGAINST[0]} draws"] == "3"
    with open(tmp_path / "report" / "replay_summary.csv") as f:
        means = {r["framework"]: r for r in csv.DictReader(f)}
    for framework, mean in means.items():
        mine = [r for r in rows if r["framework"] == framework]
        assert int(mean["runs"]) == len(mine) == 2
        for column in ("best_cm_s", f"{AGAINST[0]} replayed_cm_s"):
            expected = np.mean([float(r[column]) for r in mine])
            assert float(mean[column]) == pytest.approx(expected, rel=1e-12)
        kept = float(mean[f"{AGAINST[0]} replayed_cm_s"]) / float(mean["best_cm_s"])
        assert float(mean[f"{AGAINST[0]} kept"]) == pytest.approx(kept, rel=1e-12)
    with open(tmp_path / "report" / "replay_verdicts.csv") as f:
        judged = list(csv.DictReader(f))
    assert sorted({(int(r["number"]), r["replayed under"]) for r in judged}) == [
        (n, i) for n in (1, 5, 6, 7, 8) for i in sorted([OWN, *AGAINST])
    ]
    with open(tmp_path / "report" / "verdicts_summary.csv") as f:
        glance = list(csv.DictReader(f))
    readings = [f"replayed, {i}" for i in [OWN, *AGAINST]]
    # its checkpoints were replayed too: their honest scores are the last reading
    assert list(glance[0])[2:] == ["learning's best", *readings, HONEST]
    by_claim = {(int(r["number"]), i): r[f"replayed, {i}"] for r in glance for i in [OWN, *AGAINST]}
    replay_verdicts = {(int(r["number"]), r["replayed under"]): r["verdict"] for r in judged}
    assert by_claim == {
        (n, i): replay_verdicts.get((n, i), "—") for n in range(1, 9) for i in [OWN, *AGAINST]
    }
    assert report.index("## Verdicts at a glance") < report.index("## Verdicts on the paper")
    reviewer_checks(replayed, tmp_path / "report", report, means)


def reviewer_checks(db, out, report, means):
    """The section "What a reviewer would check" of a report of the replayed study: its
    kept shares are the replay summary's, its PPO action SD the stored policies'."""
    text = report[report.index("## What a reviewer would check") : report.index("## Cost")]
    assert "Not reached: this study's runs have 10 evaluations, fewer than the 580" in text
    assert "1–10: initial policy's episodes (its first update after n_steps × n_envs = " in text
    assert "1–10: random initial population" in text
    assert "the order at evaluation 10 is set by initialisation, not by learning" in text
    with open(out / "reviewer_luck.csv") as f:
        luck = {r["framework"]: r for r in csv.DictReader(f)}
    with open(out / "checkpoint_scores.csv") as f:
        last = {r["framework"]: r for r in csv.DictReader(f) if r["evaluation"] == "10"}
    for framework, row in luck.items():
        assert float(row["kept"]) == pytest.approx(float(means[framework][f"{OWN} kept"]))
        assert float(row["honest_cm_s"]) == pytest.approx(
            float(means[framework][f"{OWN} replayed_cm_s"])
        )
        kept = float(last[framework]["honest_cm_s"]) / float(last[framework]["learned_cm_s"])
        assert row["checkpoint"] == "10" and float(row["checkpoint_kept"]) == pytest.approx(kept)
    assert "(#learned-controllers-replayed)" in text
    with Database(db, readonly=True) as opened:
        sds = []
        for repetition in (0, 1):
            _, model = learned_model(opened, ("drl-ppo", "gecko", repetition))
            sds.append(float(model.policy.log_std.detach().exp().mean()))
    assert "final action SD of its 2 stored policies" in text
    assert f"median over runs of {np.median(sds):.2f} rad (range {min(sds):.2f}–" in text
    assert "±1.047 rad" in text and "`python -m benchmarks.ppo_sampling --db <database>`" in text


def test_a_report_without_replays_has_no_replay_section(study, tmp_path):
    report = write_report(study, tmp_path / "report", n_boot=50).read_text()
    assert "## Learned controllers replayed" not in report and "judged again" not in report
    assert not (tmp_path / "report" / "replays.csv").exists()
    assert (
        "no learned controller of this study is replayed yet; `python -m baselines.study "
        "replay --db <database>` replays them" in report
    )


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--draws", "1"], "--draws must be in [2, 10000], got 1"),
        (["--against", "rk4"], "--against: 'rk4': write integrator:timestep"),
        (["--against", "verlet:0.001"], "--against 'verlet:0.001': unknown integrator"),
        (["--threads", "0"], "--threads must be in [1, 1024], got 0"),
    ],
)
def test_bad_replay_flags_end_in_one_line_with_status_2(study, flags, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["replay", "--db", str(study), "--quiet", *flags])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_status_counts_the_replayed_runs(replayed, study, capsys):
    assert cli.main(["status", "--db", str(replayed), "--workers", "2"]) == 0
    line = capsys.readouterr().out.strip()
    assert line.endswith(
        f"; replayed: 6 under {OWN}, 6 under {AGAINST[0]} (0 done runs stored no controller)"
        "; checkpoints: 6 stored, 6 replayed."
    )
    assert cli.main(["status", "--db", str(study), "--workers", "2"]) == 0
    line = capsys.readouterr().out.strip()
    assert "replayed:" not in line and line.endswith("; checkpoints: 6 stored, 0 replayed.")


# ---------------------------------------------------------------- gaits


def test_a_traced_replay_is_the_replay_step_by_step(study):
    with Database(study, readonly=True) as db:
        config, model = learned_model(db, ("ann-revde", "gecko", 0))
    fitness, diverged = replay_controller(model, config, AGAINST[0], draws=3)
    trace = trace_controller(model, config, AGAINST[0], draws=3)
    assert trace.xy.shape == (config.max_episode_steps + 1, 4, 2)  # draw 0 and 3
    assert trace.control_period == pytest.approx(0.2)
    np.testing.assert_array_equal(trace.distance[-1], fitness)
    np.testing.assert_array_equal(trace.diverged, diverged)
    assert not trace.xy[0].any() and not trace.distance[0].any()  # from the start point
    np.testing.assert_allclose(np.linalg.norm(trace.xy, axis=2), trace.distance, atol=1e-12)


def test_gaits_are_the_stored_replays_of_every_framework(replayed):
    with Database(replayed, readonly=True) as db:
        stored = {i: db.replays(i) for i in (OWN, *AGAINST)}
        runs = {r.framework: r for r in db.done_runs() if r.repetition == 1}
    for integration in (None, *AGAINST):
        gaits, used = trace_gaits(replayed, "gecko", 1, integration, draws=3)
        assert used == (integration or OWN)
        assert [g.framework for g in gaits] == FRAMEWORKS
        for gait in gaits:
            fitness, _ = stored[used][(gait.framework, "gecko", 1)]
            np.testing.assert_array_equal(gait.trace.distance[-1], fitness)
            assert gait.seconds == pytest.approx(SETTINGS.max_episode_steps * 0.2)
            best = speed_cm_s(runs[gait.framework].fitness.max(), gait.seconds)
            assert gait.best_cm_s == pytest.approx(best)
            replayed_speed = speed_cm_s(fitness[1:].mean(), gait.seconds)
            assert gait.replayed_cm_s == pytest.approx(replayed_speed)


def test_the_gaits_command_draws_the_figure(study, tmp_path, capsys):
    out = tmp_path / "gecko.png"
    assert cli.main(["gaits", "--db", str(study), "--robot", "gecko", "--draws", "2",
                     "--out", str(out)]) == 0  # fmt: skip
    lines = capsys.readouterr().out.strip().splitlines()
    assert out.stat().st_size > 10_000 and out.read_bytes()[:4] == b"\x89PNG"
    assert [line.split(":")[0] for line in lines[:3]] == [f"{f}/gecko/0" for f in FRAMEWORKS]
    assert f"(2 perturbed draws under {OWN})" in lines[0] and lines[-1] == f"gaits: {out}"


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--robot", "spider"], "has no robot 'spider'; it has gecko"),
        (["--robot", "gecko", "--repetition", "5"], "no done run of gecko at repetition 5"),
        (["--robot", "gecko", "--repetition", "-1"], "--repetition must be >= 0, got -1"),
        (["--robot", "gecko", "--draws", "0"], "--draws must be in [1, 10000], got 0"),
        (["--robot", "gecko", "--integration", "rk4"], "--integration: 'rk4': write"),
        (["--robot", "gecko", "--out", "."], "--out . is a folder, not a file"),
    ],
)
def test_bad_gaits_flags_end_in_one_line_with_status_2(study, flags, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["gaits", "--db", str(study), *flags])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_the_gait_video_renders_the_traced_states(replayed):
    gaits, _ = trace_gaits(replayed, "gecko", repetition=0, draws=2)
    frames, fps = gait_video(gaits, width=64, height=48)
    steps = SETTINGS.max_episode_steps + 1
    assert fps == pytest.approx(5.0) and len(frames) == steps
    strip = frames[0].shape[0] - 48
    assert frames[0].shape == (strip + 48, 64 * len(FRAMEWORKS), 3) and strip > 0
    # the first frame of each tile is the environment's start state, rendered
    env = ModBotEnv(gaits[0].config.body, render_mode="rgb_array", width=64, height=48,
                    **gaits[0].config.env_arguments())  # fmt: skip
    env.reset(seed=0)
    np.testing.assert_array_equal(frames[0][strip:, :64], env.render())
    env.close()
    assert not np.array_equal(frames[-1][strip:, :64], frames[0][strip:, :64])  # it moved
    # a draw that diverges holds its last live frame from then on
    alive = gaits[0].trace.alive.copy()
    alive[3:, 0] = False
    stopped = replace(gaits[0], trace=replace(gaits[0].trace, alive=alive))
    held, _ = gait_video([stopped], width=64, height=48)
    for frame in held[3:]:
        np.testing.assert_array_equal(frame, held[2])
    np.testing.assert_array_equal(held[2], gait_video([gaits[0]], 64, 48)[0][2])


def test_the_gaits_command_writes_the_video(study, tmp_path, capsys):
    out, video = tmp_path / "gecko.png", tmp_path / "gecko.gif"
    assert cli.main(["gaits", "--db", str(study), "--robot", "gecko", "--out", str(out),
                     "--video", str(video)]) == 0  # fmt: skip
    assert video.read_bytes()[:6] == b"GIF89a"
    assert capsys.readouterr().out.strip().endswith(f"gaits: {out}, {video}")
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["gaits", "--db", str(study), "--robot", "gecko", "--video", "g.avi"])
    assert exit_info.value.code == 2
    assert "--video must end in .gif, .mp4 or .webp, got 'g.avi'" in capsys.readouterr().err


def test_a_diverged_draw_is_drawn_to_its_last_live_step_and_crossed(replayed):
    gaits, _ = trace_gaits(replayed, "gecko", repetition=0, draws=2)
    alive = gaits[0].trace.alive.copy()
    alive[3:, 1] = False  # draw 1 of the first framework diverges after step 2
    stopped = replace(gaits[0], trace=replace(gaits[0].trace, alive=alive))
    fig = gait_figure([stopped, *gaits[1:]])
    top, bottom = fig.axes[0], fig.axes[len(gaits)]
    for ax in (top, bottom):
        lengths = sorted(len(line.get_xdata()) for line in ax.lines)
        # draw 1's path (3 live rows), its cross and the start dot (1 point), draw 0 (all)
        assert 3 in lengths and lengths[-1] == SETTINGS.max_episode_steps + 1
        assert any(line.get_marker() == "x" for line in ax.lines)
    assert not any(line.get_marker() == "x" for line in fig.axes[1].lines)  # no others
