"""SIGTERM (``kill``, a batch system's or a container's end of a job) ends ``study run``
and ``zoo.generate`` as Ctrl-C does: what was finished kept, one line, exit status 143.

``baselines.train``'s own test is in tests/baselines/test_train.py.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

from baselines.study.database import Database

#: The longest wait for a command to reach the point where it is stopped, s.
WAIT = 180


def _start(module: str, *argv: str, logs: Path) -> subprocess.Popen:
    """The command, its stdout and stderr into files in ``logs``: a worker that outlives
    its driver by a moment (until it sees the driver gone) must not hold a pipe open."""
    return subprocess.Popen(
        [sys.executable, "-m", module, *argv],
        stdout=(logs / "stdout").open("w"),
        stderr=(logs / "stderr").open("w"),
    )


def _terminate_when(process: subprocess.Popen, ready: Callable[[], bool], logs: Path) -> str:
    """SIGTERM once ``ready()``; the process's stderr once it has ended."""
    deadline = time.monotonic() + WAIT
    while not ready():
        assert process.poll() is None, (logs / "stderr").read_text()
        assert time.monotonic() < deadline, "never got there"
        time.sleep(0.2)
    os.kill(process.pid, signal.SIGTERM)
    process.wait(timeout=WAIT)
    return (logs / "stderr").read_text()


def _statuses(db: Path) -> list[str]:
    if not db.is_file():
        return []
    try:
        with Database(db, readonly=True) as opened:
            return [row[3] for row in opened.run_table()]
    except Exception:  # being created by the driver this moment
        return []


def test_sigterm_ends_a_study_run_with_its_runs_handed_back(tmp_path):
    db = tmp_path / "study.sqlite"
    process = _start(
        "baselines.study", "run", "--db", str(db), "--frameworks", "cpg-revde",
        "--robots", "spider", "--repetitions", "1", "--evaluations", "1000000",
        "--max-episode-steps", "1", "--physics", "fast", "--workers", "1", "--quiet",
        logs=tmp_path,
    )  # fmt: skip
    err = _terminate_when(process, lambda: _statuses(db) == ["running"], tmp_path)
    assert process.returncode == 143, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("study: interrupted: every run done"), err
    assert _statuses(db) == ["pending"]  # handed back: the same command takes it up again


def test_sigterm_ends_a_generation_keeping_the_generations_finished(tmp_path):
    out = tmp_path / "suite"
    log = out / "evolution.csv"
    process = _start(
        "zoo.generate", "--out", str(out), "--population", "6", "--generations", "100000",
        "--offspring", "3", "--select", "2", "--speed-seconds", "0.2", "--random-cpgs", "1",
        "--neighbours", "2", "--physics", "fast", "--quiet", "--no-sheet", logs=tmp_path,
    )  # fmt: skip

    def two_generations_logged() -> bool:
        return log.is_file() and len(log.read_text().splitlines()) > 2

    err = _terminate_when(process, two_generations_logged, tmp_path)
    assert process.returncode == 143, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "interrupted" in lines[0] and "evolution.csv" in lines[0], err
    rows = log.read_text().splitlines()
    assert rows[0].startswith("generation,") and len(rows) >= 3
    assert [row.split(",")[0] for row in rows[1:]] == [str(g) for g in range(len(rows) - 1)]
    assert not list(out.glob("*.txt")) and sorted(p.name for p in out.iterdir()) == [
        "evolution.csv"
    ]
