"""The study's results database: SQLite, written only by drivers, one transaction per step.

Schema (``sqlite3 study.sqlite .schema`` shows the same):

``meta`` (key TEXT PRIMARY KEY, value TEXT): the study's settings, each value JSON:
``evaluations``, ``physics``, ``max_episode_steps``, ``episode_seconds`` (s, for the
speed), ``hyperparameters/<framework>`` (the resolved hyperparameters of every framework
ever run into it), ``body/<robot>`` (the body spec of every robot, its text: a suite file
edited after the study started is refused) and ``schema_version``. Opening a database
whose settings differ from the requested ones raises :class:`SettingsMismatch`; keys the
database lacks (a framework or robot run for the first time) are added.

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
``status``         ``pending``, ``running`` (leased by a driver), ``done``, ``failed``
``attempts``       how many times the run was handed to a worker
``lease_owner``    the driver that holds a running run (``host:pid:token``)
``lease_expires``  unix time (s) the lease ends unless its driver renews it
``num_params``     controller parameters (PPO: actor, critic and log-std)
``hyperparameters``  JSON, :func:`baselines.train.hyperparameters` of the model
``versions``       JSON, the versions of python, modbot-gym, mujoco, sb3, torch, numpy,
                   gymnasium in the worker
``host``           the worker's host name
``submitted_at``   unix time (s) the driver handed the run out
``started_at``     unix time (s) the worker started it (worker's clock)
``finished_at``    unix time (s) the worker finished it (worker's clock)
``error``          the traceback of the run's last failed attempt (kept once done)
=================  ==============================================================

``evaluations`` (run_id, evaluation) PRIMARY KEY: every evaluation of a done run,
``evaluation`` counted from 1, ``timestep`` the run's environment steps at its end and
``fitness`` the xy displacement after the episode, m. The view ``evaluation_speeds``
adds the framework, robot and repetition and ``speed_cm_s = 100 * fitness /
episode_seconds`` (:func:`modbot_gym.speed_cm_s`).

``controllers`` (run_id PRIMARY KEY, vector BLOB): what a done run learned, as
little-endian float64 bytes of the policy's ``parameters_to_vector()`` after the run: a
RevDE or CMA-ES run's best controller, a PPO run's final policy. ``policy.load_from_vector``
takes it back (:meth:`Database.controller`). Added after the first runs of the paper's
study, so older runs have none; opening a database for writing adds the table.

``replays`` (run_id, integration, draw) PRIMARY KEY: deterministic episodes of a done
run's learned controller (:mod:`baselines.study.replay`), ``integration`` as
``integrator:timestep`` (the study's own or another), ``draw`` 0 the unperturbed start
and draws 1 and on the perturbed starts, ``fitness`` the episode's xy displacement, m (0
where it diverged), ``diverged`` 1 where the simulation blew up, ``noise`` (rad) and
``seed`` how the perturbed starts were drawn: draw k's hinges offset by row k - 1 of
:func:`baselines.scoring.start_offsets` (uniform within ±noise, from
``np.random.default_rng(seed)``), the honest score's starts. Rows stored before the two
columns were added hold NULL there: their draw k had every hinge started k ×
:data:`CHAOS_RAD` rad off. Opening a database for writing adds the columns.

``checkpoints`` (run_id, evaluation) PRIMARY KEY: what a done run had learned by
evaluation ``evaluation`` (:func:`baselines.callbacks.checkpoint_evaluations`: 100, 200,
600 and 1000 of the paper's budget), ``vector`` as in ``controllers``: a RevDE or CMA-ES
run's best controller so far, a PPO run's policy after the update that ends the rollout
that reached the count (the final policy at the budget). ``populations`` (run_id,
member) PRIMARY KEY: a RevDE run's final parents, best first, with their ``fitness`` (m),
or a CMA-ES run's final mean (``fitness`` NULL: never evaluated), ``vector`` as above.
``checkpoint_replays`` (run_id, evaluation, integration, draw) PRIMARY KEY: the replays of
a checkpoint, columns as in ``replays``. The three were added after the paper's study;
opening a database for writing adds them, and older runs have no rows in them.

A run's evaluations are inserted in the same transaction that marks it ``done``; a run
that is handed out again first loses any evaluation rows in the transaction that claims
it. A driver killed at any point therefore loses at most the runs in flight.

Sharing: several drivers may work on one database at once. A driver claims a run (one
transaction: ``pending``, or ``running`` under an expired lease or a dead driver of this
host, becomes ``running`` under its lease) before it hands it to a worker, renews its
leases while the run goes on, and stores the result only while it still holds the lease.
So no run is computed twice, and a dead driver's runs are taken over once its leases
expire (at once on the same host, where its process is seen to be gone).

Opening checks the file first, without writing to it: a folder, a file that is not
SQLite, a damaged one (``PRAGMA integrity_check``), an SQLite file of something else and
one of another schema version are refused with :class:`DatabaseError`, untouched.
"""

from __future__ import annotations

import json
import os
import socket
import sqlite3
import time
import uuid
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from modbot_gym.files import RefusedFileError, refuse_link

__all__ = [
    "CHAOS_RAD",
    "SCHEMA_VERSION",
    "Database",
    "DatabaseError",
    "RunRecord",
    "SettingsMismatch",
]

#: 2: leases (``lease_owner``, ``lease_expires``) and the bodies' specs in ``meta``.
SCHEMA_VERSION = 2
_SQLITE_HEADER = b"SQLite format 3\x00"
#: The start offset of every hinge from one draw to the next of the replays stored before
#: their starts' noise and seed were (those columns NULL), rad.
CHAOS_RAD = 1e-6

# The view evaluation_speeds is modbot_gym.speed_cm_s written in SQL, in the same order
# (100.0 * fitness, then / seconds): the view is stored in the file, for readers of it
# without Python (sqlite3 and the like), so it cannot call a registered Python function.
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
    lease_owner TEXT,
    lease_expires REAL,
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
CREATE TABLE IF NOT EXISTS controllers (
    run_id INTEGER PRIMARY KEY REFERENCES runs (id) ON DELETE CASCADE,
    vector BLOB NOT NULL
);
CREATE TABLE IF NOT EXISTS replays (
    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    integration TEXT NOT NULL,
    draw INTEGER NOT NULL CHECK (draw >= 0),
    fitness REAL NOT NULL,
    diverged INTEGER NOT NULL CHECK (diverged IN (0, 1)),
    PRIMARY KEY (run_id, integration, draw)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS checkpoints (
    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    evaluation INTEGER NOT NULL CHECK (evaluation >= 1),
    vector BLOB NOT NULL,
    PRIMARY KEY (run_id, evaluation)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS populations (
    run_id INTEGER NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
    member INTEGER NOT NULL CHECK (member >= 0),
    fitness REAL,
    vector BLOB NOT NULL,
    PRIMARY KEY (run_id, member)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS checkpoint_replays (
    run_id INTEGER NOT NULL,
    evaluation INTEGER NOT NULL,
    integration TEXT NOT NULL,
    draw INTEGER NOT NULL CHECK (draw >= 0),
    fitness REAL NOT NULL,
    diverged INTEGER NOT NULL CHECK (diverged IN (0, 1)),
    noise REAL NOT NULL,
    seed INTEGER NOT NULL,
    PRIMARY KEY (run_id, evaluation, integration, draw),
    FOREIGN KEY (run_id, evaluation) REFERENCES checkpoints (run_id, evaluation)
        ON DELETE CASCADE
) WITHOUT ROWID;
CREATE VIEW IF NOT EXISTS evaluation_speeds AS
    SELECT r.framework, r.robot, r.repetition, e.run_id, e.evaluation, e.timestep, e.fitness,
           100.0 * e.fitness
               / (SELECT CAST(value AS REAL) FROM meta WHERE key = 'episode_seconds')
               AS speed_cm_s
    FROM evaluations AS e JOIN runs AS r ON r.id = e.run_id;
"""

#: Columns added to tables of databases made before them: table -> (name, type), NULL in
#: the rows already there.
ADDED_COLUMNS = {"replays": (("noise", "REAL"), ("seed", "INTEGER"))}


def _vector(blob: bytes) -> np.ndarray:
    """A stored vector: little-endian float64 bytes."""
    return np.frombuffer(blob, dtype="<f8").copy()


def _blob(vector: np.ndarray) -> bytes:
    return np.asarray(vector, dtype="<f8").tobytes()


class SettingsMismatch(Exception):
    """The database holds a study made with other settings; the message is one line."""


class DatabaseError(Exception):
    """The file is not a usable study database (left untouched); the message is one line."""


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


def _read_only_uri(path: Path) -> str:
    """A URI that opens ``path`` read-only and leaves no file behind.

    A read-only connection to a WAL database makes its ``-wal`` and ``-shm`` files and
    cannot remove them; where there is no ``-wal`` (no driver has the file open) the file
    is opened as immutable instead, which reads the database file alone.
    """
    uri = f"{path.resolve().as_uri()}?mode=ro"
    return uri if Path(f"{path}-wal").exists() else uri + "&immutable=1"


#: The files SQLite writes beside a database ``x.sqlite``: ``x.sqlite-wal`` and so on.
SQLITE_SIDE_FILES = ("-wal", "-shm", "-journal")


def check_file(path: Path, *, must_hold_study: bool) -> None:
    """Refuse a file that is not a study database of this schema, reading it only.

    An absent or empty file (no tables) passes unless ``must_hold_study``; a symbolic
    link, at the path or where SQLite writes beside it (:data:`SQLITE_SIDE_FILES`),
    never does.

    Raises:
        DatabaseError: one line naming the file and what is wrong with it.
    """
    for written in (path, *(path.with_name(path.name + end) for end in SQLITE_SIDE_FILES)):
        try:  # SQLite writes these too, and would follow a link there
            refuse_link(written)
        except RefusedFileError as exc:
            raise DatabaseError(f"{exc}; --db names an SQLite file") from None
    if path.exists() and not path.is_file():
        raise DatabaseError(f"{path} is not a file (a folder?); --db names an SQLite file")
    if not path.exists() or path.stat().st_size == 0:
        if must_hold_study:
            raise DatabaseError(f"{path} holds no study (no such file, or an empty one)")
        return
    with open(path, "rb") as f:
        head = f.read(len(_SQLITE_HEADER))
    if head.startswith(b"\x1f\x8b"):  # gzip's magic number
        raise DatabaseError(
            f"{path} is gzip-compressed: `gunzip -k {path}` first, then give --db the "
            "uncompressed file"
        )
    if head != _SQLITE_HEADER:
        raise DatabaseError(f"{path} is not an SQLite database")
    try:
        conn = sqlite3.connect(_read_only_uri(path), uri=True, timeout=30.0)
    except sqlite3.Error as exc:
        raise DatabaseError(f"{path} cannot be opened: {exc}") from None
    try:
        problems = [row[0] for row in conn.execute("PRAGMA integrity_check")]
        if problems != ["ok"]:
            raise DatabaseError(
                f"{path} is damaged (integrity_check: {problems[0]}); restore it from a copy"
            )
        names = {row[0] for row in conn.execute("SELECT name FROM sqlite_master")}
        version = None
        if "meta" in names:
            row = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()
            version = None if row is None else json.loads(row[0])
    except sqlite3.DatabaseError as exc:
        raise DatabaseError(f"{path} is damaged ({exc}); restore it from a copy") from None
    finally:
        conn.close()
    if not names:
        if must_hold_study:
            raise DatabaseError(f"{path} holds no study (an SQLite file without tables)")
        return
    if version is None or not {"meta", "runs", "evaluations"} <= names:
        shown = ", ".join(sorted(names)[:5])
        raise DatabaseError(
            f"{path} is an SQLite file of something else (tables {shown}), not a study "
            "database; use another --db"
        )
    if version != SCHEMA_VERSION:
        raise DatabaseError(
            f"{path} was written by another version of the study (schema {version}, this one "
            f"reads {SCHEMA_VERSION}); use a new --db"
        )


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


class Database:
    """The study's SQLite file; see the module docstring for the schema.

    Args:
        path: the file, created with the schema if it does not exist.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False):
        self.path = Path(path)
        check_file(self.path, must_hold_study=readonly)
        if readonly:  # the report: never a write, not even the journal mode
            uri = _read_only_uri(self.path)
            try:
                self.conn = sqlite3.connect(uri, uri=True, isolation_level=None, timeout=30.0)
            except sqlite3.Error as exc:
                raise DatabaseError(f"{self.path} cannot be opened ({exc})") from None
            return
        try:
            # Autocommit mode: every write happens inside an explicit BEGIN ... COMMIT.
            self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=30.0)
            self.conn.execute("PRAGMA foreign_keys = ON")
            # WAL lets a report (or a test) read while the driver writes.
            self.conn.execute("PRAGMA journal_mode = WAL")
        except sqlite3.Error as exc:  # e.g. a folder that does not exist, no permission
            raise DatabaseError(f"{self.path} cannot be opened for writing ({exc})") from None
        with self.transaction():
            # One statement at a time: executescript would COMMIT the open transaction.
            for statement in filter(str.strip, SCHEMA.split(";")):
                self.conn.execute(statement)
            for table, columns in ADDED_COLUMNS.items():
                for name, kind in columns:
                    if not self._has_column(table, name):
                        self.conn.execute(f"ALTER TABLE {table} ADD COLUMN {name} {kind}")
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
    ) -> bool:
        """Insert a run's evaluations (and what it learned: its controller, its controllers
        at the checkpoints, by evaluation, and its final population, members and fitness)
        and mark it done, in one transaction.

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
            self._replace_learned(run_id, controller, checkpoints, population)
            self.conn.execute(
                "UPDATE runs SET status = 'done', num_params = ?, hyperparameters = ?, "
                "versions = ?, host = ?, started_at = ?, finished_at = ?, lease_owner = NULL, "
                "lease_expires = NULL WHERE id = ?",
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
        return True

    def _replace_learned(
        self,
        run_id: int,
        controller: np.ndarray | None,
        checkpoints: dict[int, np.ndarray] | None,
        population: tuple[np.ndarray, np.ndarray] | None,
    ) -> None:
        """What a run learned, in place of what it held and of the replays of that."""
        for table in ("controllers", "replays", "checkpoint_replays", "checkpoints", "populations"):
            self.conn.execute(f"DELETE FROM {table} WHERE run_id = ?", (run_id,))
        if controller is not None:
            self.conn.execute(
                "INSERT INTO controllers (run_id, vector) VALUES (?, ?)",
                (run_id, _blob(controller)),
            )
        self.conn.executemany(
            "INSERT INTO checkpoints (run_id, evaluation, vector) VALUES (?, ?, ?)",
            [(run_id, int(n), _blob(v)) for n, v in sorted((checkpoints or {}).items())],
        )
        if population is not None:
            members, values = population
            self.conn.executemany(
                "INSERT INTO populations (run_id, member, fitness, vector) VALUES (?, ?, ?, ?)",
                [
                    (run_id, k, None if np.isnan(f) else float(f), _blob(m))
                    for k, (m, f) in enumerate(zip(members, values))
                ],
            )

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

    def controller(self, key: tuple[str, str, int]) -> np.ndarray | None:
        """What a done run learned (the ``controllers`` table), or None if it has none."""
        if not self._has_table("controllers"):
            return None
        row = self.conn.execute(
            "SELECT c.vector FROM controllers c JOIN runs r ON r.id = c.run_id "
            "WHERE r.framework = ? AND r.robot = ? AND r.repetition = ? AND r.status = 'done'",
            key,
        ).fetchone()
        return None if row is None else _vector(row[0])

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
        return {evaluation: _vector(blob) for evaluation, blob in rows}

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
        return np.stack([_vector(blob) for _, blob in rows]), fitness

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
            self._replace_learned(self._done_id(key), controller, checkpoints, population)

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
        self, integration: str
    ) -> dict[tuple[str, str, int], tuple[np.ndarray, np.ndarray]]:
        """Every done run's replays under ``integration``: (fitness, m; diverged) by draw."""
        if not self._has_table("replays"):
            return {}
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
        self, integration: str
    ) -> dict[tuple[str, str, int], tuple[float | None, int | None]]:
        """How each done run's replays under ``integration`` were started: their
        ``(noise, seed)``, or ``(None, None)`` for replays stored before those were
        recorded (draw k every hinge k × :data:`CHAOS_RAD` rad off)."""
        if not self._has_table("replays"):
            return {}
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
        self, integration: str
    ) -> dict[tuple[str, str, int, int], tuple[np.ndarray, np.ndarray, float, int]]:
        """The replays of every done run's checkpoints under ``integration``, by
        (framework, robot, repetition, evaluation): (fitness, m; diverged) by draw, and
        the ``noise`` and ``seed`` of their perturbed starts."""
        if not self._has_table("checkpoint_replays"):
            return {}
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

    def _has_table(self, name: str) -> bool:
        return bool(
            self.conn.execute(
                "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?", (name,)
            ).fetchone()
        )

    def _has_column(self, table: str, name: str) -> bool:
        return any(row[1] == name for row in self.conn.execute(f"PRAGMA table_info({table})"))

    def _done_id(self, key: tuple[str, str, int]) -> int:
        row = self.conn.execute(
            "SELECT id FROM runs WHERE framework = ? AND robot = ? AND repetition = ? "
            "AND status = 'done'",
            key,
        ).fetchone()
        if row is None:
            raise DatabaseError(f"{self.path} has no done run {'/'.join(map(str, key))}")
        return row[0]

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

    def versions(self) -> list[dict[str, str]]:
        """The distinct version sets the done runs were made with."""
        rows = self.conn.execute(
            "SELECT DISTINCT versions FROM runs WHERE status = 'done' AND versions IS NOT NULL"
        )
        return [json.loads(value) for (value,) in rows]
