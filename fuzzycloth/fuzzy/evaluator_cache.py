"""The evaluator's entries in the signed cache (fuzzycloth.signed_cache): its tables and their
measured deviation, keyed by the rule file's meaning and the versions of everything that could
change them.

An entry lives in a regular file of bounded size, HMAC-signed with this install's key
(`signed_cache.write_entry`); `read_entry` here checks what one holds (its arrays' headers
before anything is allocated, no pickle, their shapes, finiteness, order and range), and
`spot_check` recomputes a few inputs (the recorded worst one and the universe's corners among
them) with the exact path's numpy twin (skfuzzy's arithmetic; nothing is built). An entry that
fails is removed and rebuilt once, with a note on stderr and in build_info["cache_rejected"].
"""
from __future__ import annotations

import dataclasses
import hashlib
import hmac
import io
import json
import math
import zipfile
from dataclasses import asdict
from pathlib import Path

import numpy as np

from .. import signed_cache
from ..signed_cache import BadCacheEntry, checksum, member_header
from . import pointwise
from .exact import frozen
from .probes import Deviation
from .spec import FuzzySystemSpec

CACHE_VERSION = 7              # 7: an entry records its evaluation path as 'path' (was 'method')
MAX_TABLE_POINTS = 200_000     # nodes a cached table may hold (a real one has < MAX_EVALUATIONS + 2000)
SPOT_CHECKS = 8                # random inputs recomputed with skfuzzy when a cache entry is loaded
SPOT_BENDS = 24                # and a table's nodes where it bends most


def cache_key(ev, held_out: int) -> str:
    """The key of the evaluator `ev`'s entry (its spec's meaning, requested path, tolerance,
    oversampling, held-out count and build source, and `versions()`)."""
    blob = json.dumps({"spec": meaning(ev.spec), "path": ev.requested, "tol": ev.tolerance,
                       "over": ev.oversample, "held": held_out, "build_with": ev.build_with,
                       **versions()}, sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:32]


def versions() -> dict:
    return {"skfuzzy": skfuzzy_version(), "numpy": np.__version__, "cache": CACHE_VERSION,
            "code": code_digest()}


def skfuzzy_version() -> str:
    """The installed scikit-fuzzy's version, read from its metadata (a warm cache read imports
    no skfuzzy, and through it no scipy or networkx)."""
    from importlib import metadata
    try:
        return metadata.version("scikit-fuzzy")
    except metadata.PackageNotFoundError:     # a source tree on the path, not installed
        import skfuzzy
        return skfuzzy.__version__


_CODE_DIGEST: list = []


def code_digest() -> str:
    """SHA-256 of the source of fuzzycloth.fuzzy's modules (the evaluator, tables, deviation,
    exact, inference, compile, membership, spec, rulefile's coverage...: what builds a table and
    measures its bound), so an entry built by other code is never found under this code's key.
    CACHE_VERSION alone relied on being bumped by hand, and two changes to what an entry holds
    (tables' unresolved misses, the Mamdani fallback) were made without it. Falls back to the
    package version where the sources cannot be read."""
    if not _CODE_DIGEST:
        h = hashlib.sha256()
        try:
            for p in sorted(Path(__file__).resolve().parent.glob("*.py")):
                h.update(p.name.encode())
                h.update(p.read_bytes())
            _CODE_DIGEST.append(h.hexdigest()[:16])
        except OSError:
            from .. import __version__
            _CODE_DIGEST.append(f"version {__version__}")
    return _CODE_DIGEST[0]


def meaning(spec: FuzzySystemSpec):
    """What the cache key depends on: the system's meaning, not where it was read from
    (repr(spec) holds the file path and every node's location, so the same file loaded as
    'rules/x.yaml' and '/abs/rules/x.yaml' would be built twice)."""
    def walk(obj):
        if dataclasses.is_dataclass(obj):
            return [type(obj).__name__] + [[f.name, walk(getattr(obj, f.name))]
                                           for f in dataclasses.fields(obj) if f.compare]
        if isinstance(obj, (tuple, list)):
            return [walk(v) for v in obj]
        return repr(obj)
    return walk(dataclasses.replace(spec, name="", description="", source="", sha256=""))


def load(ev, key: str):
    """((table, Deviation, info) of the verified entry `key` for the evaluator `ev`, or None;
    why an entry was refused and removed, or None)."""
    def parse(data: bytes, secret: bytes):
        table, deviation, info = read_entry(data, key, ev.spec, ev.requested, secret)
        spot_check(ev, table, deviation)
        return table, deviation, info
    return signed_cache.read_entry(key, parse, "evaluator cache entry")


def save(key: str, table: dict, deviation: Deviation, info: dict) -> None:
    arrays = {}
    dead = {}
    for name, (nodes, values, gaps) in table.items():
        arrays[f"n_{name}"], arrays[f"v_{name}"] = nodes, values
        dead[name] = [list(g) for g in gaps]
    info = {k: v for k, v in info.items() if k != "cache_rejected"}
    signed_cache.write_entry(key, json.dumps({"deviation": asdict(deviation), "info": info, "dead": dead}), arrays)


def spot_check(ev, table: dict, deviation: Deviation) -> None:
    """Recompute the recorded worst input, the universe's corners and a few random inputs
    with the exact path's numpy twin (skfuzzy's arithmetic, `inference.consequent_values_numpy`:
    no skfuzzy system is built and numba is not loaded for a table): the entry's evaluator
    must miss it by the recorded deviation at the worst input, and by no more than the
    recorded bound elsewhere."""
    spec, exact = ev.spec, ev.exact
    trial = ev.answering_from(table if deviation.path == "table" else None)
    rng = np.random.default_rng(20261216)
    corners = np.meshgrid(*(np.asarray(v.universe, dtype=float) for v in spec.inputs), indexing="ij")
    x = {v.name: np.r_[c.ravel(), rng.uniform(*v.universe, SPOT_CHECKS)]
         for v, c in zip(spec.inputs, corners)}
    fired = exact.fired(x)
    for o in spec.outputs:
        ok = np.flatnonzero(fired[o.name])
        worst = deviation.worst_input[o.name]
        xs = {n: np.r_[float(worst[n]), x[n][ok]] for n in spec.input_names}
        if o.name in table:
            # and the table's own nodes where it bends most (an edited value makes a
            # zigzag there), and a few at random: each must be skfuzzy's value
            nodes, values, _ = table[o.name]
            bend = np.zeros(len(nodes))
            if len(nodes) > 2:
                slope = np.diff(values) / np.diff(nodes)
                bend[1:-1] = np.abs(np.diff(slope)) * np.minimum(np.diff(nodes)[:-1], np.diff(nodes)[1:])
            pick = np.r_[np.argsort(bend)[-SPOT_BENDS:], rng.integers(0, len(nodes), SPOT_CHECKS)]
            xs = {n: np.r_[xs[n], nodes[pick]] for n in xs}
            keep = exact.fired(xs)[o.name]
            keep[0] = True
            xs = {n: v[keep] for n, v in xs.items()}
        if not exact.fired(xs)[o.name][0]:
            raise BadCacheEntry(f"output '{o.name}': no rule fires at its recorded worst input")
        mine = trial.evaluate(xs)[o.name]
        ref = exact.values(xs, outputs=[o.name], twin=True)[o.name]   # no numba, no skfuzzy system
        err = pointwise.difference(mine, ref)
        slack = 1e-9 * exact.ranges[o.name]
        claimed = float(deviation.max_abs[o.name])
        if not np.all(np.isfinite(err)):
            raise BadCacheEntry(f"output '{o.name}' is not finite at a checked input")
        if abs(err[0] - claimed) > slack + 1e-3 * claimed:
            raise BadCacheEntry(f"output '{o.name}': the recorded deviation {claimed:.3g} is not what the "
                                f"entry gives at its recorded worst input ({err[0]:.3g})")
        bound = float(deviation.bound.get(o.name, claimed))
        if err.max() > bound + slack:
            raise BadCacheEntry(f"output '{o.name}' misses skfuzzy by {err.max():.3g} at a checked input, "
                                f"more than its recorded bound {bound:.3g}")


def _finite_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _table_value_range(o) -> tuple[float, float]:
    """The values skfuzzy's defuzzifier can give for output o, so the values a table built from
    it can hold. mom, som, lom and bisector give points of the universe. centroid gives
    sum(moment * area) / max(sum(area), eps): where the cut set's area is below eps (a rule
    fires at ~1e-16, as at the adjacent float beside a no-fire gap, which a table samples),
    that is the centroid scaled towards 0 by area / eps, so anywhere between 0 and the
    universe (an entry the evaluator wrote must not be refused by its own loader)."""
    lo, hi = (float(v) for v in o.universe)
    from .defuzzifiers import DEFUZZIFIERS
    if o.defuzzify not in DEFUZZIFIERS:          # Sugeno and Tsukamoto: a linear term may leave the universe
        return -math.inf, math.inf
    if not DEFUZZIFIERS[o.defuzzify].universe_points:
        return min(lo, 0.0), max(hi, 0.0)
    return lo, hi


def read_entry(data: bytes, key: str, spec: FuzzySystemSpec, requested: str, secret: bytes):
    """The entry's (table, Deviation, info), after every check that needs no skfuzzy."""
    outputs = spec.output_names
    tables = {f"{p}_{o}.npy" for o in outputs for p in "nv"}
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        names = set(zf.namelist())
        base = {"meta.npy", "checksum.npy"}
        # a grid is asked for: this entry is the exact path's (the grid's is beside it, grid.load)
        allowed = {"table": [base | tables], "exact": [base], "grid": [base], "auto": [base | tables, base]}[requested]
        if names not in allowed:
            raise BadCacheEntry(f"it holds {sorted(names)[:6]}, expected {sorted(allowed[0])[:6]}")
        path = "table" if names == base | tables and len(spec.inputs) == 1 else "exact"
        for member in sorted(names):
            shape, dtype = member_header(zf, member)
            if member in ("meta.npy", "checksum.npy"):
                if dtype.kind != "U" or shape != () or dtype.itemsize > 4 * 1024 ** 2:
                    raise BadCacheEntry(f"{member} is not a short text ({dtype}, shape {shape})")
            else:
                if dtype != np.dtype("<f8") or len(shape) != 1 or not 2 <= shape[0] <= MAX_TABLE_POINTS:
                    raise BadCacheEntry(f"{member} is not a list of 2 to {MAX_TABLE_POINTS} floats "
                                        f"({dtype}, shape {shape})")
    with np.load(io.BytesIO(data), allow_pickle=False) as z:  # no code is ever loaded from an entry
        meta_text = str(z["meta"])
        signature = str(z["checksum"])
        arrays = {m[:-4]: np.array(z[m[:-4]], dtype=float) for m in names if m[:2] in ("n_", "v_")}
    if not hmac.compare_digest(checksum(key, meta_text, arrays, secret), signature):
        raise BadCacheEntry("its checksum (an HMAC with this install's key) does not match its contents")
    meta = json.loads(meta_text)
    dev = meta.get("deviation") if isinstance(meta, dict) else None
    if not isinstance(dev, dict) or not isinstance(meta.get("info"), dict):
        raise BadCacheEntry("its metadata is not in the expected form")
    for field_name in ("max_abs", "max_rel", "worst_input"):
        if not isinstance(dev.get(field_name), dict) or sorted(dev[field_name]) != sorted(outputs):
            raise BadCacheEntry(f"deviation.{field_name} does not name the outputs {outputs}")
    for o in outputs:
        if not (_finite_number(dev["max_abs"][o]) and dev["max_abs"][o] >= 0 and _finite_number(dev["max_rel"][o])):
            raise BadCacheEntry(f"the deviation of '{o}' is not a finite number >= 0")
        w = dev["worst_input"][o]
        if not isinstance(w, dict) or sorted(w) != sorted(spec.input_names) or \
                not all(_finite_number(v) for v in w.values()):
            raise BadCacheEntry(f"the worst input of '{o}' is not a point of the inputs")
    if not (isinstance(dev.get("points"), int) and 0 <= dev["points"] <= 10 ** 7) or dev.get("path") != path:
        raise BadCacheEntry("its probe count or path is wrong")
    extra = {k: dev.get(k) for k in ("worst_kind", "probes", "bound", "bound_rel", "sampling_rel")}
    if not all(isinstance(v, dict) for v in extra.values()):
        raise BadCacheEntry("its metadata is not in the expected form")
    for o in outputs:
        b = extra["bound"].get(o)
        if not (_finite_number(b) and b >= dev["max_abs"][o] and _finite_number(extra["bound_rel"].get(o))):
            raise BadCacheEntry(f"the bound of '{o}' is not a finite number >= its deviation")
    deviation = Deviation(max_abs=dev["max_abs"], max_rel=dev["max_rel"], worst_input=dev["worst_input"],
                          points=dev["points"], path=dev["path"], **extra)
    table = {}
    if path == "table":
        lo, hi = spec.inputs[0].universe
        for o in spec.outputs:
            nodes, values = arrays[f"n_{o.name}"], arrays[f"v_{o.name}"]
            if nodes.shape != values.shape:
                raise BadCacheEntry(f"the table of '{o.name}' has {len(nodes)} nodes but {len(values)} values")
            if not (np.isfinite(nodes).all() and np.isfinite(values).all()):
                raise BadCacheEntry(f"the table of '{o.name}' holds non-finite numbers")
            if not (np.all(np.diff(nodes) > 0) and nodes[0] >= lo and nodes[-1] <= hi):
                raise BadCacheEntry(f"the nodes of '{o.name}' are not increasing inside [{lo:g}, {hi:g}]")
            olo, ohi = _table_value_range(o)
            pad = 1e-9 * (o.universe[1] - o.universe[0])
            if values.min() < olo - pad or values.max() > ohi + pad:
                raise BadCacheEntry(f"the table of '{o.name}' leaves its universe [{o.universe[0]:g}, "
                                    f"{o.universe[1]:g}]" + (f" (or [{olo:g}, {ohi:g}], where skfuzzy's centroid "
                                    "of a tiny cut set can land)" if o.defuzzify == "centroid" else ""))
            dead = meta.get("dead", {}).get(o.name) if isinstance(meta.get("dead"), dict) else None
            if not isinstance(dead, list) or not all(
                    isinstance(g, list) and len(g) == 2 and all(_finite_number(v) for v in g) and g[0] <= g[1]
                    for g in dead):
                raise BadCacheEntry(f"the no-fire intervals of '{o.name}' are not pairs low <= high")
            table[o.name] = (frozen(nodes), frozen(values), tuple(tuple(map(float, g)) for g in dead))
    return table, deviation, meta["info"]
