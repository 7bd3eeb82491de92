"""The reading "honest, at the checkpoints" follows the verdicts' rules at checkpoint
resolution, on invented honest scores whose verdicts a hand computation gives: every
framework's three runs on a robot score its value at the checkpoint, less 0.1, as is and
plus 0.1, so a resampled mean lies within 0.1 of the value and a difference of two
frameworks' means over robots within 0.2 of theirs."""

import re

import numpy as np
import pytest

from baselines.study import verdicts
from baselines.study.data import (
    CheckpointScores,
    StudyData,
    load,
    load_checkpoint_scores,
    load_replays,
)
from baselines.study.replay import replay_study
from baselines.study.report import write_report
from baselines.study.runner import StudySettings, run_study
from baselines.study.verdicts import Outcome
from baselines.study.verdicts.rules import combine

HOLDS, DOES_NOT_HOLD, CANNOT_TELL = Outcome.HOLDS, Outcome.DOES_NOT_HOLD, Outcome.CANNOT_TELL
COARSE = Outcome.CANNOT_TELL_CHECKPOINTS
CPG, ANN, PPO = "cpg-revde", "ann-revde", "drl-ppo"
CHECKPOINTS = (100, 200, 600, 1000)
SPREAD = np.array([-0.1, 0.0, 0.1])[:, None]


def reading(values, evaluations=CHECKPOINTS, robots=4):
    """A checkpoint reading of values[framework] (one a checkpoint) on every robot, the
    robot r's runs all r cm/s faster (which no difference between frameworks sees)."""
    names = [f"r{i}" for i in range(robots)]
    curves = {
        (f, r): np.asarray(v, float)[None, :] + i + SPREAD
        for f, v in values.items()
        for i, r in enumerate(names)
    }
    return StudyData(list(values), names, [], len(evaluations), curves,
                     dict.fromkeys(curves, 10), {}, [], measure="honest score at 1000",
                     learned_for=evaluations[-1], evaluations=tuple(evaluations))  # fmt: skip


def verdict(data, number):
    return verdicts.judge(data, n_boot=400, claims=(number,))[0]


def intervals(text):
    """Every "point [low, high]" in a verdict's text."""
    found = re.findall(r"(-?[\d.]+) \[(-?[\d.]+), (-?[\d.]+)\]", text)
    return [tuple(map(float, m)) for m in found]


def test_claim_3_at_the_checkpoints_holds_where_the_hand_computation_says():
    # at 200 PPO 5 > ANN 4 > CPG 3; at 600 ANN 8 > PPO 6 > CPG 4; at 1000 ANN 10 > 7 > 5
    values = {CPG: [1, 3, 4, 5], ANN: [1, 4, 8, 10], PPO: [1, 5, 6, 7]}
    found = verdict(reading(values), 3)
    assert found.verdict == HOLDS
    # PPO − CPG, PPO − ANN at 200; ANN − CPG, ANN − PPO at 600 and at 1000
    hand = [2.0, 1.0, 4.0, 2.0, 5.0, 3.0]
    shown = intervals(found.measured)
    assert [p for p, _, _ in shown] == pytest.approx(hand)
    for (_, low, high), d in zip(shown, hand):
        assert d - 0.2 <= low <= d <= high <= d + 0.2  # the resamples' bounds
    assert found.measured.startswith("Mean honest score over robots (cm/s), at 200: DRL+PPO >")
    values[ANN] = [1, 5.5, 8, 10]  # at 200 ANN 5.5 > PPO 5: PPO − ANN −0.5
    missed = verdict(reading(values), 3)
    assert missed.verdict == DOES_NOT_HOLD
    assert intervals(missed.measured)[1][0] == pytest.approx(-0.5)
    assert missed.why.startswith("Each difference must lie above 0: holds, does not hold, holds")


@pytest.mark.parametrize(
    "difference, later, overall",
    [
        ([0, 1, 2, 2], HOLDS, HOLDS),  # above from 200 on
        ([0, 0, 2, 2], COARSE, COARSE),  # above from 600, not at 200: (200, 600] vs 250
        ([0, 1, 0, 2], DOES_NOT_HOLD, DOES_NOT_HOLD),  # not above at 600
        ([0, 1, 2, -2], DOES_NOT_HOLD, DOES_NOT_HOLD),  # below at the end
        ([0, 1, 2, 0], CANNOT_TELL, CANNOT_TELL),  # covers 0 at the end
    ],
)
def test_claim_2_at_the_checkpoints(difference, later, overall):
    ppo = np.array([5.0, 5.0, 5.0, 5.0])
    found = verdict(reading({CPG: ppo, ANN: ppo + difference, PPO: ppo}), 2)
    assert found.verdict == overall
    assert found.why.endswith(f"the next): {later}.")
    assert "(the interval at checkpoint 100 covers 0): holds" in found.why
    ahead_at_first = verdict(reading({CPG: ppo, ANN: ppo + np.array([1, 1, 2, 2]), PPO: ppo}), 2)
    assert ahead_at_first.verdict == DOES_NOT_HOLD and "covers 0): does not hold" in (
        ahead_at_first.why
    )


def test_claim_4_brackets_the_reach_between_checkpoints():
    cpg, ppo = [1, 2, 3, 5], [1, 3, 5, 7]  # final levels 5 and 7 (6.5 and 8.5 over robots)
    # ANN reaches 5 at 200: (100, 200], sooner than 370 ± 25%; 7 at 600: (200, 600] vs 730
    early = verdict(reading({CPG: cpg, ANN: [4, 6, 8, 10], PPO: ppo}), 4)
    assert early.verdict == DOES_NOT_HOLD
    assert early.why.endswith("does not hold (sooner) and cannot tell (checkpoints).")
    assert "(6.50 cm/s) after 100, by 200 [95% from 101 to 200] (paper: 370)" in early.measured
    # 5 at 600 and 7 at 1000: (200, 600] and (600, 1000] both reach across the bands
    coarse = verdict(reading({CPG: cpg, ANN: [1, 2, 6, 10], PPO: ppo}), 4)
    assert coarse.verdict == COARSE and "(paper: 730)" in coarse.measured
    never = verdict(reading({CPG: cpg, ANN: [1, 2, 6, 6.5], PPO: ppo}), 4)  # not 7 by 1000
    assert never.verdict == DOES_NOT_HOLD and "not by 1000" in never.measured
    # finer checkpoints: 5 reached at 400 (after 300) and 7 at 800 (after 700), inside both
    finer = (100, 300, 400, 600, 700, 800, 1000)
    values = {CPG: [1] * 6 + [5], ANN: [1, 2, 6, 6, 6, 8, 9], PPO: [1] * 6 + [7]}
    found = verdict(reading(values, finer), 4)
    assert found.verdict == HOLDS, found.measured
    assert "after 300, by 400 [95% from 301 to 400]" in found.measured
    # ANN 0.05 under CPG's level at 300: some resamples reach it there, the bracket (100, 400]
    values[ANN] = [1, 4.95, 6, 6, 6, 8, 9]
    close = verdict(reading(values, finer), 4)
    assert "[95% from 101 to 400]" in close.measured
    assert close.verdict == COARSE


def test_every_claim_is_judged_on_the_checkpoint_reading():
    values = {CPG: [1, 3, 4, 5], ANN: [1, 4, 8, 10], PPO: [1, 5, 6, 7]}
    found = verdicts.judge(reading(values, robots=6), n_boot=200)
    assert [v.number for v in found] == list(range(1, 9))
    # at 1000, over robots 0 to 5 cm/s faster: ANN 10 + 2.5 against CPG 5 + 2.5
    assert found[0].verdict == HOLDS and "ratio of the means 1.67" in found[0].measured
    assert "at 1000 over 6 robots: ANN+RevDE 12.50 cm/s, CPG+RevDE 7.50" in found[0].measured
    assert "reaches CPG+RevDE's final level by checkpoint 600 (95% by 600)" in found[7].measured
    assert "efficiency (ANN+RevDE reaches every other" in found[7].why


def test_a_claim_whose_checkpoints_were_not_stored_cannot_be_told_from_them():
    values = {CPG: [1, 3, 5], ANN: [1, 4, 10], PPO: [1, 5, 7]}
    found = verdict(reading(values, (100, 200, 1000)), 3)
    assert found.verdict == COARSE and found.measured == "—"
    assert found.why == "it reads checkpoint(s) 600; this study's runs have them at 100, 200, 1000."
    short = verdict(reading(values, (10, 20, 30)), 3)
    assert short.verdict == Outcome.CANNOT_TELL_BUDGET  # the budget is checked first


def test_a_longer_studys_checkpoints_are_judged_up_to_1000():
    values = {CPG: [1, 3, 4, 5, 9], ANN: [1, 4, 8, 10, 1], PPO: [1, 5, 6, 7, 20]}
    longer = verdicts.judge(reading(values, (*CHECKPOINTS, 2000)), n_boot=100)
    cut = {f: v[:4] for f, v in values.items()}
    assert longer == verdicts.judge(reading(cut), n_boot=100)


def test_parts_left_open_by_the_checkpoints_alone_leave_the_claim_so():
    assert combine([HOLDS, COARSE]) == COARSE
    assert combine([CANNOT_TELL, COARSE]) == CANNOT_TELL
    assert combine([DOES_NOT_HOLD, COARSE]) == DOES_NOT_HOLD


def test_the_reading_is_made_of_the_scores_up_to_1000():
    learned = reading({CPG: [1, 2, 3, 4], ANN: [2, 3, 4, 5]}, robots=2)
    honest = {key: np.arange(15.0).reshape(3, 5) for key in learned.curves}
    diverged = {key: np.array([0, 0, 0, 2, 1]) for key in learned.curves}
    scores = CheckpointScores("euler:0.001", (*CHECKPOINTS, 2000), 20, 0.01, 0,
                              honest, honest, diverged)  # fmt: skip
    found = verdicts.checkpoint_reading(scores, learned)
    assert found.evaluations == CHECKPOINTS and found.budget == 4 and found.learned_for == 2000
    np.testing.assert_array_equal(found.final(CPG, "r0"), [3.0, 8.0, 13.0])
    assert found.robots == ["r0", "r1"] and found.diverged[CPG, "r0"] == 2
    assert found.measure == (
        "honest score at checkpoint 1000 (euler:0.001, mean of 20 perturbed starts within "
        "±0.01 rad)"
    )
    with pytest.raises(ValueError, match=r"scores\.evaluations"):
        verdicts.checkpoint_reading(CheckpointScores("e", (2000,), 2, 0.01, 0, {}, {}, {}), learned)


# ------------------------------------------------------------------ a real tiny study
OWN = "implicitfast:0.002"  # the fast preset's integration


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """Every framework learning for the paper's 1000 evaluations (5 control steps each)
    on one robot, twice; replayed (3 starts) and reported."""
    db = tmp_path_factory.mktemp("full") / "study.sqlite"
    settings = StudySettings(evaluations=1000, physics="fast", max_episode_steps=5)
    run_study(db, ["cpg-revde", "ann-revde", "drl-ppo"], ["snake"], 2, settings, workers=2,
              progress=False)  # fmt: skip
    replay_study(db, [], draws=3, progress=False)
    write_report(db, db.parent / "report", n_boot=50)
    return db


def test_a_real_studys_report_judges_the_claims_at_the_checkpoints(full):
    scores = load_checkpoint_scores(full)
    assert scores.evaluations == CHECKPOINTS
    found = verdicts.checkpoint_reading(scores, load(full))
    # the budget's checkpoint is the learned controller, its replay reused
    replayed = load_replays(full, OWN)
    for key in found.curves:
        np.testing.assert_array_equal(found.final(*key), replayed.final(*key))
    summary = (full.parent / "report" / "verdicts_summary.md").read_text().splitlines()
    header = f"| learning's best | replayed, {OWN} | honest, at the checkpoints |"
    assert summary[0].endswith(header)
    rows = [row.split(" | ") for row in summary[2:]]
    assert [row[-1] != "— |" for row in rows] == [True] * 8  # every claim judged
    for number in (1, 5, 6, 7):  # on final speeds: as the replays judge them
        assert rows[number - 1][-1] == rows[number - 1][-2] + " |"
    # claim 3's differences at 200, by hand from the honest scores
    at_200 = {f: scores.honest[f, "snake"][:, 1].mean() for f in found.frameworks}
    report = (full.parent / "report" / "report.md").read_text()
    claim_3 = next(line for line in report.splitlines() if line.startswith("**3, honest"))
    assert f"DRL+PPO − CPG+RevDE {at_200[PPO] - at_200[CPG]:.2f} [" in claim_3
    assert f"DRL+PPO − ANN+RevDE {at_200[PPO] - at_200[ANN]:.2f} [" in claim_3
