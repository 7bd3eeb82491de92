"""The report's figures, drawn from its numbers (:mod:`~baselines.study.report.numbers`):
each framework in its colour (:data:`~baselines.frameworks.FRAMEWORKS`), each a
``matplotlib.figure.Figure`` that :class:`~baselines.study.report.tables.Folder` saves.
Matplotlib is imported when a figure is drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from baselines.frameworks import FRAMEWORKS
from baselines.study import stats
from baselines.study.data import ReplayedRun, StudyData
from baselines.study.report import numbers
from baselines.study.report.numbers import Z95, se
from baselines.study.report.tables import fmt_p, label

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "aggregate",
    "best_so_far",
    "best_so_far_per_robot",
    "boxplots",
    "params_vs_fitness",
    "replays",
]


def _figure(**kwargs: Any) -> Figure:
    from matplotlib.figure import Figure

    return Figure(layout="constrained", **kwargs)


def _colour(name: str) -> str:
    return FRAMEWORKS[name].colour


def best_so_far(data: StudyData, curves: dict[str, tuple[np.ndarray, np.ndarray]]) -> Figure:
    """Mean best-so-far speed over robots ± 1 SD across robots (``curves``:
    :func:`~baselines.study.report.numbers.aggregate_curves`); dotted, the evaluations the
    best framework needs to reach each other's final level."""
    x = np.arange(1, data.budget + 1)
    fig = _figure(figsize=(7, 4.5))
    ax = fig.subplots()
    for f in data.frameworks:
        mean, sd = curves[f]
        ax.plot(x, mean, color=_colour(f), label=label(f))
        ax.fill_between(x, mean - sd, mean + sd, color=_colour(f), alpha=0.2, linewidth=0)
    best = max(data.frameworks, key=lambda f: curves[f][0][-1])
    marked = f"evaluations {label(best)} needs to reach\nanother framework's final level"
    for other in data.frameworks:
        level = curves[other][0][-1]
        reach = stats.evaluations_to_reach(curves[best][0], level)
        if other != best and reach is not None:
            ax.plot([1, reach, reach], [level, level, 0], ":", color="black", linewidth=1,
                    label=marked)  # fmt: skip
            ax.annotate(str(reach), (reach, 0), textcoords="offset points", xytext=(2, 4))
            marked = None  # one legend entry for all the marks
    ax.set(xlabel="evaluations", ylabel="best speed so far (cm/s)", xlim=(1, data.budget))
    ax.set_ylim(bottom=0)
    ax.set_title(f"mean over {len(data.robots)} robots, ± 1 SD across robots")
    ax.legend()
    return fig


def best_so_far_per_robot(data: StudyData) -> Figure:
    """One panel per robot (those with some frameworks only last): the mean best-so-far
    speed over repetitions ± 1.96 SE."""
    x = np.arange(1, data.budget + 1)
    grid = len(data.robots) + len(data.left_out)
    cols = min(5, grid)
    rows = math.ceil(grid / cols)
    fig = _figure(figsize=(3.2 * cols, 2.4 * rows))
    axes = np.atleast_1d(fig.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    for ax, robot in zip(axes, data.robots + data.left_out):
        for f in data.frameworks:
            if (f, robot) not in data.curves:
                continue
            curves = data.curves[f, robot]
            mean, half = curves.mean(axis=0), Z95 * se(curves)
            ax.plot(x, mean, color=_colour(f), label=label(f))
            ax.fill_between(x, mean - half, mean + half, color=_colour(f), alpha=0.2, lw=0)
        ax.set_title(robot, fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in axes[grid:]:
        ax.set_visible(False)
    axes[0].legend(fontsize=7)
    fig.supxlabel("evaluations")
    fig.supylabel("best speed so far (cm/s)")
    fig.suptitle("mean over repetitions ± 1.96 SE")
    return fig


def boxplots(found: dict[int, dict[str, np.ndarray]]) -> Figure:
    """A boxplot per framework at each evaluation of ``found``
    (:func:`~baselines.study.report.numbers.at_checkpoints`); red dots: the means."""
    fig = _figure(figsize=(3.5 * len(found), 4))
    axes = fig.subplots(1, len(found), sharey=True)
    for ax, (mark, by_framework) in zip(axes, found.items()):
        names, values = list(by_framework), list(by_framework.values())
        boxes = ax.boxplot(values, patch_artist=True, medianprops={"color": "black"})
        for box, f in zip(boxes["boxes"], names):
            box.set(facecolor=_colour(f), alpha=0.6)
        for flier, f in zip(boxes["fliers"], names):
            flier.set(markeredgecolor=_colour(f))
        ax.set_xticks(range(1, len(values) + 1), [label(f) for f in names])
        ax.plot(range(1, len(values) + 1), [v.mean() for v in values], "o", color="red")
        ax.set_title(f"{mark} evaluations")
        ax.tick_params(axis="x", labelsize=10)
    axes[0].set_ylabel("best speed so far (cm/s)")
    return fig


def aggregate(iqm: Sequence[numbers.Interval], poi: Sequence[numbers.Interval]) -> Figure:
    """The IQM of normalised scores and P(X > Y), each with its 95% interval."""
    fig = _figure(figsize=(10, 0.6 * len(poi) + 1.5))
    ax_iqm, ax_poi = fig.subplots(1, 2, gridspec_kw={"width_ratios": (1, 1.4)})
    for i, r in enumerate(iqm):
        ax_iqm.errorbar(r.point, i, xerr=[[r.point - r.low], [r.high - r.point]], fmt="o",
                        color=_colour(r.x), capsize=4)  # fmt: skip
    ax_iqm.set(yticks=range(len(iqm)), yticklabels=[label(r.x) for r in iqm])
    whole = (-0.04, 1.04)  # a point at 0 or 1 drawn whole, not cut by the axis
    ax_iqm.set(xlabel="IQM of normalised score", xlim=whole)
    for i, r in enumerate(poi):
        ax_poi.errorbar(r.point, i, xerr=[[r.point - r.low], [r.high - r.point]], fmt="o",
                        color=_colour(r.x), capsize=4)  # fmt: skip
    ax_poi.axvline(0.5, color="grey", linestyle="--", linewidth=1)
    ax_poi.set(yticks=range(len(poi)), xlim=whole, xlabel="P(X > Y)")
    ax_poi.set_yticklabels([f"{label(r.x)} > {label(r.y)}" for r in poi])
    ax_poi.yaxis.tick_right()
    fig.suptitle("stratified bootstrap 95% intervals")
    return fig


def params_vs_fitness(data: StudyData, fits: Sequence[numbers.Fit]) -> Figure:
    """Per framework, efficacy against controller parameters, one named dot per robot,
    and the least-squares line where there is one."""
    fig = _figure(figsize=(3.6 * len(fits), 3.4))
    axes = np.atleast_1d(fig.subplots(1, len(fits)))
    for ax, fit in zip(axes, fits):
        ax.scatter(fit.x, fit.y, color=_colour(fit.framework), s=16)
        for robot, xy in zip(data.robots, zip(fit.x, fit.y)):
            ax.annotate(robot, xy, textcoords="offset points", xytext=(3, 2), fontsize=6,
                        color="0.3")  # fmt: skip
        title = label(fit.framework)
        if fit.fitted:
            line = np.array([fit.x.min(), fit.x.max()])
            ax.plot(line, fit.intercept + fit.slope * line, color="red")
            title += f"\nred line: r = {fit.r:.2f}, p = {fmt_p(fit.p)}"
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("controller parameters")
    axes[0].set_ylabel("efficacy (cm/s)")
    return fig


def replays(
    frameworks: Sequence[str], runs: Sequence[ReplayedRun], integrations: Sequence[str]
) -> Figure:
    """A panel per integration: each run's replayed speed (the mean of its perturbed
    starts) against its best in learning; dotted, where the two are equal."""
    fig = _figure(figsize=(4.2 * len(integrations), 4))
    axes = np.atleast_1d(fig.subplots(1, len(integrations), sharex=True, sharey=True))
    top = max(max(run.best_cm_s, *(run.under[i].replayed_cm_s for i in integrations))
              for run in runs) * 1.05  # fmt: skip
    for ax, integration in zip(axes, integrations):
        for f in frameworks:
            mine = [run for run in runs if run.framework == f]
            ax.scatter([run.best_cm_s for run in mine],
                       [run.under[integration].replayed_cm_s for run in mine], s=14,
                       color=_colour(f), label=label(f), alpha=0.8)  # fmt: skip
        ax.plot([0, top], [0, top], ":", color="black", linewidth=1)
        ax.set(xlim=(0, top), ylim=(0, top), title=f"replayed under {integration}")
        ax.set_xlabel("best speed in learning (cm/s)")
    axes[0].set_ylabel("replayed speed, mean of perturbed starts (cm/s)")
    axes[0].legend(fontsize=8)
    return fig
