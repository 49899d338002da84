"""The study store: one SQLite database in the study folder (`study.sqlite`).

Each finished case is written in its own transaction, keyed by its case key (a hash of the
case's resolved scene, the content of its rule file and the code version), so a study killed
at any moment loses at most the cases in flight, and a rerun skips every case already stored.
"""
from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

SCHEMA = """
CREATE TABLE IF NOT EXISTS cases (
    key TEXT PRIMARY KEY,
    outcome TEXT NOT NULL,
    result TEXT NOT NULL,
    scene TEXT NOT NULL,
    overrides TEXT NOT NULL,
    finished REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
"""


class Store:
    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(str(self.path), timeout=30.0)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        with self.db:
            self.db.executescript(SCHEMA)

    def close(self) -> None:
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def keys(self) -> set[str]:
        return {k for (k,) in self.db.execute("SELECT key FROM cases")}

    def put(self, key: str, result: dict, scene: str, overrides) -> None:
        """Store one finished case (one transaction). A key already stored is left as it is."""
        with self.db:
            self.db.execute("INSERT OR IGNORE INTO cases (key, outcome, result, scene, overrides, finished) "
                            "VALUES (?, ?, ?, ?, ?, ?)",
                            (key, result.get("outcome", "failed"), json.dumps(result, allow_nan=False), scene,
                             json.dumps(list(overrides)), time.time()))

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
