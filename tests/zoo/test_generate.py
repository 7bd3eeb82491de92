"""zoo.generate: novelty, max-min selection, and a small reproducible generator run."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.controllers import CpgController
from baselines.evaluation import BatchEvaluator
from modbot_gym import ModBotEnv
from modbot_gym.body import Body
from zoo import load_suite
from zoo.generate import body_speed, main, max_min_selection, novelty, rank_sum
from zoo.variation import random_body

MAX_MODULES = 10
SMALL_RUN = [
    "--population", "12", "--generations", "2", "--offspring", "6", "--select", "4",
    "--seed", "3", "--speed-seconds", "1", "--random-cpgs", "2",
    "--max-modules", str(MAX_MODULES), "--quiet",
]  # fmt: skip


def test_max_min_selection_picks_the_farthest_point_from_those_chosen():
    points = np.array([[0, 0], [10, 0], [0, 3], [5, 5], [9, 1]], dtype=float)
    # From A: B is farthest (10). Then D (min 7.07 to A and B) beats C (3) and E (1.41);
    # then C (3) beats E (1.41), although E is farther from A than C.
    assert max_min_selection(points, 4, first=0) == [0, 1, 3, 2]
    assert max_min_selection(points, 2, first=4) == [4, 2]
    with pytest.raises(ValueError):
        max_min_selection(points, 6)


def test_novelty_is_higher_far_from_the_others_and_near_the_archive_lower():
    points = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.1], [5.0, 5.0]])
    scores = novelty(points, k=2)
    assert np.argmax(scores) == 3
    assert scores[3] > 10 * scores[:3].max()
    # A point is not its own neighbour; a duplicate is, at distance 0.
    assert novelty(np.array([[1.0], [1.0]]), k=1).tolist() == [0.0, 0.0]
    near_archive = novelty(points, archive=np.array([[5.0, 5.1]]), k=1)
    assert near_archive[3] == pytest.approx(0.1)
    assert near_archive[:3] == pytest.approx(novelty(points, k=1)[:3])


def test_rank_sum_prefers_a_body_best_at_both():
    speeds = np.array([1.0, 3.0, 2.0])
    novelties = np.array([0.5, 0.9, 0.1])
    assert rank_sum(speeds, novelties).tolist() == [5.0, 2.0, 5.0]


def test_body_speed_is_a_function_of_body_and_seed_and_the_limit_zeroes_it():
    body = Body.parse("C[F:H0-B0,Bk:H0-B0]")
    first = body_speed(body, seed=1, random_cpgs=2, steps=3)
    assert first > 0
    assert body_speed(body, seed=1, random_cpgs=2, steps=3) == first
    assert body_speed(body, seed=1, random_cpgs=2, steps=3, speed_limit=first / 2) == 0.0


def test_small_run_writes_distinct_valid_bodies_and_repeats_for_the_same_seed(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    specs = main([*SMALL_RUN, "--out", str(a)])
    assert main([*SMALL_RUN, "--out", str(b), "--no-sheet"]) == specs

    assert list(specs) == ["gen000", "gen001", "gen002", "gen003"]
    assert load_suite(a) == specs
    assert len(set(specs.values())) == 4
    for spec in specs.values():
        body = Body.parse(spec)
        assert str(body) == spec
        assert len(body.modules) <= MAX_MODULES
        assert body.num_hinges >= 1
    assert (a / "suite.png").stat().st_size > 0
    for name in ["suite.csv", "evolution.csv", *(f"{n}.txt" for n in specs)]:
        assert (a / name).read_text() == (b / name).read_text(), name
    rows = (a / "suite.csv").read_text().splitlines()
    assert len(rows) == 5 and rows[0].startswith("name,speed_cm_s,novelty")
    speeds = [float(row.split(",")[1]) for row in rows[1:]]
    assert speeds[0] == max(speeds)  # the selection starts from the fastest
    assert len((a / "evolution.csv").read_text().splitlines()) == 1 + 3  # generations 0..2


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--population", "4", "--select", "5"], "--select 5 is larger than --population 4"),
        (["--physics", "fast-ish"], "unknown --physics 'fast-ish'"),
        (["--speed-seconds", "0.3"], "--speed-seconds must be a positive multiple of 0.2 s"),
        (["--population", "1"], "--population must be in [2, 20000]"),
        (["--population", "10", "--select", "6"], "more than the 5 fastest bodies"),
        (["--population", "20", "--max-modules", "2", "--select", "2"], "could not draw 20"),
        (["--crossover", "2"], "--crossover must be in [0, 1]"),
        (["--generations", "x"], "invalid int value"),
    ],
)
def test_bad_flags_exit_with_status_2_and_one_line(tmp_path, capsys, flags, message):
    with pytest.raises(SystemExit) as exit_info:
        main([*flags, "--out", str(tmp_path / "out")])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_an_out_folder_that_holds_specs_is_refused(tmp_path, capsys):
    (tmp_path / "old.txt").write_text("C[F:H0]")
    with pytest.raises(SystemExit) as exit_info:
        main(["--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "already holds *.txt body specs" in capsys.readouterr().err


def test_random_bodies_do_not_blow_up_under_the_default_physics():
    # The speed test selects for speed: a body flung off by an instability would win.
    rng = np.random.default_rng(0)
    bodies = [b for b in (random_body(rng) for _ in range(30)) if b.num_hinges][:20]
    assert len(bodies) == 20
    for index, body in enumerate(bodies):
        controller = CpgController.from_body(body)
        params = controller.sample_initial_population(np.random.default_rng(index), 3)
        result = BatchEvaluator(ModBotEnv(body), episode_steps=25).evaluate(controller, params)
        assert not result.diverged.any(), str(body)
