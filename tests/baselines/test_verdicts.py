"""The verdicts on the paper's claims follow their rules on studies whose truth is known:
invented best-so-far curves with 1% noise between repetitions."""

from dataclasses import replace

import numpy as np
import pytest

from baselines.study import verdicts
from baselines.study.data import StudyData, robot_tests
from baselines.study.verdicts import Outcome

HOLDS, DOES_NOT_HOLD, CANNOT_TELL = Outcome.HOLDS, Outcome.DOES_NOT_HOLD, Outcome.CANNOT_TELL
CANNOT_TELL_BUDGET = Outcome.CANNOT_TELL_BUDGET

CPG, ANN, PPO = "cpg-revde", "ann-revde", "drl-ppo"


def study(
    curves, robots=20, repetitions=5, noise=0.01, scale=None, params=None, seed=0, budget=1000
):
    """A StudyData of curves[framework](evaluations 1 to budget) on every robot, times
    scale[f][r]; noise: the SD of the repetitions' factor, or framework -> that."""
    rng = np.random.default_rng(seed)
    evaluations = np.arange(1, budget + 1, dtype=float)
    names = [f"r{i:02d}" for i in range(robots)]
    data, num_params = {}, {}
    for f, curve in curves.items():
        for i, r in enumerate(names):
            factor = 1.0 if scale is None else scale[f][i]
            sd = noise[f] if isinstance(noise, dict) else noise
            jitter = 1 + sd * rng.standard_normal((repetitions, 1))
            data[f, r] = factor * jitter * np.maximum.accumulate(curve(evaluations))[None, :]
            num_params[f, r] = 10 * (i + 1) if params is None else params[f][i]
    return StudyData(list(curves), names, [], budget, data, num_params, {}, [])


def verdict(data, number):
    return verdicts.judge(data, n_boot=300, claims=(number,))[0]


def fixed(finals):
    """A StudyData of (framework, robot) -> its runs' final best speeds, flat curves."""
    robots = list(dict.fromkeys(r for _, r in finals))
    curves = {k: np.repeat(np.asarray(v, float)[:, None], 1000, axis=1) for k, v in finals.items()}
    return StudyData([CPG, ANN, PPO], robots, [], 1000, curves, dict.fromkeys(finals, 10), {}, [])


def ramp(final, reach):
    return lambda e: final * np.minimum(1.0, e / reach)


def test_twice_the_cpg_holds_at_two_and_does_not_at_four():
    cpg = ramp(10.0, 1000)
    assert verdict(study({CPG: cpg, ANN: ramp(20.0, 500), PPO: cpg}), 1).verdict == HOLDS
    four = verdict(study({CPG: cpg, ANN: ramp(40.0, 500), PPO: cpg}), 1)
    assert (
        four.verdict == DOES_NOT_HOLD
        and "above" in four.why
        and "ratio of the means 3.99" in four.measured
    )
    edge = verdict(study({CPG: cpg, ANN: ramp(25.0, 500), PPO: cpg}, noise=0.03), 1)
    assert edge.verdict == CANNOT_TELL  # 2.5 is the end of "about twice"


def test_twice_is_judged_on_three_ratios_and_the_ratio_of_the_means_decides():
    cpg, ann = ramp(1.0, 1000), ramp(1.0, 500)
    # ten robots 12.5 against 10 (ratio 1.25), ten 8 against 2 (ratio 4): the means
    # 10.25 against 6 (1.71), the per-robot ratios' mean 2.62, their geometric mean √5
    scale = {CPG: [10.0] * 10 + [2.0] * 10, ANN: [12.5] * 10 + [8.0] * 10, PPO: [1.0] * 20}
    found = verdict(study({CPG: cpg, ANN: ann, PPO: cpg}, scale=scale), 1)
    assert found.verdict == HOLDS
    assert "ratio of the means 1.71 [1.70, 1.71] (holds)" in found.measured
    assert "mean of the per-robot ratios 2.62 [2.61, 2.63] (does not hold)" in found.measured
    assert "geometric mean of the per-robot ratios 2.23 [2.23, 2.24] (holds)" in found.measured
    assert "does not hold on their mean, holds on their geometric mean; the readings" in found.why
    scale[CPG][0] = 0.0  # a robot on which CPG+RevDE never moved: no per-robot ratio
    undefined = verdict(study({CPG: cpg, ANN: ann, PPO: cpg}, scale=scale), 1)
    assert undefined.verdict == HOLDS and "ratio of the means 1.86" in undefined.measured
    assert "mean of the per-robot ratios undefined (cannot tell)" in undefined.measured
    assert "undefined here, cannot be told" in undefined.why
    same = verdict(study({CPG: cpg, ANN: ramp(2.0, 500), PPO: cpg}), 1)
    assert "holds on their mean, holds on their geometric mean, as on the ratio" in same.why


def test_the_efficiency_counts_hold_at_370_and_730():
    ann = ramp(20.0, 740)  # CPG's 10 at 370; 20 * 730 / 740 at 730
    found = verdict(study({CPG: ramp(10.0, 1000), ANN: ann, PPO: ramp(ann(730.0), 900)}), 4)
    assert found.verdict == HOLDS and "after 371 evaluations [95% 370, 372]" in found.measured
    early = verdict(study({CPG: ramp(10.0, 1000), ANN: ramp(20.0, 200), PPO: ramp(19, 900)}), 4)
    assert early.verdict == DOES_NOT_HOLD and "after 101 evaluations" in early.measured
    assert "does not hold (sooner) and does not hold (sooner)" in early.why
    never = verdict(study({CPG: ramp(10.0, 1000), ANN: ramp(9.0, 200), PPO: ramp(5, 900)}), 4)
    assert never.verdict == DOES_NOT_HOLD and "> 1000" in never.measured


def test_ppo_first_at_200_then_ann_ahead_holds_and_its_reverse_does_not():
    ppo = lambda e: 20.0 * np.sqrt(e / 1000)  # noqa: E731
    ann = ramp(22.0, 600)  # below PPO at 200 (7.3 < 8.9), above at 600 and 1000
    assert verdict(study({CPG: ramp(3.0, 1000), ANN: ann, PPO: ppo}), 3).verdict == HOLDS
    swapped = verdict(study({CPG: ramp(3.0, 1000), ANN: ppo, PPO: ann}), 3)
    assert swapped.verdict == DOES_NOT_HOLD


def test_no_difference_at_first_then_ann_clearly_ahead_from_200():
    ppo = ramp(10.0, 1000)
    ann = lambda e: np.where(e <= 150, ppo(e), ppo(e) + (e - 150) / 20)  # noqa: E731
    found = verdict(study({CPG: ppo, ANN: ann, PPO: ppo}), 2)
    assert found.verdict == HOLDS, found.why
    late = lambda e: np.where(e <= 500, ppo(e), ppo(e) + (e - 500) / 20)  # noqa: E731
    assert verdict(study({CPG: ppo, ANN: late, PPO: ppo}), 2).verdict == DOES_NOT_HOLD


def test_sixteen_and_three_significant_wins_hold_and_all_twenty_do_not():
    n = 20
    ann_wins = [3.0] * 16 + [1.0] * 4
    ppo_wins = [1.0] * 16 + [3.0] * 3 + [1.0]
    scale = {CPG: [1.0] * n, ANN: ann_wins, PPO: ppo_wins}
    data = study({f: ramp(10.0, 500) for f in scale}, scale=scale)
    _, best = robot_tests(data)  # 5 against 5, fully apart: p 0.0079, Holm x3 = 0.024
    assert [best[r] for r in data.robots[:16]] == [ANN] * 16
    assert [best[r] for r in data.robots[16:19]] == [PPO] * 3
    found = verdict(data, 5)
    assert found.verdict == HOLDS and "DRL+PPO 3" in found.measured
    scale = {CPG: [1.0] * n, ANN: [3.0] * n, PPO: [2.0] * n}
    allwins = verdict(study({f: ramp(10.0, 500) for f in scale}, scale=scale), 5)
    assert allwins.verdict == DOES_NOT_HOLD  # DRL+PPO wins none, and is best on none
    assert "no robot can be" not in found.why + verdict(data, 8).why


def test_the_win_counts_have_intervals_and_one_that_moves_with_the_runs_cannot_tell():
    steps = np.arange(5) / 10
    first = {ANN: 3 + steps, PPO: 2 + steps, CPG: 1 + steps}  # ANN+RevDE fully apart
    second = {ANN: 2 + steps, PPO: 3 + steps, CPG: 1 + steps}  # DRL+PPO fully apart
    # DRL+PPO ahead, its lowest run below ANN+RevDE's highest: p 0.095 against it, but
    # significant in a resample without that ANN+RevDE run, a third of them
    near = {ANN: [2.0, 2.1, 2.2, 2.3, 3.35], PPO: 3 + steps, CPG: 1 + steps}
    robots = [first] * 15 + [second] * 3 + [near] * 2
    data = fixed({(f, f"r{i:02d}"): v[f] for i, v in enumerate(robots) for f in v})
    best = robot_tests(data)[1]
    assert list(best.values()) == [ANN] * 15 + [PPO] * 3 + [None] * 2
    found = verdict(data, 5)  # on the counts alone 15 and 3: it would hold
    assert "ANN+RevDE 15 [15, 15]" in found.measured and "DRL+PPO 3 [3, 5]" in found.measured
    assert found.verdict == CANNOT_TELL and "(3 of 20 ± 1): cannot tell" in found.why
    robots = [first] * 14 + [second] * 6
    data = fixed({(f, f"r{i:02d}"): v[f] for i, v in enumerate(robots) for f in v})
    above = verdict(data, 5)
    assert "DRL+PPO 6 [6, 6]" in above.measured and above.verdict == DOES_NOT_HOLD
    assert "(16 of 20, less 25%): holds" in above.why


@pytest.mark.parametrize("repetitions", [2, 4])
def test_below_five_repetitions_the_verdicts_say_no_robot_can_be_significantly_best(
    repetitions,
):
    scale = {CPG: [1.0] * 20, ANN: [3.0] * 20, PPO: [2.0] * 20}
    data = study({f: ramp(10.0, 500) for f in scale}, scale=scale, repetitions=repetitions)
    assert set(robot_tests(data)[1].values()) == {None}  # fully apart, yet not significant
    claim_5, claim_8 = verdict(data, 5), verdict(data, 8)
    reach = f"At {repetitions} repetitions a framework no robot can be significantly best"
    assert reach in claim_5.why and "rests on the best in the means until 5" in claim_5.why
    assert reach in claim_8.why and "robustness part cannot be told before 5" in claim_8.why
    assert claim_5.verdict == DOES_NOT_HOLD  # DRL+PPO is best in the means on none


def test_part_way_through_the_fifth_repetition_the_verdicts_name_the_robots_out_of_reach():
    scale = {CPG: [1.0] * 20, ANN: [3.0] * 20, PPO: [2.0] * 20}
    data = study({f: ramp(10.0, 500) for f in scale}, scale=scale, repetitions=5)
    for f in scale:
        for r in data.robots[12:]:
            data.curves[f, r] = data.curves[f, r][:4]
    # 5 runs against 5 is in reach, so r11 is too, though one framework has only 4 there
    data.curves[PPO, "r11"] = data.curves[PPO, "r11"][:4]
    best = robot_tests(data)[1]
    assert [best[r] for r in data.robots[:12]] == [ANN] * 12
    assert {best[r] for r in data.robots[12:]} == {None}
    claim_5, claim_8 = verdict(data, 5), verdict(data, 8)
    assert "ANN+RevDE 12 [12, 12] (" in claim_5.measured
    reach = "On 8 of the 20 robots (4 repetitions a framework) no framework can be"
    for found in (claim_5, claim_8):
        assert reach in found.why and "none counts as significantly best before 5" in found.why
        assert "At 4 repetitions" not in found.why


def test_the_cpg_is_steadiest_when_its_spread_is_the_smallest_on_every_robot():
    curves = {f: ramp(10.0, 500) for f in (CPG, ANN, PPO)}
    found = verdict(study(curves, noise={CPG: 0.01, ANN: 0.1, PPO: 0.1}), 6)
    assert found.verdict == HOLDS and "of 20 robots" in found.measured
    wider = verdict(study(curves, noise={CPG: 0.1, ANN: 0.01, PPO: 0.1}), 6)
    assert wider.verdict == DOES_NOT_HOLD


def spreads(cpg, other):
    """20 robots whose runs are mean + sd * z: (mean, sd) for CPG+RevDE and for the others."""
    z = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    runs = {CPG: cpg, ANN: other, PPO: other}
    return fixed({(f, f"r{i:02d}"): m + sd * z for i in range(20) for f, (m, sd) in runs.items()})


def test_the_steadiest_is_judged_on_the_sd_and_the_cv_tells_a_scale_effect():
    slow = verdict(spreads(cpg=(10.0, 0.5), other=(100.0, 1.5)), 6)  # SD 1/3, CV 10/3
    assert slow.verdict == HOLDS and "on the SD holds, on the CV does not hold" in slow.why
    assert "so 'holds' is a scale effect" in slow.why
    assert "SD: CPG+RevDE 0.79, ANN+RevDE 2.37, DRL+PPO 2.37" in slow.measured
    assert "CV: CPG+RevDE 0.079, ANN+RevDE 0.024, DRL+PPO 0.024" in slow.measured
    steady = verdict(spreads(cpg=(10.0, 0.1), other=(20.0, 1.0)), 6)  # both 1/10, 1/5
    assert steady.verdict == HOLDS and "'holds' is no scale effect" in steady.why
    relative = verdict(spreads(cpg=(100.0, 2.0), other=(10.0, 1.0)), 6)  # SD 2, CV 1/5
    assert relative.verdict == DOES_NOT_HOLD and "It holds on the CV only" in relative.why


def test_the_parameter_slopes_are_judged_by_sign_and_significance():
    n = 20
    params = {f: [10 * (i + 1) for i in range(n)] for f in (CPG, ANN, PPO)}
    falling = [2.0 - 0.05 * i for i in range(n)]
    rising = [1.0 + 0.05 * i for i in range(n)]
    scale = {CPG: rising, ANN: falling, PPO: falling}
    data = study({f: ramp(10.0, 500) for f in scale}, scale=scale, params=params)
    assert verdict(data, 7).verdict == HOLDS
    scale = {CPG: falling, ANN: falling, PPO: falling}
    data = study({f: ramp(10.0, 500) for f in scale}, scale=scale, params=params)
    assert verdict(data, 7).verdict == DOES_NOT_HOLD


def test_one_repetition_or_a_missing_framework_cannot_tell():
    curves = {CPG: ramp(10.0, 1000), ANN: ramp(20.0, 500), PPO: ramp(15.0, 500)}
    single = verdicts.judge(study(curves, repetitions=1), n_boot=50)
    assert {v.verdict for v in single} == {CANNOT_TELL}
    assert "one repetition" in single[0].why and "ratio of the means 2.00" in single[0].measured
    assert verdicts.preliminary(study(curves, robots=3, repetitions=1)) == (
        "3 of 20 robots, 1 repetition a robot (under 5)"
    )
    uneven = study(curves, repetitions=3)
    uneven.curves[CPG, "r00"] = uneven.curves[CPG, "r00"][:2]  # a study part-way through
    assert verdicts.preliminary(uneven) == "2 to 3 repetitions a robot (under 5)"
    nearly = study(curves, repetitions=5)
    nearly.curves[CPG, "r00"] = nearly.curves[CPG, "r00"][:4]  # the last repetition begun
    assert verdicts.preliminary(nearly) == "4 to 5 repetitions a robot (under 5 on some)"
    no_ppo = verdicts.judge(study({CPG: curves[CPG], ANN: curves[ANN]}), n_boot=50)
    assert no_ppo[0].verdict == HOLDS  # claim 1 needs only the two RevDE frameworks
    assert all(v.verdict == CANNOT_TELL and "DRL+PPO" in v.why for v in no_ppo[1:])


def test_a_replay_reading_judges_claim_8_without_its_efficiency_part():
    curves = {CPG: ramp(10.0, 1000), ANN: ramp(20.0, 500), PPO: ramp(15.0, 500)}
    learned = study(curves)
    finals = {key: values[:, -1:] for key, values in learned.curves.items()}
    replayed = replace(learned, budget=1, curves=finals, measure="replayed", learning=False)
    whole = verdict(learned, 8)
    assert whole.verdict == HOLDS and "reaches" in whole.measured and "efficiency" in whole.why
    part = verdicts.judge(replayed, n_boot=300, claims=verdicts.FINAL_CLAIMS)
    assert [v.number for v in part] == [1, 5, 6, 7, 8]
    assert part[-1].verdict == HOLDS and "reaches" not in part[-1].measured
    assert "efficacy and robustness parts only" in part[-1].why
    assert (
        part[-1].measured
        == whole.measured[: whole.measured.index("; reaches")]
        + (whole.measured[whole.measured.index("; significantly") :])
    )
    for v in verdicts.judge(replayed, n_boot=50, claims=(2, 3, 4)):
        assert v.verdict == CANNOT_TELL and "learning curves" in v.why


def test_the_verdicts_are_the_same_for_the_same_seed():
    curves = {CPG: ramp(10.0, 1000), ANN: ramp(20.0, 500), PPO: ramp(15.0, 500)}
    data = study(curves, noise=0.2)
    first = verdicts.judge(data, n_boot=100, seed=3)
    assert first == verdicts.judge(data, n_boot=100, seed=3)
    assert [v.number for v in first] == list(range(1, 9))
    assert all(isinstance(v.verdict, Outcome) for v in first)


def test_an_outcome_reads_as_the_verdict_written():
    assert [str(o) for o in Outcome] == [
        "holds", "does not hold", "cannot tell", "cannot tell (budget)",
        "cannot tell (checkpoints)",
    ]  # fmt: skip
    assert f"**{Outcome.CANNOT_TELL_BUDGET}**" == "**cannot tell (budget)**"
    assert f"{Outcome.CANNOT_TELL_CHECKPOINTS}" == "cannot tell (checkpoints)"
    assert Outcome("does not hold") is Outcome.DOES_NOT_HOLD


@pytest.mark.parametrize("repetitions", [5, 10])
def test_a_robot_whose_runs_are_fully_apart_is_significant_at_small_repetitions(repetitions):
    scale = {CPG: [1.0], ANN: [2.0], PPO: [1.5]}
    data = study({f: ramp(10.0, 500) for f in scale}, robots=1, scale=scale,
                 repetitions=repetitions)  # fmt: skip
    tests, best = robot_tests(data)
    assert len(tests) == 3 and best["r00"] == ANN


def test_robots_whose_evaluations_diverge_often_are_left_out_of_the_second_reading():
    curves = {CPG: ramp(10.0, 1000), ANN: ramp(20.0, 500), PPO: ramp(15.0, 500)}
    data = study(curves, robots=3)
    diverged = {(f, r): 0 for f in curves for r in data.robots}
    diverged[PPO, "r01"] = 51  # of 5 x 1000: just over 1%
    diverged[ANN, "r02"] = 50  # exactly 1%: kept
    kept, flagged = verdicts.without_diverging(replace(data, diverged=diverged))
    assert flagged == {"r01": pytest.approx(0.0102)}
    assert kept.robots == ["r00", "r02"] and all(k[1] != "r01" for k in kept.curves)
    assert verdicts.without_diverging(data) == (data, {})


def test_a_budget_short_of_a_claims_evaluations_cannot_judge_it():
    curves = {CPG: ramp(10.0, 1000), ANN: ramp(40.0, 5), PPO: ramp(5.0, 5)}
    short = verdicts.judge(study(curves, budget=10), n_boot=50)
    assert [v.verdict for v in short] == [CANNOT_TELL_BUDGET] * 8  # ratio 4: not "does not hold"
    assert short[3].why == (
        "it is about evaluations 370, 730 and 1000; this study's learning stops at 10."
    )
    assert short[0].why.startswith("it is about evaluation 1000;") and short[0].measured == "—"
    nearly = verdicts.judge(study(curves, budget=999), n_boot=50)
    assert {v.verdict for v in nearly} == {CANNOT_TELL_BUDGET}
    whole = verdict(study(curves), 1)
    assert whole.verdict == DOES_NOT_HOLD and "ratio of the means 3.99" in whole.measured
    learned = study(curves)
    replayed = replace(
        learned, budget=1, curves={k: v[:, -1:] for k, v in learned.curves.items()},
        measure="replayed", learning=False, learned_for=10,
    )  # fmt: skip
    for v in verdicts.judge(replayed, n_boot=50, claims=verdicts.FINAL_CLAIMS):
        assert v.verdict == CANNOT_TELL_BUDGET and "replayed runs learned for 10" in v.why


def test_a_longer_study_is_judged_at_the_papers_1000_evaluations():
    curves = {CPG: ramp(10.0, 1000), ANN: ramp(40.0, 2000), PPO: ramp(15.0, 1000)}
    longer = verdicts.judge(study(curves, budget=2000), n_boot=100)
    cut = study(curves, budget=1000)  # the same draws: the jitter is one factor a run
    assert longer == verdicts.judge(cut, n_boot=100)
    assert longer[0].verdict == HOLDS and "after 1000 evaluations" in longer[0].measured
