"""The per-robot tests the report and the verdicts share.

:func:`robot_tests` compares the frameworks on each robot: two-sided Mann–Whitney U over
repetitions, Holm-corrected within the robot, through :func:`significantly_best`, which
also runs them on resamples of a robot's runs (the verdicts' interval of claim 5's
counts). The family is the robot: "framework A is significantly best on robot r" is a
statement about r, tested once for each robot. A correction over the whole table would
ask for the impossible at small repetition counts: with 5 repetitions a side the smallest
two-sided U-test p is 2 / C(10, 5) = 0.0079, which no Holm step over 60 tests brings
under 0.05.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from baselines.study import stats

if TYPE_CHECKING:
    from baselines.study.data import StudyData

__all__ = ["ALPHA", "RobotTest", "robot_tests", "significantly_best"]

#: The tests' significance level, after Holm's correction within a robot.
ALPHA = 0.05


@dataclass(frozen=True)
class RobotTest:
    """One pairwise test on one robot: Mann–Whitney U of ``a``'s final best speeds against
    ``b``'s, its two-sided p and p Holm-corrected among the robot's tests."""

    robot: str
    a: str
    b: str
    u: float
    p: float
    p_holm: float

    @property
    def significant(self) -> bool:
        return self.p_holm < ALPHA


def significantly_best(
    finals: dict[str, np.ndarray],
) -> tuple[list[tuple[str, str]], np.ndarray, np.ndarray, np.ndarray, list[str | None]]:
    """The tests of one robot (module docstring), row by row: ``finals`` maps each
    framework there to (rows, repetitions) final best speeds, one row a reading of the
    robot (its runs, or a resample of them).

    Returns the pairs of frameworks, then per row and pair U and p and p Holm-corrected
    within the row, and per row the framework with the highest mean that is significantly
    better than every other (None where none is).
    """
    names = list(finals)
    rows = len(next(iter(finals.values())))
    pairs = list(itertools.combinations(names, 2))
    u, p = np.zeros((rows, len(pairs))), np.ones((rows, len(pairs)))
    for j, (a, b) in enumerate(pairs):
        u[:, j], p[:, j] = stats.mann_whitney_rows(finals[a], finals[b])
    adjusted = stats.holm(p) if pairs else p
    top = np.argmax(np.stack([finals[f].mean(axis=1) for f in names], axis=1), axis=1)
    beats = np.zeros((rows, len(names)), int)  # the frameworks each top one beats
    for j, (a, b) in enumerate(pairs):
        for mine in (names.index(a), names.index(b)):
            beats[:, mine] += (top == mine) & (adjusted[:, j] < ALPHA)
    won = beats[np.arange(rows), top] == len(names) - 1
    best = [names[t] if w and len(names) > 1 else None for t, w in zip(top, won)]
    return pairs, u, p, adjusted, best


def robot_tests(data: StudyData) -> tuple[list[RobotTest], dict[str, str | None]]:
    """Every pairwise test on every robot (module docstring), and per robot the framework
    that is significantly better than every other there (None where none is)."""
    tests: list[RobotTest] = []
    best: dict[str, str | None] = {}
    for robot in data.robots + data.left_out:
        present = {
            f: data.final(f, robot)[None] for f in data.frameworks if (f, robot) in data.curves
        }
        pairs, u, p, adjusted, found = significantly_best(present)
        tests += [
            RobotTest(robot, a, b, float(u[0, j]), float(p[0, j]), float(adjusted[0, j]))
            for j, (a, b) in enumerate(pairs)
        ]
        best[robot] = found[0]
    return tests, best
