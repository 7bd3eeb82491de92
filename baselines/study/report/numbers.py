"""The report's numbers, computed from :class:`~baselines.study.data.StudyData`: one
named record a row of a table, and what the figures draw. No file, no text: the tables
(:mod:`~baselines.study.report.tables`), the figures
(:mod:`~baselines.study.report.figures`) and the prose
(:mod:`~baselines.study.report.prose`) read them.

Spreads across repetitions are the SD with ``ddof=1`` (0 for a single value) and the
standard error SD / √n; a 95% interval of a mean is ± 1.96 SE (:data:`Z95`).

The module is a little over 400 lines because it holds a record and its computation for
each of the report's dozen tables; split, the conventions above would be stated twice.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as scipy_stats

from baselines.frameworks import FRAMEWORKS
from baselines.study import stats
from baselines.study.data import (
    ALPHA,
    CheckpointScores,
    ReplayedRun,
    RobotTest,
    StudyData,
    checkpoints,
    robot_tests,
)

Z95 = 1.96


def sd(values: np.ndarray, axis: int = 0) -> np.ndarray:
    """The SD along ``axis`` (ddof 1), 0 where there is one value."""
    values = np.asarray(values, float)
    if values.shape[axis] < 2:
        return np.zeros(np.delete(values.shape, axis)) if values.ndim > 1 else np.float64(0.0)
    return values.std(axis=axis, ddof=1)


def se(values: np.ndarray, axis: int = 0) -> np.ndarray:
    """The standard error of the mean along ``axis``."""
    return sd(values, axis) / np.sqrt(np.asarray(values).shape[axis])


def aggregate_curves(data: StudyData) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Framework -> (mean over robots of per-robot mean curves, SD across robots)."""
    out = {}
    for f in data.frameworks:
        per_robot = np.stack([data.curves[f, r].mean(axis=0) for r in data.robots])
        out[f] = per_robot.mean(axis=0), sd(per_robot)
    return out


# ------------------------------------------------------------------ best at three budgets
@dataclass(frozen=True)
class Spread:
    """The best speeds so far of every run of a framework at one evaluation (cm/s)."""

    evaluation: int
    framework: str
    runs: int
    mean: float
    sd: float
    median: float
    q1: float
    q3: float


def at_checkpoints(data: StudyData) -> dict[int, dict[str, np.ndarray]]:
    """Evaluation -> framework -> every run's best speed so far there, robot by robot."""
    return {
        mark: {
            f: np.concatenate([data.curves[f, r][:, mark - 1] for r in data.robots])
            for f in data.frameworks
        }
        for mark in checkpoints(data.budget)
    }


def spreads(found: dict[int, dict[str, np.ndarray]]) -> list[Spread]:
    """The rows of the checkpoints table from :func:`at_checkpoints`."""
    rows = []
    for mark, by_framework in found.items():
        for f, v in by_framework.items():
            q1, median, q3 = np.percentile(v, [25, 50, 75])
            rows.append(Spread(mark, f, len(v), float(v.mean()), float(sd(v)), median, q1, q3))
    return rows


# ------------------------------------------------------------------ efficacy per robot
@dataclass(frozen=True)
class RobotEfficacy:
    """A framework's runs on one robot: their mean best speed and its 95% interval."""

    robot: str
    framework: str
    repetitions: int
    mean_cm_s: float
    sd_cm_s: float
    ci95_low: float
    ci95_high: float
    num_params: int
    best: bool
    significantly_best: bool


@dataclass(frozen=True)
class Efficacy:
    """The efficacy table: a row per robot and framework (all robots, those with every
    framework first), the robot tests, the robots each framework is significantly best on
    and each framework's mean efficacy over the robots with every framework."""

    rows: list[RobotEfficacy]
    tests: list[RobotTest]
    wins: dict[str, int]
    overall: dict[str, float]


def efficacy(data: StudyData) -> Efficacy:
    tests, significantly_best = robot_tests(data)
    rows = []
    wins = dict.fromkeys(data.frameworks, 0)
    for robot in data.robots + data.left_out:
        present = [f for f in data.frameworks if (f, robot) in data.curves]
        means = {f: data.efficacy(f, robot) for f in present}
        best = max(present, key=means.get)
        sig_best = significantly_best[robot] == best
        wins[best] += sig_best
        for f in present:
            final = data.final(f, robot)
            half = Z95 * float(se(final))
            rows.append(
                RobotEfficacy(robot, f, len(final), means[f], float(sd(final)), means[f] - half,
                              means[f] + half, data.num_params[f, robot], f == best,
                              f == best and sig_best)
            )  # fmt: skip
    overall = {f: np.mean([data.efficacy(f, r) for r in data.robots]) for f in data.frameworks}
    return Efficacy(rows, tests, wins, overall)


# ------------------------------------------------------------------ ranking over robots
@dataclass(frozen=True)
class Ranking:
    """The Friedman test over robots and the Nemenyi post hoc: each framework's mean rank
    (1 = best efficacy), χ² and p (nan where the test does not apply), the critical
    difference and the pairs it separates."""

    frameworks: list[str]
    robots: int
    ranks: np.ndarray
    chi2: float
    p: float
    cd: float
    separated: list[tuple[str, str]]

    @property
    def tested(self) -> bool:
        return len(self.frameworks) >= 3 and self.robots >= 2


def ranking(data: StudyData) -> Ranking:
    k, n = len(data.frameworks), len(data.robots)
    scores = np.array([[data.efficacy(f, r) for f in data.frameworks] for r in data.robots])
    ranks = stats.mean_ranks(scores)
    chi2, p = stats.friedman(scores) if k >= 3 and n >= 2 else (float("nan"), float("nan"))
    cd = stats.nemenyi_critical_difference(k, n) if k >= 2 else float("nan")
    separated = [
        (a, b)
        for (i, a), (j, b) in itertools.combinations(enumerate(data.frameworks), 2)
        if abs(ranks[i] - ranks[j]) > cd and p < ALPHA
    ]
    return Ranking(data.frameworks, n, ranks, chi2, p, cd, separated)


# ------------------------------------------------------------------ aggregate performance
@dataclass(frozen=True)
class Interval:
    """A statistic of a framework ``x`` (against ``y`` for a probability of improvement,
    else ""), its point and stratified bootstrap 95% interval."""

    x: str
    y: str
    point: float
    low: float
    high: float


def aggregate(data: StudyData, n_boot: int, seed: int) -> tuple[list[Interval], list[Interval]]:
    """The IQM of each framework's normalised scores, then P(X > Y) of every ordered pair,
    with their intervals from one random stream of ``seed``."""
    rng = np.random.default_rng(seed)
    final = {f: [data.final(f, r) for r in data.robots] for f in data.frameworks}
    scores = stats.normalise(final)
    iqm = [Interval(f, "", *stats.iqm_interval(scores[f], n_boot, rng)) for f in data.frameworks]
    poi = [
        Interval(a, b, *stats.probability_of_improvement(final[a], final[b], n_boot, rng))
        for a, b in itertools.permutations(data.frameworks, 2)
    ]
    return iqm, poi


# ------------------------------------------------------------------ efficiency
@dataclass(frozen=True)
class Reach:
    """The evaluations a framework's mean best-so-far curve needs to reach a level (None:
    not within the budget); ``target``: ``final:<framework>`` or ``fraction:<q>``."""

    framework: str
    target: str
    level_cm_s: float
    evaluations: int | None


def reaches(data: StudyData, curves: dict[str, tuple[np.ndarray, np.ndarray]]) -> list[Reach]:
    """Each framework against each other's final level, then 50, 80 and 90% of the best."""
    finals = {f: float(curves[f][0][-1]) for f in data.frameworks}
    levels = [(f"final:{g}", finals[g]) for g in data.frameworks]
    levels += [(f"fraction:{q}", q * max(finals.values())) for q in (0.5, 0.8, 0.9)]
    return [
        Reach(f, target, level, stats.evaluations_to_reach(curves[f][0], level))
        for f in data.frameworks
        for target, level in levels
        if target != f"final:{f}"
    ]


# ------------------------------------------------------------------ robustness
@dataclass(frozen=True)
class Robustness:
    """A framework's efficacy across robots: its mean, SD and CV, and the mean and
    largest width of the robots' 95% intervals."""

    framework: str
    mean_efficacy_cm_s: float
    sd_across_robots: float
    cv: float
    mean_ci95_width: float
    max_ci95_width: float


def interval_widths(data: StudyData) -> dict[tuple[str, str], float]:
    """(framework, robot) -> the width of the 95% interval of its mean best speed."""
    return {
        (f, r): 2 * Z95 * float(se(data.final(f, r))) for f in data.frameworks for r in data.robots
    }


def robustness(data: StudyData, widths: dict[tuple[str, str], float]) -> list[Robustness]:
    rows = []
    for f in data.frameworks:
        efficacy = np.array([data.efficacy(f, r) for r in data.robots])
        w_f = np.array([widths[f, r] for r in data.robots])
        spread = float(sd(efficacy))
        cv = spread / efficacy.mean() if efficacy.mean() else float("nan")
        rows.append(Robustness(f, efficacy.mean(), spread, cv, w_f.mean(), w_f.max()))
    return rows


# ------------------------------------------------------------------ parameters
@dataclass(frozen=True)
class Fit:
    """A framework's efficacy against controller parameters over robots (the points ``x``,
    ``y``) and its least-squares line; nan where the parameters do not vary, p nan for a
    line through two points."""

    framework: str
    x: np.ndarray
    y: np.ndarray
    slope: float
    intercept: float
    r: float
    p: float

    @property
    def fitted(self) -> bool:
        return len(np.unique(self.x)) >= 2

    def row(self) -> list:
        """Its row of the regression table."""
        return [self.framework, len(self.x), self.slope, self.intercept, self.r, self.p]


def fits(data: StudyData) -> list[Fit]:
    out = []
    for f in data.frameworks:
        x = np.array([data.num_params[f, r] for r in data.robots], float)
        y = np.array([data.efficacy(f, r) for r in data.robots])
        if len(np.unique(x)) >= 2:
            fit = scipy_stats.linregress(x, y)
            p = fit.pvalue if len(x) >= 3 else float("nan")  # a line through two points
            out.append(Fit(f, x, y, fit.slope, fit.intercept, fit.rvalue, p))
        else:
            out.append(Fit(f, x, y, *([float("nan")] * 4)))
    return out


# ------------------------------------------------------------------ cost
@dataclass(frozen=True)
class Cost:
    """A framework's done runs and their worker time."""

    framework: str
    runs: int
    core_hours: float
    mean_s: float
    min_s: float
    max_s: float


def costs(data: StudyData) -> list[Cost]:
    rows = []
    for f in data.frameworks:
        seconds = [s for (g, _), found in data.seconds.items() if g == f for s in found]
        if seconds:
            rows.append(Cost(f, len(seconds), sum(seconds) / 3600, float(np.mean(seconds)),
                             float(np.min(seconds)), float(np.max(seconds))))  # fmt: skip
    return rows


def busy_seconds(intervals: Sequence[tuple[float, float]]) -> float:
    """The length of the union of ``intervals``: the wall time some run was in progress."""
    total, end = 0.0, -math.inf
    for start, finish in sorted(intervals):
        if finish > end:
            total += finish - max(start, end)
            end = finish
    return total


# ------------------------------------------------------------------ replays
@dataclass(frozen=True)
class ReplayMeans:
    """A framework's runs replayed under one integration: the means of their draw 0 and
    of their replayed speeds (cm/s), the share of the best in learning that keeps, and
    the diverged draws of all the draws."""

    draw0_cm_s: float
    replayed_cm_s: float
    kept: float
    diverged: int
    draws: int


@dataclass(frozen=True)
class ReplaySummary:
    """A framework's replayed runs: how many, their mean best in learning (cm/s) and
    their means under each integration."""

    framework: str
    runs: int
    best_cm_s: float
    under: dict[str, ReplayMeans]


def replay_summaries(
    frameworks: Sequence[str], runs: Sequence[ReplayedRun], integrations: Sequence[str]
) -> list[ReplaySummary]:
    """Per framework with replayed runs, their means (:func:`load_replayed_runs`' runs)."""
    out = []
    for f in frameworks:
        mine = [run for run in runs if run.framework == f]
        if not mine:
            continue
        best = np.array([run.best_cm_s for run in mine], dtype=float).mean()
        under = {}
        for i in integrations:
            scores = [run.under[i] for run in mine]
            draw0, replayed, blew, draws = np.array(
                [[s.draw0_cm_s, s.replayed_cm_s, s.diverged, s.draws] for s in scores], float
            ).T
            kept = replayed.mean() / best if best > 0 else math.nan
            under[i] = ReplayMeans(draw0.mean(), replayed.mean(), kept, int(blew.sum()),
                                   int(draws.sum()))  # fmt: skip
        out.append(ReplaySummary(f, len(mine), best, under))
    return out


# ------------------------------------------------------------------ honest checkpoints
@dataclass(frozen=True)
class HonestScore:
    """The runs of a framework at one checkpoint, over every robot: their mean best speed
    so far in learning, and the mean, SD and quartiles of their honest scores (cm/s),
    with the diverged draws of all the draws."""

    evaluation: int
    framework: str
    runs: int
    learned_cm_s: float
    honest_cm_s: float
    honest_sd: float
    honest_median: float
    honest_q1: float
    honest_q3: float
    diverged: int
    draws: int


def honest_scores(scores: CheckpointScores) -> list[HonestScore]:
    """A row per checkpoint and framework of :func:`load_checkpoint_scores`' scores."""
    frameworks = [f for f in FRAMEWORKS if any(key[0] == f for key in scores.honest)]
    rows = []
    for k, evaluation in enumerate(scores.evaluations):
        for f in frameworks:
            keys = [key for key in scores.honest if key[0] == f]
            honest = np.concatenate([scores.honest[key][:, k] for key in keys])
            learned = np.concatenate([scores.learned[key][:, k] for key in keys])
            blew = int(sum(scores.diverged[key][k] for key in keys))
            spread = float(honest.std(ddof=1)) if len(honest) > 1 else 0.0
            q1, median, q3 = np.percentile(honest, [25, 50, 75])
            rows.append(
                HonestScore(evaluation, f, len(honest), float(learned.mean()),
                            float(honest.mean()), spread, float(median), float(q1), float(q3),
                            blew, len(honest) * scores.draws)
            )  # fmt: skip
    return rows
