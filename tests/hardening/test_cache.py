"""The evaluator cache is never trusted blindly.

Each test damages a real cache entry in one of the ways the issues list: naively (the HMAC
no longer matches), forged from public data alone (a checksum recomputed without the
install's secret key: the HMAC catches it), or forged with the install's own key (as an
attacker who can read it would; then the later checks, shapes, ranges and the spot check
against skfuzzy, must catch it), or replaced by something that is not a regular file (a FIFO,
a link to /dev/zero, a directory). Then the evaluator is loaded again: the entry must be
rejected with a note, replaced, and the physics must be skfuzzy's; the next load uses the
replacement without a note.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import stat
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth import signed_cache as C
from fuzzycloth.fuzzy import evaluator as E
from fuzzycloth.fuzzy import evaluator_cache as EC
from fuzzycloth.fuzzy.compile import compile_spec
from fuzzycloth.fuzzy.rulefile import load_rules

HERE = Path(__file__).resolve().parent
SMALL = HERE / "small_rules.yaml"
KW = dict(tolerance=1e-4, held_out=200)


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    d = tmp_path_factory.mktemp("cache")
    mp = pytest.MonkeyPatch()
    mp.setenv("FUZZYCLOTH_CACHE", str(d))
    spec = load_rules(SMALL)
    ev = E.Evaluator(spec, **KW)
    mp.undo()
    (entry,) = d.glob("*.npz")
    assert (d / C.SECRET_NAME).exists()
    return spec, entry, ev


@pytest.fixture
def cache(pristine, tmp_path, monkeypatch):
    spec, entry, ev = pristine
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path))
    shutil.copy(entry, tmp_path / entry.name)
    shutil.copy(entry.parent / C.SECRET_NAME, tmp_path / C.SECRET_NAME)   # the install's key, mode 0600
    return spec, tmp_path / entry.name, ev


def _read(path: Path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _secret(path: Path) -> bytes:
    return (path.parent / C.SECRET_NAME).read_bytes()


def _public_checksum(key: str, meta: str, arrays: dict) -> str:
    """The checksum as it was once built: from public data only (sha256)."""
    h = hashlib.sha256(key.encode())
    h.update(meta.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name], dtype="<f8")
        h.update(name.encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _write(path: Path, arrays: dict, forge):
    """forge: False (checksum left as it was), "public" (recomputed from public data alone),
    True (recomputed with the install's secret key, to reach the checks behind the HMAC)."""
    arrays = dict(arrays)
    if forge:
        key = path.stem
        nums = {k: v for k, v in arrays.items() if k not in ("meta", "checksum")}
        arrays["checksum"] = np.array(_public_checksum(key, str(arrays["meta"]), nums) if forge == "public"
                                      else C.checksum(key, str(arrays["meta"]), nums, _secret(path)))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _reload_and_check(spec, path, capsys, expect_reason: str):
    ev = E.Evaluator(spec, **KW)
    note = capsys.readouterr().err
    assert "rejected" in note and expect_reason in note, note
    assert ev.build_info["cached"] is False and expect_reason in ev.build_info["cache_rejected"]
    # the physics is skfuzzy's again
    x = np.linspace(-0.99, 0.99, 37)
    ref = compile_spec(spec).compute({"e": x})["u"]
    assert np.max(np.abs(ev(x) - ref)) <= ev.deviation.max_abs["u"] + 1e-9
    assert ev.deviation.max_rel["u"] < 1e-3
    # the entry was replaced by a regular file, and the replacement is trusted next time
    assert stat.S_ISREG(os.lstat(path).st_mode)
    again = E.Evaluator(spec, **KW)
    assert again.build_info["cached"] is True and "cache_rejected" not in again.build_info
    assert capsys.readouterr().err == ""


def test_intact_entry_is_used(cache, capsys):
    spec, path, ev = cache
    again = E.Evaluator(spec, **KW)
    assert again.build_info["cached"] is True
    assert capsys.readouterr().err == ""
    x = np.linspace(-1, 1, 11)
    assert np.array_equal(again(x), ev(x))


@pytest.mark.parametrize("forge", [False, True], ids=["naive", "forged-checksum"])
def test_negated_table(cache, capsys, forge):
    spec, path, _ = cache
    a = _read(path)
    a["v_u"] = -a["v_u"]
    _write(path, a, forge)
    _reload_and_check(spec, path, capsys, "checksum" if not forge else "recorded worst input")


@pytest.mark.parametrize("forge", ["public", True], ids=["public-checksum", "install-key"])
def test_two_adjacent_table_values_swapped(cache, capsys, forge):
    """A consistent edit. With the checksum recomputed from public data the
    HMAC catches it; even with the install's key the spot check or range checks must."""
    spec, path, ev = cache
    a = _read(path)
    v = a["v_u"].copy()
    i = int(np.argmax(np.abs(np.diff(v))))       # the pair whose swap matters most
    v[i], v[i + 1] = v[i + 1], v[i]
    assert not np.array_equal(v, a["v_u"])
    a["v_u"] = v
    _write(path, a, forge)
    if forge == "public":
        _reload_and_check(spec, path, capsys, "checksum")
    else:
        # behind the HMAC the load recomputes the table's most bent nodes: the zigzag is caught
        _reload_and_check(spec, path, capsys, "misses skfuzzy")


def test_secret_key_is_private_and_made_once(pristine):
    _, entry, _ = pristine
    key = entry.parent / C.SECRET_NAME
    st = os.lstat(key)
    assert stat.S_ISREG(st.st_mode) and stat.S_IMODE(st.st_mode) == 0o600
    assert st.st_size == C.SECRET_BYTES
    first = key.read_bytes()
    assert C.install_secret(entry.parent, create=True) == first   # not made again


def test_entry_with_a_replaced_key_is_rebuilt(cache, capsys):
    spec, path, _ = cache
    key = path.parent / C.SECRET_NAME
    key.write_bytes(os.urandom(C.SECRET_BYTES))
    _reload_and_check(spec, path, capsys, "checksum")


def test_world_readable_key_is_not_used(cache, capsys):
    spec, path, _ = cache
    key = path.parent / C.SECRET_NAME
    os.chmod(key, 0o644)
    ev = E.Evaluator(spec, **KW)
    note = capsys.readouterr().err
    assert ev.build_info["cached"] is False and "cache key" in note
    st = os.lstat(key)
    assert stat.S_IMODE(st.st_mode) == 0o600     # replaced by a private one
    again = E.Evaluator(spec, **KW)
    assert again.build_info["cached"] is True


def _in_thread_with_timeout(fn, seconds: float):
    out = {}

    def run():
        try:
            out["value"] = fn()
        except BaseException as e:  # noqa: BLE001
            out["error"] = e
    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(seconds)
    assert not t.is_alive(), f"still running after {seconds} s (hangs)"
    if "error" in out:
        raise out["error"]
    return out["value"]


def test_fifo_entry_does_not_hang(cache, capsys):
    """A FIFO in an entry's place hung every load forever."""
    spec, path, _ = cache
    path.unlink()
    os.mkfifo(path)
    _in_thread_with_timeout(lambda: _reload_and_check(spec, path, capsys, "FIFO"), 120)


def test_link_to_dev_zero_is_not_read(cache, capsys):
    """A symbolic link to /dev/zero was read until memory ran out."""
    spec, path, _ = cache
    path.unlink()
    os.symlink("/dev/zero", path)
    _in_thread_with_timeout(lambda: _reload_and_check(spec, path, capsys, "symbolic link"), 120)
    assert os.path.exists("/dev/zero")               # the link was removed, not its target


def test_link_to_a_good_entry_is_not_followed(cache, tmp_path_factory, capsys):
    spec, path, _ = cache
    elsewhere = tmp_path_factory.mktemp("elsewhere") / "entry.npz"
    shutil.move(path, elsewhere)
    os.symlink(elsewhere, path)
    _reload_and_check(spec, path, capsys, "symbolic link")
    assert elsewhere.exists()


def test_directory_entry_is_replaced_not_rebuilt_every_time(cache, capsys):
    """A directory in an entry's place was rejected, rebuilt on every call and never repaired."""
    spec, path, _ = cache
    path.unlink()
    path.mkdir()
    (path / "inner").write_text("x")
    _reload_and_check(spec, path, capsys, "directory")


@pytest.mark.parametrize("forge", [False, True], ids=["naive", "forged-checksum"])
def test_table_scaled_by_1000(cache, capsys, forge):
    spec, path, _ = cache
    a = _read(path)
    a["v_u"] = a["v_u"] * 1000
    _write(path, a, forge)
    _reload_and_check(spec, path, capsys, "checksum" if not forge else "leaves its universe")


def test_faked_deviation(cache, capsys):
    spec, path, _ = cache
    a = _read(path)
    meta = json.loads(str(a["meta"]))
    meta["deviation"]["max_abs"]["u"] = 0.0
    meta["deviation"]["max_rel"]["u"] = 0.0
    a["meta"] = np.array(json.dumps(meta))
    _write(path, a, forge=True)
    _reload_and_check(spec, path, capsys, "recorded deviation")


def test_mismatched_lengths(cache, capsys):
    spec, path, _ = cache
    a = _read(path)
    a["v_u"] = a["v_u"][:-5]
    _write(path, a, forge=True)
    _reload_and_check(spec, path, capsys, "nodes but")


def test_string_where_a_number_belongs(cache, capsys):
    spec, path, _ = cache
    a = _read(path)
    a["n_u"] = a["n_u"].astype(str)
    _write(path, a, forge=False)
    _reload_and_check(spec, path, capsys, "not a list of")


def test_string_in_the_metadata(cache, capsys):
    spec, path, _ = cache
    a = _read(path)
    meta = json.loads(str(a["meta"]))
    meta["deviation"]["max_abs"]["u"] = "0.0"
    a["meta"] = np.array(json.dumps(meta))
    _write(path, a, forge=True)
    _reload_and_check(spec, path, capsys, "not a finite number")


def test_huge_declared_array_is_refused_before_allocating(cache, capsys):
    """A 2 MB entry whose array header declares 10^9 floats: refused from the header."""
    spec, path, _ = cache
    a = _read(path)
    big = np.lib.format.header_data_from_array_1_0(a["n_u"])
    big["shape"] = (10 ** 9,)
    with zipfile.ZipFile(path, "w") as zf:
        for name, arr in a.items():
            with zf.open(f"{name}.npy", "w") as fh:
                if name == "n_u":
                    np.lib.format.write_array_header_1_0(fh, big)
                    fh.write(b"\0" * 2_000_000)
                else:
                    np.lib.format.write_array(fh, arr)
    assert 2_000_000 < path.stat().st_size < 3_000_000
    _reload_and_check(spec, path, capsys, "not a list of")


def test_oversized_entry_is_refused_from_its_size(cache, capsys):
    spec, path, _ = cache
    with open(path, "ab") as fh:
        fh.write(b"\0" * (9 * 1024 ** 2))
    _reload_and_check(spec, path, capsys, "cache_entry_bytes")


def test_pickled_object_is_never_loaded(cache, capsys):
    spec, path, _ = cache
    a = _read(path)
    a["meta"] = np.array([{"deviation": 1}], dtype=object)
    with open(path, "wb") as fh:
        np.savez(fh, **a)
    _reload_and_check(spec, path, capsys, "not a short text")


def test_garbage_file(cache, capsys):
    spec, path, _ = cache
    path.write_bytes(b"PK\x03\x04 not a zip at all")
    _reload_and_check(spec, path, capsys, "unreadable")


def test_failed_write_leaves_no_stray_file(pristine, tmp_path, monkeypatch):
    spec, _, _ = pristine
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path))

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(np, "savez", broken)
    ev = E.Evaluator(spec, **KW)
    assert ev.build_info["cached"] is False
    assert [p.name for p in tmp_path.iterdir()] == [C.SECRET_NAME]   # the key, made once; no entry, no stray


EDGE = """format: fuzzycloth/rules
version: 1
name: edge
inputs:
  x:
    universe: [0.0, 1.0]
    terms:
      a0: {shape: trimf, params: [0.5, 0.75, 1.0]}
outputs:
  y:
    universe: [5.0, 6.0]
    terms:
      b0: {shape: trimf, params: [5.2, 5.5, 5.8]}
    defuzzify: centroid
    no_fire: 5.5
rules:
- {if: x is a0, then: y is b0, weight: 0.01}
"""


def test_own_entry_with_a_centroid_of_a_tiny_cut_set_is_used(tmp_path, monkeypatch, capsys):
    """An entry the evaluator had just written was refused by its own loader ("the
    table of 'y0' leaves its universe") and rebuilt on every call. The table samples the float
    just beside a no-fire gap, where the rule fires at ~1e-16: the cut set's area is below eps
    and skfuzzy's centroid, sum(moment * area) / max(area, eps), lands between 0 and the universe."""
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path / "cache"))
    path = tmp_path / "edge.yaml"
    path.write_text(EDGE, encoding="utf-8")
    spec = load_rules(path)
    ev = E.Evaluator(spec, **KW)
    nodes, values, dead, _ = ev.curve()
    i = int(np.argmin(values))
    assert values[i] < 5.0 and nodes[i] == np.nextafter(0.5, 1.0), (nodes[i], values[i])
    # skfuzzy's own value there, not an artefact of the table
    assert values[i] == float(compile_spec(spec).compute({"x": nodes[i:i + 1]})["y"][0])
    capsys.readouterr()
    again = E.Evaluator(spec, **KW)
    assert again.build_info["cached"] is True and "cache_rejected" not in again.build_info
    assert capsys.readouterr().err == ""
    x = np.linspace(0, 1, 101)
    assert np.array_equal(again(x), ev(x))


def test_table_below_zero_is_still_refused(tmp_path, monkeypatch, capsys):
    """The loader's range is what skfuzzy can give (for a centroid: the universe and down to
    0), not anything: the same entry with a value moved below 0, signed with the install's
    key, is refused."""
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path / "cache"))
    path = tmp_path / "edge.yaml"
    path.write_text(EDGE, encoding="utf-8")
    spec = load_rules(path)
    E.Evaluator(spec, **KW)
    (entry,) = (tmp_path / "cache").glob("*.npz")
    a = _read(entry)
    v = a["v_y"].copy()
    v[int(np.argmin(v))] = -0.5
    a["v_y"] = v
    _write(entry, a, True)
    capsys.readouterr()
    again = E.Evaluator(spec, **KW)
    note = capsys.readouterr().err
    assert "leaves its universe" in note and again.build_info["cached"] is False


def test_entry_built_by_other_code_is_not_used(pristine, tmp_path, monkeypatch):
    """An entry's key holds a digest of fuzzycloth.fuzzy's sources: after a change to the code
    that builds tables and measures bounds, an entry the old code wrote is not found (it would
    be consistent, signed and pass the spot check, with the old code's claim)."""
    spec, entry, _ = pristine
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path))
    shutil.copy(entry, tmp_path / entry.name)
    shutil.copy(entry.parent / C.SECRET_NAME, tmp_path / C.SECRET_NAME)
    assert E.Evaluator(spec, **KW).build_info["cached"] is True
    real = EC.code_digest()
    monkeypatch.setattr(EC, "code_digest", lambda: real + "-edited")
    other = E.Evaluator(spec, **KW)
    assert other.build_info["cached"] is False and "cache_rejected" not in other.build_info
    assert len(list(tmp_path.glob("*.npz"))) == 2
    monkeypatch.setattr(EC, "code_digest", lambda: real)
    assert E.Evaluator(spec, **KW).build_info["cached"] is True
