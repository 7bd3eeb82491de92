"""The study's report: the paper's figures and tables, and the KPIs, from the database.

``write_report(db, out)`` writes into ``out``:

===============================  ===========================================================
file                             what it shows
===============================  ===========================================================
``best_so_far.png``              mean best-so-far speed against evaluations per framework,
                                 over robots, ± 1 SD across robots; dotted: the
                                 evaluations the best framework needs for each other's
                                 final level (the paper's 370 and 730)
``best_so_far_per_robot.png``    one panel per robot, mean over repetitions ± 1.96 SE
``boxplots.png``, ``checkpoints``  best-so-far speed of every run at 200, 600 and 1000
                                 evaluations (20%, 60%, 100% of a smaller budget); red dot
                                 = mean
``efficacy``                     per robot: each framework's mean best speed and its
                                 controller parameters; best in bold, † significantly
                                 better than every other framework on that robot
``pairwise_tests``               the Mann–Whitney U tests behind the †, Holm-corrected
                                 within each robot (:mod:`baselines.study.data` says why)
``friedman``                     Friedman test over robots; mean ranks, Nemenyi critical
                                 difference and the pairs it separates
``iqm``, ``aggregate.png``       IQM of normalised scores, stratified bootstrap 95% interval
``probability_of_improvement``   P(X > Y) averaged over robots, with its interval
``efficiency``                   evaluations each framework's mean best-so-far curve needs
                                 to reach another's final level, and 50/80/90% of the best
                                 final level
``robustness``                   per framework: mean efficacy over robots, its SD and CV,
                                 and the mean and largest width of the robots' 95% intervals
``interval_widths``              per robot and framework: the width of the 95% interval of
                                 the mean best speed (2 × 1.96 SE)
``params_vs_fitness.png``,       per framework: efficacy against controller parameters over
``regression``                   robots, with the least-squares line (``linregress``)
``verdicts``                     each claim of the paper: what was measured, and whether
                                 it holds (:mod:`baselines.study.verdicts`)
``verdicts_summary``             every claim's verdict under every reading of the runs
                                 (the report's first table)
``replays``, ``replay_summary``  per run: its best speed in learning and its learned
                                 controller replayed (:mod:`baselines.study.replay`) under
                                 each integration: draw 0 and the mean of the perturbed
                                 draws; their means per framework, and the share of the
                                 best each keeps; ``replay_verdicts``: claims 1, 5, 6, 7, 8
                                 judged on those speeds (only once ``study replay`` has run)
``checkpoint_scores``            per checkpoint and framework: the best so far in learning
                                 and the honest score of the controller there (only for
                                 runs that stored checkpoints, once replayed);
                                 ``checkpoint_verdicts``: the claims judged on those
                                 scores (the reading "honest, at the checkpoints")
``reviewer_scale``,              "What a reviewer would check"
``reviewer_early``,              (:mod:`~baselines.study.report.reviewer`): the mean best so
``reviewer_luck``                far at evaluation 580 beside the authors' early plots; at
                                 evaluation 10 and the mean of evaluations 1-10, with the
                                 evaluations that are initialisation alone; the best in
                                 learning against the honest score (once replayed)
``cost``                         per framework: runs, worker hours, mean seconds per run
``report.md``                    all of the above
===============================  ===========================================================

A name without an extension is a table, written as ``.csv`` (full precision) and ``.md``.
Speeds are cm/s. "Best speed" of a run is its best fitness within the budget as speed;
efficacy is its mean over repetitions. Statistics across robots use the robots on which
every framework has a done run. Methods: :mod:`baselines.study.stats`.

The report's jobs are modules of their own: the database is read by
:mod:`baselines.study.data`; :mod:`~baselines.study.report.numbers` computes the tables'
rows as named records, :mod:`~baselines.study.report.figures` draws the figures (importing
matplotlib when it does), :mod:`~baselines.study.report.tables` writes the CSV and
Markdown, and :mod:`~baselines.study.report.prose` and
:mod:`~baselines.study.report.verdict_prose` write report.md's text around them; the
readings the verdicts are judged on are :mod:`~baselines.study.report.readings`. The
section "What a reviewer would check" has its numbers in
:mod:`~baselines.study.report.reviewer` and its text in
:mod:`~baselines.study.report.reviewer_prose`.

``compare_studies(dbs)`` (:mod:`~baselines.study.report.compare`, ``study compare``) sets
the verdicts of two or more studies side by side: for each, on the paper's measure and
on its honest score, each verdict with the figure that decided it.
"""

from __future__ import annotations

from pathlib import Path

from baselines.study.data import (
    StudyData,
    checkpoints,
    done_intervals,
    done_loads,
    load,
    load_checkpoint_scores,
    load_replayed_runs,
)
from baselines.study.episodes import own_reading
from baselines.study.report import numbers, prose, reviewer_prose, verdict_prose
from baselines.study.report import readings as computed
from baselines.study.report.compare import compare_studies
from baselines.study.report.tables import Folder
from baselines.study.verdicts import Verdict
from modbot_gym.files import write_file

__all__ = ["StudyData", "checkpoints", "compare_studies", "load", "write_report"]


def _replay_section(
    w: Folder, data: StudyData, readings: dict[str, StudyData | None], runs: list,
    n_boot: int, seed: int,
) -> tuple[str, dict[str, list[Verdict]]]:  # fmt: skip
    """The replays of :func:`~baselines.study.report.readings.replays` (the study's own
    integration first; ``runs``, their replayed runs) and the claims on final speeds
    judged on them, per reading (``"replayed, <integration>"``)."""
    own, integrations = own_reading(data.settings, data.frameworks)[0], list(readings)
    starts = "; ".join(f"{r.measure}" for r in readings.values() if r is not None)
    text, judged = verdict_prose.replayed(w, readings, integrations, n_boot, seed)
    return prose.replays(w, data, runs, integrations, own, starts, text), judged


def write_report(
    db_path: str | Path, out: str | Path, *, n_boot: int = 2000, seed: int = 0
) -> Path:
    """Write the figures, the tables and ``report.md`` of a study; returns report.md.

    Args:
        db_path: the study database.
        out: the report folder (created).
        n_boot: bootstrap resamples for the IQM and probability-of-improvement intervals.
        seed: the bootstrap's random seed.
    """
    data = load(db_path)
    if not data.robots:
        raise ValueError(f"{db_path}: no robot has done runs of every framework")
    w = Folder(Path(out))
    aggregate = numbers.aggregate_curves(data)
    integrations = computed.replay_integrations(db_path, data)
    replays = computed.replays(db_path, data, integrations)
    text, readings = verdict_prose.judged(w, data, n_boot, seed, replayed=bool(replays))
    sections = [
        text,
        prose.curves(w, data, aggregate),
        prose.checkpoints(w, data),
        prose.efficacy(w, data),
        prose.ranking(w, data),
        prose.aggregate(w, data, n_boot, seed),
        prose.efficiency(w, data, aggregate),
        prose.robustness(w, data),
        prose.parameters(w, data),
    ]
    runs = load_replayed_runs(db_path, integrations, data.budget) if replays else []
    if replays:
        text, replayed = _replay_section(w, data, replays, runs, n_boot, seed)
        sections.append(text)
        readings |= replayed
    scores = load_checkpoint_scores(db_path)
    if scores is not None:
        text, honest = verdict_prose.honest(w, data, scores, n_boot, seed)
        sections.append(prose.honest_checkpoints(w, scores, text))
        readings |= honest
    sections.append(
        reviewer_prose.section(w, db_path, data, aggregate, list(replays), runs, scores)
    )
    cost = prose.cost(w, data, done_intervals(db_path), done_loads(db_path))
    if cost is not None:
        sections.append(cost)
    sections.insert(0, verdict_prose.at_a_glance(w, data, readings))
    report = w.out / "report.md"
    write_file(report, prose.heading(db_path, data) + "\n" + "\n\n".join(sections))
    return report
