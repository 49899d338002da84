"""The study store: one SQLite database in the study folder (`study.sqlite`).

Each finished case is written in its own transaction, keyed by its case key (a hash of the
case's resolved scene, the content of its rule file and the code version), so a study killed
at any moment loses at most the cases in flight, and a rerun skips every case already stored.

The store is checked when it is opened. A file that is not an SQLite database, or fails
SQLite's `PRAGMA integrity_check`, is refused with one message that gives the remedy (run
the study with `--fresh`); nothing in it is used or changed. Each stored case carries a
checksum (SHA-256 of its key and record); a case whose record no longer matches it (edited, or
damaged in a way SQLite cannot see) is removed, so the study computes it again, with a note on
stderr. The checksum catches changes, not forgery: it is computed from the record alone. Cases
stored before checksums existed get theirs when the store is first opened.
"""
from __future__ import annotations

import hashlib
import json
import sqlite3
import sys
import time
from pathlib import Path

from ..errors import InputError, Location, Problem

SCHEMA = """
CREATE TABLE IF NOT EXISTS cases (
    key TEXT PRIMARY KEY,
    outcome TEXT NOT NULL,
    result TEXT NOT NULL,
    scene TEXT NOT NULL,
    overrides TEXT NOT NULL,
    finished REAL NOT NULL,
    checksum TEXT
);
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
"""
SQLITE_HEADER = b"SQLite format 3\x00"


def record_checksum(key: str, outcome: str, result: str, scene: str, overrides: str) -> str:
    """SHA-256 of a stored case's key and record, as stored (text)."""
    h = hashlib.sha256()
    for part in (key, outcome, result, scene, overrides):
        b = str(part).encode("utf-8", "surrogatepass")
        h.update(len(b).to_bytes(8, "little"))
        h.update(b)
    return h.hexdigest()


class DamagedStore(InputError):
    """The study store cannot be used; the message says to rerun with --fresh."""


class Store:
    def __init__(self, path: str | Path, *, note=None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.note = note or (lambda m: print(m, file=sys.stderr))
        self.recomputed: list[str] = []   # keys whose stored record failed its checksum
        self._check_header()
        self.db = None
        try:
            self.db = sqlite3.connect(str(self.path), timeout=30.0)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            rows = self.db.execute("PRAGMA integrity_check").fetchall()
            if [r[0] for r in rows] != ["ok"]:
                raise self._damaged("SQLite's integrity check reports " + "; ".join(str(r[0]) for r in rows[:3]))
            with self.db:
                self.db.executescript(SCHEMA)
                columns = {r[1] for r in self.db.execute("PRAGMA table_info(cases)")}
                if "checksum" not in columns:  # a store written before checksums
                    self.db.execute("ALTER TABLE cases ADD COLUMN checksum TEXT")
            self._verify()
        except sqlite3.DatabaseError as e:
            self._close_quietly()
            raise self._damaged(f"SQLite: {e}") from None
        except InputError:
            self._close_quietly()
            raise

    def _damaged(self, why: str) -> DamagedStore:
        from ..limits import excerpt
        return DamagedStore(Problem(Location(str(self.path)), f"the study store is damaged ({excerpt(why, 160)}); "
                                    "its cases cannot be trusted: run the study again with --fresh to start it over "
                                    "(the stored cases and references are deleted and computed again)"))

    def _check_header(self) -> None:
        try:
            with open(self.path, "rb") as fh:
                head = fh.read(len(SQLITE_HEADER))
        except FileNotFoundError:
            return
        except OSError as e:
            raise self._damaged(f"cannot read it: {e.strerror}") from None
        if head and head != SQLITE_HEADER:
            raise self._damaged("it is not an SQLite database")

    def _close_quietly(self) -> None:
        if self.db is not None:
            try:
                self.db.close()
            except sqlite3.Error:
                pass

    def _verify(self) -> None:
        """Give legacy cases their checksum; remove (to recompute) those that fail theirs."""
        bad, legacy = [], []
        for key, outcome, result, scene, overrides, checksum in self.db.execute(
                "SELECT key, outcome, result, scene, overrides, checksum FROM cases"):
            good = record_checksum(key, outcome, result, scene, overrides)
            if checksum is None:
                legacy.append((good, key))
                continue
            ok = checksum == good
            if ok:
                try:
                    json.loads(result)
                    json.loads(overrides)
                except ValueError:
                    ok = False
            if not ok:
                bad.append(key)
        with self.db:
            self.db.executemany("UPDATE cases SET checksum = ? WHERE key = ?", legacy)
            self.db.executemany("DELETE FROM cases WHERE key = ?", [(k,) for k in bad])
        self.recomputed = bad
        if bad:
            from ..limits import excerpt
            shown = ", ".join(excerpt(k, 16) for k in bad[:5]) + (" ..." if len(bad) > 5 else "")
            self.note(f"note: {self.path}: the stored record of {len(bad)} case(s) does not match its checksum "
                      f"(changed since it was written: {shown}); computing them again")

    def close(self) -> None:
        self._close_quietly()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def keys(self) -> set[str]:
        return {k for (k,) in self.db.execute("SELECT key FROM cases")}

    def put(self, key: str, result: dict, scene: str, overrides) -> None:
        """Store one finished case (one transaction). A key already stored is left as it is."""
        outcome, text, over = result.get("outcome", "failed"), json.dumps(result, allow_nan=False), \
            json.dumps(list(overrides))
        with self.db:
            self.db.execute("INSERT OR IGNORE INTO cases (key, outcome, result, scene, overrides, finished, checksum) "
                            "VALUES (?, ?, ?, ?, ?, ?, ?)",
                            (key, outcome, text, scene, over, time.time(),
                             record_checksum(key, outcome, text, scene, over)))

    def get(self, key: str) -> dict | None:
        row = self.db.execute("SELECT result FROM cases WHERE key = ?", (key,)).fetchone()
        return json.loads(row[0]) if row else None

    def results(self) -> dict[str, dict]:
        return {k: json.loads(r) for k, r in self.db.execute("SELECT key, result FROM cases")}

    def finished_times(self) -> dict[str, float]:
        return dict(self.db.execute("SELECT key, finished FROM cases"))

    def set_meta(self, name: str, value) -> None:
        with self.db:
            self.db.execute("INSERT OR REPLACE INTO meta (name, value) VALUES (?, ?)", (name, json.dumps(value)))

    def meta(self, name: str, default=None):
        row = self.db.execute("SELECT value FROM meta WHERE name = ?", (name,)).fetchone()
        return json.loads(row[0]) if row else default

    # -- costs: each case's stepper timed alone in the quiet pass after the cases ran (studycost) --
    _COSTS = "CREATE TABLE IF NOT EXISTS costs (key TEXT PRIMARY KEY, cost TEXT NOT NULL)"

    def put_cost(self, key: str, cost: dict) -> None:
        """Store one case's quiet-pass cost (one transaction)."""
        with self.db:
            self.db.execute(self._COSTS)
            self.db.execute("INSERT OR REPLACE INTO costs (key, cost) VALUES (?, ?)",
                            (key, json.dumps(cost, allow_nan=False)))

    def costs(self) -> dict[str, dict]:
        with self.db:
            self.db.execute(self._COSTS)
        return {k: json.loads(c) for k, c in self.db.execute("SELECT key, cost FROM costs")}
