"""The text of the report's section "What a reviewer would check": a paragraph a check,
with its figures and, where it helps, a small table (``reviewer_scale``, ``reviewer_early``,
``reviewer_luck``), from the numbers of :mod:`~baselines.study.report.reviewer`; where a
study is partial (few evaluations, no replays, no PPO run, no stored policy or
hyperparameters) it says what is not reached or not recorded.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from baselines.frameworks import label
from baselines.study.data import CheckpointScores, ReplayedRun, StudyData
from baselines.study.episodes import own_reading
from baselines.study.report import reviewer
from baselines.study.report.prose import own_words
from baselines.study.report.reviewer import AUTHORS_EARLY, EARLY, Early
from baselines.study.report.tables import Folder, Table, fmt
from modbot_gym.model import JOINT_RANGE

__all__ = ["REPLAY_COMMAND", "SAMPLING_COMMAND", "section"]

#: The command that replays a study's learned controllers and checkpoints.
REPLAY_COMMAND = "python -m baselines.study replay --db <database>"
#: The command that scores a study's final PPO policies with mean and sampled actions.
SAMPLING_COMMAND = "python -m benchmarks.ppo_sampling --db <database>"


def _scale_text(w: Folder, data: StudyData, aggregate: dict) -> str:
    a = AUTHORS_EARLY
    rows = reviewer.scale(data, aggregate)
    head = (
        f"**The speed scale against the authors' early plots.** The authors' code's early "
        f"result plots ({a.evaluation} evaluations) show a mean best-so-far speed over robots "
        + ", ".join(f"{label(f)} ≈ {v:g}" for f, v in a.over_robots.items())
        + " cm/s, and on the gecko "
        + ", ".join(f"{label(f)} ≈ {v:g}" for f, v in a.gecko.items())
        + " cm/s."
    )
    if rows is None:
        return (
            f"{head} Not reached: this study's runs have {data.budget} evaluations, fewer "
            f"than the {a.evaluation} of those plots.\n"
        )
    raw = [
        [r.framework, r.over_robots_cm_s, r.authors_over_robots, r.ratio, r.gecko_cm_s,
         r.authors_gecko, r.gecko_ratio]
        for r in rows
    ]  # fmt: skip
    table = Table(
        "reviewer_scale",
        ["framework", "over_robots_cm_s", "authors_over_robots", "ratio", "gecko_cm_s",
         "authors_gecko", "gecko_ratio"],
        raw,
        ["framework", "this study, over robots", "authors", "ratio", "this study, gecko",
         "authors, gecko", "ratio"],
        [[label(row[0]), *(fmt(v) for v in row[1:])] for row in raw],
    )  # fmt: skip
    ratios = [v for row in raw for v in (row[3], row[6]) if v is not None]
    return (
        f"{head} This study's mean best-so-far at evaluation {a.evaluation} (over its "
        f"{len(data.robots)} robots with every framework, each robot the mean of its runs, "
        "as the learning curves average; on the gecko the mean of its runs) and its ratio "
        f"to theirs (—: no figure of theirs or no gecko run){_ratios_sentence(ratios)}\n\n"
        + w.table(table)
    )


def _ratios_sentence(ratios: Sequence[float]) -> str:
    """What the ratios to the authors' figures say, ending the paragraph's sentence."""
    if not ratios:
        return ":"
    low, high = min(ratios), max(ratios)
    scale = "faster than" if low > 1 else "slower than" if high < 1 else "on either side of"
    return f". The ratios run from {low:.2f} to {high:.2f}: this study is {scale} those plots."


def _order(values: dict[str, float]) -> str:
    return " > ".join(label(f) for f in sorted(values, key=values.get, reverse=True))


def _early_verdict(rows: Sequence[Early]) -> str:
    unknown = [label(r.framework) for r in rows if r.initial is None]
    learned = [r for r in rows if r.initial is not None and r.initial < EARLY]
    if learned:
        return "By then " + ", ".join(
            f"{label(r.framework)} has learned for {EARLY - r.initial} evaluation(s) past its "
            f"first {r.initial}" for r in learned
        ) + f", so the order at evaluation {EARLY} is partly set by learning" + (
            f" ({', '.join(unknown)}: initialisation not recorded)." if unknown else "."
        )  # fmt: skip
    if unknown:
        others = f"; the others' first {EARLY} evaluations are initialisation alone"
        return (
            f"How much of it is initialisation is not recorded for {', '.join(unknown)} (no "
            f"stored hyperparameters){others if len(unknown) < len(rows) else ''}."
        )
    return (
        f"Every one of the first {EARLY} evaluations of every framework is initialisation "
        f"alone, so the order at evaluation {EARLY} is set by initialisation, not by learning."
    )


def _early_text(w: Folder, db_path: str | Path, data: StudyData, aggregate: dict) -> str:
    head = "**The early order against initialisation.**"
    rows = reviewer.early(db_path, data, aggregate)
    if rows is None:
        return f"{head} Not reached: the runs have {data.budget} evaluations, under {EARLY}.\n"
    raw = [[r.framework, r.best_cm_s, r.mean_cm_s, r.initial, r.what] for r in rows]
    table = Table(
        "reviewer_early",
        ["framework", "best_so_far_cm_s", "mean_cm_s", "initial_evaluations", "initial_what"],
        raw,
        ["framework", f"best so far at {EARLY}", f"mean of evaluations 1–{EARLY}",
         "initialisation alone"],
        [[label(r.framework), fmt(r.best_cm_s), fmt(r.mean_cm_s),
          f"1–{r.initial}: {r.what}" if r.initial else r.what] for r in rows],
    )  # fmt: skip
    final = {f: float(aggregate[f][0][-1]) for f in data.frameworks}
    best = {r.framework: r.best_cm_s for r in rows}
    mean = {r.framework: r.mean_cm_s for r in rows}
    return (
        f"{head} Per framework, the mean best-so-far at evaluation {EARLY} and the mean "
        f"speed of evaluations 1–{EARLY} (cm/s, over robots as above), and which of its "
        f"first evaluations are initialisation alone (from the stored hyperparameters, "
        f"`hyperparameters/<framework>` in the study's meta):\n\n{w.table(table)}\n"
        f"The order at evaluation {EARLY}: {_order(best)}; by the mean of evaluations "
        f"1–{EARLY}: {_order(mean)}; at the end of the budget ({data.budget}): "
        f"{_order(final)}. {_early_verdict(rows)}\n"
    )


def _share(kept: float) -> str:
    return f"{100 * kept:.0f}%" if np.isfinite(kept) else "—"


def _luck_text(
    w: Folder,
    db_path: str | Path,
    data: StudyData,
    integrations: Sequence[str],
    runs: Sequence[ReplayedRun],
    scores: CheckpointScores | None,
) -> str:
    head = "**How much of each framework's best is luck.**"
    rows = reviewer.luck(data, runs, integrations, scores)
    if not rows:
        return (
            f"{head} Not recorded: no learned controller of this study is replayed yet; "
            f"`{REPLAY_COMMAND}` replays them (and the checkpoints), and the report then "
            "sets each framework's best in learning beside its honest score here.\n"
        )
    table = Table(
        "reviewer_luck",
        ["framework", "runs", "best_cm_s", "honest_cm_s", "kept", "checkpoint",
         "checkpoint_kept"],
        [[r.framework, r.runs, r.best_cm_s, r.honest_cm_s, r.kept, r.checkpoint,
          r.checkpoint_kept] for r in rows],
        ["framework", "runs", "best in learning", "honest score", "kept",
         "kept at the last checkpoint"],
        [[label(r.framework), r.runs, fmt(r.best_cm_s), fmt(r.honest_cm_s),
          _share(r.kept), "—" if r.checkpoint_kept is None else
          f"{_share(r.checkpoint_kept)} (at {r.checkpoint})"] for r in rows],
    )  # fmt: skip
    luckiest = min(rows, key=lambda r: r.kept if np.isfinite(r.kept) else np.inf)
    if not reviewer.checkpoints_stored(db_path):
        note = "; the runs stored no checkpoints, so there is no kept share at a checkpoint"
    elif not any(r.checkpoint for r in rows):
        note = f"; no checkpoint is scored yet (`{REPLAY_COMMAND}` scores them)"
    else:
        note = ""
    return (
        f"{head} Each framework's mean best in learning against its honest score: the "
        "mean speed of each run's learned controller over perturbed starts under the "
        f"{own_words(data)} ({own_reading(data.settings, data.frameworks)[0]}; the section "
        "[Learned controllers replayed](#learned-controllers-replayed) has every "
        "integration). The share of the best a framework does not keep is its luck: "
        f"{label(luckiest.framework)} keeps the least, {_share(luckiest.kept)}"
        + note
        + ".\n\n"
        + w.table(table)
    )


def _noise_text(db_path: str | Path, data: StudyData) -> str:
    head = "**Whether PPO's lead rests on exploration noise.**"
    spreads = reviewer.action_spreads(db_path, data)
    if not spreads:
        return f"{head} Not reached: this study has no done PPO run.\n"
    parts = []
    for s in spreads:
        if not len(s.sds):
            parts.append(
                f"Not recorded for {label(s.framework)}: none of its {s.without_policy} done "
                "runs stored its final policy (a run done before the study stored its "
                "controllers has none)."
            )
            continue
        median = float(np.median(s.sds))
        parts.append(
            f"{label(s.framework)} learns with actions sampled from a Gaussian around its "
            f"mean action; the final action SD of its {len(s.sds)} stored policies, exp("
            f"log_std) averaged over the hinges, has a median over runs of {median:.2f} rad "
            f"(range {s.sds.min():.2f}–{s.sds.max():.2f}; a fresh policy's is "
            f"{s.start_sd:.2f}), {median / JOINT_RANGE:.2f} times the joint range's "
            f"half-width (±60° = ±{JOINT_RANGE:.3f} rad); sampled actions are clipped to the "
            f"action space's ±{s.action_bound:g} rad."
            + (f" {s.without_policy} done runs stored no policy." if s.without_policy else "")
        )
    return (
        f"{head} " + " ".join(parts) + " Its best in learning is a sampled episode, while "
        "this study's replays take the mean action (deterministic). "
        f"`{SAMPLING_COMMAND}` scores each final policy both ways on the same starts (the "
        "honest score under the study's own integration, sampled actions seeded).\n"
    )


def section(
    w: Folder,
    db_path: str | Path,
    data: StudyData,
    aggregate: dict,
    integrations: Sequence[str],
    runs: Sequence[ReplayedRun],
    scores: CheckpointScores | None,
) -> str:
    """The section's Markdown: the four checks (module docstring); ``aggregate``:
    :func:`~baselines.study.report.numbers.aggregate_curves`; ``integrations``: those
    replayed, the study's own first (empty: none), and ``runs`` the replayed runs
    (:func:`~baselines.study.data.load_replayed_runs`); ``scores``: the checkpoints'
    honest scores (:func:`~baselines.study.data.load_checkpoint_scores`, None: none), as
    the report has loaded them for its other sections."""
    checks = [
        "Four checks of this study's figures, each from its database alone.\n",
        _scale_text(w, data, aggregate),
        _early_text(w, db_path, data, aggregate),
        _luck_text(w, db_path, data, integrations, runs, scores),
        _noise_text(db_path, data),
    ]
    return "## What a reviewer would check\n\n" + "\n".join(checks).rstrip() + "\n"
