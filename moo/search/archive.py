"""The SQLite archive of a run: every evaluation as it completes, a checkpoint per generation.

``out/evaluations.sqlite`` holds

* ``meta(key, value)``: the run's configuration (JSON values);
* ``evaluations``: one row per design: its id (the design's number, in the order the search
  first asked for it), its key (the canonical x as hex float64 bytes), x,
  the decoded design, the objectives in their natural sense, F (minimised), G, the breakdown
  per (mannequin, task) as JSON, seconds, the generation that first asked for it, a time stamp;
* ``generations``: the population after each generation (X, F) and its wall time;
* ``failures``: one row per design whose evaluation raised in the study's code: its key, x, the
  decoded design, the message and the traceback (:mod:`moo.search.faults`);
* ``events``: what happened to the run itself: a worker that died, an interrupt.

Each row is committed on its own, so a killed run loses at most the evaluations in flight.

The archive is data, checked before use. ``meta`` records ``format`` (``FORMAT``); opening an
archive for writing first checks it on a read-only connection (SQLite's ``quick_check``, the
tables and columns of the schema, the format) and refuses a damaged one with a message that
names the damage and what is still readable, so a damaged archive is never written to.
Readers (:func:`read_snapshot`) open it read-only (``file:...?mode=ro``) and read meta,
evaluations and generations in one read transaction: a consistent snapshot while a run writes
(SQLite's WAL isolates readers from the writer).
"""

from __future__ import annotations

import json
import os
import sqlite3
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kinematics.errors import InputError, fail

from ..folder import check_entry

if TYPE_CHECKING:
    from ..study import DesignResult
    from .faults import DesignFailure

ARCHIVE = "evaluations.sqlite"   # the archive's file name in a results folder
FORMAT = "cedo-archive/1"        # meta["format"]: the schema this module reads and writes

SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS evaluations (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    x_key TEXT UNIQUE NOT NULL,
    generation INTEGER NOT NULL,
    x TEXT NOT NULL,
    design TEXT NOT NULL,
    objectives TEXT NOT NULL,
    F TEXT NOT NULL,
    G TEXT NOT NULL,
    breakdown TEXT NOT NULL,
    seconds REAL NOT NULL,
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS generations (
    generation INTEGER PRIMARY KEY,
    X TEXT NOT NULL,
    F TEXT NOT NULL,
    n_evaluations INTEGER NOT NULL,
    seconds REAL NOT NULL,
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS failures (
    x_key TEXT PRIMARY KEY,
    generation INTEGER NOT NULL,
    x TEXT NOT NULL,
    design TEXT NOT NULL,
    message TEXT NOT NULL,
    traceback TEXT NOT NULL,
    seconds REAL NOT NULL,
    created REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS events (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    created REAL NOT NULL,
    generation INTEGER NOT NULL,
    kind TEXT NOT NULL,
    detail TEXT NOT NULL,
    n_designs INTEGER NOT NULL
);
"""

# The tables and columns an archive of FORMAT must hold (others may be added beside them).
REQUIRED = {
    "meta": ("key", "value"),
    "evaluations": ("id", "x_key", "generation", "x", "design", "objectives", "F", "G", "breakdown", "seconds",
                    "created"),
    "generations": ("generation", "X", "F", "n_evaluations", "seconds", "created"),
    "failures": ("x_key", "generation", "x", "design", "message", "traceback", "seconds", "created"),
    "events": ("id", "created", "generation", "kind", "detail", "n_designs"),
}


def x_key(x: np.ndarray) -> str:
    """The identity of a canonical design vector: its float64 bytes in hex."""
    return np.ascontiguousarray(x, dtype=np.float64).tobytes().hex()


class Archive:
    """An open archive; use as a context manager or call :meth:`close`.

    Parameters
    ----------
    path : the sqlite file (created with its folder if missing)
    """

    @classmethod
    def over(cls, path: Path, db: sqlite3.Connection) -> Archive:
        """An archive object reading through a connection the caller opened (and closes): the
        read-only snapshot's, inside its own transaction."""
        self = cls.__new__(cls)          # not __init__: it would open (and may create) the file
        self.path, self._db = path, db
        return self

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        check_files(self.path)                # never a link, never a device: sqlite would follow it
        fresh = not self.path.exists() or self.path.stat().st_size == 0 or _no_tables(self.path)
        if not fresh:
            check_archive(self.path)          # read-only: a damaged archive is never opened for writing
        try:
            self._db = sqlite3.connect(self.path, timeout=30.0)
            self._db.execute("PRAGMA journal_mode=WAL")
            if fresh:       # the schema and its format in one transaction: never a schema without a format
                self._db.executescript("BEGIN;\n" + SCHEMA + "INSERT OR IGNORE INTO meta (key, value) VALUES "
                                       f"('format', '{json.dumps(FORMAT)}');\nCOMMIT;")
            else:           # tables a newer schema adds beside the required ones
                self._db.executescript(SCHEMA)
        except sqlite3.DatabaseError as exc:
            raise damaged(self.path, f"SQLite cannot use it ({exc})") from None

    def __enter__(self) -> Archive:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    # ---------------------------------------------------------------- meta
    def set_meta(self, **values: object) -> None:
        """Store settings of the run by name (JSON values), replacing earlier ones."""
        with self._db:
            self._db.executemany("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)",
                                 [(k, json.dumps(v)) for k, v in values.items()])

    def meta(self) -> dict:
        return {str(k): _json(v, "meta", "value") for k, v in self._db.execute("SELECT key, value FROM meta")}

    # ---------------------------------------------------------------- evaluations
    def put(self, generation: int, result: DesignResult, number: int | None = None) -> None:
        """Store one ``moo.study.DesignResult`` (ignored if that design is already stored).

        ``number``: its id, the design's number in the run (``moo.search.problem.Evaluator``
        numbers designs in the order the search asks for them, so that ids do not depend on
        which worker finished first); None, or an id another design holds (an archive written
        before designs were numbered): the next free id."""
        columns = ("x_key, generation, x, design, objectives, F, G, breakdown, seconds, created")
        values = (x_key(result.x), int(generation), json.dumps(result.x.tolist()), json.dumps(result.design),
                  json.dumps(result.evaluation.objectives()), json.dumps(result.F.tolist()),
                  json.dumps(result.G.tolist()), json.dumps([c.as_dict() for c in result.evaluation.cases]),
                  float(result.seconds), time.time())
        with self._db:
            stored = 0
            if number is not None:
                stored = self._db.execute(f"INSERT OR IGNORE INTO evaluations (id, {columns}) VALUES "
                                          f"(?, {', '.join('?' * len(values))})", (int(number), *values)).rowcount
            if not stored:
                self._db.execute(f"INSERT OR IGNORE INTO evaluations ({columns}) VALUES "
                                 f"({', '.join('?' * len(values))})", values)

    def lookup(self, keys: Iterable[str]) -> dict:
        """The stored (F, G) of the designs among ``keys``: {key: (F, G)}."""
        keys = list(keys)
        out = {}
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            rows = self._db.execute(
                f"SELECT x_key, F, G FROM evaluations WHERE x_key IN ({','.join('?' * len(chunk))})", chunk)
            for k, F, G in rows:
                try:
                    out[k] = (_floats(_json(F, "evaluations", "F")), _floats(_json(G, "evaluations", "G")))
                except _NotJson as exc:
                    raise damaged(self.path, str(exc)) from None
        return out

    def evaluations(self) -> list[dict]:
        """Every stored evaluation, in the order they were stored."""
        cols = ("id", "x_key", "generation", "x", "design", "objectives", "F", "G", "breakdown", "seconds", "created")
        rows = self._db.execute(f"SELECT {', '.join(cols)} FROM evaluations ORDER BY id")
        out = []
        for row in rows:
            d = dict(zip(cols, row, strict=True))
            for key in ("x", "design", "objectives", "F", "G", "breakdown"):
                d[key] = _json(d[key], "evaluations", key)
            out.append(d)
        return out

    def count(self) -> int:
        return int(self._db.execute("SELECT COUNT(*) FROM evaluations").fetchone()[0])

    # ---------------------------------------------------------------- generations
    def checkpoint(self, generation: int, X: np.ndarray, F: np.ndarray, n_evaluations: int, seconds: float) -> None:
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO generations (generation, X, F, n_evaluations, seconds, created) "
                "VALUES (?, ?, ?, ?, ?, ?)",
                (int(generation), json.dumps(np.asarray(X).tolist()), json.dumps(np.asarray(F).tolist()),
                 int(n_evaluations), float(seconds), time.time()))

    def generations(self) -> list[dict]:
        rows = self._db.execute("SELECT generation, X, F, n_evaluations, seconds FROM generations ORDER BY generation")
        return [{"generation": g, "X": _json(X, "generations", "X"), "F": _json(F, "generations", "F"),
                 "n_evaluations": n, "seconds": s}
                for g, X, F, n, s in rows]

    # ---------------------------------------------------------------- failures and events
    def put_failure(self, generation: int, failure: DesignFailure) -> None:
        """Store a design whose evaluation raised (replacing an earlier failure of that design)."""
        with self._db:
            self._db.execute(
                "INSERT OR REPLACE INTO failures (x_key, generation, x, design, message, traceback, seconds, created) "
                "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                (x_key(failure.x), int(generation), json.dumps(np.asarray(failure.x).tolist()),
                 json.dumps(failure.design), failure.message, failure.traceback, float(failure.seconds), time.time()))

    def forget_failure(self, key: str) -> None:
        """Drop the failure of one design (it was evaluated again and succeeded)."""
        with self._db:
            self._db.execute("DELETE FROM failures WHERE x_key = ?", (key,))

    def failed(self, keys: Iterable[str]) -> set:
        """The keys among ``keys`` of designs stored as failed."""
        keys = list(keys)
        out = set()
        for i in range(0, len(keys), 500):
            chunk = keys[i:i + 500]
            rows = self._db.execute(f"SELECT x_key FROM failures WHERE x_key IN ({','.join('?' * len(chunk))})",
                                    chunk)
            out.update(k for (k,) in rows)
        return out

    def failures(self) -> list[dict]:
        """Every stored failure, oldest first: x_key, generation, x, design, message, traceback, seconds."""
        cols = ("x_key", "generation", "x", "design", "message", "traceback", "seconds")
        rows = self._db.execute(f"SELECT {', '.join(cols)} FROM failures ORDER BY created, x_key")
        out = []
        for row in rows:
            d = dict(zip(cols, row, strict=True))
            d["x"], d["design"] = _json(d["x"], "failures", "x"), _json(d["design"], "failures", "design")
            out.append(d)
        return out

    def add_event(self, generation: int, kind: str, detail: str, n_designs: int = 0) -> None:
        """Record something that happened to the run (e.g. kind "worker_died", detail "SIGKILL",
        the number of designs evaluated again because of it)."""
        with self._db:
            self._db.execute("INSERT INTO events (created, generation, kind, detail, n_designs) VALUES (?, ?, ?, ?, ?)",
                             (time.time(), int(generation), str(kind), str(detail), int(n_designs)))

    def events(self) -> list[dict]:
        """Every recorded event, oldest first: created, generation, kind, detail, n_designs."""
        cols = ("created", "generation", "kind", "detail", "n_designs")
        rows = self._db.execute(f"SELECT {', '.join(cols)} FROM events ORDER BY id")
        return [dict(zip(cols, row, strict=True)) for row in rows]

# --------------------------------------------------------------------------- checking and reading
def check_files(path: Path) -> None:
    """Refuse an archive whose file (or its -wal, -shm, -journal) is a symlink or not a regular
    file (``moo.folder.check_entry``): SQLite would open the link's target."""
    for suffix in ("", "-wal", "-shm", "-journal"):
        check_entry(Path(str(path) + suffix))


def _json(value: object, table: str, column: str) -> object:
    """A JSON column's value; a value that is not JSON text is damage, said in one line."""
    if not isinstance(value, str):
        raise _NotJson(f"its table {table!r} holds a {type(value).__name__} in the JSON column {column!r}")
    try:
        return json.loads(value)
    except (ValueError, RecursionError):
        raise _NotJson(f"its table {table!r} holds text that is not JSON in the column {column!r}") from None


def _floats(value: object) -> np.ndarray:
    """A JSON vector of finite numbers as float64 (else :class:`_NotJson`)."""
    if not isinstance(value, list) or len(value) > 10_000 or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise _NotJson("its table 'evaluations' holds an F or G that is not a list of numbers")
    out = np.array(value, dtype=float)
    if not np.all(np.isfinite(out)):
        raise _NotJson("its table 'evaluations' holds an F or G that is not finite (NaN or infinite)")
    return out


class _NotJson(Exception):
    """A JSON column of the archive that does not hold JSON (turned into the damage InputError)."""


def _connect_read_only(path: Path) -> sqlite3.Connection:
    """A read-only connection (``mode=ro``); ``immutable=1`` where the folder cannot be written
    (a received folder on read-only media: no -shm file can be made there)."""
    uri = Path(path).resolve().as_uri()
    try:
        db = sqlite3.connect(f"{uri}?mode=ro", uri=True, timeout=30.0)
        db.execute("SELECT 1 FROM sqlite_master LIMIT 1").fetchall()
        return db
    except sqlite3.OperationalError:
        if os.access(Path(path).parent, os.W_OK):
            raise
        return sqlite3.connect(f"{uri}?immutable=1", uri=True, timeout=30.0)


_OTHER_FORMAT = "other format: "    # marks a sound archive of another format (not damage)


def _no_tables(path: Path) -> bool:
    """A database with no table at all: a run killed between creating the file and its schema."""
    try:
        db = _connect_read_only(path)
        try:
            return db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0] == 0
        finally:
            db.close()
    except sqlite3.DatabaseError:
        return False


def _damage(db: sqlite3.Connection) -> str | None:
    """What is wrong with an open archive, or None: SQLite's quick_check, the schema, the format."""
    try:
        problems = [row[0] for row in db.execute("PRAGMA quick_check(3)") if row[0] != "ok"]
    except sqlite3.DatabaseError as exc:
        return f"SQLite cannot read it ({exc})"
    if problems:
        text = " ".join(" ".join(problems).split())
        return "SQLite's quick_check found damage (" + (text if len(text) <= 200 else text[:197] + "...") + ")"
    return _schema_damage(db)


def _schema_damage(db: sqlite3.Connection) -> str | None:
    tables = {name for (name,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
    if "meta" not in tables:
        return "its table 'meta' is missing"
    # The format first: an archive of an earlier cedo lacks tables by design, it is not damaged.
    row = db.execute("SELECT value FROM meta WHERE key = 'format'").fetchone()
    try:
        found = None if row is None else json.loads(row[0])
    except ValueError:
        found = row[0]
    if found != FORMAT:
        what = ("records no format (an archive written by cedo before its archives had one)" if found is None
                else f"is in the format {found!r}")
        return f"{_OTHER_FORMAT}it {what}, and this cedo reads and writes {FORMAT!r}"
    for table, columns in REQUIRED.items():
        if table not in tables:
            return f"its table {table!r} is missing"
        have = {row[1] for row in db.execute(f"PRAGMA table_info({table})")}
        missing = [c for c in columns if c not in have]
        if missing:
            return f"its table {table!r} lacks the columns {', '.join(missing)}"
    return None


def readable_evaluations(path: str | Path) -> int:
    """How many evaluations of an archive can still be read, row by row (0 if none can)."""
    n = 0
    try:
        db = _connect_read_only(Path(path))
    except sqlite3.DatabaseError:
        return 0
    try:
        for _ in db.execute("SELECT id, x, F, G FROM evaluations"):
            n += 1
    except sqlite3.DatabaseError:
        pass
    finally:
        db.close()
    return n


def damaged(path: Path, damage: str) -> InputError:
    """The error for a damaged archive: what is wrong, that nothing was written, what can be saved."""
    n = readable_evaluations(path)
    saved = (f"{n} of its evaluations can still be read (its table 'evaluations'): keep a copy of the folder, and "
             "run again with another --out" if n else "No evaluation can be read from it: run again with another --out")
    what = (f"is not an archive cedo can use: {damage[len(_OTHER_FORMAT):]}" if damage.startswith(_OTHER_FORMAT)
            else f"is damaged: {damage}")
    return fail("archive", str(path), f"{what}; cedo wrote nothing to it. {saved}")


def check_archive(path: str | Path) -> None:
    """Raise the damage InputError unless ``path`` is a sound archive of ``FORMAT`` (read-only)."""
    path = Path(path)
    try:
        db = _connect_read_only(path)
    except sqlite3.DatabaseError as exc:
        raise damaged(path, f"SQLite cannot open it ({exc})") from None
    try:
        damage = _damage(db)
    except sqlite3.DatabaseError as exc:
        damage = f"SQLite cannot read it ({exc})"
    finally:
        db.close()
    if damage is not None:
        raise damaged(path, damage)


@dataclass(frozen=True)
class Snapshot:
    """An archive as it was at one moment: meta, every evaluation, generation, failure and event."""

    meta: dict
    evaluations: list
    generations: list
    failures: list
    events: list


def read_snapshot(path: str | Path, *, rows: bool = True) -> Snapshot:
    """Read an archive without writing or locking anything: meta, evaluations and generations
    in one read transaction, so that a run writing meanwhile cannot show half of a generation.

    ``rows=False`` reads the meta only. A damaged archive raises the damage InputError.
    """
    path = Path(path)
    check_files(path)
    try:
        db = _connect_read_only(path)
    except sqlite3.DatabaseError as exc:
        raise damaged(path, f"SQLite cannot open it ({exc})") from None
    db.isolation_level = None              # transactions by hand: one BEGIN .. COMMIT for the snapshot
    try:
        db.execute("BEGIN")
        damage = _schema_damage(db)
        if damage is not None:
            raise damaged(path, damage)
        reader = Archive.over(path, db)
        snapshot = Snapshot(reader.meta(), reader.evaluations() if rows else [],
                            reader.generations() if rows else [], reader.failures() if rows else [],
                            reader.events() if rows else [])
        db.execute("COMMIT")
    except sqlite3.DatabaseError as exc:
        raise damaged(path, f"SQLite cannot read it ({exc})") from None
    except _NotJson as exc:
        raise damaged(path, str(exc)) from None
    finally:
        db.close()
    return snapshot
