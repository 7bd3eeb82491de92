"""The study's results database: SQLite, written only by drivers, one transaction per step.

:class:`Database` is the file, opened checked (read-only for a report, else with the
tables of a database made before brought up to date); its parts are modules of their own:

=============================  ============================================================
module                         what it holds
=============================  ============================================================
:mod:`.schema`                 the tables and their columns (its docstring is the schema),
                               the columns added since the first studies, the check of a
                               file before it is opened, the stored form of a vector
:mod:`.connection`             opening, the transactions, the look-ups every part shares
:mod:`.runs`                   the runs table: the plan, the drivers' leases on runs, the
                               runs done and failed (:class:`RunRecord`)
:mod:`.learned`                what the done runs learned (controllers, checkpoints,
                               populations) and its replays
=============================  ============================================================

:class:`Database` itself adds the study's settings, the ``meta`` table
(:meth:`Database.settings`, :meth:`Database.check_settings`).
"""

from __future__ import annotations

import json
from typing import Any

from baselines.study.database.learned import Integrations, LearnedTables
from baselines.study.database.runs import RunRecord, RunTable, driver_id
from baselines.study.database.schema import (
    ADDED_COLUMNS,
    CHAOS_RAD,
    SCHEMA,
    SCHEMA_VERSION,
    SQLITE_SIDE_FILES,
    DatabaseError,
    SettingsMismatch,
    check_file,
)

__all__ = [
    "ADDED_COLUMNS",
    "CHAOS_RAD",
    "SCHEMA",
    "SCHEMA_VERSION",
    "SQLITE_SIDE_FILES",
    "Database",
    "DatabaseError",
    "Integrations",
    "RunRecord",
    "SettingsMismatch",
    "check_file",
    "driver_id",
]


class Database(RunTable, LearnedTables):
    """The study's SQLite file; :mod:`baselines.study.database.schema` is its schema.

    Args:
        path: the file, created with the schema if it does not exist.
        readonly: open it without ever writing to it (a report); it must hold a study.

    Raises:
        DatabaseError: the file is not a usable study database (left untouched).
    """

    def __enter__(self) -> Database:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def settings(self) -> dict[str, Any]:
        """Every meta entry, decoded."""
        rows = self.conn.execute("SELECT key, value FROM meta ORDER BY key")
        return {key: json.loads(value) for key, value in rows}

    def keep_projection(self, projection: dict[str, Any]) -> None:
        """Store ``projection`` as the ``projection`` meta entry unless one is there (the
        study's first start made it). Not a setting: no later start is checked
        against it."""
        with self.transaction():
            self.conn.execute(
                "INSERT OR IGNORE INTO meta (key, value) VALUES ('projection', ?)",
                (json.dumps(projection),),
            )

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
