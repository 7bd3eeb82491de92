"""The paper's claims judged in two or more studies side by side (``study compare``):
one table, a row per claim, and for each study two columns, each cell the verdict, the
figure that decided it and its 95% interval (:attr:`~baselines.study.verdicts.Verdict.figure`):

- the paper's measure, the best speed so far in learning
  (:data:`~baselines.study.report.readings.LEARNED`);
- the honest score (:func:`~baselines.study.report.readings.honest_reading`): the
  reading "honest, at the checkpoints" where the study has checkpoint scores; otherwise
  its final controllers replayed under its own integration from 20 or more honest
  starts, where the claims on the learning curves (2, 3, 4 and claim 8's efficiency
  part) are :data:`NOT_MEASURABLE`; :data:`NO_HONEST` where it has neither.

Each study's readings are those its own report judges, by the same code and with the
same resamples, so a cell's verdict is the one ``study report`` gives for that reading of
that database.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from baselines.study.data import load
from baselines.study.report import readings
from baselines.study.report.tables import Table
from baselines.study.verdicts import Verdict
from baselines.study.verdicts.rules import CURVES_ONLY

__all__ = ["NOT_MEASURABLE", "NO_HONEST", "cell", "compare_studies", "study_readings"]

#: A claim on the learning curves in a reading of final controllers only.
NOT_MEASURABLE = CURVES_ONLY
#: The honest column of a study with no checkpoint scores and no honest replay.
NO_HONEST = "no honest score"


def cell(verdict: Verdict) -> str:
    """A verdict in the table: ``"<verdict>: <figure>"``, the verdict alone where nothing
    was measured."""
    return f"{verdict.verdict}: {verdict.figure}" if verdict.figure else str(verdict.verdict)


def study_readings(
    db_path: str | Path, n_boot: int = 2000, seed: int = 0
) -> tuple[list[Verdict], str | None, list[Verdict]]:
    """A study's two readings: the verdicts on the paper's measure, and the name and
    verdicts of its honest score (None and [] where it has none).

    Args:
        db_path: the study database.
        n_boot: bootstrap resamples of the verdicts' intervals.
        seed: the bootstrap's random seed.

    Raises:
        ValueError: where no robot has done runs of every framework.
        DatabaseError: where ``db_path`` is no study database.
    """
    data = load(db_path)
    if not data.robots:
        raise ValueError(f"{db_path}: no robot has done runs of every framework")
    honest = readings.honest_reading(db_path, data, n_boot, seed)
    name, found = honest if honest is not None else (None, [])
    return readings.learned(data, n_boot, seed), name, found


def compare_studies(dbs: Mapping[str, str | Path], *, n_boot: int = 2000, seed: int = 0) -> Table:
    """The verdicts of studies side by side (module docstring): the table
    ``verdicts_compared``, a row per claim; for each study the columns ``"<label>:
    learning's best"`` and ``"<label>: <its honest reading>"`` (``honest, at the
    checkpoints``, ``replayed, <integration>``, or ``honest score (none)``).

    Args:
        dbs: label -> study database, two or more, in the table's order.
        n_boot: bootstrap resamples of the verdicts' intervals (as ``study report``'s).
        seed: the bootstrap's random seed (as ``study report``'s).

    Returns:
        The table, to write with :meth:`~baselines.study.report.tables.Folder.table`.

    Raises:
        ValueError: where ``dbs`` names fewer than two studies, or a study has no robot
            with done runs of every framework.
        DatabaseError: where a path is no study database.
    """
    if len(dbs) < 2:
        raise ValueError(f"dbs: two or more studies to compare, got {len(dbs)}")
    header, columns = [], []
    claims: dict[int, str] = {}
    for name, path in dbs.items():
        learned, honest_name, honest = study_readings(path, n_boot, seed)
        claims |= {v.number: v.claim for v in learned}
        header += [f"{name}: {readings.LEARNED}", f"{name}: {honest_name or 'honest score (none)'}"]
        columns.append({v.number: cell(v) for v in learned})
        by_number = {v.number: cell(v) for v in honest}
        missing = NOT_MEASURABLE if honest_name is not None else NO_HONEST
        columns.append({n: by_number.get(n, missing) for n in claims})
    rows = [[n, claim, *(column[n] for column in columns)] for n, claim in claims.items()]
    return Table(
        "verdicts_compared",
        ["number", "claim", *header],
        rows,
        ["#", "the paper's claim", *header],
    )
