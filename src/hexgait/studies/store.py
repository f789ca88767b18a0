"""The results store: one SQLite file (WAL mode), one row per scenario, keyed by a hash of its parameters and the
robot file. One column per parameter (named as in `--param`) and one per metric (named as in `hexgait walk --json`),
plus ``key``, ``status`` (ok or failed), ``error``, ``point_wall_time_s``, ``hexgait_version``,
``source_fingerprint`` (:mod:`hexgait.fingerprint`: the code that computed the row) and ``robot``. A row is reused
only by code with the same fingerprint; other rows are stale and are recomputed in place. Every finished point is
committed at once, so a sweep killed at any moment loses at most the points in flight."""

from __future__ import annotations

import os
import sqlite3
from dataclasses import fields
from pathlib import Path
from typing import Any

from hexgait.controllers.reflexes import EVENTS
from hexgait.errors import HexgaitError
from hexgait.metrics import Metrics
from hexgait.parameters import PARAMETERS
from hexgait.run_statistics import RunStatistics

_FIXED_COLUMNS = {
    "key": "TEXT PRIMARY KEY",
    "status": "TEXT NOT NULL",
    "error": "TEXT",
    "point_wall_time_s": "REAL",
    "hexgait_version": "TEXT",
    "source_fingerprint": "TEXT",
    "robot": "TEXT",
}
EXPORT_FORMATS = ("csv", "parquet")
_SQL_TYPES = {str: "TEXT", int: "INTEGER", float: "REAL"}
# Column types from the schema, not from the first value seen (which may be NULL).
_COLUMN_TYPES = {
    **{name: _SQL_TYPES[parameter.kind] for name, parameter in PARAMETERS.items()},
    **{f.name: "INTEGER" if f.type in ("bool", "int") else "REAL" for f in fields(Metrics)},
    **{f.name: "INTEGER" if f.type == "int" else "REAL" for f in fields(RunStatistics)},
    "real_time_factor": "REAL",
    **{f"reflex_{name}": "INTEGER" for name in EVENTS},
}


METRIC_COLUMNS = [f.name for f in fields(Metrics)] + [*(f.name for f in fields(RunStatistics)), "real_time_factor"]
FIXED_COLUMNS = list(_FIXED_COLUMNS)


_SQLITE_HEADER = b"SQLite format 3\x00"


class ResultsStore:
    """A results file, opened (and created if absent). A file that is not SQLite, is read-only, or holds a
    ``results`` table that is not hexgait's is refused, naming the file.

    ``read_only`` opens an existing store only to read it (an export): a file without hexgait's ``results`` table —
    empty, or someone else's database — is refused, and nothing in the file can change."""

    def __init__(self, path: Path, read_only: bool = False) -> None:
        self.path = Path(path)
        _check_file(self.path)
        if read_only:
            self._db = self._open_read_only()
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0)
            _check_columns({info[1] for info in self._db.execute("PRAGMA table_info(results)")}, self.path)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            columns = ", ".join(f'"{name}" {kind}' for name, kind in _FIXED_COLUMNS.items())
            self._db.execute(f"CREATE TABLE IF NOT EXISTS results ({columns})")
            self._add_columns(_FIXED_COLUMNS)  # a store written before a column existed
            self._db.commit()
        except sqlite3.OperationalError as exc:
            problem = "is read-only" if "readonly" in str(exc) else f"cannot be used ({exc})"
            raise HexgaitError(f"results file {str(self.path)!r} {problem}") from None
        except sqlite3.DatabaseError as exc:
            raise HexgaitError(f"results file {str(self.path)!r} is not a usable SQLite database: {exc}") from None

    def _open_read_only(self) -> sqlite3.Connection:
        columns = table_columns(self.path).get("results")
        if columns is None:
            raise HexgaitError(f"results file {str(self.path)!r} holds no 'results' table: it is not a results store")
        _check_columns(columns, self.path)
        return _read_only(self.path)

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultsStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def keys(self, status: str | None = None) -> set[str]:
        """Keys of the points stored (with the given status)."""
        if status is None:
            return {k for (k,) in self._db.execute("SELECT key FROM results")}
        return {k for (k,) in self._db.execute("SELECT key FROM results WHERE status = ?", (status,))}

    def fingerprints(self, status: str | None = None) -> dict[str, str | None]:
        """Key → source fingerprint of the points stored (with the given status)."""
        query = "SELECT key, source_fingerprint FROM results" + ("" if status is None else " WHERE status = ?")
        return dict(self._db.execute(query, () if status is None else (status,)).fetchall())

    def reusable_row(self, key: str, fingerprint: str) -> dict[str, Any] | None:
        """The row stored under ``key`` if the code with ``fingerprint`` computed it; else None."""
        row = self.row(key)
        return row if row is not None and row["source_fingerprint"] == fingerprint else None

    def write(self, row: dict[str, Any]) -> None:
        """Store one point's row, replacing any earlier row with its key, and commit."""
        self._add_columns(row)
        names = list(row)
        placeholders = ", ".join("?" for _ in names)
        quoted = ", ".join(f'"{n}"' for n in names)
        values = [int(v) if isinstance(v, bool) else v for v in row.values()]
        self._db.execute(f"INSERT OR REPLACE INTO results ({quoted}) VALUES ({placeholders})", values)
        self._db.commit()

    def row(self, key: str, columns: list[str] | None = None) -> dict[str, Any] | None:
        """The row stored under ``key``, if any: every column, or only ``columns`` (those the table lacks are None).

        A store holds the columns of every point ever written to it; a caller that needs rows independent of that
        history names its columns."""
        cursor = self._db.execute("SELECT * FROM results WHERE key = ?", (key,))
        values = cursor.fetchone()
        if values is None:
            return None
        row = dict(zip([d[0] for d in cursor.description], values, strict=True))
        return row if columns is None else {name: row.get(name) for name in columns}

    def rows(self) -> list[dict[str, Any]]:
        """Every stored row, in key order."""
        cursor = self._db.execute("SELECT * FROM results ORDER BY key")
        names = [d[0] for d in cursor.description]
        return [dict(zip(names, values, strict=True)) for values in cursor]

    def dataframe(self) -> Any:
        """The rows as a pandas DataFrame."""
        import pandas as pd

        return pd.read_sql_query("SELECT * FROM results ORDER BY key", self._db)

    def export(self, path: Path, fmt: str) -> int:
        """Write the rows as CSV or Parquet; returns how many."""
        if fmt not in EXPORT_FORMATS:
            raise HexgaitError(f"export format {fmt!r} does not exist; available: {', '.join(EXPORT_FORMATS)}")
        frame = self.dataframe()
        if fmt == "csv":
            frame.to_csv(path, index=False)
        else:
            frame.to_parquet(path, index=False)
        return len(frame)

    def _add_columns(self, row: dict[str, Any]) -> None:
        """Add the columns of ``row`` the table lacks, typed from the schema."""
        existing = {info[1] for info in self._db.execute("PRAGMA table_info(results)")}
        for name in row:
            if name not in existing:
                kind = _COLUMN_TYPES.get(name) or _FIXED_COLUMNS.get(name, "TEXT").split()[0]
                self._db.execute(f'ALTER TABLE results ADD COLUMN "{name}" {kind}')


def table_columns(path: Path) -> dict[str, set[str]]:
    """The tables of an existing SQLite file and the names of their columns, read without changing the file."""
    _check_file(path)
    db = _read_only(path)
    try:
        names = [name for (name,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")]
        quoted = {name: name.replace('"', '""') for name in names}
        return {name: {info[1] for info in db.execute(f'PRAGMA table_info("{quoted[name]}")')} for name in names}
    except sqlite3.DatabaseError as exc:
        raise HexgaitError(f"results file {str(path)!r} is not a usable SQLite database: {exc}") from None
    finally:
        db.close()


def _read_only(path: Path) -> sqlite3.Connection:
    """An existing SQLite file opened so that nothing can change it. A writable file is opened read-write but refuses
    every write (query_only), so that the last reader of a store in WAL mode removes the -wal and -shm files it
    needed; a read-only file is opened read-only."""
    if not path.exists():
        raise HexgaitError(f"results file {str(path)!r} does not exist")
    mode = "rw" if os.access(path, os.W_OK) else "ro"
    try:
        db = sqlite3.connect(f"{path.resolve().as_uri()}?mode={mode}", uri=True, timeout=30.0)
        db.execute("PRAGMA query_only = ON")
    except sqlite3.DatabaseError as exc:
        raise HexgaitError(f"results file {str(path)!r} is not a usable SQLite database: {exc}") from None
    return db


def _check_columns(columns: set[str], path: Path) -> None:
    """A ``results`` table (of these columns) already there must be hexgait's: its key and status columns."""
    if columns and not {"key", "status"} <= columns:
        shown = ", ".join(sorted(columns)[:6])
        raise HexgaitError(
            f"results file {str(path)!r} holds a 'results' table that is not hexgait's (columns {shown}…); "
            "give another --db"
        )


def _check_file(path: Path) -> None:
    """An existing path must be a SQLite file (an empty file is a new store)."""
    if not path.exists():
        return
    if path.is_dir():
        raise HexgaitError(f"results file {str(path)!r} is a directory; give a file name")
    if not path.is_file():
        raise HexgaitError(f"results file {str(path)!r} is not a regular file")
    try:
        with path.open("rb") as file:
            header = file.read(len(_SQLITE_HEADER))
    except OSError as exc:
        raise HexgaitError(f"results file {str(path)!r} cannot be read: {exc.strerror}") from None
    if header and header != _SQLITE_HEADER:
        raise HexgaitError(f"results file {str(path)!r} is not a SQLite database; give another --db")


def load_results(path: str | Path) -> Any:
    """The results of a store as a pandas DataFrame, one row per point."""
    with ResultsStore(Path(path), read_only=True) as store:
        return store.dataframe()
