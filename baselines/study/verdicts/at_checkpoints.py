"""The reading "honest, at the checkpoints": the claims judged on the honest scores of
each run's best-so-far controller at its checkpoints (``study replay``,
:class:`~baselines.study.data.CheckpointScores`) instead of the best speed so far.

:func:`checkpoint_reading` makes those scores a :class:`~baselines.study.data.StudyData`
whose curves have one column a checkpoint (its ``evaluations``), so
:func:`baselines.study.verdicts.judge` judges it with the same rules, resamples and judges
as every other reading: claims 1, 5, 6 and 7 on the scores at the budget's checkpoint,
claim 3 at the checkpoints 200, 600 and 1000, claim 8 with its efficiency part read at
the checkpoints. Claims 2 and 4 are about evaluations between checkpoints (250, 370, 730),
which a curve at checkpoints can only bracket: their judges here, :func:`claim_2` and
:func:`claim_4`, say "cannot tell (checkpoints)" where the bracket decides nothing.

An honest score need not rise with the evaluations (a best-so-far controller can walk
worse from perturbed starts than an earlier one did), and between two checkpoints it is
not known. So "reaches" and "above 0 from" are read at the checkpoints: the first
checkpoint at which the level is reached, the first from which the interval stays above
0; an excursion between two checkpoints is not seen.
"""

from __future__ import annotations

import numpy as np

from baselines.frameworks import label
from baselines.study.data import CheckpointScores, StudyData
from baselines.study.verdicts.rules import (
    ABOUT,
    ANN,
    CPG,
    DOES_NOT_HOLD,
    HOLDS,
    PAPER_BUDGET,
    PPO,
    SHORT,
    Curves,
    Measurement,
    Outcome,
    about,
    ci,
    combine,
    reach,
    shown_evaluations,
)

CANNOT_TELL, COARSE = Outcome.CANNOT_TELL, Outcome.CANNOT_TELL_CHECKPOINTS


def checkpoint_reading(scores: CheckpointScores, data: StudyData) -> StudyData:
    """The honest checkpoint scores as a study to judge: curves (repetitions,
    checkpoints) of honest scores, cm/s, ``evaluations`` the checkpoints up to the paper's
    budget (a longer study's later ones are left out, as its curves are cut at 1000).

    Args:
        scores: the honest scores (:func:`~baselines.study.data.load_checkpoint_scores`).
        data: the study's learning (:func:`~baselines.study.data.load`), for its
            controllers' parameters, settings and versions.

    Returns:
        The reading; ``learned_for`` is the runs' last checkpoint, their budget.

    Raises:
        ValueError: where ``scores`` has no checkpoint at or before the paper's budget.
    """
    keep = [i for i, e in enumerate(scores.evaluations) if e <= PAPER_BUDGET]
    if not keep:
        raise ValueError(f"scores.evaluations {scores.evaluations}: none at or before 1000")
    evaluations = tuple(scores.evaluations[i] for i in keep)
    frameworks = [f for f in data.frameworks if any(k[0] == f for k in scores.honest)]
    robots = [r for r in (*data.robots, *data.left_out) if any(k[1] == r for k in scores.honest)]
    full = [r for r in robots if all((f, r) in scores.honest for f in frameworks)]
    starts = f"mean of {scores.draws} perturbed starts within ±{scores.noise:g} rad"
    return StudyData(
        frameworks=frameworks,
        robots=full,
        left_out=[r for r in robots if r not in full],
        budget=len(evaluations),
        curves={key: rows[:, keep] for key, rows in scores.honest.items()},
        num_params={key: data.num_params[key] for key in scores.honest},
        settings=data.settings,
        versions=data.versions,
        diverged={key: int(d[keep[-1]]) for key, d in scores.diverged.items()},
        measure=f"honest score at checkpoint {evaluations[-1]} ({scores.integration}, {starts})",
        learning=True,
        learned_for=scores.evaluations[-1],
        evaluations=evaluations,
    )


def claim_2(data: StudyData, c: Curves) -> Measurement:
    """Claim 2 at the checkpoints: no difference at checkpoint 100 (the interval of
    ANN+RevDE − DRL+PPO covers 0), and the interval above 0 from evaluation 250 or earlier
    to the end. Read at the checkpoints, it separates after the last checkpoint at which
    it is not above 0 and by the next: that part holds where the next is at or before 250,
    does not hold where the last is at or after 250 (or, as on the full curve, where the
    interval lies below 0 at the end), and cannot be told from the checkpoints where 250
    lies between them (with 100, 200, 600 and 1000: above at 600 and 1000, not at 200)."""
    first, latest = 100, (1 + ABOUT) * 200
    marks = data.evaluations
    found = {m: c.difference(ANN, PPO, m) for m in marks}
    shown = "; ".join(f"at {m}: {ci(*d)}" for m, d in found.items())
    _, low, high = found[first]
    at_first = HOLDS if low <= 0 <= high else DOES_NOT_HOLD
    if found[marks[-1]][1] <= 0:
        later = DOES_NOT_HOLD if found[marks[-1]][2] < 0 else CANNOT_TELL
        where = "Its interval is not above 0 at the last checkpoint."
        figure = f"not above 0 at {marks[-1]}"
    else:
        last_not = max((m for m in marks if found[m][1] <= 0), default=0)
        by = min(m for m in marks if m > last_not)
        later = HOLDS if by <= latest else DOES_NOT_HOLD if last_not >= latest else COARSE
        where = f"Its interval lies above 0 at every checkpoint from {by} to the end" + (
            f", not at {last_not}." if last_not else "."
        )
        figure = f"above 0 from checkpoint {by}"
    measured = (
        f"{label(ANN)} − {label(PPO)}, mean honest score over robots (cm/s): {shown}. {where}"
    )
    why = (
        f"No difference at first (the interval at checkpoint {first} covers 0): {at_first}; "
        f"clearly higher after about 200 (the interval above 0 from evaluation "
        f"{latest:.0f} or earlier to the end, which the checkpoints place between the last "
        f"one where it is not above 0 and the next): {later}."
    )
    figure = f"at {first}: {ci(*found[first])}; {figure}"
    return Measurement(measured, combine([at_first, later]), why, figure)


def _bracket(evaluations: tuple[int, ...], low: float, high: float) -> tuple[int, float]:
    """The evaluations a reach between columns ``low`` and ``high`` (from 1; past the
    last: not reached) can lie at: from just after the checkpoint before ``low`` (or 1) to
    ``high``'s checkpoint (infinity where not reached)."""
    earliest = evaluations[int(low) - 2] + 1 if low >= 2 else 1
    latest = evaluations[int(high) - 1] if high <= len(evaluations) else np.inf
    return earliest, latest


def _shown(earliest: int, latest: float, last: int) -> str:
    """The reach's bracket of :func:`_bracket` in words: "after a, by b"; "by b" from
    the start; "not by" the ``last`` checkpoint where not reached."""
    if latest > last:
        return f"not by {last}"
    return (f"after {earliest - 1}, " if earliest > 1 else "") + f"by {latest:.0f}"


def claim_4(data: StudyData, c: Curves) -> Measurement:
    """Claim 4 at the checkpoints: the first checkpoint at which ANN+RevDE's mean honest
    score over robots reaches each other framework's at the last checkpoint brackets the
    reach (after the checkpoint before it, by it), in the curves and in every resample.
    The bracket across the resamples' 95% decides as "about x" does an interval: it holds
    inside x ± 25% (with 100, 200, 600, 1000 no bracket lies inside 370's or 730's, so
    it cannot hold), does not hold outside it (or where the level is not reached at any
    checkpoint, as on the full curve), and otherwise cannot be told from the checkpoints.
    What it cannot tell: where between two checkpoints the reach lies, and whether the
    score reached the level between two earlier checkpoints and fell back."""
    parts, said, shown, figure = [], [], [], []
    marks, n = data.evaluations, data.budget
    for other, target in ((CPG, 370), (PPO, 730)):
        point = reach(c.point[ANN], np.array([c.point[other][-1]]), n)[0]
        boot = reach(c.boot[ANN], c.boot[other][:, -1], n)
        low, high = np.percentile(boot, [2.5, 97.5], method="inverted_cdf")
        earliest, latest = _bracket(marks, low, high)
        part = DOES_NOT_HOLD if point > n else about(earliest, latest, target)
        part = COARSE if part == CANNOT_TELL else part
        parts.append(part)
        sooner = "sooner" if latest < target else "later"
        said.append(f"{part} ({sooner})" if part == DOES_NOT_HOLD else str(part))
        reached = _shown(*_bracket(marks, point, point), marks[-1])
        by = shown_evaluations(latest, marks[-1])
        shown.append(
            f"{label(other)}'s final level ({c.point[other][-1]:.2f} cm/s) "
            f"{reached} [95% from {earliest} to {by}] (paper: {target:.0f})"
        )
        figure.append(f"{SHORT[other]}'s level {reached} [{earliest}, {by}] (paper {target})")
    measured = (
        f"{label(ANN)}'s mean honest score over robots at checkpoints "
        f"{', '.join(map(str, marks))} reaches " + "; ".join(shown) + "."
    )
    why = (
        "Each count's bracket (after the checkpoint before the reach, by the reach's, "
        f"across 95% of resamples) must lie within ± 25% of the paper's: {said[0]} and "
        f"{said[1]}."
    )
    return Measurement(measured, combine(parts), why, "; ".join(figure))
