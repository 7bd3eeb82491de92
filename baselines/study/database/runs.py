"""The runs table of a study database: the plan, the leases on runs, and the runs done.

A run's evaluations are inserted in the same transaction that marks it ``done``; a run
that is handed out again first loses any evaluation rows in the transaction that claims
it. A driver killed at any point therefore loses at most the runs in flight.

Sharing: several drivers may work on one database at once. A driver claims a run (one
transaction: ``pending``, or ``running`` under an expired lease or a dead driver of this
host, becomes ``running`` under its lease) before it hands it to a worker, renews its
leases while the run goes on, and stores the result only while it still holds the lease.
So no run is computed twice, and a dead driver's runs are taken over once its leases
expire (at once on the same host, where its process is seen to be gone).
"""

from __future__ import annotations

import json
import os
import socket
import time
import uuid
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from baselines.study.database.connection import Connection
from baselines.study.database.learned import replace_learned
from baselines.study.database.schema import has_column

__all__ = ["RunRecord", "RunTable", "driver_id"]


def driver_id() -> str:
    """A lease owner: ``host:pid:token``, unique to this process."""
    return f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:8]}"


def _owner_is_dead(owner: str | None) -> bool:
    """Whether a lease's driver is a process of this host that no longer exists."""
    if owner is None:
        return True
    host, _, rest = owner.partition(":")
    pid = rest.partition(":")[0]
    if host != socket.gethostname() or not pid.isdigit():
        return False  # another host's driver: only its lease's expiry tells
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


@dataclass(frozen=True)
class RunRecord:
    """A done run as the report reads it: its key, its size, every fitness (m) and the
    seconds its worker took (None where the database lacks the times)."""

    id: int
    framework: str
    robot: str
    repetition: int
    num_params: int
    fitness: np.ndarray
    seconds: float | None = None


class RunTable(Connection):
    """The runs table's rows: planned, leased to a driver, done or failed."""

    def plan(self, runs: Iterable[tuple[str, str, int, int, str]]) -> None:
        """Add (framework, robot, repetition, seed, config JSON) rows not there yet."""
        with self.transaction():
            self.conn.executemany(
                "INSERT OR IGNORE INTO runs (framework, robot, repetition, seed, config) "
                "VALUES (?, ?, ?, ?, ?)",
                list(runs),
            )

    def restart_failed(self, keys: Iterable[tuple[str, str, int]]) -> None:
        """Make the failed runs of ``keys`` pending again: a new ``run`` retries them."""
        with self.transaction():
            self.conn.executemany(
                "UPDATE runs SET status = 'pending' WHERE status = 'failed' "
                "AND framework = ? AND robot = ? AND repetition = ?",
                list(keys),
            )

    def statuses(self, keys: Iterable[tuple[str, str, int]]) -> dict[tuple[str, str, int], str]:
        """The status of each run of ``keys``."""
        out = {}
        for key in keys:
            row = self.conn.execute(
                "SELECT status FROM runs WHERE framework = ? AND robot = ? AND repetition = ?",
                key,
            ).fetchone()
            out[key] = row[0]
        return out

    def abandoned(self) -> int:
        """Runs left running by a driver that is gone: their lease ran out, or their
        driver is a dead process of this host. The next driver takes them over."""
        now = time.time()
        rows = self.conn.execute(
            "SELECT lease_owner, lease_expires FROM runs WHERE status = 'running'"
        ).fetchall()
        return sum((expires or 0.0) <= now or _owner_is_dead(owner) for owner, expires in rows)

    def claim(self, key: tuple[str, str, int], owner: str, lease_s: float) -> str:
        """Take the run under ``owner``'s lease for ``lease_s`` seconds, if it is free.

        Returns ``"claimed"``, or why not: ``"done"``, ``"failed"`` or ``"held"`` (by a
        live driver). A run is free when pending, or running under a lease that expired
        or whose driver is a dead process of this host.
        """
        now = time.time()
        with self.transaction():
            run_id, status, holder, expires = self.conn.execute(
                "SELECT id, status, lease_owner, lease_expires FROM runs "
                "WHERE framework = ? AND robot = ? AND repetition = ?",
                key,
            ).fetchone()
            if status in ("done", "failed"):
                return status
            if status == "running" and (expires or 0.0) > now and not _owner_is_dead(holder):
                return "held"
            self.conn.execute("DELETE FROM evaluations WHERE run_id = ?", (run_id,))
            self.conn.execute(
                "UPDATE runs SET status = 'running', attempts = attempts + 1, lease_owner = ?, "
                "lease_expires = ?, submitted_at = ?, started_at = NULL, finished_at = NULL "
                "WHERE id = ?",
                (owner, now + lease_s, now, run_id),
            )
        return "claimed"

    def renew(self, owner: str, lease_s: float) -> None:
        """Extend every lease ``owner`` holds by ``lease_s`` seconds from now."""
        with self.transaction():
            self.conn.execute(
                "UPDATE runs SET lease_expires = ? WHERE lease_owner = ? AND status = 'running'",
                (time.time() + lease_s, owner),
            )

    def release(self, owner: str) -> None:
        """Hand back every run ``owner`` still holds (a driver that stops early)."""
        with self.transaction():
            self.conn.execute(
                "UPDATE runs SET status = 'pending', lease_owner = NULL, lease_expires = NULL "
                "WHERE lease_owner = ? AND status = 'running'",
                (owner,),
            )

    def _held(self, key: tuple[str, str, int], owner: str) -> int | None:
        row = self.conn.execute(
            "SELECT id FROM runs WHERE framework = ? AND robot = ? AND repetition = ? "
            "AND status = 'running' AND lease_owner = ?",
            (*key, owner),
        ).fetchone()
        return None if row is None else row[0]

    def record_done(
        self,
        key: tuple[str, str, int],
        owner: str,
        *,
        fitness: np.ndarray,
        timesteps: np.ndarray,
        num_params: int,
        hyperparameters: dict[str, Any],
        versions: dict[str, str],
        host: str,
        started_at: float,
        finished_at: float,
        controller: np.ndarray | None = None,
        checkpoints: dict[int, np.ndarray] | None = None,
        population: tuple[np.ndarray, np.ndarray] | None = None,
        load: dict[str, Any] | None = None,
    ) -> bool:
        """Insert a run's evaluations (and what it learned: its controller, its controllers
        at the checkpoints, by evaluation, and its final population, members and fitness)
        and mark it done, in one transaction; ``load`` is the worker's load
        (:func:`baselines.study.worker.machine_load`), stored as JSON.

        Returns False, storing nothing, when ``owner`` no longer holds the run's lease
        (it expired and another driver took the run over).
        """
        with self.transaction():
            run_id = self._held(key, owner)
            if run_id is None:
                return False
            self.conn.execute("DELETE FROM evaluations WHERE run_id = ?", (run_id,))
            self.conn.executemany(
                "INSERT INTO evaluations (run_id, evaluation, timestep, fitness) "
                "VALUES (?, ?, ?, ?)",
                [
                    (run_id, index, int(step), float(value))
                    for index, (value, step) in enumerate(zip(fitness, timesteps), start=1)
                ],
            )
            replace_learned(self.conn, run_id, controller, checkpoints, population)
            self.conn.execute(
                "UPDATE runs SET status = 'done', num_params = ?, hyperparameters = ?, "
                "versions = ?, host = ?, started_at = ?, finished_at = ?, load = ?, "
                "lease_owner = NULL, lease_expires = NULL WHERE id = ?",
                (
                    int(num_params),
                    json.dumps(hyperparameters),
                    json.dumps(versions),
                    host,
                    started_at,
                    finished_at,
                    None if load is None else json.dumps(load),
                    run_id,
                ),
            )
        return True

    def record_failed(
        self, key: tuple[str, str, int], owner: str, error: str, *, retry: bool
    ) -> None:
        """Record a failed attempt; the run becomes pending again if ``retry``, else failed."""
        with self.transaction():
            run_id = self._held(key, owner)
            if run_id is None:
                return
            self.conn.execute(
                "UPDATE runs SET status = ?, error = ?, finished_at = ?, lease_owner = NULL, "
                "lease_expires = NULL WHERE id = ?",
                ("pending" if retry else "failed", error, time.time(), run_id),
            )

    # ----------------------------------------------------------------- reading
    def done_runs(self) -> list[RunRecord]:
        """Every done run with its fitness (m) in evaluation order."""
        runs = self.conn.execute(
            "SELECT id, framework, robot, repetition, num_params, finished_at - started_at "
            "FROM runs WHERE status = 'done' ORDER BY framework, robot, repetition"
        ).fetchall()
        fitness: dict[int, list[float]] = {run[0]: [] for run in runs}
        rows = self.conn.execute(
            "SELECT e.run_id, e.fitness FROM evaluations AS e JOIN runs AS r ON r.id = e.run_id "
            "WHERE r.status = 'done' ORDER BY e.run_id, e.evaluation"
        )
        for run_id, value in rows:
            fitness[run_id].append(value)
        return [
            RunRecord(id_, framework, robot, repetition, n, np.array(fitness[id_]), seconds)
            for id_, framework, robot, repetition, n, seconds in runs
        ]

    def best_fitness(self, key: tuple[str, str, int]) -> float:
        """A done run's best fitness in learning (m).

        Raises:
            DatabaseError: the study has no such done run.
        """
        (best,) = self.conn.execute(
            "SELECT MAX(fitness) FROM evaluations WHERE run_id = ?", (self._done_id(key),)
        ).fetchone()
        return float(best)

    def run_table(self) -> list[tuple[str, str, int, str, float | None]]:
        """Every planned run: framework, robot, repetition, status, and the seconds its
        worker took where it is done."""
        rows = self.conn.execute(
            "SELECT framework, robot, repetition, status, "
            "CASE WHEN status = 'done' THEN finished_at - started_at END FROM runs "
            "ORDER BY repetition, id"
        )
        return [tuple(row) for row in rows]

    def done_intervals(self) -> list[tuple[float, float]]:
        """Each done run's worker start and finish (epoch seconds), where recorded."""
        rows = self.conn.execute(
            "SELECT started_at, finished_at FROM runs WHERE status = 'done' "
            "AND started_at IS NOT NULL AND finished_at IS NOT NULL ORDER BY started_at"
        )
        return [tuple(row) for row in rows]

    def done_loads(self) -> list[dict[str, Any]]:
        """The load each done run recorded (:func:`baselines.study.worker.machine_load`),
        in start order; runs done before the ``load`` column was added have none."""
        if not has_column(self.conn, "runs", "load"):
            return []
        rows = self.conn.execute(
            "SELECT load FROM runs WHERE status = 'done' AND load IS NOT NULL ORDER BY started_at"
        )
        return [json.loads(value) for (value,) in rows]

    def versions(self) -> list[dict[str, str]]:
        """The distinct version sets the done runs were made with."""
        rows = self.conn.execute(
            "SELECT DISTINCT versions FROM runs WHERE status = 'done' AND versions IS NOT NULL"
        )
        return [json.loads(value) for (value,) in rows]
