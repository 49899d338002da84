"""Axes of a study: each axis is a list of points, a point a (label, overrides) pair; the cases of a
study are the product of its axes. An axis is one of

    {key: K, values: [...]}            the listed values
    {key: K, linear: {from, to, num}}  num values evenly spaced (numpy.linspace)
    {key: K, log: {from, to, num}}     num values evenly spaced in log (numpy.geomspace)
    {rules: GLOB}                      every rule file matching GLOB (relative to the study file),
                                       set as stepper.controller.rules (absolute), labelled by file stem
    {variants: [{label, set, rules?}]} named override sets; with `rules`, one variant per matching file
    {zip: [axis, axis, ...]}           axes of equal length walked together

`key` may be a list of key paths that all take the same value (e.g. the three spring families).
"""
from __future__ import annotations

import glob as _glob
import itertools
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

RULES_KEY = "stepper.controller.rules"


@dataclass(frozen=True)
class Point:
    label: object          # a number (for numeric axes) or a string
    overrides: tuple       # ("KEY.PATH=VALUE", ...)


@dataclass(frozen=True)
class Axis:
    name: str
    points: tuple          # of Point


def override(key: str, value) -> str:
    """KEY=VALUE with VALUE written so that the scene's --set reader gives `value` back."""
    return f"{key}={json.dumps(value)}"


def overrides_of(spec) -> list[str]:
    """A `set:` entry (mapping KEY: VALUE or list of KEY=VALUE strings) as override strings."""
    if spec is None:
        return []
    if isinstance(spec, dict):
        return [override(k, v) for k, v in spec.items()]
    return [str(s) for s in spec]


class GlobTooWide(ValueError):
    """A rule glob whose folders hold more entries than the glob_entries limit (message: the tail)."""


def _glob_reach(full: Path) -> tuple[Path, int | None]:
    """The folder a glob starts from (its parts before the first wildcard) and how many folder levels
    below it the glob can reach (None: any number, for `**`)."""
    parts = full.parts
    first = next((i for i, part in enumerate(parts) if _glob.has_magic(part)), len(parts))
    rest = parts[first:]
    return Path(*parts[:first]) if first else Path(full.anchor or "."), (None if "**" in rest else len(rest))


def _count_entries(top: Path, depth: int | None, limit: int) -> int:
    """Entries below `top` down to `depth` levels, not following links; stops counting past `limit`."""
    count, todo = 0, [(top, 0)]
    while todo:
        folder, level = todo.pop()
        try:
            with os.scandir(folder) as it:
                for entry in it:
                    count += 1
                    if count > limit:
                        return count
                    if (depth is None or level + 1 < depth) and entry.is_dir(follow_symlinks=False):
                        todo.append((entry.path, level + 1))
        except OSError:
            continue
    return count


def rule_files(pattern: str, base: Path) -> list[Path]:
    """The rule files matching `pattern` (relative to `base`), sorted. The folders the glob can reach are
    counted first, so a `**` over a large tree is refused (GlobTooWide) instead of walked."""
    from ..limits import GLOB_ENTRIES
    p = Path(pattern)
    full = p if p.is_absolute() else base / p
    top, depth = _glob_reach(full)
    if depth != 0 and _count_entries(top, depth, GLOB_ENTRIES.value) > GLOB_ENTRIES.value:
        raise GlobTooWide(f"the folders this glob can reach under '{top}' hold more than "
                          f"{GLOB_ENTRIES.value} entries (limit {GLOB_ENTRIES.name}; to go past it on purpose set "
                          f"{GLOB_ENTRIES.env}=N); narrow the glob to the folder of your rule files")
    return [Path(f).resolve() for f in sorted(_glob.glob(str(full), recursive=True)) if Path(f).is_file()]


def _number(v):
    """Round away float noise of linspace/geomspace (0.0010000000000000002 -> 0.001)."""
    v = float(v)
    if v == 0 or not math.isfinite(v):
        return v
    r = float(f"{v:.12g}")
    return int(r) if r.is_integer() and abs(r) < 1e15 else r


def axis_points(ax: dict, base: Path) -> list[Point]:
    keys = ax.get("key")
    keys = [keys] if isinstance(keys, str) else list(keys or [])

    def at(value, label=None):
        return Point(value if label is None else label, tuple(override(k, value) for k in keys))

    if "values" in ax:
        return [at(v, v if isinstance(v, (int, float, str)) and not isinstance(v, bool) else json.dumps(v))
                for v in ax["values"]]
    if "linear" in ax:
        r = ax["linear"]
        return [at(_number(v)) for v in np.linspace(r["from"], r["to"], r["num"])]
    if "log" in ax:
        r = ax["log"]
        with np.errstate(invalid="ignore", divide="ignore"):   # from / to <= 0 is the spec's message, not numpy's
            return [at(_number(v)) for v in np.geomspace(r["from"], r["to"], r["num"])]
    if "rules" in ax:
        key = keys[0] if keys else RULES_KEY
        return [Point(f.stem, (override(key, str(f)),)) for f in rule_files(ax["rules"], base)]
    if "variants" in ax:
        out = []
        for v in ax["variants"]:
            fixed = tuple(overrides_of(v.get("set")))
            if "rules" in v:
                for f in rule_files(v["rules"], base):
                    out.append(Point(v["label"].replace("{rules}", f.stem), fixed + (override(RULES_KEY, str(f)),)))
            else:
                out.append(Point(v["label"], fixed))
        return out
    if "zip" in ax:
        members = [axis_points(m, base) for m in ax["zip"]]
        out = []
        for pts in zip(*members):
            labels = [p.label for p in pts]
            out.append(Point(labels[0] if len(set(map(str, labels))) == 1 else " / ".join(map(str, labels)),
                             tuple(o for p in pts for o in p.overrides)))
        return out
    raise ValueError(f"axis {ax!r} has no points")  # pragma: no cover - the schema and spec refuse it


def axis_name(ax: dict, k: int) -> str:
    if ax.get("name"):
        return ax["name"]
    key = ax.get("key")
    if isinstance(key, list):
        key = key[0]
    if key:
        return key
    if "rules" in ax:
        return "rules"
    if "variants" in ax:
        return "variant"
    if "zip" in ax:
        return " / ".join(axis_name(m, i) for i, m in enumerate(ax["zip"]))
    return f"axis{k}"


def product(axes: list[Axis]):
    """(labels dict, overrides) of every case of the product of `axes` (in order: last axis fastest)."""
    for combo in itertools.product(*(a.points for a in axes)):
        labels = {a.name: p.label for a, p in zip(axes, combo)}
        yield labels, tuple(o for p in combo for o in p.overrides)
