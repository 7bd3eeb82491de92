"""The judges of claims 1 to 4, on the mean best-so-far curves over robots: the ratio
of ANN+RevDE's final level to CPG+RevDE's (1), the differences between the frameworks over
the evaluations (2, 3) and the evaluations ANN+RevDE needs to reach the others' final
levels (4). Each returns a :class:`~baselines.study.verdicts.rules.Measurement`.
"""

from __future__ import annotations

import numpy as np

from baselines.study.data import (
    StudyData,
    checkpoints,
)
from baselines.study.verdicts.rules import (
    ABOUT,
    ANN,
    CANNOT_TELL,
    CPG,
    DOES_NOT_HOLD,
    HOLDS,
    PPO,
    SHORT,
    Curves,
    Measurement,
    Outcome,
    about,
    ahead,
    ci,
    column,
    combine,
    curve_value,
    interval95,
    label,
    reach,
    shown_evaluations,
)


def _ratios(
    data: StudyData, c: Curves
) -> tuple[list[tuple[str, float, np.ndarray]], np.ndarray | None]:
    """Claim 1's three readings of ANN+RevDE over CPG+RevDE, each a name, its point and
    its bootstrap resamples: the ratio of the means over robots (the decider), the mean
    of the per-robot ratios and their geometric mean; and the per-robot ratios. Those
    rest on every robot's mean, in the runs and in every resample, being above 0; where
    one is not, they are nan and None."""
    first = c.point[ANN][-1] / c.point[CPG][-1], c.boot[ANN][:, -1] / c.boot[CPG][:, -1]
    ann = np.array([data.efficacy(ANN, r) for r in data.robots])
    cpg = np.array([data.efficacy(CPG, r) for r in data.robots])
    ratio = None
    mean = geometric = np.nan, np.full(len(first[1]), np.nan)
    if min(ann.min(), cpg.min(), c.robots[ANN].min(), c.robots[CPG].min()) > 0:
        ratio, boot = ann / cpg, c.robots[ANN] / c.robots[CPG]
        mean = ratio.mean(), boot.mean(axis=1)
        geometric = np.exp(np.log(ratio).mean()), np.exp(np.log(boot).mean(axis=1))
    readings = [
        ("ratio of the means", *first),
        ("mean of the per-robot ratios", *mean),
        ("geometric mean of the per-robot ratios", *geometric),
    ]
    return readings, ratio


def _twice(verdict: Outcome, low: float) -> str:
    """Where the interval of a ratio, from ``low``, lies for its ``verdict`` on "about
    twice"."""
    band = f"{(1 - ABOUT) * 2:g}–{(1 + ABOUT) * 2:g} (twice ± 25%)"
    if verdict == HOLDS:
        return f"lies inside {band}."
    if verdict == DOES_NOT_HOLD:
        return f"lies {'above' if low > 2 else 'below'} {band}" + (
            f"; {label(ANN)} is ahead of {label(CPG)} all the same." if low > 1 else "."
        )
    return f"reaches across an end of {band}."


def claim_1(data: StudyData, c: Curves) -> Measurement:
    found, per_robot = _ratios(data, c)
    readings = []
    for name, point, boot in found:
        low, high = interval95(boot)
        if np.isfinite(point):
            readings.append((name, ci(point, low, high), about(low, high, 2.0), low))
        else:
            readings.append((name, "undefined", CANNOT_TELL, low))
    measured = (
        f"Mean {data.measure} over {len(data.robots)} robots: "
        f"{label(ANN)} {c.point[ANN][-1]:.2f} cm/s, {label(CPG)} {c.point[CPG][-1]:.2f} "
        "cm/s; "
        + "; ".join(f"{name} {shown} ({v})" for name, shown, v, _ in readings)
        + "; "
        + (
            f"per robot the ratio runs from {per_robot.min():.2f} to {per_robot.max():.2f}."
            if per_robot is not None
            else "a robot's mean is not above 0 (in the runs or a resample), so the per-robot "
            "ratios are undefined."
        )
    )
    _, figure, verdict, low = readings[0]
    why = (
        "The ratio of the means decides, as the paper's mean-fitness figure plots the mean "
        f"over robots: its interval {_twice(verdict, low)}"
    )
    others = [v for _, _, v, _ in readings[1:]]
    if per_robot is None:
        why += " The per-robot ratios, undefined here, cannot be told."
    else:
        why += (
            " The per-robot ratios weigh every robot alike, however fast: "
            f"{others[0]} on their mean, {others[1]} on their geometric mean"
            + (
                ", as on the ratio of the means."
                if set(others) == {verdict}
                else "; the readings disagree, so the verdict rests on how the robots are weighed."
            )
        )
    return Measurement(measured, verdict, why, figure)


def claim_2(data: StudyData, c: Curves) -> Measurement:
    first, latest = 100, (1 + ABOUT) * 200
    low, high = interval95(c.boot[ANN] - c.boot[PPO])
    above = low > 0
    below = np.flatnonzero(~above)
    separated = None if not above[-1] else int(below[-1] + 2) if below.size else 1
    found = {m: c.difference(ANN, PPO, m) for m in sorted({first, *checkpoints(data.budget)})}
    shown = "; ".join(f"at {m}: {ci(*d)}" for m, d in found.items())
    measured = f"{label(ANN)} − {label(PPO)}, mean best speed over robots (cm/s): {shown}. " + (
        f"Its interval lies above 0 from evaluation {separated} to the end."
        if separated
        else "Its interval does not stay above 0 to the end."
    )
    at_first = HOLDS if low[first - 1] <= 0 <= high[first - 1] else DOES_NOT_HOLD
    if separated is not None:
        later = HOLDS if separated <= latest else DOES_NOT_HOLD
    else:
        later = DOES_NOT_HOLD if high[-1] < 0 else CANNOT_TELL
    why = (
        f"No difference at first (the interval at evaluation {first} covers 0): {at_first}; "
        f"clearly higher after about 200 (the interval above 0 from "
        f"evaluation {latest:.0f} or earlier to the end): {later}."
    )
    figure = f"at {first}: {ci(*found[first])}; " + (
        f"above 0 from {separated}" if separated else "not above 0 to the end"
    )
    return Measurement(measured, combine([at_first, later]), why, figure)


def claim_3(data: StudyData, c: Curves) -> Measurement:
    """Claim 3 at the boxplots' evaluations, which a curve at checkpoints has too."""
    early, middle, end = checkpoints(data.evaluations[-1] if data.evaluations else data.budget)
    parts, shown, deciding = [], [], []
    for mark, leader in ((early, PPO), (middle, ANN), (end, ANN)):
        means = {f: c.point[f][column(data.evaluations, mark)] for f in data.frameworks}
        order = " > ".join(label(f) for f in sorted(means, key=means.get, reverse=True))
        diffs, closest = [], None
        for other in (CPG, ANN, PPO):
            if other == leader:
                continue
            point, low, high = c.difference(leader, other, mark)
            parts.append(ahead(low, high))
            diffs.append(f"{label(leader)} − {label(other)} {ci(point, low, high)}")
            if closest is None or low < closest[1]:
                closest = (other, low, f"{SHORT[leader]} − {SHORT[other]} {ci(point, low, high)}")
        shown.append(f"at {mark}: {order}; " + ", ".join(diffs))
        deciding.append(f"{mark}: {closest[2]}")
    measured = f"Mean {curve_value(data)} over robots (cm/s), " + "; ".join(shown) + "."
    why = f"Each difference must lie above 0: {', '.join(parts)} (in the order shown)."
    # the figure: at each evaluation the leader's difference from its closest rival
    return Measurement(measured, combine(parts), why, "; ".join(deciding))


def claim_4(data: StudyData, c: Curves) -> Measurement:
    parts, said, shown, figure = [], [], [], []
    for other, target in ((CPG, 370), (PPO, 730)):
        point = reach(c.point[ANN], np.array([c.point[other][-1]]), data.budget)[0]
        boot = reach(c.boot[ANN], c.boot[other][:, -1], data.budget)
        low, high = np.percentile(boot, [2.5, 97.5], method="inverted_cdf")
        part = DOES_NOT_HOLD if point > data.budget else about(low, high, target)
        parts.append(part)
        sooner = "sooner" if high < target else "later"
        said.append(f"{part} ({sooner})" if part == DOES_NOT_HOLD else str(part))
        at, first, last = (shown_evaluations(e, data.budget) for e in (point, low, high))
        shown.append(
            f"{label(other)}'s final level ({c.point[other][-1]:.2f} cm/s) after "
            f"{at} evaluations [95% {first}, {last}] (paper: {target:.0f})"
        )
        figure.append(f"{SHORT[other]}'s level after {at} [{first}, {last}] (paper {target})")
    measured = (
        f"{label(ANN)}'s mean best-so-far curve over robots reaches " + "; ".join(shown) + "."
    )
    why = f"Each count's interval must lie within ± 25% of the paper's: {said[0]} and {said[1]}."
    return Measurement(measured, combine(parts), why, "; ".join(figure))
