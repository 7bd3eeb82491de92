"""The report's verdicts on the paper's claims (:mod:`baselines.study.verdicts`) in words
and tables: :func:`judged` on the learning's best speeds (and without the robots whose
evaluations diverged often), :func:`replayed` on the learned controllers' replays,
:func:`honest` on the honest scores at the checkpoints, and :func:`at_a_glance`, every
reading side by side, the report's first section.

A *reading* is one set of runs' final values the eight claims are judged on; readings
map its name (:data:`LEARNED`, ``"without <robots>"``, ``"replayed, <integration>"``,
:data:`HONEST`) to its verdicts, which :mod:`~baselines.study.report.readings` computes.
"""

from __future__ import annotations

from collections.abc import Sequence

from baselines.study import verdicts
from baselines.study.data import CheckpointScores, StudyData
from baselines.study.report import readings as computed
from baselines.study.report.prose import section
from baselines.study.report.readings import HONEST, LEARNED
from baselines.study.report.tables import Folder, Table
from baselines.study.verdicts import Verdict

__all__ = ["FINAL", "HONEST", "LEARNED", "at_a_glance", "honest", "judged", "replayed"]

#: "1, 5, 6, 7 and 8 (its efficacy and robustness parts)": the claims a replay judges again
_SHOWN = [f"{n} ({verdicts.FINAL_PARTS[n]})" if n in verdicts.FINAL_PARTS else str(n)
          for n in verdicts.FINAL_CLAIMS]  # fmt: skip
FINAL = ", ".join(_SHOWN[:-1]) + " and " + _SHOWN[-1]


def _without(w: Folder, found: list[Verdict], second: list[Verdict], kept: StudyData,
             names: str) -> str:  # fmt: skip
    """The verdicts without the robots ``names``: their table, and where they differ."""
    w.table(Table("verdicts_without", ["number", "without", "measured", "verdict", "why"],
                  [[v.number, names, v.measured, v.verdict, v.why] for v in second]))  # fmt: skip
    changed = [(v, u) for v, u in zip(found, second) if u.verdict != v.verdict]
    return (
        f"\n*Without {names}* ({len(kept.robots)} robots): "
        + ("every verdict is the same.\n" if not changed else "the verdicts that differ.\n\n")
        + "\n".join(
            f"**{u.number}, without {names}.** Verdict: **{u.verdict}** (with them: "
            f"{v.verdict}). {u.measured} {u.why}\n"
            for v, u in changed
        )
        + "\n([verdicts_without.csv](verdicts_without.csv))\n"
    )


def _diverged_note(flagged: dict[str, float]) -> str:
    """Which robots' evaluations diverged often, and what the report does about it."""
    if not flagged:
        return ""
    shares = ", ".join(f"{r} {100 * s:.1f}%" for r, s in flagged.items())
    return (
        f"On {len(flagged)} robot(s) more than {100 * verdicts.DIVERGED_LIMIT:g}% of some "
        f"framework's evaluations diverged and scored 0 ({shares}: the largest share of "
        "any framework); there the integration, not only the framework, shapes the "
        "result, so [the table above](#verdicts-at-a-glance) also gives the verdicts "
        "without them, and the end of this section what they measured where they "
        "differ.\n"
    )


def judged(
    w: Folder, data: StudyData, n_boot: int, seed: int, replayed: bool = False
) -> tuple[str, dict[str, list[Verdict]]]:
    """The verdicts' section, and its readings: the verdicts on the learning's best
    speeds under :data:`LEARNED`, and without the robots whose evaluations diverged often
    (if any) under ``"without <robots>"``."""
    found = computed.learned(data, n_boot, seed)
    partial = verdicts.preliminary(data)
    kept, flagged = verdicts.without_diverging(data)
    second = verdicts.judge(kept, n_boot=n_boot, seed=seed) if flagged and kept.robots else []
    readings = {LEARNED: found}
    details = "\n".join(
        f"**{v.number}. {v.claim}** *{v.where}.* Verdict: **{v.verdict}**. {v.measured} {v.why}\n"
        for v in found
    )
    if second:
        readings[f"without {', '.join(flagged)}"] = second
        details += _without(w, found, second, kept, ", ".join(flagged))
    rows = [[v.number, v.claim, v.where, v.measured, v.verdict, v.why] for v in found]
    w.table(Table("verdicts", ["number", "claim", "where", "measured", "verdict", "why"], rows))
    text = section(
        "Verdicts on the paper's claims",
        (f"*Preliminary: {partial}.*\n" if partial else "")
        + "Holds / does not hold: the measurement says so beyond its 95% interval or test; "
        "cannot tell: its uncertainty covers both. 'About x' is x ± 25%. Intervals: "
        f"{n_boot} stratified bootstrap resamples of the runs within each robot and "
        "framework (`baselines.study.verdicts` gives every rule).\n"
        + _diverged_note(flagged)
        + (
            f"Claims {FINAL} are judged again on the learned controllers' replayed "
            "speeds in [Learned controllers replayed](#learned-controllers-replayed).\n"
            if replayed
            else ""
        ),
        details,
        "([verdicts.csv](verdicts.csv))\n",
    )
    return text, readings


def replayed(
    w: Folder,
    readings: dict[str, StudyData | None],
    integrations: Sequence[str],
    n_boot: int,
    seed: int,
) -> tuple[str, dict[str, list[Verdict]]]:
    """The claims on final speeds judged on each integration's replays (``readings``:
    :func:`~baselines.study.data.load_replays` by integration): their table, their text
    for the replays' section, and the readings ``"replayed, <integration>"``."""
    judged = computed.replayed(readings, n_boot, seed)
    rows = [
        [v.number, i, v.measured, v.verdict, v.why]
        for number in verdicts.FINAL_CLAIMS
        for i in integrations
        for v in judged.get(i, [])
        if v.number == number
    ]
    w.table(Table("replay_verdicts", ["number", "replayed under", "measured", "verdict", "why"],
                  rows))  # fmt: skip
    details = "\n".join(
        f"**{v.number}, replayed under {i}.** Verdict: **{v.verdict}**. {v.measured} {v.why}\n"
        for i, found in judged.items()
        for v in found
    )
    text = (
        f"\nClaims {FINAL} rest on final speeds, so they are judged again on the "
        "replayed speeds ([Verdicts at a glance](#verdicts-at-a-glance) sets them beside "
        "the learning's best; the learning curves cannot be replayed):\n"
        "\n" + details
    )
    return text, {f"replayed, {i}": found for i, found in judged.items()}


def honest(
    w: Folder, data: StudyData, scores: CheckpointScores, n_boot: int, seed: int
) -> tuple[str, dict[str, list[Verdict]]]:
    """The claims judged on the honest scores at the checkpoints
    (:func:`~baselines.study.verdicts.checkpoint_reading`): their table
    (``checkpoint_verdicts``), their text for the checkpoints' section, and the reading
    :data:`HONEST` (none where no robot has scores of every framework)."""
    judged = computed.honest(scores, data, n_boot, seed)
    if judged is None:
        return "", {}
    reading, found = judged
    w.table(Table("checkpoint_verdicts", ["number", "measured", "verdict", "why"],
                  [[v.number, v.measured, v.verdict, v.why] for v in found]))  # fmt: skip
    details = "\n".join(
        f"**{v.number}, honest at the checkpoints.** Verdict: **{v.verdict}**. {v.measured} "
        f"{v.why}\n"
        for v in found
    )
    text = (
        f"\nThe claims judged again on these honest scores ({len(reading.robots)} robots; "
        f"checkpoints {', '.join(map(str, reading.evaluations))}), by the same rules read "
        "at the checkpoints (`baselines.study.verdicts.at_checkpoints`; cannot tell "
        "(checkpoints): the checkpoints are too coarse to place what the claim is about):\n"
        "\n" + details + "\n([checkpoint_verdicts.csv](checkpoint_verdicts.csv))\n"
    )
    return text, {HONEST: found}


def at_a_glance(w: Folder, data: StudyData, readings: dict[str, list[Verdict]]) -> str:
    """Every verdict of every reading in one table (``verdicts_summary.md``, which
    ``docs/paper-study.md`` shows too), and its section."""
    header = ["number", "claim", *readings]
    rows = []
    for v in readings[LEARNED]:
        cells = [v.number, v.claim]
        for found in readings.values():
            mine = next((u for u in found if u.number == v.number), None)
            cells.append("—" if mine is None else mine.verdict)
        rows.append(cells)
    md_rows = [[*row[:2], f"**{row[2]}**", *row[3:]] for row in rows]
    text = w.table(
        Table("verdicts_summary", header, rows, ["#", "the paper's claim", *readings], md_rows)
    )
    partial = verdicts.preliminary(data)
    others = []
    if any(name.startswith("without") for name in readings):
        others.append("without the robots whose evaluations diverged often")
    if any(name.startswith("replayed") for name in readings):
        others.append(
            "each learned controller replayed from perturbed starts under each integration "
            "([Learned controllers replayed](#learned-controllers-replayed); —: a claim a "
            "replay cannot judge)"
        )
    if HONEST in readings:
        others.append(
            "the honest score (mean speed from perturbed starts) of each run's best-so-far "
            "controller at the checkpoints ([Honest scores at the "
            "checkpoints](#honest-scores-at-the-checkpoints))"
        )
    return (
        "## Verdicts at a glance\n\n"
        + (f"*Preliminary: {partial}.*\n" if partial else "")
        + f"Each claim of the paper judged on the {data.measure}, the paper's measure "
        "([Verdicts on the paper's claims](#verdicts-on-the-papers-claims) gives what was "
        "measured and the rule)"
        + (", and on other readings of the same runs: " + "; ".join(others) if others else "")
        + ".\n\n"
        + text
    )
