"""The evaluator cache is never trusted blindly (issue 9, item 5).

Each test damages a real cache entry in one of the ways the issue lists, either naively
(the checksum no longer matches) or forged with a recomputed checksum (so the later checks,
shapes, ranges and the spot check against skfuzzy, must catch it), then loads the evaluator
again: the entry must be rejected with a note, rebuilt, and the physics must be skfuzzy's.
"""
from __future__ import annotations

import json
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fuzzycloth.fuzzy import evaluator as E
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
    return spec, entry, ev


@pytest.fixture
def cache(pristine, tmp_path, monkeypatch):
    spec, entry, ev = pristine
    monkeypatch.setenv("FUZZYCLOTH_CACHE", str(tmp_path))
    shutil.copy(entry, tmp_path / entry.name)
    return spec, tmp_path / entry.name, ev


def _read(path: Path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _write(path: Path, arrays: dict, forge: bool):
    arrays = dict(arrays)
    if forge:
        key = path.stem
        nums = {k: v for k, v in arrays.items() if k not in ("meta", "checksum")}
        arrays["checksum"] = np.array(E._checksum(key, str(arrays["meta"]), nums))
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
    # and the rebuilt entry is trusted next time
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
    assert list(tmp_path.iterdir()) == []
