"""What a study's done runs learned, and its replays: the ``controllers``, ``checkpoints``,
``populations``, ``replays`` and ``checkpoint_replays`` tables (:mod:`~baselines.study.
database.schema`). A database made before a table was added reads as one without rows
there.

The replays are read under one integration (``"euler:0.001"``), or under one for each
framework (``{"cpg-revde": "euler:0.00025", "ann-revde": "euler:0.0005"}``, each run's
under its framework's, those of a framework not named left out): an
:data:`Integrations`."""

from __future__ import annotations

import sqlite3
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from baselines.study.database.connection import Connection
from baselines.study.database.schema import from_blob, to_blob

__all__ = ["Integrations", "LearnedTables", "replace_learned"]

#: An integration, ``integrator:timestep``, or one by framework name.
Integrations = str | Mapping[str, str]

_Found = TypeVar("_Found")


def _by_framework(
    read: Callable[[str], dict[tuple, _Found]], integration: Integrations
) -> dict[tuple, _Found]:
    """What ``read`` finds under ``integration``; under a mapping, each run's (a key
    whose first item is its framework) under its framework's, in key order."""
    if isinstance(integration, str):
        return read(integration)
    found = {}
    for one in dict.fromkeys(integration.values()):
        found |= {key: v for key, v in read(one).items() if integration.get(key[0]) == one}
    return dict(sorted(found.items()))


def replace_learned(
    conn: sqlite3.Connection,
    run_id: int,
    controller: np.ndarray | None,
    checkpoints: dict[int, np.ndarray] | None,
    population: tuple[np.ndarray, np.ndarray] | None,
) -> None:
    """What a run learned, in place of what it held and of the replays of that, inside
    the caller's transaction."""
    for table in ("controllers", "replays", "checkpoint_replays", "checkpoints", "populations"):
        conn.execute(f"DELETE FROM {table} WHERE run_id = ?", (run_id,))
    if controller is not None:
        conn.execute(
            "INSERT INTO controllers (run_id, vector) VALUES (?, ?)",
            (run_id, to_blob(controller)),
        )
    conn.executemany(
        "INSERT INTO checkpoints (run_id, evaluation, vector) VALUES (?, ?, ?)",
        [(run_id, int(n), to_blob(v)) for n, v in sorted((checkpoints or {}).items())],
    )
    if population is not None:
        members, values = population
        conn.executemany(
            "INSERT INTO populations (run_id, member, fitness, vector) VALUES (?, ?, ?, ?)",
            [
                (run_id, k, None if np.isnan(f) else float(f), to_blob(m))
                for k, (m, f) in enumerate(zip(members, values))
            ],
        )


class LearnedTables(Connection):
    """The tables of what the done runs learned and of its replays."""

    def controller(self, key: tuple[str, str, int]) -> np.ndarray | None:
        """What a done run learned (the ``controllers`` table), or None if it has none."""
        if not self._has_table("controllers"):
            return None
        row = self.conn.execute(
            "SELECT c.vector FROM controllers c JOIN runs r ON r.id = c.run_id "
            "WHERE r.framework = ? AND r.robot = ? AND r.repetition = ? AND r.status = 'done'",
            key,
        ).fetchone()
        return None if row is None else from_blob(row[0])

    def checkpoints(self, key: tuple[str, str, int]) -> dict[int, np.ndarray]:
        """What a done run had learned at each checkpoint (evaluation -> vector), in
        evaluation order; empty for a run stored before the table existed."""
        if not self._has_table("checkpoints"):
            return {}
        rows = self.conn.execute(
            "SELECT c.evaluation, c.vector FROM checkpoints c JOIN runs r ON r.id = c.run_id "
            "WHERE r.framework = ? AND r.robot = ? AND r.repetition = ? AND r.status = 'done' "
            "ORDER BY c.evaluation",
            key,
        )
        return {evaluation: from_blob(blob) for evaluation, blob in rows}

    def population(self, key: tuple[str, str, int]) -> tuple[np.ndarray, np.ndarray] | None:
        """A done run's final population: members (k, P) and fitness (k,), m (NaN: never
        evaluated); None where it stored none (PPO, or a run stored before the table)."""
        if not self._has_table("populations"):
            return None
        rows = self.conn.execute(
            "SELECT p.fitness, p.vector FROM populations p JOIN runs r ON r.id = p.run_id "
            "WHERE r.framework = ? AND r.robot = ? AND r.repetition = ? AND r.status = 'done' "
            "ORDER BY p.member",
            key,
        ).fetchall()
        if not rows:
            return None
        fitness = np.array([np.nan if f is None else f for f, _ in rows])
        return np.stack([from_blob(blob) for _, blob in rows]), fitness

    def store_learned(
        self,
        key: tuple[str, str, int],
        controller: np.ndarray,
        checkpoints: dict[int, np.ndarray] | None = None,
        population: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        """Store what a done run learned (as :meth:`record_done` does), in place of what
        it held: a run relearned with its seed (:func:`baselines.study.replay.relearn`)."""
        with self.transaction():
            replace_learned(self.conn, self._done_id(key), controller, checkpoints, population)

    def stored_checkpoints(self) -> list[tuple[str, str, int, int]]:
        """Every done run's checkpoints: (framework, robot, repetition, evaluation)."""
        if not self._has_table("checkpoints"):
            return []
        rows = self.conn.execute(
            "SELECT r.framework, r.robot, r.repetition, c.evaluation FROM checkpoints c "
            "JOIN runs r ON r.id = c.run_id WHERE r.status = 'done' ORDER BY r.id, c.evaluation"
        )
        return [tuple(row) for row in rows]

    def record_replays(
        self,
        key: tuple[str, str, int],
        integration: str,
        fitness: np.ndarray,
        diverged: np.ndarray,
        *,
        noise: float,
        seed: int,
    ) -> None:
        """Store a done run's replays under one integration, draw 0 first, replacing any;
        ``noise`` and ``seed`` are how its perturbed starts were drawn."""
        self._replace_draws(
            "replays", key, {"integration": integration}, fitness, diverged, noise, seed
        )

    def record_checkpoint_replays(
        self,
        key: tuple[str, str, int],
        evaluation: int,
        integration: str,
        fitness: np.ndarray,
        diverged: np.ndarray,
        *,
        noise: float,
        seed: int,
    ) -> None:
        """Store the replays of a done run's checkpoint, as :meth:`record_replays` does."""
        scope = {"evaluation": evaluation, "integration": integration}
        self._replace_draws("checkpoint_replays", key, scope, fitness, diverged, noise, seed)

    def _replace_draws(
        self,
        table: str,
        key: tuple[str, str, int],
        scope: dict[str, Any],
        fitness: np.ndarray,
        diverged: np.ndarray,
        noise: float,
        seed: int,
    ) -> None:
        """Replace the draws of a done run in ``table`` (``replays`` or
        ``checkpoint_replays``) where its columns equal ``scope``: one row a draw, draw 0
        first, with the ``noise`` and ``seed`` of the perturbed starts."""
        with self.transaction():
            fixed = {"run_id": self._done_id(key), **scope}
            where = " AND ".join(f"{column} = ?" for column in fixed)
            self.conn.execute(f"DELETE FROM {table} WHERE {where}", tuple(fixed.values()))
            columns = [*fixed, "draw", "fitness", "diverged", "noise", "seed"]
            self.conn.executemany(
                f"INSERT INTO {table} ({', '.join(columns)}) "
                f"VALUES ({', '.join('?' * len(columns))})",
                [
                    (*fixed.values(), draw, float(value), int(bool(blew)), noise, seed)
                    for draw, (value, blew) in enumerate(zip(fitness, diverged))
                ],
            )

    def replays(
        self, integration: Integrations
    ) -> dict[tuple[str, str, int], tuple[np.ndarray, np.ndarray]]:
        """Every done run's replays under ``integration`` (one, or by framework; module
        docstring): (fitness, m; diverged) by draw."""
        if not self._has_table("replays"):
            return {}
        if not isinstance(integration, str):
            return _by_framework(self.replays, integration)
        rows = self.conn.execute(
            "SELECT r.framework, r.robot, r.repetition, p.fitness, p.diverged "
            "FROM replays p JOIN runs r ON r.id = p.run_id "
            "WHERE p.integration = ? AND r.status = 'done' ORDER BY r.id, p.draw",
            (integration,),
        )
        found: dict[tuple[str, str, int], tuple[list[float], list[bool]]] = {}
        for framework, robot, repetition, value, blew in rows:
            fitness, diverged = found.setdefault((framework, robot, repetition), ([], []))
            fitness.append(value)
            diverged.append(bool(blew))
        return {key: (np.array(f), np.array(d)) for key, (f, d) in found.items()}

    def replay_starts(
        self, integration: Integrations
    ) -> dict[tuple[str, str, int], tuple[float | None, int | None]]:
        """How each done run's replays under ``integration`` (one, or by framework) were
        started: their ``(noise, seed)``, or ``(None, None)`` for replays stored before
        those were recorded (draw k every hinge k ×
        :data:`~baselines.study.database.schema.CHAOS_RAD` rad off)."""
        if not self._has_table("replays"):
            return {}
        if not isinstance(integration, str):
            return _by_framework(self.replay_starts, integration)
        if not self._has_column("replays", "noise"):
            return {key: (None, None) for key in self.replays(integration)}
        rows = self.conn.execute(
            "SELECT DISTINCT r.framework, r.robot, r.repetition, p.noise, p.seed "
            "FROM replays p JOIN runs r ON r.id = p.run_id "
            "WHERE p.integration = ? AND r.status = 'done' AND p.draw = 0",
            (integration,),
        )
        return {(f, robot, k): (noise, seed) for f, robot, k, noise, seed in rows}

    def checkpoint_replays(
        self, integration: Integrations
    ) -> dict[tuple[str, str, int, int], tuple[np.ndarray, np.ndarray, float, int]]:
        """The replays of every done run's checkpoints under ``integration`` (one, or by
        framework), by (framework, robot, repetition, evaluation): (fitness, m;
        diverged) by draw, and the ``noise`` and ``seed`` of their perturbed starts."""
        if not self._has_table("checkpoint_replays"):
            return {}
        if not isinstance(integration, str):
            return _by_framework(self.checkpoint_replays, integration)
        rows = self.conn.execute(
            "SELECT r.framework, r.robot, r.repetition, p.evaluation, p.fitness, p.diverged, "
            "p.noise, p.seed FROM checkpoint_replays p JOIN runs r ON r.id = p.run_id "
            "WHERE p.integration = ? AND r.status = 'done' ORDER BY r.id, p.evaluation, p.draw",
            (integration,),
        )
        found: dict[tuple[str, str, int, int], tuple[list[float], list[bool], float, int]] = {}
        for framework, robot, repetition, evaluation, value, blew, noise, seed in rows:
            entry = found.setdefault(
                (framework, robot, repetition, evaluation), ([], [], noise, seed)
            )
            entry[0].append(value)
            entry[1].append(bool(blew))
        return {key: (np.array(f), np.array(d), n, s) for key, (f, d, n, s) in found.items()}

    def checkpoint_counts(self) -> tuple[int, int]:
        """The done runs' checkpoints stored, and those replayed (under any integration)."""
        if not self._has_table("checkpoints"):
            return 0, 0
        (stored,) = self.conn.execute(
            "SELECT COUNT(*) FROM checkpoints c JOIN runs r ON r.id = c.run_id "
            "WHERE r.status = 'done'"
        ).fetchone()
        (replayed,) = self.conn.execute(
            "SELECT COUNT(*) FROM (SELECT DISTINCT p.run_id, p.evaluation "
            "FROM checkpoint_replays p JOIN runs r ON r.id = p.run_id WHERE r.status = 'done')"
        ).fetchone()
        return int(stored), int(replayed)

    def replayed_frameworks(self) -> dict[str, set[str]]:
        """The frameworks of the done runs replayed under each integration."""
        if not self._has_table("replays"):
            return {}
        rows = self.conn.execute(
            "SELECT DISTINCT p.integration, r.framework FROM replays p "
            "JOIN runs r ON r.id = p.run_id WHERE r.status = 'done'"
        )
        found: dict[str, set[str]] = {}
        for integration, framework in rows:
            found.setdefault(integration, set()).add(framework)
        return found

    def replay_counts(self) -> tuple[dict[str, int], int]:
        """The done runs replayed under each integration, and the done runs that stored
        no controller (and cannot be replayed without learning them again)."""
        counts: dict[str, int] = {}
        if self._has_table("replays"):
            rows = self.conn.execute(
                "SELECT p.integration, COUNT(DISTINCT p.run_id) FROM replays p "
                "JOIN runs r ON r.id = p.run_id WHERE r.status = 'done' GROUP BY 1 ORDER BY 1"
            )
            counts = dict(rows.fetchall())
        stored = "SELECT run_id FROM controllers" if self._has_table("controllers") else "SELECT 0"
        (without,) = self.conn.execute(
            f"SELECT COUNT(*) FROM runs WHERE status = 'done' AND id NOT IN ({stored})"
        ).fetchone()
        return counts, int(without)
