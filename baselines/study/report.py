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
                                 runs that stored checkpoints, once replayed)
``cost``                         per framework: runs, worker hours, mean seconds per run
``report.md``                    all of the above
===============================  ===========================================================

A name without an extension is a table, written as ``.csv`` (full precision) and ``.md``.
Speeds are cm/s. "Best speed" of a run is its best fitness within the budget as speed;
efficacy is its mean over repetitions. Statistics across robots use the robots on which
every framework has a done run. Methods: :mod:`baselines.study.stats`.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from scipy import stats as scipy_stats

from baselines.frameworks import FRAMEWORKS
from baselines.study import stats, verdicts
from baselines.study.data import (
    ALPHA,
    StudyData,
    checkpoint_table,
    checkpoints,
    load,
    load_replays,
    robot_tests,
)
from baselines.study.database import Database
from baselines.study.replay import own_integration
from modbot_gym import speed_cm_s
from modbot_gym.files import make_folder, save_figure, write_file

__all__ = ["StudyData", "checkpoints", "load", "write_report"]

Z95 = 1.96
LEARNED = "learning's best"  # the reading of the verdicts on the paper's own measure
#: "1, 5, 6, 7 and 8 (its efficacy and robustness parts)": the claims a replay judges again
_SHOWN = [f"{n} ({verdicts.FINAL_PARTS[n]})" if n in verdicts.FINAL_PARTS else str(n)
          for n in verdicts.FINAL_CLAIMS]  # fmt: skip
_FINAL = ", ".join(_SHOWN[:-1]) + " and " + _SHOWN[-1]


# ---------------------------------------------------------------------------- tables
def _fmt(value: Any, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if isinstance(value, float | np.floating):
        return f"{value:.{digits}f}"
    return str(value)


def _fmt_p(p: float) -> str:
    return "—" if math.isnan(p) else (f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}")


def _markdown(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


class _Writer:
    """Writes the tables and figures into the report folder and collects report.md."""

    def __init__(self, out: Path):
        self.out = out
        self.sections: list[str] = []
        make_folder(out)

    def table(
        self,
        name: str,
        header: Sequence[str],
        rows: Sequence[Sequence[Any]],
        md_header: Sequence[str] | None = None,
        md_rows: Sequence[Sequence[Any]] | None = None,
    ) -> str:
        """``name.csv`` (raw values) and ``name.md`` (formatted); returns the Markdown."""
        table = io.StringIO(newline="")
        writer = csv.writer(table)
        writer.writerow(header)
        writer.writerows(["" if cell is None else cell for cell in row] for row in rows)
        write_file(self.out / f"{name}.csv", table.getvalue())
        if md_rows is None:
            md_rows = [[_fmt(cell) for cell in row] for row in rows]
        text = _markdown(md_header or header, md_rows)
        write_file(self.out / f"{name}.md", text)
        return text + f"\n([{name}.csv]({name}.csv))\n"

    def figure(self, name: str, figure: Figure) -> str:
        save_figure(figure, self.out / f"{name}.png", dpi=120, bbox_inches="tight")
        return f"![{name}]({name}.png)\n"

    def section(self, title: str, *parts: str) -> None:
        self.sections.append(f"## {title}\n\n" + "\n".join(parts))


def _label(name: str) -> str:
    return FRAMEWORKS[name].label


def _colour(name: str) -> str:
    return FRAMEWORKS[name].colour


def _sd(values: np.ndarray, axis: int = 0) -> np.ndarray:
    values = np.asarray(values, float)
    if values.shape[axis] < 2:
        return np.zeros(np.delete(values.shape, axis)) if values.ndim > 1 else np.float64(0.0)
    return values.std(axis=axis, ddof=1)


def _se(values: np.ndarray, axis: int = 0) -> np.ndarray:
    return _sd(values, axis) / np.sqrt(np.asarray(values).shape[axis])


def _aggregate_curves(data: StudyData) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Framework -> (mean over robots of per-robot mean curves, SD across robots)."""
    out = {}
    for f in data.frameworks:
        per_robot = np.stack([data.curves[f, r].mean(axis=0) for r in data.robots])
        out[f] = per_robot.mean(axis=0), _sd(per_robot)
    return out


# ----------------------------------------------------------------------- sections
def _curves_section(w: _Writer, data: StudyData, aggregate: dict) -> None:
    x = np.arange(1, data.budget + 1)
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for f in data.frameworks:
        mean, sd = aggregate[f]
        ax.plot(x, mean, color=_colour(f), label=_label(f))
        ax.fill_between(x, mean - sd, mean + sd, color=_colour(f), alpha=0.2, linewidth=0)
    best = max(data.frameworks, key=lambda f: aggregate[f][0][-1])
    marked = f"evaluations {_label(best)} needs to reach\nanother framework's final level"
    for other in data.frameworks:
        level = aggregate[other][0][-1]
        reach = stats.evaluations_to_reach(aggregate[best][0], level)
        if other != best and reach is not None:
            ax.plot([1, reach, reach], [level, level, 0], ":", color="black", linewidth=1,
                    label=marked)  # fmt: skip
            ax.annotate(str(reach), (reach, 0), textcoords="offset points", xytext=(2, 4))
            marked = None  # one legend entry for all the marks
    ax.set(xlabel="evaluations", ylabel="best speed so far (cm/s)", xlim=(1, data.budget))
    ax.set_ylim(bottom=0)
    ax.set_title(f"mean over {len(data.robots)} robots, ± 1 SD across robots")
    ax.legend()
    grid = len(data.robots) + len(data.left_out)
    cols = min(5, grid)
    rows = math.ceil(grid / cols)
    per_robot = Figure(figsize=(3.2 * cols, 2.4 * rows), layout="constrained")
    axes = np.atleast_1d(per_robot.subplots(rows, cols, sharex=True, squeeze=False)).ravel()
    for ax_r, robot in zip(axes, data.robots + data.left_out):
        for f in data.frameworks:
            if (f, robot) not in data.curves:
                continue
            curves = data.curves[f, robot]
            mean, half = curves.mean(axis=0), Z95 * _se(curves)
            ax_r.plot(x, mean, color=_colour(f), label=_label(f))
            ax_r.fill_between(x, mean - half, mean + half, color=_colour(f), alpha=0.2, lw=0)
        ax_r.set_title(robot, fontsize=9)
        ax_r.tick_params(labelsize=7)
    for ax_r in axes[grid:]:
        ax_r.set_visible(False)
    axes[0].legend(fontsize=7)
    per_robot.supxlabel("evaluations")
    per_robot.supylabel("best speed so far (cm/s)")
    per_robot.suptitle("mean over repetitions ± 1.96 SE")
    w.section(
        "Learning curves",
        w.figure("best_so_far", fig),
        "Mean best-so-far speed over robots (each robot the mean of its repetitions); "
        "bands ± 1 SD across robots. Dotted: evaluations the best framework needs to reach "
        "each other framework's final level.\n",
        w.figure("best_so_far_per_robot", per_robot),
    )


def _checkpoint_section(w: _Writer, data: StudyData) -> None:
    marks = checkpoints(data.budget)
    fig = Figure(figsize=(3.5 * len(marks), 4), layout="constrained")
    axes = fig.subplots(1, len(marks), sharey=True)
    rows = []
    for ax, mark in zip(axes, marks):
        values = [
            np.concatenate([data.curves[f, r][:, mark - 1] for r in data.robots])
            for f in data.frameworks
        ]
        boxes = ax.boxplot(values, patch_artist=True, medianprops={"color": "black"})
        for box, f in zip(boxes["boxes"], data.frameworks):
            box.set(facecolor=_colour(f), alpha=0.6)
        for flier, f in zip(boxes["fliers"], data.frameworks):
            flier.set(markeredgecolor=_colour(f))
        ax.set_xticks(range(1, len(values) + 1), [_label(f) for f in data.frameworks])
        ax.plot(range(1, len(values) + 1), [v.mean() for v in values], "o", color="red")
        ax.set_title(f"{mark} evaluations")
        ax.tick_params(axis="x", labelsize=10)
        for f, v in zip(data.frameworks, values):
            q1, median, q3 = np.percentile(v, [25, 50, 75])
            rows.append([mark, f, len(v), float(v.mean()), float(_sd(v)), median, q1, q3])
    axes[0].set_ylabel("best speed so far (cm/s)")
    header = ["evaluation", "framework", "runs", "mean", "sd", "median", "q1", "q3"]
    w.section(
        "Best speed at three budgets",
        w.figure("boxplots", fig),
        "Every run of every robot; red dots: means.\n",
        w.table(
            "checkpoints",
            header,
            rows,
            md_rows=[[m, _label(f), n, *(_fmt(v) for v in rest)] for m, f, n, *rest in rows],
        ),
    )


def _efficacy_section(w: _Writer, data: StudyData) -> None:
    tests, significantly_best = robot_tests(data)
    all_robots = data.robots + data.left_out
    csv_rows, md_rows = [], []
    wins = dict.fromkeys(data.frameworks, 0)
    for robot in all_robots:
        present = [f for f in data.frameworks if (f, robot) in data.curves]
        means = {f: data.efficacy(f, robot) for f in present}
        best = max(present, key=means.get)
        sig_best = significantly_best[robot] == best
        wins[best] += sig_best
        md_row = [robot]
        for f in data.frameworks:
            if f not in means:
                md_row += ["—", "—"]
                continue
            final = data.final(f, robot)
            half = Z95 * float(_se(final))
            is_best = f == best
            cell = _fmt(means[f])
            cell = f"**{cell}**" if is_best else cell
            md_row += [cell + (" †" if is_best and sig_best else ""), data.num_params[f, robot]]
            csv_rows.append(
                [robot, f, len(final), means[f], float(_sd(final)), means[f] - half,
                 means[f] + half, data.num_params[f, robot], is_best, is_best and sig_best]
            )  # fmt: skip
        md_rows.append(md_row)
    overall = {f: np.mean([data.efficacy(f, r) for r in data.robots]) for f in data.frameworks}
    best_overall = max(data.frameworks, key=overall.get)
    last = ["**mean over robots**"]
    for f in data.frameworks:
        cell = _fmt(overall[f])
        last += [f"**{cell}**" if f == best_overall else cell, f"wins {wins[f]}"]
    md_rows.append(last)
    header = ["robot", "framework", "repetitions", "mean_cm_s", "sd_cm_s", "ci95_low",
              "ci95_high", "num_params", "best", "significantly_best"]  # fmt: skip
    md_header = ["robot"] + [h for f in data.frameworks for h in (f"{_label(f)} (cm/s)", "Np")]
    test_rows = [
        [t.robot, t.a, t.b, data.efficacy(t.a, t.robot), data.efficacy(t.b, t.robot), t.u, t.p,
         t.p_holm, t.significant]
        for t in tests
    ]  # fmt: skip
    test_md = [
        [r[0], _label(r[1]), _label(r[2]), _fmt(r[3]), _fmt(r[4]), _fmt(r[5], 1), _fmt_p(r[6]),
         _fmt_p(r[7]), "yes" if r[8] else ""]
        for r in test_rows
    ]  # fmt: skip
    test_header = ["robot", "a", "b", "mean_a", "mean_b", "U", "p", "p_holm", "significant"]
    w.section(
        "Efficacy per robot",
        "Mean best speed over repetitions (cm/s) and controller parameters Np (PPO: actor, "
        "critic and log-std). Bold: the best on the robot; †: significantly better than "
        "every other framework on it (two-sided Mann–Whitney U over repetitions, "
        f"Holm-corrected among the robot's {len(tests) // max(1, len(all_robots))} tests, "
        f"α = {ALPHA}). 'wins': robots where the framework is significantly best.\n",
        w.table("efficacy", header, csv_rows, md_header, md_rows),
        "### The tests\n",
        w.table("pairwise_tests", test_header, test_rows, test_header, test_md),
    )


def _friedman_section(w: _Writer, data: StudyData) -> None:
    k, n = len(data.frameworks), len(data.robots)
    scores = np.array([[data.efficacy(f, r) for f in data.frameworks] for r in data.robots])
    ranks = stats.mean_ranks(scores)
    if k >= 3 and n >= 2:
        chi2, p = stats.friedman(scores)
        note = f"Friedman χ² = {chi2:.3f}, p = {_fmt_p(p)} ({k} frameworks, {n} robots)."
    else:
        chi2 = p = float("nan")
        note = f"The Friedman test needs 3 or more frameworks and 2 or more robots ({k}, {n})."
    cd = stats.nemenyi_critical_difference(k, n) if k >= 2 else float("nan")
    separated = [
        f"{_label(a)} vs {_label(b)}"
        for (i, a), (j, b) in itertools.combinations(enumerate(data.frameworks), 2)
        if abs(ranks[i] - ranks[j]) > cd and p < ALPHA
    ]
    rows = [[f, ranks[i], chi2, p, cd] for i, f in enumerate(data.frameworks)]
    md_rows = [[_label(f), _fmt(ranks[i])] for i, f in enumerate(data.frameworks)]
    w.section(
        "Ranking over robots",
        f"{note} Post hoc: mean ranks over robots (1 = best efficacy) and the Nemenyi "
        f"critical difference CD = {_fmt(cd, 3)} (α = {ALPHA}); two frameworks differ where "
        "their mean ranks differ by more than CD and the Friedman test rejects. "
        f"Separated: {', '.join(separated) or 'none'}.\n",
        w.table(
            "friedman",
            ["framework", "mean_rank", "chi2", "p", "nemenyi_cd"],
            rows,
            ["framework", "mean rank"],
            md_rows,
        ),
    )


def _aggregate_section(w: _Writer, data: StudyData, n_boot: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    final = {f: [data.final(f, r) for r in data.robots] for f in data.frameworks}
    scores = stats.normalise(final)
    iqm_rows = [[f, *stats.iqm_interval(scores[f], n_boot, rng)] for f in data.frameworks]
    poi_rows = [
        [a, b, *stats.probability_of_improvement(final[a], final[b], n_boot, rng)]
        for a, b in itertools.permutations(data.frameworks, 2)
    ]
    fig = Figure(figsize=(10, 0.6 * len(poi_rows) + 1.5), layout="constrained")
    ax_iqm, ax_poi = fig.subplots(1, 2, gridspec_kw={"width_ratios": (1, 1.4)})
    for i, (f, point, low, high) in enumerate(iqm_rows):
        ax_iqm.errorbar(point, i, xerr=[[point - low], [high - point]], fmt="o",
                        color=_colour(f), capsize=4)  # fmt: skip
    ax_iqm.set(yticks=range(len(iqm_rows)), yticklabels=[_label(r[0]) for r in iqm_rows])
    whole = (-0.04, 1.04)  # a point at 0 or 1 drawn whole, not cut by the axis
    ax_iqm.set(xlabel="IQM of normalised score", xlim=whole)
    for i, (a, _, point, low, high) in enumerate(poi_rows):
        ax_poi.errorbar(point, i, xerr=[[point - low], [high - point]], fmt="o",
                        color=_colour(a), capsize=4)  # fmt: skip
    ax_poi.axvline(0.5, color="grey", linestyle="--", linewidth=1)
    ax_poi.set(yticks=range(len(poi_rows)), xlim=whole, xlabel="P(X > Y)")
    ax_poi.set_yticklabels([f"{_label(a)} > {_label(b)}" for a, b, *_ in poi_rows])
    ax_poi.yaxis.tick_right()
    fig.suptitle("stratified bootstrap 95% intervals")
    w.section(
        "Aggregate performance",
        w.figure("aggregate", fig),
        f"Scores: each run's best speed, min-max normalised per robot over the runs of all "
        f"frameworks. IQM: mean of the middle 50% of the {len(data.robots)} robots' scores "
        f"pooled; probability of improvement: P(X > Y) per robot (Mann–Whitney, U / nm), "
        f"averaged over robots. Intervals: {n_boot} stratified bootstrap resamples "
        "(repetitions within each robot), 2.5 and 97.5 percentiles.\n",
        w.table(
            "iqm",
            ["framework", "iqm", "ci95_low", "ci95_high"],
            iqm_rows,
            md_rows=[
                [_label(f), _fmt(p, 3), _fmt(lo, 3), _fmt(hi, 3)] for f, p, lo, hi in iqm_rows
            ],
        ),
        "### Probability of improvement\n",
        w.table(
            "probability_of_improvement",
            ["x", "y", "p_x_better", "ci95_low", "ci95_high"],
            poi_rows,
            md_rows=[
                [_label(a), _label(b), _fmt(p, 3), _fmt(lo, 3), _fmt(hi, 3)]
                for a, b, p, lo, hi in poi_rows
            ],
        ),
    )


def _efficiency_section(w: _Writer, data: StudyData, aggregate: dict) -> None:
    finals = {f: float(aggregate[f][0][-1]) for f in data.frameworks}
    best_final = max(finals.values())
    # (csv target, Markdown target, level): the others' final levels, then fractions
    targets = [(f"final:{g}", f"final level of {_label(g)}", finals[g]) for g in data.frameworks]
    targets += [
        (f"fraction:{q}", f"{round(100 * q)}% of the best final level", q * best_final)
        for q in (0.5, 0.8, 0.9)
    ]
    rows, md_rows = [], []
    for f in data.frameworks:
        for target, md_target, level in targets:
            if target == f"final:{f}":
                continue
            reach = stats.evaluations_to_reach(aggregate[f][0], level)
            rows.append([f, target, level, reach])
            md_rows.append([_label(f), md_target, _fmt(level), _fmt(reach)])
    w.section(
        "Efficiency",
        "Evaluations each framework's mean best-so-far curve (over robots) needs to reach a "
        f"level; — : not within the {data.budget} evaluations.\n",
        w.table(
            "efficiency",
            ["framework", "target", "level_cm_s", "evaluations"],
            rows,
            ["framework", "target", "level (cm/s)", "evaluations"],
            md_rows,
        ),
    )


def _robustness_section(w: _Writer, data: StudyData) -> None:
    widths = {
        (f, r): 2 * Z95 * float(_se(data.final(f, r))) for f in data.frameworks for r in data.robots
    }
    rows = []
    for f in data.frameworks:
        efficacy = np.array([data.efficacy(f, r) for r in data.robots])
        w_f = np.array([widths[f, r] for r in data.robots])
        sd = float(_sd(efficacy))
        cv = sd / efficacy.mean() if efficacy.mean() else float("nan")
        rows.append([f, efficacy.mean(), sd, cv, w_f.mean(), w_f.max()])
    width_rows = [[r, *(widths[f, r] for f in data.frameworks)] for r in data.robots]
    w.section(
        "Robustness",
        "Spread of the per-robot efficacy across robots (SD, and CV = SD / mean) and the "
        "width of each robot's 95% interval of the mean best speed (2 × 1.96 SE).\n",
        w.table(
            "robustness",
            [
                "framework",
                "mean_efficacy_cm_s",
                "sd_across_robots",
                "cv",
                "mean_ci95_width",
                "max_ci95_width",
            ],
            rows,
            [
                "framework",
                "mean efficacy (cm/s)",
                "SD across robots",
                "CV",
                "mean 95% width",
                "largest 95% width",
            ],
            [[_label(r[0]), *(_fmt(v) for v in r[1:])] for r in rows],
        ),
        "### 95% interval widths per robot (cm/s)\n",
        w.table(
            "interval_widths",
            ["robot", *data.frameworks],
            width_rows,
            ["robot", *map(_label, data.frameworks)],
        ),
    )


def _parameters_section(w: _Writer, data: StudyData) -> None:
    fig = Figure(figsize=(3.6 * len(data.frameworks), 3.4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(data.frameworks)))
    rows = []
    for ax, f in zip(axes, data.frameworks):
        x = np.array([data.num_params[f, r] for r in data.robots], float)
        y = np.array([data.efficacy(f, r) for r in data.robots])
        ax.scatter(x, y, color=_colour(f), s=16)
        for robot, xy in zip(data.robots, zip(x, y)):
            ax.annotate(robot, xy, textcoords="offset points", xytext=(3, 2), fontsize=6,
                        color="0.3")  # fmt: skip
        title = _label(f)
        if len(np.unique(x)) >= 2:
            fit = scipy_stats.linregress(x, y)
            line = np.array([x.min(), x.max()])
            ax.plot(line, fit.intercept + fit.slope * line, color="red")
            p = fit.pvalue if len(x) >= 3 else float("nan")  # a line through two points
            rows.append([f, len(x), fit.slope, fit.intercept, fit.rvalue, p])
            title += f"\nred line: r = {fit.rvalue:.2f}, p = {_fmt_p(p)}"
        else:
            rows.append([f, len(x), *([float("nan")] * 4)])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("controller parameters")
    axes[0].set_ylabel("efficacy (cm/s)")
    md_rows = [
        [_label(f), n, _fmt(slope, 5), _fmt(intercept), _fmt(r), _fmt_p(p)]
        for f, n, slope, intercept, r, p in rows
    ]
    header = ["framework", "robots", "slope_cm_s_per_param", "intercept_cm_s", "r", "p"]
    w.section(
        "Parameters against fitness",
        w.figure("params_vs_fitness", fig),
        "One dot per robot; red: least-squares line (scipy.stats.linregress).\n",
        w.table(
            "regression",
            header,
            rows,
            ["framework", "robots", "slope (cm/s per parameter)", "intercept (cm/s)", "r", "p"],
            md_rows,
        ),
    )


def _verdicts_section(
    w: _Writer, data: StudyData, n_boot: int, seed: int, replayed: bool = False
) -> dict[str, list[verdicts.Verdict]]:
    """Writes the verdicts section; returns its readings: the verdicts on the learning's
    best speeds under ``"learning's best"``, and without the robots whose evaluations
    diverged often (if any) under ``"without <robots>"``."""
    found = verdicts.judge(data, n_boot=n_boot, seed=seed)
    partial = verdicts.preliminary(data)
    kept, flagged = verdicts.without_diverging(data)
    second = verdicts.judge(kept, n_boot=n_boot, seed=seed) if flagged and kept.robots else []
    rows = [[v.number, v.claim, v.where, v.measured, v.verdict, v.why] for v in found]
    readings = {LEARNED: found}
    if second:
        readings[f"without {', '.join(flagged)}"] = second
    details = "\n".join(
        f"**{v.number}. {v.claim}** *{v.where}.* Verdict: **{v.verdict}**. {v.measured} {v.why}\n"
        for v in found
    )
    if second:
        names = ", ".join(flagged)
        w.table("verdicts_without", ["number", "without", "measured", "verdict", "why"],
                [[v.number, names, v.measured, v.verdict, v.why] for v in second])  # fmt: skip
        changed = [(v, u) for v, u in zip(found, second) if u.verdict != v.verdict]
        details += (
            f"\n*Without {names}* ({len(kept.robots)} robots): "
            + ("every verdict is the same.\n" if not changed else "the verdicts that differ.\n\n")
            + "\n".join(
                f"**{u.number}, without {names}.** Verdict: **{u.verdict}** (with them: "
                f"{v.verdict}). {u.measured} {u.why}\n"
                for v, u in changed
            )
            + "\n([verdicts_without.csv](verdicts_without.csv))\n"
        )
    note = ""
    if flagged:
        shares = ", ".join(f"{r} {100 * s:.1f}%" for r, s in flagged.items())
        note = (
            f"On {len(flagged)} robot(s) more than {100 * verdicts.DIVERGED_LIMIT:g}% of some "
            f"framework's evaluations diverged and scored 0 ({shares}: the largest share of "
            "any framework); there the integration, not only the framework, shapes the "
            "result, so [the table above](#verdicts-at-a-glance) also gives the verdicts "
            "without them, and the end of this section what they measured where they "
            "differ.\n"
        )
    w.table("verdicts", ["number", "claim", "where", "measured", "verdict", "why"], rows)
    w.section(
        "Verdicts on the paper's claims",
        (f"*Preliminary: {partial}.*\n" if partial else "")
        + "Holds / does not hold: the measurement says so beyond its 95% interval or test; "
        "cannot tell: its uncertainty covers both. 'About x' is x ± 25%. Intervals: "
        f"{n_boot} stratified bootstrap resamples of the runs within each robot and "
        "framework (`baselines.study.verdicts` gives every rule).\n"
        + note
        + (
            f"Claims {_FINAL} are judged again on the learned controllers' replayed "
            "speeds in [Learned controllers replayed](#learned-controllers-replayed).\n"
            if replayed
            else ""
        ),
        details,
        "([verdicts.csv](verdicts.csv))\n",
    )
    return readings


def _glance_section(
    w: _Writer, data: StudyData, readings: dict[str, list[verdicts.Verdict]]
) -> str:
    """Every verdict of every reading in one table (``verdicts_summary.md``, which
    ``docs/paper-study.md`` shows too); returns its Markdown."""
    first = readings[LEARNED]
    header = ["number", "claim", *readings]
    rows = []
    for v in first:
        cells = [v.number, v.claim]
        for found in readings.values():
            mine = next((u for u in found if u.number == v.number), None)
            cells.append("—" if mine is None else mine.verdict)
        rows.append(cells)
    md_rows = [[*row[:2], f"**{row[2]}**", *row[3:]] for row in rows]
    text = w.table("verdicts_summary", header, rows, ["#", "the paper's claim", *readings], md_rows)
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
    w.sections.insert(
        0,
        "## Verdicts at a glance\n\n"
        + (f"*Preliminary: {partial}.*\n" if partial else "")
        + f"Each claim of the paper judged on the {data.measure}, the paper's measure "
        "([Verdicts on the paper's claims](#verdicts-on-the-papers-claims) gives what was "
        "measured and the rule)"
        + (", and on other readings of the same runs: " + "; ".join(others) if others else "")
        + ".\n\n"
        + text,
    )
    return text


def _replay_section(
    w: _Writer,
    db_path: str | Path,
    data: StudyData,
    integrations: list[str],
    n_boot: int,
    seed: int,
) -> dict[str, list[verdicts.Verdict]]:
    """The replays under ``integrations``; returns the claims on final speeds judged on
    them, per reading (``"replayed, <integration>"``)."""
    own = own_integration(data.settings)
    integrations = sorted(integrations, key=lambda i: (i != own, i))
    with Database(db_path, readonly=True) as db:
        found = {i: db.replays(i) for i in integrations}
        best = {(r.framework, r.robot, r.repetition): r.fitness[: data.budget].max()
                for r in db.done_runs()}  # fmt: skip
    to_speed = speed_cm_s(1.0, float(data.settings["episode_seconds"]))
    keys = sorted(set.intersection(*(set(found[i]) for i in integrations)))
    rows = []
    for key in keys:
        row = [*key, best[key] * to_speed]
        for i in integrations:
            fitness, diverged = found[i][key]
            row += [fitness[0] * to_speed, float(np.mean(fitness[1:])) * to_speed,
                    int(np.count_nonzero(diverged[1:])), len(fitness) - 1]  # fmt: skip
        rows.append(row)
    header = ["framework", "robot", "repetition", "best_cm_s"]
    for i in integrations:
        header += [f"{i} draw0_cm_s", f"{i} replayed_cm_s", f"{i} diverged", f"{i} draws"]
    w.table("replays", header, rows)
    fig = Figure(figsize=(4.2 * len(integrations), 4), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(integrations), sharex=True, sharey=True))
    top = max(max(row[3], *row[5::4]) for row in rows) * 1.05
    for k, (ax, integration) in enumerate(zip(axes, integrations)):
        for f in data.frameworks:
            mine = [row for row in rows if row[0] == f]
            ax.scatter([row[3] for row in mine], [row[5 + 4 * k] for row in mine], s=14,
                       color=_colour(f), label=_label(f), alpha=0.8)  # fmt: skip
        ax.plot([0, top], [0, top], ":", color="black", linewidth=1)
        ax.set(xlim=(0, top), ylim=(0, top), title=f"replayed under {integration}")
        ax.set_xlabel("best speed in learning (cm/s)")
    axes[0].set_ylabel("replayed speed, mean of perturbed starts (cm/s)")
    axes[0].legend(fontsize=8)
    summary, md_summary = [], []
    for f in data.frameworks:
        mine = np.array([row[3:] for row in rows if row[0] == f], dtype=float)
        if not mine.size:
            continue
        raw = [f, len(mine), mine[:, 0].mean()]
        cells = [_label(f), len(mine), _fmt(raw[-1])]
        for k, _ in enumerate(integrations):
            draw0, replayed, blew, draws = mine[:, 1 + 4 * k : 5 + 4 * k].T
            kept = replayed.mean() / raw[2] if raw[2] > 0 else math.nan
            raw += [draw0.mean(), replayed.mean(), kept, int(blew.sum()), int(draws.sum())]
            cells += [_fmt(draw0.mean()), _fmt(replayed.mean()), f"{100 * kept:.0f}%",
                      f"{int(blew.sum())} of {int(draws.sum())}"]  # fmt: skip
        summary.append(raw)
        md_summary.append(cells)
    header = ["framework", "runs", "best_cm_s"]
    md_header = ["framework", "runs", "best in learning"]
    for i in integrations:
        header += [f"{i} draw0_cm_s", f"{i} replayed_cm_s", f"{i} kept", f"{i} diverged",
                   f"{i} draws"]  # fmt: skip
        md_header += [f"{i} draw 0", f"{i} replayed", f"{i} kept", f"{i} diverged draws"]
    summary_table = w.table("replay_summary", header, summary, md_header, md_summary)
    readings = {i: load_replays(db_path, i) for i in integrations}
    judged = {
        i: verdicts.judge(r, n_boot=n_boot, seed=seed, claims=verdicts.FINAL_CLAIMS)
        for i, r in readings.items()
        if r is not None and r.robots
    }
    csv_rows = [
        [v.number, i, v.measured, v.verdict, v.why]
        for number in verdicts.FINAL_CLAIMS
        for i in integrations
        for v in judged.get(i, [])
        if v.number == number
    ]
    w.table("replay_verdicts", ["number", "replayed under", "measured", "verdict", "why"],
            csv_rows)  # fmt: skip
    details = "\n".join(
        f"**{v.number}, replayed under {i}.** Verdict: **{v.verdict}**. {v.measured} {v.why}\n"
        for i, found_verdicts in judged.items()
        for v in found_verdicts
    )
    starts = "; ".join(f"{r.measure}" for r in readings.values() if r is not None)
    w.section(
        "Learned controllers replayed",
        "Every run's learned controller (a RevDE run's best, a PPO run's final policy) "
        "replayed, deterministic 30 s episodes batched (`python -m baselines.study replay`): "
        "draw 0 from the start state, the other draws from perturbed starts, under the "
        f"study's own integration ({own}) and others of the same model ({starts}). A CPG's "
        "or ANN's draw 0 under its own integration is its best episode of learning again; "
        "the optimiser picked that episode as its best of all, so a run's replayed speed is "
        "the mean of its perturbed draws, and *kept* is that mean over the best in "
        f"learning's. Means over the {len(keys)} runs replayed under every integration "
        "(cm/s):\n",
        summary_table,
        "\n" + w.figure("replays", fig),
        "Each point a run; on the dotted line a run's replays walk as fast as its best "
        "episode of learning. Every run: [replays.md](replays.md). One robot's replays, "
        "drawn path by path (and rendered, with `--video`): `python -m baselines.study "
        "gaits --db <database> --robot <robot>`.\n",
        f"\nClaims {_FINAL} rest on final speeds, so they are judged again on the "
        "replayed speeds ([Verdicts at a glance](#verdicts-at-a-glance) sets them beside "
        "the learning's best; the learning curves cannot be replayed):\n",
        details,
        "([replays.csv](replays.csv), [replay_verdicts.csv](replay_verdicts.csv))\n",
    )
    return {f"replayed, {i}": found for i, found in judged.items()}


def _honest_checkpoint_section(w: _Writer, db_path: str | Path) -> None:
    """The checkpoints' honest scores beside the best so far, where they were replayed."""
    table = checkpoint_table(db_path)
    if table is None:
        return
    w.section(
        "Honest scores at the checkpoints",
        "Each run's best-so-far controller (PPO: its policy) at the checkpoints, scored by "
        "its mean speed over perturbed starts (`python -m baselines.study replay`), beside "
        "the best speed so far in learning that the paper's curves plot (cm/s):\n",
        w.table("checkpoint_scores", *table),
    )


def _busy_seconds(intervals: Sequence[tuple[float, float]]) -> float:
    """The length of the union of ``intervals``: the wall time some run was in progress."""
    total, end = 0.0, -math.inf
    for start, finish in sorted(intervals):
        if finish > end:
            total += finish - max(start, end)
            end = finish
    return total


def _cost_section(w: _Writer, data: StudyData, db_path: str | Path) -> None:
    with Database(db_path, readonly=True) as db:
        intervals = db.done_intervals()
    rows = []
    for f in data.frameworks:
        seconds = [s for (g, _), values in data.seconds.items() if g == f for s in values]
        if seconds:
            rows.append([f, len(seconds), sum(seconds) / 3600, float(np.mean(seconds)),
                         float(np.min(seconds)), float(np.max(seconds))])  # fmt: skip
    if not rows:
        return
    total = sum(r[2] for r in rows)
    busy = _busy_seconds(intervals) / 3600
    wall = ""
    if busy > 0:
        first, last = min(s for s, _ in intervals), max(f for _, f in intervals)
        wall = (
            f" Wall time with some run in progress (the union of the done runs' spans): "
            f"{busy:.1f} h, {total / busy:.2f} runs at a time on average; from the first "
            f"start to the last finish {(last - first) / 3600:.1f} h."
        )
    w.section(
        "Cost",
        "Worker time of every done run (its worker's clock, start to finish; one core "
        f"each): {total:.1f} core-hours in all.{wall}\n",
        w.table(
            "cost",
            ["framework", "runs", "core_hours", "mean_s", "min_s", "max_s"],
            rows,
            ["framework", "runs", "core-hours", "mean s per run", "fastest s", "slowest s"],
            [[_label(r[0]), r[1], _fmt(r[2]), *(f"{v:.0f}" for v in r[3:])] for r in rows],
        ),
    )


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
    w = _Writer(Path(out))
    aggregate = _aggregate_curves(data)
    with Database(db_path, readonly=True) as db:
        integrations = list(db.replay_counts()[0])
    readings = _verdicts_section(w, data, n_boot, seed, replayed=bool(integrations))
    _curves_section(w, data, aggregate)
    _checkpoint_section(w, data)
    _efficacy_section(w, data)
    _friedman_section(w, data)
    _aggregate_section(w, data, n_boot, seed)
    _efficiency_section(w, data, aggregate)
    _robustness_section(w, data)
    _parameters_section(w, data)
    if integrations:
        readings |= _replay_section(w, db_path, data, integrations, n_boot, seed)
    _honest_checkpoint_section(w, db_path)
    _cost_section(w, data, db_path)
    _glance_section(w, data, readings)
    s = data.settings
    counts = {f: sum(len(c) for k, c in data.curves.items() if k[0] == f) for f in data.frameworks}
    evaluations = {f: data.budget * counts[f] for f in data.frameworks}
    diverged = {f: sum(n for k, n in data.diverged.items() if k[0] == f) for f in data.frameworks}
    where = sorted({k[1] for k, n in data.diverged.items() if n}) if data.diverged else []
    header = [
        "# Controller comparison study\n",
        f"Database `{Path(db_path).name}`: {s['evaluations']} evaluations per run "
        f"({data.budget} in the curves), physics `{s['physics']}`"
        + "".join(f", {key} {s[key]}" for key in ("integrator", "timestep") if key in s)
        + ", "
        f"{s['max_episode_steps']} control steps per evaluation ({s['episode_seconds']:g} s).",
        "Done runs: " + ", ".join(f"{_label(f)} {n}" for f, n in counts.items()) + ".",
        "Evaluations that diverged (scored 0, which only a diverged simulation does): "
        + ", ".join(f"{_label(f)} {diverged[f]} of {evaluations[f]}" for f in data.frameworks)
        + (f" (on {', '.join(where)})" if where else "")
        + ".",
        f"Robots with every framework ({len(data.robots)}): {', '.join(data.robots) or 'none'}."
        + (f" With some only: {', '.join(data.left_out)}." if data.left_out else ""),
        "Versions: "
        + "; ".join(", ".join(f"{k} {v}" for k, v in sorted(v.items())) for v in data.versions)
        + ".\n",
    ]
    report = w.out / "report.md"
    write_file(report, "\n".join(header) + "\n" + "\n\n".join(w.sections))
    return report
