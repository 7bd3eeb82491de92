"""How far a study has got and how long it takes: ``study status``'s line and ``study
run``'s estimate before it starts.

:func:`progress` reads the database (read-only) and projects the rest's time from the done
runs' own times: a robot's mean where it has done runs, else the mean of all.
:func:`estimate` projects a study not started from one timed control step per robot and
physics (:func:`baselines.train.time_control_step`).
"""

from __future__ import annotations

import os
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from baselines import train
from baselines.study.database import Database
from baselines.study.pools import default_workers
from baselines.study.runner import train_config
from baselines.study.settings import StudySettings

__all__ = ["estimate", "progress", "project", "projection_record"]

#: A row of :meth:`~baselines.study.database.Database.run_table`: framework, robot,
#: repetition, status, and the seconds its worker took where it is done.
Row = tuple[str, str, int, str, float | None]


def project(
    frameworks: list[str], robots: list[str], repetitions: int, settings: StudySettings
) -> dict[str, float]:
    """Each framework's projected worker seconds for the whole plan, from one timed control
    step per robot and physics (under ``as-run`` the CPG's runs have a model and an
    integration of their own, and ``settings.integrations`` may give one framework its own
    step)."""
    steps = settings.evaluations * settings.max_episode_steps
    timed: dict[tuple[str, str], float] = {}  # (physics, robot) -> s a control step
    seconds = dict.fromkeys(frameworks, 0.0)
    for framework in frameworks:
        for robot in robots:
            config = train_config(framework, robot, 0, settings)
            if (config.physics, robot) not in timed:
                timed[config.physics, robot] = train.time_control_step(config)
            seconds[framework] += timed[config.physics, robot] * steps * repetitions
    return seconds


def projection_record(
    seconds: dict[str, float], robots: list[str], repetitions: int, workers: int | None
) -> dict[str, Any]:
    """What a study's ``projection`` meta entry holds (:func:`project`'s seconds, and when,
    where and for what they were made), for its report to set its cost against."""
    return {
        "core_hours": {f: s / 3600 for f, s in seconds.items()},
        "runs": {f: len(robots) * repetitions for f in seconds},
        "workers": workers or default_workers(),
        "cores": os.cpu_count(),
        "load": [round(x, 2) for x in os.getloadavg()],
        "made_at": time.time(),
    }


def estimate(
    frameworks: list[str],
    robots: list[str],
    repetitions: int,
    workers: int | None,
    settings: StudySettings,
    seconds: dict[str, float] | None = None,
) -> str:
    """The study's estimated wall time and each framework's worker time: :func:`project`'s
    (or ``seconds``, made by it before)."""
    if seconds is None:
        seconds = project(frameworks, robots, repetitions, settings)
    workers = workers or default_workers()
    total = sum(seconds.values()) / workers
    each = ", ".join(f"{f} {s / 3600:.1f}" for f, s in seconds.items())
    return (
        f"estimated wall time: {train.duration(total)} for "
        f"{len(frameworks) * repetitions * len(robots)} runs on {workers} workers, if none is "
        f"done yet ({sum(seconds.values()) / 3600:.1f} core-hours: {each}; simulation only, "
        "from one timed control step per robot and physics)"
    )


def progress(db_path: str | Path, workers: int) -> str:
    """How far a study has got: runs by status and framework, the repetitions complete,
    the worker hours spent, and the rest's time from the done runs' own times (a robot's
    mean where it has done runs, else the mean of all)."""
    with Database(db_path, readonly=True) as db:
        rows = db.run_table()
        replayed, without = db.replay_counts()
        checkpoints, checkpoints_replayed = db.checkpoint_counts()
        abandoned = db.abandoned()
    if not rows:
        return f"{db_path}: no runs planned"
    text = f"{db_path}: " + _runs(rows, abandoned) + _time(rows, workers)
    if replayed:
        text += (
            "; replayed: "
            + ", ".join(f"{n} under {i}" for i, n in replayed.items())
            + f" ({without} done run{'s' if without != 1 else ''} stored no controller)"
        )
    if checkpoints:
        text += f"; checkpoints: {checkpoints} stored, {checkpoints_replayed} replayed"
    return text + "."


def _runs(rows: list[Row], abandoned: int) -> str:
    """The runs by status and framework, and the repetitions complete (of the one under
    way, its robots and runs done)."""
    counts = Counter(row[3] for row in rows)
    done = [row for row in rows if row[3] == "done"]
    per_framework = Counter(row[0] for row in done)
    frameworks = list(dict.fromkeys(row[0] for row in rows))
    robots = list(dict.fromkeys(row[1] for row in rows))
    repetitions = sorted({row[2] for row in rows})
    complete = [k for k in repetitions if all(r[3] == "done" for r in rows if r[2] == k)]
    current = next((k for k in repetitions if k not in complete), None)
    text = (
        f"{len(done)} of {len(rows)} runs done ("
        + ", ".join(f"{f} {per_framework[f]}" for f in frameworks)
        + f"), {counts['running']} running"
        + (f" ({abandoned} of them abandoned: `study run` takes them over)" if abandoned else "")
        + f", {counts['failed']} failed; "
        f"repetitions complete: {len(complete)} of {len(repetitions)}"
    )
    if current is not None:
        runs = [r for r in rows if r[2] == current]
        robots_done = sum(all(r[3] == "done" for r in runs if r[1] == robot) for robot in robots)
        runs_done = sum(r[3] == "done" for r in runs)
        text += (
            f", repetition {current}: {robots_done} of {len(robots)} robots complete, "
            f"{runs_done} of {len(runs)} runs done"
        )
    return text


def _time(rows: list[Row], workers: int) -> str:
    """The core-hours spent, and while runs remain the rest's, projected from the done
    runs' own times ("" where no done run has its times)."""
    done = [row for row in rows if row[3] == "done"]
    seconds = [row[4] for row in done if row[4] is not None]
    if not seconds:
        return ""
    overall = float(np.mean(seconds))
    if len(done) == len(rows):
        return f"; {sum(seconds) / 3600:.1f} core-hours in all ({overall:.0f} s a run)"
    by_robot: dict[str, list[float]] = {}
    for row in done:
        if row[4] is not None:
            by_robot.setdefault(row[1], []).append(row[4])
    rest = sum(float(np.mean(by_robot.get(row[1], [overall]))) for row in rows if row[3] != "done")
    return (
        f"; {sum(seconds) / 3600:.1f} core-hours so far ({overall:.0f} s a run); "
        f"to go: about {rest / 3600:.1f} core-hours, {train.duration(rest / workers)} "
        f"on {workers} workers"
    )
