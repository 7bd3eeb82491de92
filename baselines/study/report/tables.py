"""The report's tables and its folder: each table written twice, as ``.csv`` (the raw
values) and ``.md`` (formatted), and each figure as ``.png``, through
:mod:`modbot_gym.files`.

A :class:`Table` holds a table's name, its CSV header and rows, and, where they differ,
its Markdown header and rows; :class:`Folder` writes tables and figures into the report
folder and returns the Markdown that report.md shows of them.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from baselines.frameworks import label
from baselines.study.data import ReplayedRun, RobotTest, StudyData
from baselines.study.report import numbers
from modbot_gym.files import make_folder, save_figure, write_file

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["Folder", "Table", "fmt", "fmt_p", "label", "values"]


def fmt(value: Any, digits: int = 2) -> str:
    """A cell of a Markdown table: a float to ``digits`` places, — for None or nan."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "—"
    if isinstance(value, float | np.floating):
        return f"{value:.{digits}f}"
    return str(value)


def fmt_p(p: float) -> str:
    """A p-value: two significant digits, or in exponent form below 0.001."""
    return "—" if math.isnan(p) else (f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}")


def values(record: Any) -> list[Any]:
    """A dataclass record's fields, in order: its row of a CSV table."""
    return [getattr(record, f.name) for f in fields(record)]


def _markdown(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Table:
    """One table of the report.

    Attributes:
        name: its file name without the extension.
        header, rows: the CSV's header and rows, raw values (None an empty cell).
        md_header: the Markdown header; None: ``header``.
        md_rows: the Markdown rows; None: ``rows`` through :func:`fmt`.
    """

    name: str
    header: Sequence[str]
    rows: Sequence[Sequence[Any]]
    md_header: Sequence[str] | None = None
    md_rows: Sequence[Sequence[Any]] | None = None

    def csv(self) -> str:
        table = io.StringIO(newline="")
        writer = csv.writer(table)
        writer.writerow(self.header)
        writer.writerows(["" if cell is None else cell for cell in row] for row in self.rows)
        return table.getvalue()

    def markdown(self) -> str:
        rows = self.md_rows
        if rows is None:
            rows = [[fmt(cell) for cell in row] for row in self.rows]
        return _markdown(self.md_header or self.header, rows)


class Folder:
    """The report folder (created): writes tables and figures into it."""

    def __init__(self, out: Path):
        self.out = out
        make_folder(out)

    def table(self, table: Table) -> str:
        """Write ``name.csv`` and ``name.md``; returns the Markdown with a link to the CSV."""
        write_file(self.out / f"{table.name}.csv", table.csv())
        text = table.markdown()
        write_file(self.out / f"{table.name}.md", text)
        return text + f"\n([{table.name}.csv]({table.name}.csv))\n"

    def figure(self, name: str, figure: Figure) -> str:
        """Write ``name.png``; returns its Markdown image."""
        save_figure(figure, self.out / f"{name}.png", dpi=120, bbox_inches="tight")
        return f"![{name}]({name}.png)\n"


# ------------------------------------------------------------------ the tables
def checkpoint_table(rows: Sequence[numbers.Spread]) -> Table:
    """``checkpoints``: the best speeds so far at the three budgets."""
    return Table(
        "checkpoints",
        ["evaluation", "framework", "runs", "mean", "sd", "median", "q1", "q3"],
        [values(r) for r in rows],
        md_rows=[
            [r.evaluation, label(r.framework), r.runs, *map(fmt, values(r)[3:])] for r in rows
        ],
    )


def efficacy_table(data: StudyData, found: numbers.Efficacy) -> Table:
    """``efficacy``: a row per robot, each framework's mean and parameters, bold the best,
    † the significantly best, and a last row of the means over robots and the wins."""
    by_key = {(r.robot, r.framework): r for r in found.rows}
    md_rows = []
    for robot in data.robots + data.left_out:
        md_row = [robot]
        for f in data.frameworks:
            row = by_key.get((robot, f))
            if row is None:
                md_row += ["—", "—"]
                continue
            cell = f"**{fmt(row.mean_cm_s)}**" if row.best else fmt(row.mean_cm_s)
            md_row += [cell + (" †" if row.significantly_best else ""), row.num_params]
        md_rows.append(md_row)
    best_overall = max(data.frameworks, key=found.overall.get)
    last = ["**mean over robots**"]
    for f in data.frameworks:
        cell = fmt(found.overall[f])
        last += [f"**{cell}**" if f == best_overall else cell, f"wins {found.wins[f]}"]
    md_rows.append(last)
    md_header = ["robot"] + [h for f in data.frameworks for h in (f"{label(f)} (cm/s)", "Np")]
    header = [field.name for field in fields(numbers.RobotEfficacy)]
    return Table("efficacy", header, [values(r) for r in found.rows], md_header, md_rows)


def tests_table(data: StudyData, tests: Sequence[RobotTest]) -> Table:
    """``pairwise_tests``: every Mann–Whitney U test on every robot."""
    rows = [
        [t.robot, t.a, t.b, data.efficacy(t.a, t.robot), data.efficacy(t.b, t.robot), t.u, t.p,
         t.p_holm, t.significant]
        for t in tests
    ]  # fmt: skip
    md_rows = [
        [r[0], label(r[1]), label(r[2]), fmt(r[3]), fmt(r[4]), fmt(r[5], 1), fmt_p(r[6]),
         fmt_p(r[7]), "yes" if r[8] else ""]
        for r in rows
    ]  # fmt: skip
    header = ["robot", "a", "b", "mean_a", "mean_b", "U", "p", "p_holm", "significant"]
    return Table("pairwise_tests", header, rows, header, md_rows)


def ranking_table(found: numbers.Ranking) -> Table:
    """``friedman``: each framework's mean rank, with the test's χ², p and the CD."""
    names = found.frameworks
    return Table(
        "friedman",
        ["framework", "mean_rank", "chi2", "p", "nemenyi_cd"],
        [[f, found.ranks[i], found.chi2, found.p, found.cd] for i, f in enumerate(names)],
        ["framework", "mean rank"],
        [[label(f), fmt(found.ranks[i])] for i, f in enumerate(names)],
    )


def iqm_table(rows: Sequence[numbers.Interval]) -> Table:
    return Table(
        "iqm",
        ["framework", "iqm", "ci95_low", "ci95_high"],
        [[r.x, r.point, r.low, r.high] for r in rows],
        md_rows=[[label(r.x), fmt(r.point, 3), fmt(r.low, 3), fmt(r.high, 3)] for r in rows],
    )


def improvement_table(rows: Sequence[numbers.Interval]) -> Table:
    return Table(
        "probability_of_improvement",
        ["x", "y", "p_x_better", "ci95_low", "ci95_high"],
        [values(r) for r in rows],
        md_rows=[
            [label(r.x), label(r.y), fmt(r.point, 3), fmt(r.low, 3), fmt(r.high, 3)] for r in rows
        ],
    )


def _target(target: str) -> str:
    """An efficiency target in words: ``final:<framework>`` or ``fraction:<q>``."""
    kind, _, what = target.partition(":")
    if kind == "final":
        return f"final level of {label(what)}"
    return f"{round(100 * float(what))}% of the best final level"


def efficiency_table(rows: Sequence[numbers.Reach]) -> Table:
    return Table(
        "efficiency",
        ["framework", "target", "level_cm_s", "evaluations"],
        [values(r) for r in rows],
        ["framework", "target", "level (cm/s)", "evaluations"],
        [
            [label(r.framework), _target(r.target), fmt(r.level_cm_s), fmt(r.evaluations)]
            for r in rows
        ],
    )


def robustness_table(rows: Sequence[numbers.Robustness]) -> Table:
    return Table(
        "robustness",
        [field.name for field in fields(numbers.Robustness)],
        [values(r) for r in rows],
        [
            "framework",
            "mean efficacy (cm/s)",
            "SD across robots",
            "CV",
            "mean 95% width",
            "largest 95% width",
        ],
        [[label(r.framework), *map(fmt, values(r)[1:])] for r in rows],
    )


def widths_table(data: StudyData, widths: dict[tuple[str, str], float]) -> Table:
    return Table(
        "interval_widths",
        ["robot", *data.frameworks],
        [[r, *(widths[f, r] for f in data.frameworks)] for r in data.robots],
        ["robot", *map(label, data.frameworks)],
    )


def regression_table(rows: Sequence[numbers.Fit]) -> Table:
    return Table(
        "regression",
        ["framework", "robots", "slope_cm_s_per_param", "intercept_cm_s", "r", "p"],
        [fit.row() for fit in rows],
        ["framework", "robots", "slope (cm/s per parameter)", "intercept (cm/s)", "r", "p"],
        [
            [
                label(fit.framework),
                len(fit.x),
                fmt(fit.slope, 5),
                fmt(fit.intercept),
                fmt(fit.r),
                fmt_p(fit.p),
            ]
            for fit in rows
        ],
    )


def cost_table(rows: Sequence[numbers.Cost], projected: Mapping[str, float] | None = None) -> Table:
    """``cost``: each framework's done runs and their worker time; with ``projected``
    (s per run by framework, ``study run``'s projection) that too, and the ratio."""
    header = ["framework", "runs", "core_hours", "mean_s", "min_s", "max_s"]
    shown = ["framework", "runs", "core-hours", "mean s per run", "fastest s", "slowest s"]
    data = [values(r) for r in rows]
    cells = [
        [
            label(r.framework),
            r.runs,
            fmt(r.core_hours),
            *(f"{v:.0f}" for v in (r.mean_s, r.min_s, r.max_s)),
        ]
        for r in rows
    ]
    if projected:
        header += ["projected_s", "taken_over_projected"]
        shown += ["projected s per run", "taken / projected"]
        for r, row, cell in zip(rows, data, cells, strict=True):
            ahead = projected.get(r.framework, math.nan)
            row += [ahead, r.mean_s / ahead]
            cell += [f"{ahead:.0f}", f"{r.mean_s / ahead:.2f}"]
    return Table("cost", header, data, shown, cells)


def replays_table(runs: Sequence[ReplayedRun], integrations: Sequence[str]) -> Table:
    """``replays``: every replayed run, its best in learning and its replays."""
    header = ["framework", "robot", "repetition", "best_cm_s"]
    for i in integrations:
        header += [f"{i} draw0_cm_s", f"{i} replayed_cm_s", f"{i} diverged", f"{i} draws"]
    rows = [
        [run.framework, run.robot, run.repetition, run.best_cm_s,
         *(v for i in integrations for v in values(run.under[i]))]
        for run in runs
    ]  # fmt: skip
    return Table("replays", header, rows)


def replay_summary_table(
    rows: Sequence[numbers.ReplaySummary], integrations: Sequence[str]
) -> Table:
    """``replay_summary``: per framework, the means of its replayed runs."""
    header = ["framework", "runs", "best_cm_s"]
    md_header = ["framework", "runs", "best in learning"]
    for i in integrations:
        header += [f"{i} draw0_cm_s", f"{i} replayed_cm_s", f"{i} kept", f"{i} diverged",
                   f"{i} draws"]  # fmt: skip
        md_header += [f"{i} draw 0", f"{i} replayed", f"{i} kept", f"{i} diverged draws"]
    raw, md_rows = [], []
    for row in rows:
        raw.append([row.framework, row.runs, row.best_cm_s,
                    *(v for i in integrations for v in values(row.under[i]))])  # fmt: skip
        cells = [label(row.framework), row.runs, fmt(row.best_cm_s)]
        for i in integrations:
            m = row.under[i]
            cells += [fmt(m.draw0_cm_s), fmt(m.replayed_cm_s), f"{100 * m.kept:.0f}%",
                      f"{m.diverged} of {m.draws}"]  # fmt: skip
        md_rows.append(cells)
    return Table("replay_summary", header, raw, md_header, md_rows)


def honest_table(rows: Sequence[numbers.HonestScore], draws: int, noise: float) -> Table:
    """``checkpoint_scores``: the checkpoints' honest scores beside the best so far."""
    md_header = ["evaluations", "framework", "runs", "best in learning",
                 f"honest score ({draws} starts ±{noise:g} rad)", "SD", "median", "q1", "q3",
                 "diverged draws"]  # fmt: skip
    md_rows = [
        [str(r.evaluation), label(r.framework), str(r.runs),
         *(f"{v:.2f}" for v in values(r)[3:9]), f"{r.diverged} of {r.draws}"]
        for r in rows
    ]  # fmt: skip
    header = [field.name for field in fields(numbers.HonestScore)]
    return Table("checkpoint_scores", header, [values(r) for r in rows], md_header, md_rows)
