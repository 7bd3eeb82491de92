"""The verdict on each claim of the paper, computed from a study's data.

Every claim gets a measurement with a 95% interval or a test, and one of three verdicts:

- **holds**: the measurement says what the paper says, beyond its uncertainty;
- **does not hold**: it says otherwise, beyond its uncertainty;
- **cannot tell**: its uncertainty covers both; **cannot tell (budget)** where the
  study's runs stop before the evaluations the claim is about.

:func:`judge` returns them as :class:`Verdict` records, the verdict an :class:`Outcome`.

The rules, fixed when 10 of the study's 300 runs were done (one repetition of four
robots, too few to decide any verdict):

- Intervals are stratified bootstrap 95% intervals (percentiles 2.5 and 97.5; repetitions
  resampled within each framework and robot) of the statistic the paper plots: the mean
  over robots of each robot's mean best-so-far curve.
- "About x" means x ± 25%. A claim of about x holds when the interval lies inside
  [0.75 x, 1.25 x], does not hold when it lies outside, and cannot be told otherwise.
- "A is ahead of B" holds when the interval of A − B lies above 0 and does not hold when
  it lies below; "no difference" holds when the interval covers 0.
- A claim of several parts holds when every part holds, does not hold when any part does
  not, and cannot be told otherwise.
- Per-robot significance is :func:`baselines.study.data.robot_tests` (Mann–Whitney U,
  Holm within the robot, α = 0.05); trends over robots use ``scipy.stats.linregress``
  (claim 7) and paired Wilcoxon signed-rank tests (claim 6), Holm-corrected together
  (for claim 6, the two tests of each measure).

Added when the study was done (issue 26, point 5), for the readings a reviewer would
dispute; the deciders of claims 1 and 6 are those fixed before:

- Claim 1's "twice" is read three ways, each with its interval and verdict shown: the
  ratio of the means over robots, which decides (the paper's mean-fitness figure plots
  the mean over robots, so its "twice" is a ratio of those means), the mean of the
  per-robot ratios and their geometric mean (which weigh every robot alike, however
  fast; the arithmetic one leans to the robots where CPG+RevDE is slow).
- Claim 5's counts of robots where a framework is significantly best get intervals: the
  same resampling of the runs, every robot tested again and the robots recounted
  (:func:`_win_intervals`, its own random stream). A count holds when its interval lies
  in the paper's range, does not hold when it lies above, or below where the means rule
  out more repetitions lifting it, and cannot be told otherwise. (Before, the point
  counts decided.)
- Claim 6 is judged on two spreads of each robot's runs: the SD, which decides (the
  paper's claim and its bands are absolute), and the CV, the SD over the robot's mean. A
  slower framework's runs spread less in cm/s for its speed alone, so where the two
  disagree the verdict says that "holds" is a scale effect.
- Each claim is about the evaluations it names, and its final results about the paper's
  1000: a study whose runs learned for fewer cannot judge it (cannot tell (budget)), and
  a longer study's curves are judged cut at 1000. (Before, the counts were scaled to a
  smaller budget, which judged a 20-evaluation study's "after 370" at evaluation 7.)

A study with fewer than 20 robots or fewer than 5 repetitions is judged by the same rules,
its verdicts marked preliminary by :func:`preliminary`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from enum import Enum
from itertools import combinations

import numpy as np
from scipy import stats as scipy_stats

from baselines.frameworks import FRAMEWORKS
from baselines.study import stats
from baselines.study.data import (
    ALPHA,
    StudyData,
    checkpoints,
    robot_tests,
    significantly_best,
)

__all__ = [
    "DIVERGED_LIMIT",
    "FINAL_CLAIMS",
    "FINAL_PARTS",
    "Outcome",
    "Verdict",
    "judge",
    "preliminary",
    "without_diverging",
]

ABOUT = 0.25  # "about x" is x ± 25%
PAPER_BUDGET, PAPER_ROBOTS = 1000, 20
CPG, ANN, PPO = "cpg-revde", "ann-revde", "drl-ppo"
#: A robot on which more than this share of some framework's evaluations diverged (and
#: scored 0) is left out of the verdicts' second reading (:func:`without_diverging`).
DIVERGED_LIMIT = 0.01


class Outcome(str, Enum):
    """A verdict on a claim (module docstring); its value is the verdict as written."""

    HOLDS = "holds"
    DOES_NOT_HOLD = "does not hold"
    CANNOT_TELL = "cannot tell"
    #: a claim about more evaluations than the study's runs learned for
    CANNOT_TELL_BUDGET = "cannot tell (budget)"

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


#: shorthand for the rules below
HOLDS, DOES_NOT_HOLD, CANNOT_TELL = Outcome.HOLDS, Outcome.DOES_NOT_HOLD, Outcome.CANNOT_TELL


@dataclass(frozen=True)
class Verdict:
    """One claim of the paper and where this study puts it.

    Attributes:
        number: the claim's number, 1 to 8.
        claim: what the paper states, in short.
        where: where the paper states it.
        measured: what this study measured, with its intervals or tests.
        verdict: where the measurement puts the claim.
        why: the rule that decided it, on these figures.
    """

    number: int
    claim: str
    where: str
    measured: str
    verdict: Outcome
    why: str


@dataclass(frozen=True)
class Measurement:
    """What a claim's judge found: the ``measured`` text, the ``verdict`` and ``why``."""

    measured: str
    verdict: Outcome
    why: str


def _label(name: str) -> str:
    return FRAMEWORKS[name].label


def _combine(parts: Sequence[Outcome]) -> Outcome:
    if DOES_NOT_HOLD in parts:
        return DOES_NOT_HOLD
    return HOLDS if all(p == HOLDS for p in parts) else CANNOT_TELL


def _ahead(low: float, high: float) -> Outcome:
    """The verdict on "ahead" from the interval of a difference."""
    return HOLDS if low > 0 else DOES_NOT_HOLD if high < 0 else CANNOT_TELL


def _about(low: float, high: float, x: float) -> Outcome:
    """The verdict on "about x" from an interval."""
    lo, hi = (1 - ABOUT) * x, (1 + ABOUT) * x
    if lo <= low and high <= hi:
        return HOLDS
    return DOES_NOT_HOLD if high < lo or low > hi else CANNOT_TELL


def _interval(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    low, high = np.percentile(samples, [2.5, 97.5], axis=0)
    return low, high


def _ci(point: float, low: float, high: float, digits: int = 2) -> str:
    return f"{point:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


class _Curves:
    """Each framework's mean-over-robots best-so-far curve and its bootstrap resamples;
    from the same resamples, ``robots``: each robot's mean final value, (n_boot, robots)
    in ``data.robots`` order."""

    def __init__(self, data: StudyData, n_boot: int, rng: np.random.Generator):
        self.point: dict[str, np.ndarray] = {}
        self.boot: dict[str, np.ndarray] = {}
        self.robots: dict[str, np.ndarray] = {}
        for f in data.frameworks:
            per_robot = [data.curves[f, r] for r in data.robots]
            self.point[f] = np.mean([c.mean(axis=0) for c in per_robot], axis=0)
            total = np.zeros((n_boot, data.budget))
            self.robots[f] = np.zeros((n_boot, len(per_robot)))
            for i, c in enumerate(per_robot):
                draws = rng.integers(0, len(c), size=(n_boot, len(c)))
                for k in range(len(c)):
                    total += c[draws[:, k]] / len(c)
                self.robots[f][:, i] = c[draws, -1].mean(axis=1)
            self.boot[f] = total / len(per_robot)

    def difference(self, a: str, b: str, evaluation: int) -> tuple[float, float, float]:
        """A − B at an evaluation (from 1): the point and its interval."""
        i = evaluation - 1
        low, high = _interval(self.boot[a][:, i] - self.boot[b][:, i])
        return float(self.point[a][i] - self.point[b][i]), float(low), float(high)


def _reach(curves: np.ndarray, levels: np.ndarray, budget: int) -> np.ndarray:
    """First evaluation at which each curve reaches its level; budget + 1 where none does."""
    hits = np.atleast_2d(curves) >= np.reshape(levels, (-1, 1))
    return np.where(hits.any(axis=1), hits.argmax(axis=1) + 1, budget + 1)


def _evaluations(value: float, budget: int) -> str:
    return f"> {budget}" if value > budget else f"{value:.0f}"


def _missing(data: StudyData, needed: Sequence[str]) -> str | None:
    absent = [f for f in needed if f not in data.frameworks]
    if absent:
        return "the study has no runs of " + " or ".join(map(_label, absent))
    if not data.robots:
        return "no robot has done runs of every framework"
    return None


# ---------------------------------------------------------------------- the claims
def _ratios(
    data: StudyData, c: _Curves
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
            f"; {_label(ANN)} is ahead of {_label(CPG)} all the same." if low > 1 else "."
        )
    return f"reaches across an end of {band}."


def _claim_1(data: StudyData, c: _Curves) -> Measurement:
    found, per_robot = _ratios(data, c)
    readings = []
    for name, point, boot in found:
        low, high = _interval(boot)
        if np.isfinite(point):
            readings.append((name, _ci(point, low, high), _about(low, high, 2.0), low))
        else:
            readings.append((name, "undefined", CANNOT_TELL, low))
    measured = (
        f"Mean {data.measure} over {len(data.robots)} robots: "
        f"{_label(ANN)} {c.point[ANN][-1]:.2f} cm/s, {_label(CPG)} {c.point[CPG][-1]:.2f} "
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
    _, _, verdict, low = readings[0]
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
    return Measurement(measured, verdict, why)


def _claim_2(data: StudyData, c: _Curves) -> Measurement:
    first, latest = 100, (1 + ABOUT) * 200
    low, high = _interval(c.boot[ANN] - c.boot[PPO])
    above = low > 0
    below = np.flatnonzero(~above)
    separated = None if not above[-1] else int(below[-1] + 2) if below.size else 1
    marks = sorted({first, *checkpoints(data.budget)})
    shown = "; ".join(f"at {m}: {_ci(*c.difference(ANN, PPO, m))}" for m in marks)
    measured = f"{_label(ANN)} − {_label(PPO)}, mean best speed over robots (cm/s): {shown}. " + (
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
    return Measurement(measured, _combine([at_first, later]), why)


def _claim_3(data: StudyData, c: _Curves) -> Measurement:
    early, middle, end = checkpoints(data.budget)
    parts, shown = [], []
    for mark, leader in ((early, PPO), (middle, ANN), (end, ANN)):
        means = {f: c.point[f][mark - 1] for f in data.frameworks}
        order = " > ".join(_label(f) for f in sorted(means, key=means.get, reverse=True))
        diffs = []
        for other in (CPG, ANN, PPO):
            if other == leader:
                continue
            point, low, high = c.difference(leader, other, mark)
            parts.append(_ahead(low, high))
            diffs.append(f"{_label(leader)} − {_label(other)} {_ci(point, low, high)}")
        shown.append(f"at {mark}: {order}; " + ", ".join(diffs))
    measured = "Mean best speed over robots (cm/s), " + "; ".join(shown) + "."
    why = f"Each difference must lie above 0: {', '.join(parts)} (in the order shown)."
    return Measurement(measured, _combine(parts), why)


def _claim_4(data: StudyData, c: _Curves) -> Measurement:
    parts, said, shown = [], [], []
    for other, target in ((CPG, 370), (PPO, 730)):
        point = _reach(c.point[ANN], np.array([c.point[other][-1]]), data.budget)[0]
        boot = _reach(c.boot[ANN], c.boot[other][:, -1], data.budget)
        low, high = np.percentile(boot, [2.5, 97.5], method="inverted_cdf")
        part = DOES_NOT_HOLD if point > data.budget else _about(low, high, target)
        parts.append(part)
        sooner = "sooner" if high < target else "later"
        said.append(f"{part} ({sooner})" if part == DOES_NOT_HOLD else str(part))
        shown.append(
            f"{_label(other)}'s final level ({c.point[other][-1]:.2f} cm/s) after "
            f"{_evaluations(point, data.budget)} evaluations [95% "
            f"{_evaluations(low, data.budget)}, {_evaluations(high, data.budget)}] "
            f"(paper: {target:.0f})"
        )
    measured = (
        f"{_label(ANN)}'s mean best-so-far curve over robots reaches " + "; ".join(shown) + "."
    )
    why = f"Each count's interval must lie within ± 25% of the paper's: {said[0]} and {said[1]}."
    return Measurement(measured, _combine(parts), why)


def _wins(data: StudyData) -> tuple[dict[str, int], dict[str, int], dict[str, list[str]]]:
    """Per framework: robots where it is significantly best, best in the means, and which."""
    _, best = robot_tests(data)
    significant = dict.fromkeys(data.frameworks, 0)
    in_means = dict.fromkeys(data.frameworks, 0)
    which: dict[str, list[str]] = {f: [] for f in data.frameworks}
    for robot in data.robots:
        top = max(data.frameworks, key=lambda f: data.efficacy(f, robot))
        in_means[top] += 1
        if best[robot] is not None:
            significant[best[robot]] += 1
            which[best[robot]].append(robot)
    return significant, in_means, which


def _win_intervals(
    data: StudyData, n_boot: int, rng: np.random.Generator
) -> dict[str, tuple[int, int]]:
    """Per framework, the 95% interval of its count of robots where it is significantly
    best: each robot's runs of each framework resampled (as for the other intervals), the
    robot tested again (:func:`~baselines.study.data.significantly_best`) and the robots
    counted, ``n_boot`` times.

    A resample repeats some runs and drops others, so two frameworks whose runs overlap by
    one can come apart in it, and a count near the edge of significance moves: the
    interval says how much the count rests on which runs happened, not what 20
    repetitions would give.
    """
    counts = np.zeros((n_boot, len(data.frameworks)), int)
    for robot in data.robots:
        finals = {}
        for f in data.frameworks:
            runs = data.final(f, robot)
            finals[f] = runs[rng.integers(0, len(runs), size=(n_boot, len(runs)))]
        best = np.array(significantly_best(finals)[-1], dtype=object)
        for j, f in enumerate(data.frameworks):
            counts[:, j] += best == f
    low, high = np.percentile(counts, [2.5, 97.5], axis=0, method="inverted_cdf")
    return {f: (int(low[j]), int(high[j])) for j, f in enumerate(data.frameworks)}


def _count_part(
    interval: tuple[int, int], at_least: int, at_most: int, in_means: int, behind: bool
) -> Outcome:
    """The verdict on "significantly best on at_least to at_most robots" from the count's
    interval: holds inside, does not hold above; below, does not hold only where more
    repetitions could not lift it (best in the means on fewer robots than at_least, or
    ``behind`` another framework), else cannot tell."""
    low, high = interval
    if at_least <= low and high <= at_most:
        return HOLDS
    if low > at_most or (high < at_least and (in_means < at_least or behind)):
        return DOES_NOT_HOLD
    return CANNOT_TELL


def _claim_5(data: StudyData, c: _Curves, n_boot: int, rng: np.random.Generator) -> Measurement:
    n = len(data.robots)
    significant, in_means, which = _wins(data)
    interval = _win_intervals(data, n_boot, rng)
    ann_needs = math.ceil((1 - ABOUT) * 16 * n / PAPER_ROBOTS)
    ppo_range = (round(2 * n / PAPER_ROBOTS), round(4 * n / PAPER_ROBOTS))
    reps = sorted(set(_repetition_counts(data)))
    measured = (
        f"Of {n} robots ({'/'.join(map(str, reps))} repetition{'s' if reps != [1] else ''} "
        "each), significantly best: "
        + ", ".join(
            f"{_label(f)} {significant[f]} [{interval[f][0]}, {interval[f][1]}]"
            + (f" ({', '.join(which[f])})" if which[f] else "")
            for f in data.frameworks
        )
        + "; best in the means: "
        + ", ".join(f"{_label(f)} {in_means[f]}" for f in data.frameworks)
        + f". Intervals: {n_boot} resamples of the runs within each robot and framework, "
        "each recounted."
    )
    behind = any(interval[f][0] > interval[ANN][1] for f in data.frameworks if f != ANN)
    ann = _count_part(interval[ANN], ann_needs, n, in_means[ANN], behind)
    ppo = _count_part(interval[PPO], *ppo_range, in_means[PPO], False)
    why = (
        f"Each count's interval must lie in the paper's range: {_label(ANN)} significantly "
        f"best on at least {ann_needs} (16 of 20, less 25%): {ann}; {_label(PPO)} on "
        f"{ppo_range[0]} to {ppo_range[1]} (3 of 20 ± 1): {ppo}. Above the range it does "
        "not hold; below it, only where the framework is best in the means on too few "
        f"robots (or, for {_label(ANN)}, behind another framework's interval), since "
        "elsewhere more repetitions could lift it (cannot tell); the paper had 20 "
        "repetitions per robot."
    ) + _out_of_reach(data, "this verdict rests on the best in the means until")
    return Measurement(measured, _combine([ann, ppo]), why)


def _out_of_reach(data: StudyData, then: str) -> str:
    """Why no framework can be significantly best on some robots at their repetitions,
    and ``then`` what follows where that holds of every robot; "" where none is out of
    reach.

    The smallest two-sided p of a Mann–Whitney U test of n runs against m is
    2 / C(n + m, n); to be best a framework must win all its tests on the robot, the
    first after Holm's factor (the robot's pairwise tests,
    :func:`~baselines.study.data.robot_tests`). A study part-way through its last
    repetition has robots on either side.
    """
    holm = math.comb(len(data.frameworks), 2)

    def smallest(n: int, m: int) -> float:
        return 2 / math.comb(n + m, n)

    counts = _counts_by_robot(data)
    out = [
        r
        for r, robot_counts in counts.items()
        if all(holm * smallest(n, m) >= ALPHA for n, m in combinations(robot_counts, 2))
    ]
    if not out:
        return ""
    repetitions = min(min(counts[r]) for r in out)
    need = next(n for n in range(repetitions, 100) if holm * smallest(n, n) < ALPHA)
    plural = "s" if repetitions != 1 else ""
    test = (
        f"a U test of {repetitions} runs against {repetitions} gives p ≥ "
        f"{smallest(repetitions, repetitions):.2g}, "
        f"{min(1.0, holm * smallest(repetitions, repetitions)):.2g} after Holm"
    )
    if len(out) < len(data.robots):
        return (
            f" On {len(out)} of the {len(data.robots)} robots ({repetitions} repetition"
            f"{plural} a framework) no framework can be significantly best yet: {test}; "
            f"there none counts as significantly best before {need} repetitions."
        )
    return (
        f" At {repetitions} repetition{plural} a framework no robot can be significantly "
        f"best: {test}, so {then} {need} repetitions."
    )


def _signed_rank(x: np.ndarray, y: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p of paired x − y (1 where every pair is equal)."""
    if np.all(x == y):
        return 1.0
    return float(scipy_stats.wilcoxon(x, y).pvalue)


def _spreads(data: StudyData) -> dict[str, dict[str, np.ndarray]]:
    """Claim 6's two spreads of each robot's final speeds across repetitions, per measure
    and framework (robots in ``data.robots`` order): "SD" (cm/s) and "CV" (the SD over the
    robot's mean), the CV left out (empty) where some robot's mean is not above 0."""
    sd = {
        f: np.array([np.std(data.final(f, r), ddof=1) for r in data.robots])
        for f in data.frameworks
    }
    means = {f: np.array([data.efficacy(f, r) for r in data.robots]) for f in data.frameworks}
    if min(m.min() for m in means.values()) <= 0:
        return {"SD": sd, "CV": {}}
    return {"SD": sd, "CV": {f: sd[f] / means[f] for f in data.frameworks}}


def _lowest(spread: dict[str, np.ndarray]) -> tuple[list[float], list[str], int]:
    """Whether CPG+RevDE's spread is lower than each other framework's over robots: the
    signed-rank p of each (Holm over the two), each's verdict, and on how many robots
    CPG+RevDE's is the lowest."""
    mine = spread[CPG]
    others = [f for f in spread if f != CPG]
    pvalues = stats.holm([_signed_rank(mine, spread[f]) for f in others])
    parts = []
    for f, p in zip(others, pvalues):
        lower = np.median(mine - spread[f]) < 0
        parts.append(HOLDS if p < ALPHA and lower else DOES_NOT_HOLD if p < ALPHA else CANNOT_TELL)
    narrowest = sum(all(mine[i] < spread[f][i] for f in others) for i in range(len(mine)))
    return list(pvalues), parts, narrowest


def _scale_effect(sd: Outcome, cv: Outcome) -> str:
    """Whether the SD's verdict on claim 6 is a scale effect, from it and the CV's."""
    if sd == HOLDS and cv == HOLDS:
        return (
            f"It holds on the CV too, so 'holds' is no scale effect: {_label(CPG)} is "
            "steadier for its speed as well."
        )
    if sd == HOLDS and cv == DOES_NOT_HOLD:
        return (
            "It holds on the SD and the reverse holds on the CV, so 'holds' is a scale "
            f"effect: {_label(CPG)}'s runs spread less in cm/s because they are slower, and "
            "for its speed they spread more."
        )
    if sd == HOLDS:
        return (
            "It holds on the SD, and the CV cannot tell, so 'holds' may be a scale effect of "
            f"{_label(CPG)}'s slower speeds."
        )
    if cv == HOLDS:
        return f"It holds on the CV only: {_label(CPG)} is steadier for its speed, not in cm/s."
    word = "cannot be told" if cv == CANNOT_TELL else cv
    return f"On the CV it {word}{' either' if cv == sd else ''}."


def _claim_6(data: StudyData, c: _Curves) -> Measurement:
    others = [f for f in data.frameworks if f != CPG]
    shown, found = [], {}
    for measure, spread in _spreads(data).items():
        if not spread:
            shown.append(f"{measure}: undefined (a robot's mean is not above 0)")
            found[measure] = CANNOT_TELL
            continue
        pvalues, parts, narrowest = _lowest(spread)
        digits = 2 if measure == "SD" else 3
        medians = ", ".join(f"{_label(f)} {np.median(spread[f]):.{digits}f}" for f in spread)
        shown.append(
            f"{measure}: {medians}; {_label(CPG)} the lowest on {narrowest} of "
            f"{len(data.robots)} robots; signed-rank p (Holm) against "
            + ", ".join(f"{_label(f)} {p:.2g}" for f, p in zip(others, pvalues))
            + f" ({', '.join(parts)})"
        )
        found[measure] = _combine(parts)
    measured = (
        f"Spread of the {data.measure} across repetitions, per robot, median over robots: "
        "the SD (cm/s) and the CV (the SD over the robot's mean). " + ". ".join(shown) + "."
    )
    why = (
        f"{_label(CPG)}'s spread must be significantly lower than each other framework's "
        f"over robots: on the SD {found['SD']}, on the CV {found['CV']}. The SD "
        "decides, as the paper's claim and its bands are absolute (± 1.96 SE, equal "
        "repetitions, so proportional to the SD). " + _scale_effect(found["SD"], found["CV"])
    )
    return Measurement(measured, found["SD"], why)


def _claim_7(data: StudyData, c: _Curves) -> Measurement:
    parts, shown = [], []
    for f, sign in ((ANN, -1), (PPO, -1), (CPG, +1)):
        x = np.array([data.num_params[f, r] for r in data.robots], float)
        y = np.array([data.efficacy(f, r) for r in data.robots])
        if len(x) < 3 or np.ptp(x) == 0:
            parts.append(CANNOT_TELL)
            shown.append(f"{_label(f)}: too few robots for a slope")
            continue
        fit = scipy_stats.linregress(x, y)
        claimed = np.sign(fit.slope) == sign
        parts.append(CANNOT_TELL if fit.pvalue >= ALPHA else HOLDS if claimed else DOES_NOT_HOLD)
        shown.append(
            f"{_label(f)} slope {fit.slope:.3g} cm/s per parameter, r {fit.rvalue:.2f}, "
            f"p {fit.pvalue:.2g}"
        )
    measured = (
        f"Least-squares line of efficacy against controller parameters over "
        f"{len(data.robots)} robots: " + "; ".join(shown) + "."
    )
    why = (
        "Each slope must have the claimed sign at p < 0.05 (falling, falling, rising): "
        f"{', '.join(parts)}. The parameter count grows with the hinge count, so a slope "
        "here is also a slope in body size."
    )
    return Measurement(measured, _combine(parts), why)


def _reaches_within(
    data: StudyData, c: _Curves, others: Sequence[str]
) -> tuple[list[Outcome], list[str]]:
    """Claim 8's efficiency: whether ANN+RevDE's curve reaches each of ``others``' final
    level within the budget in 97.5% of resamples; the verdicts, and what was found."""
    parts, shown = [], []
    for f in others:
        point = _reach(c.point[ANN], np.array([c.point[f][-1]]), data.budget)[0]
        boot = _reach(c.boot[ANN], c.boot[f][:, -1], data.budget)
        high = np.percentile(boot, 97.5, method="inverted_cdf")
        parts.append(
            DOES_NOT_HOLD if point > data.budget else HOLDS if high <= data.budget else CANNOT_TELL
        )
        shown.append(
            f"reaches {_label(f)}'s final level after {_evaluations(point, data.budget)} "
            f"(95% up to {_evaluations(high, data.budget)})"
        )
    return parts, shown


def _robust_across_bodies(data: StudyData, others: Sequence[str]) -> tuple[Outcome, str]:
    """Claim 8's robustness: whether ANN+RevDE is significantly best on more robots than
    any of ``others``, and what was found (with the CV of efficacy, shown only)."""
    significant, _, _ = _wins(data)
    rivals = max(significant[f] for f in others)
    if significant[ANN] > rivals:
        robust = HOLDS
    elif rivals > 0 and rivals >= significant[ANN]:
        robust = DOES_NOT_HOLD
    else:
        robust = CANNOT_TELL
    cv = {}
    for f in data.frameworks:
        values = np.array([data.efficacy(f, r) for r in data.robots])
        cv[f] = np.std(values, ddof=1) / values.mean() if len(values) > 1 else float("nan")
    shown = (
        "significantly best on "
        + ", ".join(f"{_label(f)} {significant[f]}" for f in data.frameworks)
        + " robots; CV of efficacy across robots "
        + ", ".join(f"{_label(f)} {cv[f]:.2f}" for f in data.frameworks)
    )
    return robust, shown


def _claim_8(data: StudyData, c: _Curves, n_boot: int, rng: np.random.Generator) -> Measurement:
    others = [f for f in data.frameworks if f != ANN]
    final = {f: [data.final(f, r) for r in data.robots] for f in data.frameworks}
    efficacy, shown = [], []
    for f in others:
        point, low, high = stats.probability_of_improvement(final[ANN], final[f], n_boot, rng)
        efficacy.append(_ahead(low - 0.5, high - 0.5))
        shown.append(f"P({_label(ANN)} > {_label(f)}) {_ci(point, low, high)}")
    efficiency, reached = _reaches_within(data, c, others) if data.learning else ([], [])
    robust, robust_shown = _robust_across_bodies(data, others)
    shown += [*reached, robust_shown]
    measured = "; ".join(shown) + "."
    parts = [_combine(efficacy)]
    rules = [f"Efficacy (every P({_label(ANN)} > other) interval above 0.5): {parts[-1]}"]
    if data.learning:
        parts.append(_combine(efficiency))
        rules.append(
            f"efficiency ({_label(ANN)} reaches every other framework's final level within "
            f"the budget in 97.5% of resamples): {parts[-1]}"
        )
    parts.append(robust)
    rules.append(
        "robustness across bodies in the paper's sense (significantly best on more robots "
        f"than any other): {robust}"
    )
    why = (
        "; ".join(rules)
        + ". The CV is shown, not judged: the paper does not use it."
        + _out_of_reach(data, "the robustness part cannot be told before")
        + (
            ""
            if data.learning
            else " Efficiency needs the learning curves, so this verdict is on the efficacy "
            "and robustness parts only."
        )
    )
    return Measurement(measured, _combine(parts), why)


@dataclass(frozen=True)
class _Claim:
    """A claim of the paper: what it states and where, the frameworks it needs, the
    evaluations it is about (the final results are the paper's 1000) and its judge,
    ``measure(data, curves, *extra)``; ``spread``: whether it is about the spread across
    repetitions (which needs two or more)."""

    claim: str
    where: str
    needed: tuple[str, ...]
    evaluations: tuple[int, ...]
    measure: Callable[..., Measurement]
    spread: bool = False


_CLAIMS = [
    _Claim(
        "ANN+RevDE reaches about twice CPG+RevDE's fitness after 1000 evaluations.",
        "Results, Efficacy (the mean-fitness figure)",
        (ANN, CPG),
        (1000,),
        _claim_1,
    ),
    _Claim(
        "ANN+RevDE and DRL+PPO do not differ significantly at first; after about 200 "
        "evaluations ANN+RevDE is clearly higher.",
        "Results, Efficacy (the mean-fitness figure)",
        (ANN, PPO),
        (100, 200, 1000),
        _claim_2,
    ),
    _Claim(
        "At 200 evaluations DRL+PPO has the highest mean fitness; at 600 and 1000 "
        "ANN+RevDE is ahead.",
        "Results, Efficacy (boxplots at three budgets)",
        (ANN, PPO, CPG),
        (200, 600, 1000),
        _claim_3,
    ),
    _Claim(
        "ANN+RevDE reaches CPG+RevDE's final level after about 370 evaluations and "
        "DRL+PPO's after about 730.",
        "Results, Efficiency",
        (ANN, PPO, CPG),
        (370, 730, 1000),
        _claim_4,
    ),
    _Claim(
        "ANN+RevDE is significantly best on 16 of the 20 robots, DRL+PPO on 3.",
        "Results, Robustness; Conclusions",
        (ANN, PPO, CPG),
        (1000,),
        _claim_5,
    ),
    _Claim(
        "CPG+RevDE is the most stable: the narrowest bands and the lowest SD across runs.",
        "Results, Robustness (per-robot curves); Conclusions",
        (CPG, ANN, PPO),
        (1000,),
        _claim_6,
        spread=True,
    ),
    _Claim(
        "Fitness falls with the number of controller parameters for ANN+RevDE and "
        "DRL+PPO, and rises with it for CPG+RevDE.",
        "Results, Efficacy (the parameters-against-fitness panel)",
        (ANN, PPO, CPG),
        (1000,),
        _claim_7,
    ),
    _Claim(
        "Overall, ANN+RevDE is the best framework in efficacy, efficiency and robustness.",
        "Conclusions",
        (ANN, PPO, CPG),
        (1000,),
        _claim_8,
    ),
]


#: The claims that rest on final speeds, which a replay of the learned controllers can
#: judge again: 1, 5, 6, 7 wholly, 8 in its efficacy and robustness parts (its efficiency
#: part, like claims 2, 3 and 4, rests on the learning curves).
FINAL_CLAIMS = (1, 5, 6, 7, 8)
#: The claims of FINAL_CLAIMS that a replay judges in part, and which part.
FINAL_PARTS = {8: "its efficacy and robustness parts"}


def _short(data: StudyData, claim: _Claim) -> str | None:
    """Why the study's budget cannot judge the claim, or None where it reaches the
    evaluations the claim is about."""
    if data.learned_for >= max(claim.evaluations):
        return None
    counts = [str(e) for e in claim.evaluations]
    named = counts[0] if len(counts) == 1 else ", ".join(counts[:-1]) + " and " + counts[-1]
    runs = "learning stops at" if data.learning else "replayed runs learned for"
    plural = "s" if len(counts) > 1 else ""
    return f"it is about evaluation{plural} {named}; this study's {runs} {data.learned_for}"


def _at_paper_budget(data: StudyData) -> StudyData:
    """Learning curves longer than the paper's budget cut at it: the claims are about its
    evaluations (a study's own budget shows in the rest of its report)."""
    if not data.learning or data.budget <= PAPER_BUDGET:
        return data
    return replace(
        data,
        budget=PAPER_BUDGET,
        curves={key: c[:, :PAPER_BUDGET] for key, c in data.curves.items()},
        measure="",
        learned_for=PAPER_BUDGET,
    )


def _cannot_judge(data: StudyData, number: int, claim: _Claim, single: bool) -> Verdict | None:
    """The verdict on a claim this study cannot measure, and why; None where it can."""
    missing, verdict = _missing(data, claim.needed), CANNOT_TELL
    if missing is None and single and claim.spread:
        missing = "the SD across runs needs two or more repetitions per robot"
    if missing is None and not data.learning and number not in FINAL_CLAIMS:
        missing = "it rests on the learning curves, which a replay does not give"
    if missing is None and _short(data, claim):
        missing, verdict = _short(data, claim), Outcome.CANNOT_TELL_BUDGET
    if missing is None:
        return None
    return Verdict(number, claim.claim, claim.where, "—", verdict, missing + ".")


def judge(
    data: StudyData, *, n_boot: int = 2000, seed: int = 0, claims: Sequence[int] | None = None
) -> list[Verdict]:
    """The verdicts on a study (module docstring for the rules): all eight, or ``claims``."""
    data = _at_paper_budget(data)
    rng = np.random.default_rng(seed)
    curves = _Curves(data, n_boot, rng) if data.robots else None
    single = _repetitions(data) < 2
    out = []
    for number, claim in enumerate(_CLAIMS, start=1):
        if claims is not None and number not in claims:
            continue
        unjudged = _cannot_judge(data, number, claim, single)
        if unjudged is not None:
            out.append(unjudged)
            continue
        extra = {
            _claim_5: (n_boot, np.random.default_rng((seed, 5))),  # the others' stay as they were
            _claim_8: (n_boot, rng),
        }.get(claim.measure, ())
        found = claim.measure(data, curves, *extra)
        verdict, why = found.verdict, found.why
        if single:  # every interval would be a point
            verdict = CANNOT_TELL
            why += " But one repetition per robot gives no interval, so it cannot be told yet."
        out.append(Verdict(number, claim.claim, claim.where, found.measured, verdict, why))
    return out


def _counts_by_robot(data: StudyData) -> dict[str, list[int]]:
    """Each robot's repetitions of each framework, over the robots with all of them."""
    return {r: [len(data.final(f, r)) for f in data.frameworks] for r in data.robots}


def _repetition_counts(data: StudyData) -> list[int]:
    """The repetitions of each framework on each robot with all of them."""
    return [n for counts in _counts_by_robot(data).values() for n in counts]


def _repetitions(data: StudyData) -> int:
    """The fewest repetitions of any framework on any robot with all of them."""
    return min(_repetition_counts(data), default=0)


def preliminary(data: StudyData) -> str | None:
    """Why the verdicts on this study are preliminary, or None when it is the full study."""
    counts = _repetition_counts(data)
    reps, most = min(counts, default=0), max(counts, default=0)
    short = []
    if len(data.robots) < PAPER_ROBOTS:
        short.append(f"{len(data.robots)} of {PAPER_ROBOTS} robots")
    if reps < 5:
        count = f"{reps} to {most}" if most > reps else f"{reps}"
        under = "under 5 on some" if most >= 5 else "under 5"
        short.append(f"{count} repetition{'s' if most != 1 else ''} a robot ({under})")
    if data.budget < PAPER_BUDGET:
        short.append(f"{data.budget} of {PAPER_BUDGET} evaluations")
    return ", ".join(short) if short else None


def without_diverging(
    data: StudyData, limit: float = DIVERGED_LIMIT
) -> tuple[StudyData, dict[str, float]]:
    """The study without the robots on which more than ``limit`` of some framework's
    evaluations diverged, and those robots with their largest diverged share.

    A diverged evaluation scores 0: it hides a gait, and to PPO it is a return of 0. Where
    that happens often, the integration, not the framework, shapes the result, so the
    report gives the verdicts both with and without such robots.
    """
    shares: dict[str, float] = {}
    for (f, r), count in data.diverged.items():
        runs = len(data.curves[f, r])
        share = count / (runs * data.budget) if runs else 0.0
        if share > limit:
            shares[r] = max(shares.get(r, 0.0), share)
    if not shares:
        return data, {}
    kept = replace(
        data,
        robots=[r for r in data.robots if r not in shares],
        left_out=[r for r in data.left_out if r not in shares],
        curves={k: v for k, v in data.curves.items() if k[1] not in shares},
        num_params={k: v for k, v in data.num_params.items() if k[1] not in shares},
        seconds={k: v for k, v in data.seconds.items() if k[1] not in shares},
        diverged={k: v for k, v in data.diverged.items() if k[1] not in shares},
    )
    return kept, shares
