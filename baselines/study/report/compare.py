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

__all__ = [
    "NOT_MEASURABLE",
    "NO_HONEST",
    "cell",
    "compare_studies",
    "compare_verdicts",
    "study_readings",
    "summary",
]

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
    """The verdicts of studies side by side: the table of :func:`compare_verdicts`."""
    return compare_verdicts(dbs, n_boot=n_boot, seed=seed)[0]


def compare_verdicts(
    dbs: Mapping[str, str | Path], *, n_boot: int = 2000, seed: int = 0
) -> tuple[Table, dict[str, dict[int, str]]]:
    """The verdicts of studies side by side (module docstring): the table
    ``verdicts_compared``, a row per claim; for each study the columns ``"<label>:
    learning's best"`` and ``"<label>: <its honest reading>"`` (``honest, at the
    checkpoints``, ``replayed, <integration>``, or ``honest score (none)``).

    Args:
        dbs: label -> study database, two or more, in the table's order.
        n_boot: bootstrap resamples of the verdicts' intervals (as ``study report``'s).
        seed: the bootstrap's random seed (as ``study report``'s).

    Returns:
        The table, to write with :meth:`~baselines.study.report.tables.Folder.table`,
        and its cells' verdicts: study label -> reading (the paper's measure first, then
        the honest score, named as in the header) -> claim number -> the verdict,
        :data:`NOT_MEASURABLE` or :data:`NO_HONEST`; for :func:`summary`.

    Raises:
        ValueError: where ``dbs`` names fewer than two studies, or a study has no robot
            with done runs of every framework.
        DatabaseError: where a path is no study database.
    """
    if len(dbs) < 2:
        raise ValueError(f"dbs: two or more studies to compare, got {len(dbs)}")
    header, columns = [], []
    outcomes: dict[str, dict[str, dict[int, str]]] = {}
    claims: dict[int, str] = {}
    for name, path in dbs.items():
        learned, honest_name, honest = study_readings(path, n_boot, seed)
        claims |= {v.number: v.claim for v in learned}
        honest_column = honest_name or "honest score (none)"
        header += [f"{name}: {readings.LEARNED}", f"{name}: {honest_column}"]
        columns.append({v.number: cell(v) for v in learned})
        outcomes[name] = {readings.LEARNED: {v.number: str(v.verdict) for v in learned}}
        by_number = {v.number: v for v in honest}
        missing = NOT_MEASURABLE if honest_name is not None else NO_HONEST
        columns.append({n: cell(by_number[n]) if n in by_number else missing for n in claims})
        outcomes[name][honest_column] = {
            n: str(by_number[n].verdict) if n in by_number else missing for n in claims
        }
    rows = [[n, claim, *(column[n] for column in columns)] for n, claim in claims.items()]
    table = Table(
        "verdicts_compared",
        ["number", "claim", *header],
        rows,
        ["#", "the paper's claim", *header],
    )
    return table, outcomes


def summary(outcomes: Mapping[str, Mapping[str, Mapping[int, str]]]) -> str:
    """The answer in a few lines, from :func:`compare_verdicts`'s verdicts: for each
    study and reading the claims by verdict, and for each pair of studies on the same
    reading (the paper's measure; the honest score) the claims whose verdicts differ.
    """
    lines = []
    for study, columns in outcomes.items():
        for column, found in columns.items():
            by_verdict: dict[str, list[int]] = {}
            for number, verdict in sorted(found.items()):
                by_verdict.setdefault(verdict, []).append(number)
            parts = [f"{v} {', '.join(map(str, ns))}" for v, ns in by_verdict.items()]
            lines.append(f"- **{study}: {column}**: " + "; ".join(parts) + ".")
    studies = list(outcomes)
    for k, reading in enumerate(("the paper's measure", "the honest score")):
        for a, first in enumerate(studies):
            for second in studies[a + 1 :]:
                one, other = (list(outcomes[s].values())[k] for s in (first, second))
                differ = [
                    f"{n} ({one[n]} / {other.get(n, '-')})"
                    for n in sorted(one)
                    if one[n] != other.get(n)
                ]
                lines.append(
                    f"- On {reading}, {first} against {second}: "
                    + (f"the verdicts differ on claims {', '.join(differ)}." if differ
                       else "every verdict is the same.")
                )  # fmt: skip
    return "\n".join(lines) + "\n"
