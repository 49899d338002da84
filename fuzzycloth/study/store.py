"""The study store: one SQLite database in the study folder (`study.sqlite`).

Each finished case is written in its own transaction, keyed by its case key (a hash of the
case's resolved scene, the content of its rule file and the code version), so a study killed
at any moment loses at most the cases in flight, and a rerun skips every case already stored.

The store is checked when it is opened. It (and SQLite's side files beside it) must be a
regular file or missing: a symbolic link is refused (it would send the writes out of the study
folder), and so is a FIFO or device (opening it would hang), before anything is opened. A file
that is not an SQLite database, or fails SQLite's `PRAGMA integrity_check`, is refused with one
message that gives the remedy (run the study with `--fresh`); nothing in it is used or changed.
Each stored case carries a signature of its key and record (`fuzzycloth.signing`: an HMAC with
this install's secret key), so a record edited since it was written, even with its checksum
recomputed, is detected: such a case, and one with no signature (a store written before
signatures, or by another install), is removed, so the study computes it again, with a note on
stderr of how many.
"""
from __future__ import annotations

import json
import os
import sqlite3
import sys
import time
from pathlib import Path

from ..errors import InputError, Location, Problem
from .. import signing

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


#: SQLite's files beside a database NAME: each is written through like the database itself
SIDE_FILES = ("-wal", "-shm", "-journal")


def store_entries(name: str) -> dict:
    """The entries of an output folder an SQLite store NAME writes (for `outdir.check_entries`)."""
    return {name + suffix: "file" for suffix in ("",) + SIDE_FILES}


def record_checksum(key: str, outcome: str, result: str, scene: str, overrides: str) -> str:
    """The signature of a stored case's key and record, as stored (text), with this install's key."""
    return signing.sign(signing.install_key(), key, outcome, result, scene, overrides)


def check_sqlite_file(path: Path, damaged) -> None:
    """Refuse, before SQLite opens it, a store that is not a regular file (or missing): a link or
    a side file that is one, a FIFO, a device, a folder (`outdir.check_entry`, located at the
    file); then one whose first bytes are not SQLite's (read without following a link or
    waiting on a FIFO): `damaged(why)` gives the exception to raise."""
    from ..outdir import check_entry
    path = Path(path)
    for suffix in ("",) + SIDE_FILES:
        check_entry(path.parent, path.name + suffix, Location(str(path) + suffix))
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except FileNotFoundError:
        return
    except OSError as e:
        raise damaged(f"cannot read it: {e.strerror}") from None
    try:
        head = os.read(fd, len(SQLITE_HEADER))
    except OSError as e:
        raise damaged(f"cannot read it: {e.strerror}") from None
    finally:
        os.close(fd)
    if head and head != SQLITE_HEADER:
        raise damaged("it is not an SQLite database")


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
        check_sqlite_file(self.path, self._damaged)

    def _close_quietly(self) -> None:
        if self.db is not None:
            try:
                self.db.close()
            except sqlite3.Error:
                pass

    def _verify(self) -> None:
        """Remove (to recompute) the cases whose signature is missing or does not verify."""
        bad = []
        key_ = signing.install_key()
        for key, outcome, result, scene, overrides, checksum in self.db.execute(
                "SELECT key, outcome, result, scene, overrides, checksum FROM cases"):
            ok = signing.verify(key_, checksum, key, outcome, result, scene, overrides)
            if ok:
                try:
                    json.loads(result)
                    json.loads(overrides)
                except ValueError:
                    ok = False
            if not ok:
                bad.append(key)
        with self.db:
            self.db.executemany("DELETE FROM cases WHERE key = ?", [(k,) for k in bad])
        self.recomputed = bad
        if bad:
            from ..limits import excerpt
            shown = ", ".join(excerpt(k, 16) for k in bad[:5]) + (" ..." if len(bad) > 5 else "")
            self.note(f"note: {self.path}: the stored record of {len(bad)} case(s) does not match its checksum "
                      f"(an HMAC with this install's key: changed since it was written, unsigned, or written by "
                      f"another install: {shown}); computing them again")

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
