"""The text of report.md around its figures and tables: one function a section, each
writing its tables and figures into the report folder and returning the section's
Markdown, and :func:`heading`, the report's opening lines. The verdicts' sections are in
:mod:`~baselines.study.report.verdict_prose`.
"""

from __future__ import annotations

from collections.abc import Sequence
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from baselines.study.data import (
    ALPHA,
    CheckpointScores,
    ReplayedRun,
    StudyData,
)
from baselines.study.episodes import own_integrations
from baselines.study.report import figures, numbers, tables
from baselines.study.report.tables import Folder, fmt, fmt_p, label

__all__ = [
    "aggregate",
    "checkpoints",
    "cost",
    "curves",
    "efficacy",
    "efficiency",
    "heading",
    "honest_checkpoints",
    "parameters",
    "ranking",
    "replays",
    "robustness",
    "section",
]


def section(title: str, *parts: str) -> str:
    """A section of report.md: its title and its parts, a line apart."""
    return f"## {title}\n\n" + "\n".join(parts)


def curves(w: Folder, data: StudyData, aggregate: dict) -> str:
    return section(
        "Learning curves",
        w.figure("best_so_far", figures.best_so_far(data, aggregate)),
        "Mean best-so-far speed over robots (each robot the mean of its repetitions); "
        "bands ± 1 SD across robots. Dotted: evaluations the best framework needs to reach "
        "each other framework's final level.\n",
        w.figure("best_so_far_per_robot", figures.best_so_far_per_robot(data)),
    )


def checkpoints(w: Folder, data: StudyData) -> str:
    found = numbers.at_checkpoints(data)
    return section(
        "Best speed at three budgets",
        w.figure("boxplots", figures.boxplots(found)),
        "Every run of every robot; red dots: means.\n",
        w.table(tables.checkpoint_table(numbers.spreads(found))),
    )


def efficacy(w: Folder, data: StudyData) -> str:
    found = numbers.efficacy(data)
    robots = len(data.robots) + len(data.left_out)
    return section(
        "Efficacy per robot",
        "Mean best speed over repetitions (cm/s) and controller parameters Np (PPO: actor, "
        "critic and log-std). Bold: the best on the robot; †: significantly better than "
        "every other framework on it (two-sided Mann–Whitney U over repetitions, "
        f"Holm-corrected among the robot's {len(found.tests) // max(1, robots)} tests, "
        f"α = {ALPHA}). 'wins': robots where the framework is significantly best.\n",
        w.table(tables.efficacy_table(data, found)),
        "### The tests\n",
        w.table(tables.tests_table(data, found.tests)),
    )


def ranking(w: Folder, data: StudyData) -> str:
    found = numbers.ranking(data)
    k, n = len(found.frameworks), found.robots
    if found.tested:
        note = f"Friedman χ² = {found.chi2:.3f}, p = {fmt_p(found.p)} ({k} frameworks, {n} robots)."
    else:
        note = f"The Friedman test needs 3 or more frameworks and 2 or more robots ({k}, {n})."
    separated = [f"{label(a)} vs {label(b)}" for a, b in found.separated]
    return section(
        "Ranking over robots",
        f"{note} Post hoc: mean ranks over robots (1 = best efficacy) and the Nemenyi "
        f"critical difference CD = {fmt(found.cd, 3)} (α = {ALPHA}); two frameworks differ "
        "where their mean ranks differ by more than CD and the Friedman test rejects. "
        f"Separated: {', '.join(separated) or 'none'}.\n",
        w.table(tables.ranking_table(found)),
    )


def aggregate(w: Folder, data: StudyData, n_boot: int, seed: int) -> str:
    iqm, poi = numbers.aggregate(data, n_boot, seed)
    return section(
        "Aggregate performance",
        w.figure("aggregate", figures.aggregate(iqm, poi)),
        f"Scores: each run's best speed, min-max normalised per robot over the runs of all "
        f"frameworks. IQM: mean of the middle 50% of the {len(data.robots)} robots' scores "
        f"pooled; probability of improvement: P(X > Y) per robot (Mann–Whitney, U / nm), "
        f"averaged over robots. Intervals: {n_boot} stratified bootstrap resamples "
        "(repetitions within each robot), 2.5 and 97.5 percentiles.\n",
        w.table(tables.iqm_table(iqm)),
        "### Probability of improvement\n",
        w.table(tables.improvement_table(poi)),
    )


def efficiency(w: Folder, data: StudyData, aggregate: dict) -> str:
    return section(
        "Efficiency",
        "Evaluations each framework's mean best-so-far curve (over robots) needs to reach a "
        f"level; — : not within the {data.budget} evaluations.\n",
        w.table(tables.efficiency_table(numbers.reaches(data, aggregate))),
    )


def robustness(w: Folder, data: StudyData) -> str:
    widths = numbers.interval_widths(data)
    return section(
        "Robustness",
        "Spread of the per-robot efficacy across robots (SD, and CV = SD / mean) and the "
        "width of each robot's 95% interval of the mean best speed (2 × 1.96 SE).\n",
        w.table(tables.robustness_table(numbers.robustness(data, widths))),
        "### 95% interval widths per robot (cm/s)\n",
        w.table(tables.widths_table(data, widths)),
    )


def parameters(w: Folder, data: StudyData) -> str:
    fits = numbers.fits(data)
    return section(
        "Parameters against fitness",
        w.figure("params_vs_fitness", figures.params_vs_fitness(data, fits)),
        "One dot per robot; red: least-squares line (scipy.stats.linregress).\n",
        w.table(tables.regression_table(fits)),
    )


def own_words(data: StudyData) -> str:
    """What the own replay reading is replayed under, in words that follow "the": the
    "study's own integration" where every framework has it, else the "frameworks' own
    integrations"."""
    own = set(own_integrations(data.settings, data.frameworks).values())
    return "study's own integration" if len(own) <= 1 else "frameworks' own integrations"


def replays(
    w: Folder,
    data: StudyData,
    runs: Sequence[ReplayedRun],
    integrations: Sequence[str],
    own: str,
    starts: str,
    judged: str,
) -> str:
    """The replays under ``integrations``, the ``own`` reading's name (the study's own
    integration, or each framework's, :func:`own_words`), how their starts were drawn,
    and ``judged``: the verdicts on them
    (:func:`~baselines.study.report.verdict_prose.replayed`)."""
    w.table(tables.replays_table(runs, integrations))
    summary = numbers.replay_summaries(data.frameworks, runs, integrations)
    return section(
        "Learned controllers replayed",
        "Every run's learned controller (a RevDE run's best, a PPO run's final policy) "
        "replayed, deterministic 30 s episodes batched (`python -m baselines.study replay`): "
        "draw 0 from the start state, the other draws from perturbed starts, under the "
        + (f"{own_words(data)} ({own})" if "(" not in own else f"{own_words(data)}, {own},")
        + " and others of the same model "
        f"({starts}). A CPG's or ANN's draw 0 under its own integration is its best episode "
        "of learning again; the optimiser picked that episode as its best of all, so a run's "
        "replayed speed is the mean of its perturbed draws, and *kept* is that mean over the "
        f"best in learning's. Means over the {len(runs)} runs replayed under every "
        "integration (cm/s):\n",
        w.table(tables.replay_summary_table(summary, integrations)),
        "\n" + w.figure("replays", figures.replays(data.frameworks, runs, integrations)),
        "Each point a run; on the dotted line a run's replays walk as fast as its best "
        "episode of learning. Every run: [replays.md](replays.md). One robot's replays, "
        "drawn path by path (and rendered, with `--video`): `python -m baselines.study "
        "gaits --db <database> --robot <robot>`.\n",
        judged,
        "([replays.csv](replays.csv), [replay_verdicts.csv](replay_verdicts.csv))\n",
    )


def honest_checkpoints(w: Folder, scores: CheckpointScores, judged: str = "") -> str:
    """The checkpoints' honest scores beside the best so far, and ``judged``: the claims
    judged on them (:func:`~baselines.study.report.verdict_prose.honest`)."""
    rows = numbers.honest_scores(scores)
    return section(
        "Honest scores at the checkpoints",
        "Each run's best-so-far controller (PPO: its policy) at the checkpoints, scored by "
        "its mean speed over perturbed starts (`python -m baselines.study replay`), beside "
        "the best speed so far in learning that the paper's curves plot (cm/s):\n",
        w.table(tables.honest_table(rows, scores.draws, scores.noise)),
        *([judged] if judged else []),
    )


def load_sentence(loads: Sequence[dict], runs: int) -> str:
    """What the done runs' recorded ``loads`` (:func:`baselines.study.data.done_loads`)
    say of the machine their seconds were taken on, in one sentence."""
    if not loads:
        return (
            " The machine's load was not recorded (the runs were done before the study "
            "stored it), so these seconds compare only with others taken beside them."
        )
    starts = [x["start"][0] for x in loads if x.get("start")]
    ends = [x["end"][0] for x in loads]
    cores = sorted({x["cores"] for x in loads})
    on = " or ".join(str(c) for c in cores)
    at_start = (
        f"at their starts a median {np.median(starts):.2f} ({min(starts):.2f}-{max(starts):.2f}), "
        if starts
        else ""
    )
    return (
        f" The load average over one minute on the workers ({on} cores), recorded by "
        f"{len(loads)} of the {runs} runs: {at_start}at their ends a median "
        f"{np.median(ends):.2f} ({min(ends):.2f}-{max(ends):.2f})."
    )


def cost(
    w: Folder,
    data: StudyData,
    intervals: Sequence[tuple[float, float]],
    loads: Sequence[dict] = (),
) -> str | None:
    """Worker time per framework, the wall time of ``intervals`` and the load the runs
    recorded (``loads``); None where no done run recorded its time."""
    rows = numbers.costs(data)
    if not rows:
        return None
    total = sum(r.core_hours for r in rows)
    busy = numbers.busy_seconds(intervals) / 3600
    wall = ""
    if busy > 0:
        first, last = min(s for s, _ in intervals), max(f for _, f in intervals)
        wall = (
            f" Wall time with some run in progress (the union of the done runs' spans): "
            f"{busy:.1f} h, {total / busy:.2f} runs at a time on average; from the first "
            f"start to the last finish {(last - first) / 3600:.1f} h."
        )
    projected, against = _projection(data.settings.get("projection"), rows)
    return section(
        "Cost",
        "Worker time of every done run (its worker's clock, start to finish; one core "
        f"each): {total:.1f} core-hours in all.{wall}"
        f"{load_sentence(loads, sum(r.runs for r in rows))}{against}\n",
        w.table(tables.cost_table(rows, projected)),
    )


def _projection(record: dict | None, rows: Sequence[numbers.Cost]) -> tuple[dict, str]:
    """``study run``'s projection (the ``projection`` meta entry of its first start) as s
    per run by framework, and a sentence setting the done runs' time against it; empty
    where the study has none (it started before projections were kept)."""
    if not record:
        return {}, ""
    per_run = {f: h * 3600 / record["runs"][f] for f, h in record["core_hours"].items()}
    made = datetime.fromtimestamp(record["made_at"], tz=timezone.utc)
    known = [r for r in rows if r.framework in per_run]
    if not known:
        return per_run, ""
    spent = sum(r.runs * r.mean_s for r in known)
    taken = spent / sum(r.runs * per_run[r.framework] for r in known)
    return per_run, (
        f" `study run` projected {sum(record['core_hours'].values()):.1f} core-hours for "
        f"its {sum(record['runs'].values())} runs when started on {made:%Y-%m-%d %H:%M} UTC "
        "(the first start to keep its projection; "
        + ", ".join(f"{label(f)} {h:.1f}" for f, h in record["core_hours"].items())
        + ", from one timed control step per robot and physics, load average "
        f"{record['load'][0]:.2f} on {record['cores']} cores); the done runs "
        f"took {taken:.2f} times their projected time (the table's last columns)."
    )


def heading(db_path: str | Path, data: StudyData) -> str:
    """The report's opening lines: the study's settings, its runs and their versions."""
    s = data.settings
    counts = {f: sum(len(c) for k, c in data.curves.items() if k[0] == f) for f in data.frameworks}
    evaluations = {f: data.budget * counts[f] for f in data.frameworks}
    diverged = {f: sum(n for k, n in data.diverged.items() if k[0] == f) for f in data.frameworks}
    where = sorted({k[1] for k, n in data.diverged.items() if n}) if data.diverged else []
    lines = [
        "# Controller comparison study\n",
        f"Database `{Path(db_path).name}`: {s['evaluations']} evaluations per run "
        f"({data.budget} in the curves), physics `{s['physics']}`"
        + "".join(f", {key} {s[key]}" for key in ("integrator", "timestep") if key in s)
        + "".join(f", {f}'s runs at {i}" for f, i in s.get("integrations", {}).items())
        + ", "
        f"{s['max_episode_steps']} control steps per evaluation ({s['episode_seconds']:g} s).",
        "Done runs: " + ", ".join(f"{label(f)} {n}" for f, n in counts.items()) + ".",
        "Evaluations that diverged (scored 0, which only a diverged simulation does): "
        + ", ".join(f"{label(f)} {diverged[f]} of {evaluations[f]}" for f in data.frameworks)
        + (f" (on {', '.join(where)})" if where else "")
        + ".",
        f"Robots with every framework ({len(data.robots)}): {', '.join(data.robots) or 'none'}."
        + (f" With some only: {', '.join(data.left_out)}." if data.left_out else ""),
        "Versions: "
        + "; ".join(", ".join(f"{k} {v}" for k, v in sorted(v.items())) for v in data.versions)
        + ".\n",
    ]
    return "\n".join(lines)
