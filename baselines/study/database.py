"""The study's results database: SQLite, written only by the driver, one transaction per step.

Schema (``sqlite3 study.sqlite .schema`` shows the same):

``meta`` (key TEXT PRIMARY KEY, value TEXT): the study's settings, each value JSON:
``evaluations``, ``physics``, ``max_episode_steps``, ``episode_seconds`` (s, for the
speed), ``hyperparameters/<framework>`` (the resolved hyperparameters of every framework
ever run into it) and ``schema_version``. Opening a database whose settings differ from
the requested ones raises :class:`SettingsMismatch`; keys the database lacks (a framework
run for the first time) are added.

``runs``: one row per (framework, robot, repetition), UNIQUE:

=================  ==============================================================
column             value
=================  ==============================================================
``id``             INTEGER PRIMARY KEY
``framework``      ``cpg-revde``, ``ann-revde``, ``drl-ppo``, ``cpg-cmaes``, ``ann-cmaes``
``robot``          a suite robot (``modbot_gym.SUITE``)
``repetition``     0, 1, ...
``seed``           :func:`baselines.study.runner.run_seed` of the three above
``config``         JSON of the run's :class:`~baselines.train.TrainConfig`
``status``         ``pending``, ``running`` (handed to a worker), ``done``, ``failed``
``attempts``       how many times the run was handed to a worker
``num_params``     controller parameters (PPO: actor, critic and log-std)
``hyperparameters``  JSON, :func:`baselines.train.hyperparameters` of the model
``versions``       JSON, the versions of python, modbot-gym, mujoco, sb3, torch, numpy,
                   gymnasium in the worker
``host``           the worker's host name
``submitted_at``   unix time (s) the driver handed the run out
``started_at``     unix time (s) the worker started it (worker's clock)
``finished_at``    unix time (s) the worker finished it (worker's clock)
``error``          the traceback of a failed run
=================  ==============================================================

``evaluations`` (run_id, evaluation) PRIMARY KEY: every evaluation of a done run,
``evaluation`` counted from 1, ``timestep`` the run's environment steps at its end and
``fitness`` the xy displacement after the episode, m. The view ``evaluation_speeds``
adds the framework, robot and repetition and ``speed_cm_s = 100 * fitness /
episode_seconds``.

A run's evaluations are inserted in the same transaction that marks it ``done``; a run
that is handed out again first loses any evaluation rows in the transaction that marks it
``pending``. A driver killed at any point therefore loses at most the runs in flight.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SCHEMA_VERSION", "Database", "RunRecord", "SettingsMismatch"]

SCHEMA_VERSION = 1

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    framework TEXT NOT NULL,
    robot TEXT NOT NULL,
    repetition INTEGER NOT NULL CHECK (repetition >= 0),
    seed INTEGER NOT NULL,
    config TEXT NOT NULL,
    status TEXT NOT NULL DEFAULT 'pending'
        CHECK (status IN ('pending', 'running', 'done', 'failed')),
    attempts INTEGER NOT NULL DEFAULT 0,
    num_params INTEGER,
    hyperparameters TEXT,
    versions TEXT,
    host TEXT,
    submitted_at REAL,
    started_at REAL,
    finished_at REAL,
    error TEXT,
    UNIQUE (framework, robot, repetition)
);
CREATE TABLE IF NOT EXISTS evaluations (
    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    evaluation INTEGER NOT NULL CHECK (evaluation >= 1),
    timestep INTEGER NOT NULL,
    fitness REAL NOT NULL,
    PRIMARY KEY (run_id, evaluation)
) WITHOUT ROWID;
CREATE VIEW IF NOT EXISTS evaluation_speeds AS
    SELECT r.framework, r.robot, r.repetition, e.run_id, e.evaluation, e.timestep, e.fitness,
           100.0 * e.fitness
               / (SELECT CAST(value AS REAL) FROM meta WHERE key = 'episode_seconds')
               AS speed_cm_s
    FROM evaluations AS e JOIN runs AS r ON r.id = e.run_id;
"""


class SettingsMismatch(Exception):
    """The database holds a study made with other settings; the message is one line."""


@dataclass(frozen=True)
class RunRecord:
    """A done run as the report reads it: its key, its size and every fitness (m)."""

    id: int
    framework: str
    robot: str
    repetition: int
    num_params: int
    fitness: np.ndarray


class Database:
    """The study's SQLite file; see the module docstring for the schema.

    Args:
        path: the file, created with the schema if it does not exist.
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        # Autocommit mode: every write happens inside an explicit BEGIN ... COMMIT.
        self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
        self.conn.execute("PRAGMA foreign_keys = ON")
        # WAL lets a report (or a test) read while the driver writes.
        self.conn.execute("PRAGMA journal_mode = WAL")
        with self.transaction():
            # One statement at a time: executescript would COMMIT the open transaction.
            for statement in filter(str.strip, SCHEMA.split(";")):
                self.conn.execute(statement)
            self.conn.execute(
                "INSERT OR IGNORE INTO meta (key, value) VALUES ('schema_version', ?)",
                (json.dumps(SCHEMA_VERSION),),
            )

    def close(self) -> None:
        self.conn.close()

    def __enter__(self) -> Database:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK if the block raises."""
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            yield self.conn
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        self.conn.execute("COMMIT")

    # ------------------------------------------------------------------ settings
    def settings(self) -> dict[str, Any]:
        """Every meta entry, decoded."""
        rows = self.conn.execute("SELECT key, value FROM meta ORDER BY key")
        return {key: json.loads(value) for key, value in rows}

    def check_settings(self, settings: dict[str, Any]) -> None:
        """Refuse other settings than the stored ones; store the keys not there yet.

        Raises:
            SettingsMismatch: one line naming the first differing settings.
        """
        # A JSON round trip, so that tuples and lists compare equal.
        wanted = {key: json.loads(json.dumps(value)) for key, value in settings.items()}
        with self.transaction():
            stored = self.settings()
            differ = [key for key in wanted if key in stored and stored[key] != wanted[key]]
            if differ:
                shown = "; ".join(
                    f"{key} {json.dumps(stored[key])} there, {json.dumps(wanted[key])} now"
                    for key in differ[:2]
                )
                more = f" and {len(differ) - 2} more" if len(differ) > 2 else ""
                raise SettingsMismatch(
                    f"{self.path} holds a study with other settings ({shown}{more}); "
                    "use another --db or the same settings"
                )
            self.conn.executemany(
                "INSERT INTO meta (key, value) VALUES (?, ?)",
                [(key, json.dumps(value)) for key, value in wanted.items() if key not in stored],
            )

    # -------------------------------------------------------------------- runs
    def plan(self, runs: Iterable[tuple[str, str, int, int, str]]) -> None:
        """Add (framework, robot, repetition, seed, config JSON) rows not there yet."""
        with self.transaction():
            self.conn.executemany(
                "INSERT OR IGNORE INTO runs (framework, robot, repetition, seed, config) "
                "VALUES (?, ?, ?, ?, ?)",
                list(runs),
            )

    def restart_unfinished(
        self, keys: Iterable[tuple[str, str, int]]
    ) -> list[tuple[str, str, int]]:
        """Mark every run of ``keys`` that is not done as pending again, dropping its rows.

        Returns the keys of the runs still to do, in the order given.
        """
        todo = []
        with self.transaction():
            for key in keys:
                row = self.conn.execute(
                    "SELECT id, status FROM runs WHERE framework = ? AND robot = ? "
                    "AND repetition = ?",
                    key,
                ).fetchone()
                if row is None or row[1] == "done":
                    continue
                self.conn.execute("DELETE FROM evaluations WHERE run_id = ?", (row[0],))
                self.conn.execute(
                    "UPDATE runs SET status = 'pending', submitted_at = NULL, started_at = NULL, "
                    "finished_at = NULL WHERE id = ?",
                    (row[0],),
                )
                todo.append(key)
        return todo

    def mark_running(self, key: tuple[str, str, int]) -> None:
        with self.transaction():
            self.conn.execute(
                "UPDATE runs SET status = 'running', attempts = attempts + 1, submitted_at = ? "
                "WHERE framework = ? AND robot = ? AND repetition = ?",
                (time.time(), *key),
            )

    def record_done(
        self,
        key: tuple[str, str, int],
        *,
        fitness: np.ndarray,
        timesteps: np.ndarray,
        num_params: int,
        hyperparameters: dict[str, Any],
        versions: dict[str, str],
        host: str,
        started_at: float,
        finished_at: float,
    ) -> None:
        """Insert a run's evaluations and mark it done, in one transaction."""
        with self.transaction():
            (run_id,) = self.conn.execute(
                "SELECT id FROM runs WHERE framework = ? AND robot = ? AND repetition = ?", key
            ).fetchone()
            self.conn.execute("DELETE FROM evaluations WHERE run_id = ?", (run_id,))
            self.conn.executemany(
                "INSERT INTO evaluations (run_id, evaluation, timestep, fitness) "
                "VALUES (?, ?, ?, ?)",
                [
                    (run_id, index, int(step), float(value))
                    for index, (value, step) in enumerate(zip(fitness, timesteps), start=1)
                ],
            )
            self.conn.execute(
                "UPDATE runs SET status = 'done', num_params = ?, hyperparameters = ?, "
                "versions = ?, host = ?, started_at = ?, finished_at = ?, error = NULL "
                "WHERE id = ?",
                (
                    int(num_params),
                    json.dumps(hyperparameters),
                    json.dumps(versions),
                    host,
                    started_at,
                    finished_at,
                    run_id,
                ),
            )

    def record_failed(self, key: tuple[str, str, int], error: str) -> None:
        with self.transaction():
            self.conn.execute(
                "UPDATE runs SET status = 'failed', error = ?, finished_at = ? "
                "WHERE framework = ? AND robot = ? AND repetition = ?",
                (error, time.time(), *key),
            )

    def status_counts(self) -> dict[str, int]:
        rows = self.conn.execute("SELECT status, COUNT(*) FROM runs GROUP BY status")
        return dict(rows.fetchall())

    # ----------------------------------------------------------------- reading
    def done_runs(self) -> list[RunRecord]:
        """Every done run with its fitness (m) in evaluation order."""
        runs = self.conn.execute(
            "SELECT id, framework, robot, repetition, num_params FROM runs "
            "WHERE status = 'done' ORDER BY framework, robot, repetition"
        ).fetchall()
        fitness: dict[int, list[float]] = {run[0]: [] for run in runs}
        rows = self.conn.execute(
            "SELECT e.run_id, e.fitness FROM evaluations AS e JOIN runs AS r ON r.id = e.run_id "
            "WHERE r.status = 'done' ORDER BY e.run_id, e.evaluation"
        )
        for run_id, value in rows:
            fitness[run_id].append(value)
        return [
            RunRecord(run_id, framework, robot, repetition, num_params, np.array(fitness[run_id]))
            for run_id, framework, robot, repetition, num_params in runs
        ]

    def versions(self) -> list[dict[str, str]]:
        """The distinct version sets the done runs were made with."""
        rows = self.conn.execute(
            "SELECT DISTINCT versions FROM runs WHERE status = 'done' AND versions IS NOT NULL"
        )
        return [json.loads(value) for (value,) in rows]
