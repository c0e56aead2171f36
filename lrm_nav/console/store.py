"""The console's transports: the queue and the history, kept in SQLite (WAL) so a crash or a restart of the
console loses none of them. No ROS here: the console's dispatcher and its API both go through this."""

from __future__ import annotations

import csv
import io
import sqlite3
import threading
import time
from dataclasses import asdict, dataclass, fields
from pathlib import Path

# The states of a transport (docs/INTERFACES.md, "Dispatch console"); the last three are final.
QUEUED, ACTIVE, REACHED, ABORTED, CANCELLED = "queued", "active", "reached", "aborted", "cancelled"
STATES = (QUEUED, ACTIVE, REACHED, ABORTED, CANCELLED)
FINAL = (REACHED, ABORTED, CANCELLED)
MAX_PRIORITY = 9  # priority 0 (routine) .. 9; higher goes first, then first come


@dataclass
class Transport:
    id: int
    origin: str
    destination: str
    priority: int
    patient: str
    state: str
    reason: str
    created: float  # unix time (s)
    started: float | None
    ended: float | None
    leg: str  # what the chair is doing for it: "" (queued), "to pickup", "boarding", "to destination", "done"
    contacts: int  # contacts the simulation counted while it was active (none off a simulation)
    safety_stops: int  # protective stops the safety monitor began while it was active

    def as_json(self) -> dict:
        """The API's shape: ``from`` and ``to`` as INTERFACES.md names them."""
        out = asdict(self)
        out["from"], out["to"] = out.pop("origin"), out.pop("destination")
        return out


_COLUMNS = [f.name for f in fields(Transport)]
_SCHEMA = """
CREATE TABLE IF NOT EXISTS transports (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    origin TEXT NOT NULL, destination TEXT NOT NULL, priority INTEGER NOT NULL, patient TEXT NOT NULL,
    state TEXT NOT NULL, reason TEXT NOT NULL, created REAL NOT NULL, started REAL, ended REAL,
    leg TEXT NOT NULL, contacts INTEGER NOT NULL, safety_stops INTEGER NOT NULL
);
CREATE INDEX IF NOT EXISTS transports_by_state ON transports (state);
CREATE TABLE IF NOT EXISTS flags (name TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


class QueueFull(Exception):
    pass


class TransportStore:
    """The queue (priority, then first come) and the history, in one SQLite file in WAL mode; every change is
    committed at once (synchronous=FULL: a power cut loses no committed request). Thread-safe: the API and
    the dispatcher share it."""

    def __init__(self, path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(str(self.path), check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.executescript(_SCHEMA)

    def close(self) -> None:
        with self._lock:
            self._db.close()

    def _rows(self, sql: str, args=()) -> list[Transport]:
        with self._lock:
            rows = self._db.execute(f"SELECT {', '.join(_COLUMNS)} FROM transports {sql}", args).fetchall()
        return [Transport(*row) for row in rows]

    def _write(self, sql: str, args=()) -> int:
        with self._lock:
            return self._db.execute(sql, args).rowcount

    def add(self, origin: str, destination: str, priority: int = 0, patient: str = "",
            max_queued: int | None = None) -> Transport:
        """Queue a transport; ``max_queued``: refuse (QueueFull) when that many already wait."""
        with self._lock:
            if max_queued is not None:
                waiting = self._db.execute("SELECT COUNT(*) FROM transports WHERE state = ?", (QUEUED,)).fetchone()[0]
                if waiting >= max_queued:
                    raise QueueFull(f"the queue is full ({waiting} waiting)")
            cursor = self._db.execute(
                "INSERT INTO transports (origin, destination, priority, patient, state, reason, created, leg, "
                "contacts, safety_stops) VALUES (?, ?, ?, ?, ?, '', ?, '', 0, 0)",
                (origin, destination, int(priority), patient, QUEUED, time.time()))
            new_id = cursor.lastrowid
        return self.get(new_id)

    def flag(self, name: str, value: str | None = None) -> str | None:
        """A small setting that must outlive the console (``value`` sets it, "" clears it); its value."""
        with self._lock:
            if value is not None:
                self._db.execute("INSERT INTO flags (name, value) VALUES (?, ?) ON CONFLICT(name) DO UPDATE "
                                 "SET value = excluded.value", (name, value))
                return value
            row = self._db.execute("SELECT value FROM flags WHERE name = ?", (name,)).fetchone()
        return row[0] if row else None

    def get(self, transport_id: int) -> Transport | None:
        rows = self._rows("WHERE id = ?", (int(transport_id),))
        return rows[0] if rows else None

    def queue(self) -> list[Transport]:
        """The transports waiting, in the order they will go: priority, then first come."""
        return self._rows("WHERE state = ? ORDER BY priority DESC, id ASC", (QUEUED,))

    def active(self) -> Transport | None:
        rows = self._rows("WHERE state = ? ORDER BY id ASC", (ACTIVE,))
        return rows[0] if rows else None

    def history(self, limit: int | None = None) -> list[Transport]:
        """Every transport, newest first (``limit``: only that many)."""
        return self._rows("ORDER BY id DESC" + (" LIMIT ?" if limit else ""), (int(limit),) if limit else ())

    def start(self, transport_id: int) -> bool:
        """Queued -> active (to its pickup); False if it was no longer queued (cancelled meanwhile)."""
        return self._write("UPDATE transports SET state = ?, started = ?, leg = 'to pickup' WHERE id = ? AND state = ?",
                           (ACTIVE, time.time(), int(transport_id), QUEUED)) == 1

    def set_leg(self, transport_id: int, leg: str) -> None:
        self._write("UPDATE transports SET leg = ? WHERE id = ? AND state = ?", (leg, int(transport_id), ACTIVE))

    def finish(self, transport_id: int, state: str, reason: str) -> bool:
        """An active or queued transport to a final ``state`` with its ``reason``; False if it had ended."""
        if state not in FINAL:
            raise ValueError(f"{state!r} is not a final state ({', '.join(FINAL)})")
        return self._write("UPDATE transports SET state = ?, reason = ?, ended = ?, leg = 'done' "
                           "WHERE id = ? AND state IN (?, ?)",
                           (state, reason, time.time(), int(transport_id), QUEUED, ACTIVE)) == 1

    def count(self, transport_id: int, contacts: int = 0, safety_stops: int = 0) -> None:
        """Add contacts and protective stops seen while the transport was active."""
        self._write("UPDATE transports SET contacts = contacts + ?, safety_stops = safety_stops + ? WHERE id = ?",
                    (int(contacts), int(safety_stops), int(transport_id)))

    def csv(self) -> str:
        """The history as CSV, oldest first, with a header row."""
        out = io.StringIO()
        writer = csv.writer(out)
        names = ["id", "from", "to", *[c for c in _COLUMNS if c not in ("id", "origin", "destination")]]
        writer.writerow(names)
        for t in reversed(self.history()):
            row = t.as_json()
            writer.writerow([_cell(row[n]) for n in names])
        return out.getvalue()


def _cell(value):
    """A CSV cell a spreadsheet will not run: text starting as a formula is quoted as text (OWASP)."""
    if isinstance(value, str) and value[:1] in ("=", "+", "-", "@", "\t", "\r"):
        return "'" + value
    return value
