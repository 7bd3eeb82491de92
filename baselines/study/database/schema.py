"""The study database's schema: its tables, the columns added since, and the check of a file.

``sqlite3 study.sqlite .schema`` shows the same.

``meta`` (key TEXT PRIMARY KEY, value TEXT): the study's settings, each value JSON:
``evaluations``, ``physics``, ``max_episode_steps``, ``episode_seconds`` (s, for the
speed), ``hyperparameters/<framework>`` (the resolved hyperparameters of every framework
ever run into it), ``body/<robot>`` (the body spec of every robot, its text: a suite file
edited after the study started is refused) and ``schema_version``; and, not a setting
(no later start is checked against it), ``projection``: what ``study run`` projected the
study to cost at its first start (:func:`baselines.study.status.projection_record`), which
the report's cost is set against. Opening a database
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
``load``           JSON, the worker's ``cores`` and its load averages (1, 5, 15 min)
                   at the run's ``start`` and ``end``; NULL in runs done before the
                   column was added (opening a database for writing adds it)
=================  ==============================================================

``evaluations`` (run_id, evaluation) PRIMARY KEY: every evaluation of a done run,
``evaluation`` counted from 1, ``timestep`` the run's environment steps at its end and
``fitness`` the xy displacement after the episode, m. The view ``evaluation_speeds``
adds the framework, robot and repetition and ``speed_cm_s = 100 * fitness /
episode_seconds`` (:func:`modbot_gym.speed_cm_s`).

``controllers`` (run_id PRIMARY KEY, vector BLOB): what a done run learned, as
little-endian float64 bytes of the policy's ``parameters_to_vector()`` after the run: a
RevDE or CMA-ES run's best controller, a PPO run's final policy. ``policy.load_from_vector``
takes it back (:meth:`~baselines.study.database.Database.controller`). Added after the
first runs of the paper's study, so older runs have none; opening a database for writing
adds the table.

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

Opening checks the file first, without writing to it: a folder, a file that is not
SQLite, a damaged one (``PRAGMA integrity_check``), an SQLite file of something else and
one of another schema version are refused with :class:`DatabaseError`, untouched.
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import numpy as np

from modbot_gym.files import RefusedFileError, refuse_link

__all__ = [
    "ADDED_COLUMNS",
    "CHAOS_RAD",
    "SCHEMA",
    "SCHEMA_VERSION",
    "SQLITE_SIDE_FILES",
    "DatabaseError",
    "SettingsMismatch",
    "check_file",
    "create_tables",
    "from_blob",
    "has_column",
    "has_table",
    "read_only_uri",
    "to_blob",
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
ADDED_COLUMNS = {
    "replays": (("noise", "REAL"), ("seed", "INTEGER")),
    "runs": (("load", "TEXT"),),
}


def from_blob(blob: bytes) -> np.ndarray:
    """A stored vector: little-endian float64 bytes."""
    return np.frombuffer(blob, dtype="<f8").copy()


def to_blob(vector: np.ndarray) -> bytes:
    """A vector as it is stored: little-endian float64 bytes."""
    return np.asarray(vector, dtype="<f8").tobytes()


class SettingsMismatch(Exception):
    """The database holds a study made with other settings; the message is one line."""


class DatabaseError(Exception):
    """The file is not a usable study database (left untouched); the message is one line."""


def read_only_uri(path: Path) -> str:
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
    names, version = _tables_and_version(path)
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


def _tables_and_version(path: Path) -> tuple[set[str], object]:
    """The names in an SQLite file's ``sqlite_master`` and its ``schema_version`` (None
    where it has none), read only, after checking that it is an undamaged SQLite file.

    Raises:
        DatabaseError: the file is compressed, not SQLite, or damaged.
    """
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
        conn = sqlite3.connect(read_only_uri(path), uri=True, timeout=30.0)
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
    return names, version


def create_tables(conn: sqlite3.Connection) -> None:
    """Make the tables of :data:`SCHEMA` that a database lacks and add the
    :data:`ADDED_COLUMNS` its tables lack (a database made before them), inside the
    caller's transaction; a new database is stamped with :data:`SCHEMA_VERSION`."""
    # One statement at a time: executescript would COMMIT the open transaction.
    for statement in filter(str.strip, SCHEMA.split(";")):
        conn.execute(statement)
    for table, columns in ADDED_COLUMNS.items():
        for name, kind in columns:
            if not has_column(conn, table, name):
                conn.execute(f"ALTER TABLE {table} ADD COLUMN {name} {kind}")
    conn.execute(
        "INSERT OR IGNORE INTO meta (key, value) VALUES ('schema_version', ?)",
        (json.dumps(SCHEMA_VERSION),),
    )


def has_table(conn: sqlite3.Connection, name: str) -> bool:
    """Whether the database has the table ``name`` (one made before it may not)."""
    return bool(
        conn.execute(
            "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?", (name,)
        ).fetchone()
    )


def has_column(conn: sqlite3.Connection, table: str, name: str) -> bool:
    """Whether ``table`` has the column ``name`` (one made before it may not)."""
    return any(row[1] == name for row in conn.execute(f"PRAGMA table_info({table})"))
