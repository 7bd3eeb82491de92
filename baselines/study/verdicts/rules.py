"""The verdicts' records and the rules every claim's judge applies (the package
docstring, :mod:`baselines.study.verdicts`, states them): :class:`Outcome`,
:class:`Verdict`, the parts' verdicts (:func:`combine`, :func:`ahead`, :func:`about`),
the bootstrap resamples of the curves (:class:`Curves`) and the study's repetitions.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import Enum

import numpy as np

from baselines.frameworks import label
from baselines.study.data import (
    StudyData,
)

ABOUT = 0.25  # "about x" is x ± 25%
PAPER_BUDGET, PAPER_ROBOTS = 1000, 20
CPG, ANN, PPO = "cpg-revde", "ann-revde", "drl-ppo"
#: The frameworks' names in a verdict's :attr:`Verdict.figure`, where space is short.
SHORT = {CPG: "CPG", ANN: "ANN", PPO: "PPO"}
#: A claim part on the learning curves, in a figure of a reading of final controllers.
CURVES_ONLY = "not measurable (final controllers only)"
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
    #: a claim that the checkpoints' curve (``StudyData.evaluations``) is too coarse to
    #: place, or whose evaluations are not among the checkpoints
    CANNOT_TELL_CHECKPOINTS = "cannot tell (checkpoints)"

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
        figure: the figure that decided it, in a few characters: the deciding number(s)
            with their 95% interval, or the deciding parts' tests or verdicts; empty
            where nothing was measured.
    """

    number: int
    claim: str
    where: str
    measured: str
    verdict: Outcome
    why: str
    figure: str = ""


@dataclass(frozen=True)
class Measurement:
    """What a claim's judge found: the ``measured`` text, the ``verdict``, ``why``, and
    the ``figure`` that decided it (:attr:`Verdict.figure`)."""

    measured: str
    verdict: Outcome
    why: str
    figure: str = ""


def combine(parts: Sequence[Outcome]) -> Outcome:
    """A claim of several parts: does not hold where any does not, holds where all hold,
    cannot tell (checkpoints) where only the checkpoints leave some parts open, else
    cannot tell."""
    if DOES_NOT_HOLD in parts:
        return DOES_NOT_HOLD
    if all(p == HOLDS for p in parts):
        return HOLDS
    coarse = Outcome.CANNOT_TELL_CHECKPOINTS
    return coarse if all(p in (HOLDS, coarse) for p in parts) else CANNOT_TELL


def ahead(low: float, high: float) -> Outcome:
    """The verdict on "ahead" from the interval of a difference."""
    return HOLDS if low > 0 else DOES_NOT_HOLD if high < 0 else CANNOT_TELL


def about(low: float, high: float, x: float) -> Outcome:
    """The verdict on "about x" from an interval."""
    lo, hi = (1 - ABOUT) * x, (1 + ABOUT) * x
    if lo <= low and high <= hi:
        return HOLDS
    return DOES_NOT_HOLD if high < lo or low > hi else CANNOT_TELL


def interval95(samples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    low, high = np.percentile(samples, [2.5, 97.5], axis=0)
    return low, high


def ci(point: float, low: float, high: float, digits: int = 2) -> str:
    return f"{point:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"


def column(evaluations: Sequence[int], evaluation: int) -> int:
    """The curves' column (from 0) of an evaluation (from 1).

    Args:
        evaluations: those the columns stand for (:attr:`StudyData.evaluations`), empty
            for every evaluation.
        evaluation: the evaluation.

    Raises:
        ValueError: where ``evaluations`` are checkpoints and ``evaluation`` is not one.
    """
    if not evaluations:
        return evaluation - 1
    if evaluation not in evaluations:
        raise ValueError(f"evaluation {evaluation} is not among the checkpoints {evaluations}")
    return list(evaluations).index(evaluation)


def curve_value(data: StudyData) -> str:
    """What the curves' values are, in words: the best speed so far, or at checkpoints
    the honest score (the checkpoint reading, :mod:`~baselines.study.verdicts.at_checkpoints`)."""
    return "honest score" if data.evaluations else "best speed"


class Curves:
    """Each framework's mean-over-robots best-so-far curve and its bootstrap resamples;
    from the same resamples, ``robots``: each robot's mean final value, (n_boot, robots)
    in ``data.robots`` order. For a curve at checkpoints, ``evaluations`` are those its
    columns stand for (:attr:`StudyData.evaluations`)."""

    def __init__(self, data: StudyData, n_boot: int, rng: np.random.Generator):
        self.evaluations = data.evaluations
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
        """A − B at an evaluation (from 1; for a curve at checkpoints, one of them): the
        point and its interval."""
        i = column(self.evaluations, evaluation)
        low, high = interval95(self.boot[a][:, i] - self.boot[b][:, i])
        return float(self.point[a][i] - self.point[b][i]), float(low), float(high)


def reach(curves: np.ndarray, levels: np.ndarray, budget: int) -> np.ndarray:
    """First evaluation at which each curve reaches its level; budget + 1 where none does."""
    hits = np.atleast_2d(curves) >= np.reshape(levels, (-1, 1))
    return np.where(hits.any(axis=1), hits.argmax(axis=1) + 1, budget + 1)


def shown_evaluations(value: float, budget: int) -> str:
    return f"> {budget}" if value > budget else f"{value:.0f}"


def lacking(data: StudyData, needed: Sequence[str]) -> str | None:
    absent = [f for f in needed if f not in data.frameworks]
    if absent:
        return "the study has no runs of " + " or ".join(map(label, absent))
    if not data.robots:
        return "no robot has done runs of every framework"
    return None


# ---------------------------------------------------------------------- the claims
def counts_by_robot(data: StudyData) -> dict[str, list[int]]:
    """Each robot's repetitions of each framework, over the robots with all of them."""
    return {r: [len(data.final(f, r)) for f in data.frameworks] for r in data.robots}


def repetition_counts(data: StudyData) -> list[int]:
    """The repetitions of each framework on each robot with all of them."""
    return [n for counts in counts_by_robot(data).values() for n in counts]


def fewest_repetitions(data: StudyData) -> int:
    """The fewest repetitions of any framework on any robot with all of them."""
    return min(repetition_counts(data), default=0)
