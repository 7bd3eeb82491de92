"""The gallery of gaits: each framework's best run by its honest score, rendered walking with
its core's path, on one page that gives its speeds and the command that wrote it."""

import gzip
import shutil
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest
from PIL import Image

from baselines.study import __main__ as cli
from baselines.study.database import Database
from baselines.study.gaits import trace_gait
from baselines.study.gallery import (
    EVERY,
    FPS,
    HEIGHT,
    WIDTH,
    Clip,
    best_runs,
    gait_clip,
    gallery_page,
)
from baselines.study.replay import replay_study
from baselines.study.runner import StudySettings, run_study
from modbot_gym import speed_cm_s
from modbot_gym.env import ModBotEnv

SETTINGS = StudySettings(evaluations=10, physics="fast", max_episode_steps=5)
FRAMEWORKS = ["cpg-revde", "ann-revde", "drl-ppo"]
OWN = "implicitfast:0.002"  # the fast preset's integration
SECONDS = 5 * 0.2
COMMITTED = Path(__file__).resolve().parents[1] / "data" / "study_before_checkpoints.sqlite.gz"


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    db = tmp_path_factory.mktemp("gallery") / "study.sqlite"
    run_study(db, FRAMEWORKS, ["gecko"], 2, SETTINGS, workers=2, progress=False)
    replay_study(db, [], draws=3, progress=False)
    return db


@pytest.fixture(scope="module")
def honest(replayed):
    """(framework, repetition) -> the run's honest score, cm/s, from the replays table."""
    with Database(replayed, readonly=True) as db:
        stored = db.replays(OWN)
    return {
        (f, k): float(speed_cm_s(fitness[1:].mean(), SECONDS))
        for (f, _, k), (fitness, _) in stored.items()
    }


def test_the_best_run_is_the_one_of_the_highest_honest_score(replayed, honest):
    with Database(replayed, readonly=True) as db:
        picks = best_runs(db, OWN)
    assert [p.framework for p in picks] == FRAMEWORKS
    for pick in picks:
        best = max(honest[pick.framework, k] for k in (0, 1))
        assert pick.honest_cm_s == pytest.approx(best)
        assert pick.honest_cm_s == pytest.approx(honest[pick.framework, pick.repetition])
        assert pick.draws == 3 and pick.diverged == 0


def test_a_clip_is_draw_0_with_the_cores_path_drawn(replayed):
    with Database(replayed, readonly=True) as db:
        gait = trace_gait(db, ("cpg-revde", "gecko", 0), OWN, draws=1)
    frames = gait_clip(gait, width=64, height=48, every=2)
    assert len(frames) == 4 and frames[0].shape == (48, 64, 3)  # steps 0, 2, 4 and 5
    env = ModBotEnv(gait.config.body, render_mode="rgb_array", width=64, height=48,
                    **gait.config.env_arguments())  # fmt: skip
    env.reset(seed=0)
    np.testing.assert_array_equal(frames[0], env.render())  # the start state, no path yet
    env.data.qpos[:] = gait.trace.qpos[-1, 0]
    mujoco.mj_forward(env.model, env.data)
    plain = env.render()
    env.close()
    assert not np.array_equal(frames[-1], plain)  # the last state, with its path


def test_the_gallery_command_writes_the_clips_and_the_page(replayed, honest, tmp_path, capsys):
    folder = tmp_path / "docs" / "gallery"
    argv = ["gaits", "--db", str(replayed), "--gallery", str(folder), "--robots", "gecko"]
    assert cli.main([*argv, "--quiet"]) == 0
    page = folder.with_name("gallery.md")
    assert capsys.readouterr().out.strip() == f"gallery: {page}, 3 clips in {folder}"
    text = page.read_text()
    assert text.startswith("# A gallery of gaits\n") and "6× real time" in text
    assert f"python -m baselines.study gaits --db {replayed} --gallery {folder}" in text
    assert "| robot | CPG+RevDE | ANN+RevDE | DRL+PPO |" in text
    for framework in FRAMEWORKS:
        image = folder / f"gecko-{framework}.webp"
        with Image.open(image) as clip:
            assert clip.format == "WEBP" and clip.size == (WIDTH, HEIGHT)
            assert clip.n_frames == 3  # steps 0 and 3 and the last, 5
        best = max((0, 1), key=lambda k: (honest[framework, k], -k))
        cell = f"](gallery/gecko-{framework}.webp)<br>run {best}: in learning "
        assert cell in text and f"honest **{honest[framework, best]:.1f}**" in text
    again = tmp_path / "again" / "gallery"
    assert cli.main(["gaits", "--db", str(replayed), "--gallery", str(again), "--quiet"]) == 0
    for image in folder.iterdir():  # the same study gives the same gallery
        assert (again / image.name).read_bytes() == image.read_bytes()


def test_a_study_without_honest_replays_says_how_to_make_them(tmp_path, capsys):
    db = tmp_path / "before.sqlite"
    with gzip.open(COMMITTED) as source, db.open("wb") as target:
        shutil.copyfileobj(source, target)  # its replays predate the honest score's starts
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["gaits", "--db", str(db), "--gallery", str(tmp_path / "gallery")])
    assert exit_info.value.code == 2
    assert "run `python -m baselines.study replay` first" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["gaits", "--db", str(db)])
    assert "gaits needs --robot NAME, or --gallery FOLDER" in capsys.readouterr().err


def test_a_clip_whose_draw_diverged_says_so(replayed):
    with Database(replayed, readonly=True) as db:
        (pick, *_) = best_runs(db, OWN)
        gait = trace_gait(db, pick.key, OWN, draws=1)
    alive = gait.trace.alive.copy()
    alive[3:, 0] = False  # draw 0 diverges after step 2
    stopped = replace(gait, trace=replace(gait.trace, alive=alive))
    page = gallery_page([Clip(pick, stopped, "gallery/x.webp")], OWN, "cmd", EVERY, FPS)
    assert page.count(" (diverged)") == 1 and "its clip holds its last state" in page
    assert " (diverged)" not in gallery_page([Clip(pick, gait, "x.webp")], OWN, "cmd", 1, 5.0)
