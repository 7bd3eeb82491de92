"""The connection to a study database that every part of :class:`~baselines.study.database.
Database` shares: opening (checked, read-only or with the schema brought up to date), one
transaction per step, and the look-ups of tables and done runs."""

from __future__ import annotations

import sqlite3
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from baselines.study.database.schema import (
    DatabaseError,
    check_file,
    create_tables,
    has_column,
    has_table,
    read_only_uri,
)

__all__ = ["Connection"]


class Connection:
    """An open study database (:func:`~baselines.study.database.schema.check_file` first).

    Args:
        path: the file, created with the schema if it does not exist.
        readonly: open it without ever writing to it (it must hold a study).
    """

    def __init__(self, path: str | Path, *, readonly: bool = False):
        self.path = Path(path)
        check_file(self.path, must_hold_study=readonly)
        if readonly:  # the report: never a write, not even the journal mode
            uri = read_only_uri(self.path)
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
            create_tables(self.conn)

    def close(self) -> None:
        self.conn.close()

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

    def _has_table(self, name: str) -> bool:
        return has_table(self.conn, name)

    def _has_column(self, table: str, name: str) -> bool:
        return has_column(self.conn, table, name)

    def _done_id(self, key: tuple[str, str, int]) -> int:
        """The id of a done run.

        Raises:
            DatabaseError: the study has no such done run.
        """
        row = self.conn.execute(
            "SELECT id FROM runs WHERE framework = ? AND robot = ? AND repetition = ? "
            "AND status = 'done'",
            key,
        ).fetchone()
        if row is None:
            raise DatabaseError(f"{self.path} has no done run {'/'.join(map(str, key))}")
        return row[0]
