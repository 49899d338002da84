"""Where outputs go, through the real CLI: never into a device, a FIFO or through a planted link;
a bad output name, a file-size limit or a damaged store is one message, exit 2, no traceback;
stored records that were forged are not trusted; a resumed tuning draws new trials.
"""
from __future__ import annotations

import hashlib
import json
import os
import resource
import shutil
import signal
import sqlite3
import stat
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent
SMALL = HERE / "small_rules.yaml"
TINY = ROOT / "tests" / "study" / "data" / "tiny.yaml"
TINY_TUNE = HERE / "tiny_tune.yaml"
VICTIM_TEXT = "a file outside the output folder\n"
STUDY = f"""format: fuzzycloth/study
version: 1
scene: {TINY}
set: {{stepper.duration: 0.05}}
axes:
  - {{key: forces.damping, values: [1, 2]}}
"""


def cli(*args, timeout=300, **kw):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=timeout, **kw)


def refused(r, *words) -> str:
    """The one message of a refusal (exit 2, no traceback), which must hold each of `words`."""
    assert r.returncode == 2, (r.returncode, r.stdout[-1000:], r.stderr[-3000:])
    assert "Traceback" not in r.stderr, r.stderr[-3000:]
    lines = [ln for ln in r.stderr.replace("\r", "\n").splitlines() if ln.strip() and "%|" not in ln]
    assert len(lines) == 1, lines
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def ok(r):
    assert r.returncode == 0, (r.stdout[-2000:], r.stderr[-3000:])
    return r


def victim(tmp_path) -> Path:
    v = tmp_path / "victim.txt"
    v.write_text(VICTIM_TEXT)
    return v


# --- 1. a device, FIFO or link at -o FILE is never replaced ---------------------------------
ONE_FILE = {
    "convert": ("rules", "convert", SMALL, "-o", "{}.fis"),
    "eval": ("rules", "eval", SMALL, "--grid", "5", "--quiet", "-o", "{}.csv"),
    "curve": ("rules", "curve", SMALL, "--points", "5", "--quiet", "-o", "{}.csv"),
    "plot": ("rules", "plot", SMALL, "--quiet", "-o", "{}.png"),
}


def _args(command, stem):
    return [str(a).format(stem) if "{}" in str(a) else a for a in ONE_FILE[command]]


def _make_special(path: Path, kind: str):
    if kind == "fifo":
        os.mkfifo(path)
    else:
        try:
            os.mknod(path, 0o644 | stat.S_IFCHR, os.makedev(1, 3))   # a /dev/null of its own, in tmp
        except PermissionError:
            pytest.skip("making a device node is not permitted here")


@pytest.mark.parametrize("kind", ["fifo", "chardev"])
@pytest.mark.parametrize("command", sorted(ONE_FILE))
def test_a_device_or_fifo_at_o_is_refused_and_kept(tmp_path, command, kind):
    args = _args(command, tmp_path / "out")
    target = Path(args[-1])
    _make_special(target, kind)
    before = os.lstat(target)
    line = refused(cli(*args, timeout=120), f"'{target}' is ", "not a regular file")
    assert line.startswith("-o "), line
    after = os.lstat(target)
    assert stat.S_IFMT(after.st_mode) == stat.S_IFMT(before.st_mode) and after.st_rdev == before.st_rdev
    assert sorted(p.name for p in tmp_path.iterdir()) == [target.name]   # no temporary left beside it


def test_a_link_at_o_is_refused_and_its_target_kept(tmp_path):
    v = victim(tmp_path)
    link = tmp_path / "out.csv"
    link.symlink_to(v)
    refused(cli(*_args("curve", tmp_path / "out")), "is a symbolic link", str(v))
    assert link.is_symlink() and v.read_text() == VICTIM_TEXT


# --- 2. nothing is written through a link planted in an output folder -----------------------
def _study_file(tmp_path) -> Path:
    s = tmp_path / "s.yaml"
    s.write_text(STUDY)
    return s


def plant_link(tmp_path, entry: str, folder: bool):
    """tmp_path/out/ENTRY, a link to an empty folder, or to a file name, outside out (a missing
    one: SQLite would create it); returns (out, a check that nothing was written there)."""
    out = tmp_path / "out"
    out.mkdir()
    if folder:
        elsewhere = tmp_path / "elsewhere"
        elsewhere.mkdir()
        (out / entry).symlink_to(elsewhere, target_is_directory=True)
        return out, lambda: list(elsewhere.iterdir()) == []
    v = tmp_path / "victim.sqlite"
    (out / entry).symlink_to(v)
    return out, lambda: not os.path.lexists(v)


@pytest.mark.parametrize("entry", ["study.sqlite", "study.sqlite-wal", "references"])
def test_study_refuses_a_planted_link(tmp_path, entry):
    out, unchanged = plant_link(tmp_path, entry, folder=entry == "references")
    line = refused(cli("study", _study_file(tmp_path), "-o", out, "--quiet", "--workers", "1"),
                   f"'{out / entry}' is a symbolic link")
    assert line.startswith("-o "), line
    assert unchanged()
    assert sorted(p.name for p in out.iterdir()) == [entry]


@pytest.mark.parametrize("entry", ["tune.sqlite", "trials"])
def test_tune_refuses_a_planted_link(tmp_path, entry):
    out, unchanged = plant_link(tmp_path, entry, folder=entry == "trials")
    refused(cli("tune", TINY_TUNE, "-o", out, "--quiet", "--workers", "1", "--trials", "1"),
            f"'{out / entry}' is a symbolic link")
    assert unchanged()


def test_examples_copy_refuses_a_linked_subfolder(tmp_path):
    dest = tmp_path / "dest"
    dest.mkdir()
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (dest / "rules").symlink_to(elsewhere, target_is_directory=True)
    refused(cli("examples", "copy", "paper_flag", "--to", dest), f"'{dest / 'rules'}' is a symbolic link")
    assert list(elsewhere.iterdir()) == [] and sorted(p.name for p in dest.iterdir()) == ["rules"]


def test_links_at_temporary_names_are_removed_not_followed(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    v = victim(tmp_path)
    (out / ".probes.fuzzycloth-tmp-planted.csv").symlink_to(v)
    (out / ".energy.fuzzycloth-tmp-dangling.csv").symlink_to(tmp_path / "nowhere")
    ok(cli("run", TINY, "-o", out, "--quiet", "--set", "stepper.duration=0.05", "--set", "reference.method=none",
           "--set", "outputs.plots=[]"))
    assert v.read_text() == VICTIM_TEXT and not (tmp_path / "nowhere").exists()
    assert [p.name for p in out.iterdir() if ".fuzzycloth-tmp-" in p.name] == []
    assert (out / "probes.csv").is_file() and not (out / "probes.csv").is_symlink()


# --- 3. bad output names and a file-size limit: one message, no traceback -------------------
@pytest.mark.parametrize("command", ["convert", "curve", "plot"])
def test_an_output_name_too_long_is_one_message(tmp_path, command):
    suffix = Path(ONE_FILE[command][-1]).suffix
    long_name = tmp_path / ("a" * (256 - len(suffix)))
    refused(cli(*_args(command, long_name)), "longer than 255 bytes")
    deep = tmp_path / ("d/" * 2100)
    args = _args(command, deep / "x")
    assert len(args[-1]) > 4096
    refused(cli(*args), "path_chars")
    assert list(tmp_path.iterdir()) == []


def _small_file_limit():
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    resource.setrlimit(resource.RLIMIT_FSIZE, (512, 512))


@pytest.mark.parametrize("command", ["curve", "convert"])
def test_a_file_size_limit_is_one_message_and_nothing_half_written(tmp_path, command):
    out = tmp_path / ("big.csv" if command == "curve" else "big.fcl")
    args = (["rules", "curve", SMALL, "--points", "200", "--quiet"] if command == "curve"
            else ["rules", "convert", ROOT / "rules" / "paper.yaml"]) + ["-o", out]
    refused(cli(*args, preexec_fn=_small_file_limit), "File too large", str(out))
    assert list(tmp_path.iterdir()) == []      # neither the file nor a temporary


# --- 4. stores that would hang or mislead ---------------------------------------------------
@pytest.mark.parametrize("how", ["fifo", "link to a fifo"])
def test_a_fifo_as_the_study_store_is_refused_not_waited_on(tmp_path, how):
    out = tmp_path / "out"
    out.mkdir()
    if how == "fifo":
        os.mkfifo(out / "study.sqlite")
    else:
        os.mkfifo(tmp_path / "pipe")
        (out / "study.sqlite").symlink_to(tmp_path / "pipe")
    refused(cli("study", _study_file(tmp_path), "-o", out, "--quiet", "--workers", "1", timeout=120),
            f"'{out / 'study.sqlite'}' is ")


@pytest.fixture(scope="module")
def tuned(tmp_path_factory):
    """A tiny tuning of 2 trials, then extended to 4 in a second process (the folder's copy per test)."""
    out = tmp_path_factory.mktemp("tuned") / "t"
    ok(cli("tune", TINY_TUNE, "-o", out, "--quiet", "--workers", "1", "--trials", "2"))
    ok(cli("tune", TINY_TUNE, "-o", out, "--quiet", "--workers", "1", "--trials", "4"))
    return out


def _copy(tuned, tmp_path) -> Path:
    out = tmp_path / "t"
    shutil.copytree(tuned, out, symlinks=True)
    return out


def _trials(db: Path):
    con = sqlite3.connect(db)
    try:
        rows = con.execute("SELECT t.number, t.state, p.param_name, p.param_value FROM trials t "
                           "JOIN trial_params p ON p.trial_id = t.trial_id ORDER BY t.number").fetchall()
    finally:
        con.close()
    trials = {}
    for number, state, name, value in rows:
        trials.setdefault((number, state), {})[name] = value
    return trials


def test_an_extended_tuning_repeats_no_trial(tuned):
    trials = _trials(tuned / "tune.sqlite")
    complete = [tuple(sorted(p.items())) for (n, s), p in trials.items() if s == "COMPLETE"]
    assert len(complete) == 4
    assert len(set(complete)) == 4, trials


@pytest.mark.parametrize("damage", ["truncated", "bytes flipped", "a folder"])
def test_a_damaged_tuning_store_is_one_message(tuned, tmp_path, damage):
    out = _copy(tuned, tmp_path)
    db = out / "tune.sqlite"
    data = db.read_bytes()
    if damage == "truncated":
        db.write_bytes(data[:len(data) // 3])
    elif damage == "bytes flipped":
        page = 4096
        db.write_bytes(data[:page] + bytes(b ^ 0xA5 for b in data[page:4 * page]) + data[4 * page:])
    else:
        db.unlink()
        db.mkdir()
    line = refused(cli("tune", TINY_TUNE, "-o", out, "--quiet", "--workers", "1", "--trials", "4"))
    if damage == "a folder":
        assert "is a folder, not a regular file" in line, line
    else:
        assert line.startswith(f"{db}: the tuning store is damaged"), line
        assert "move it aside" in line, line


# --- 5. forged records are not trusted ------------------------------------------------------
def _sha256_of_parts(*parts) -> str:
    """The store's checksum as anyone can compute it: SHA-256 of the length-prefixed parts."""
    h = hashlib.sha256()
    for part in parts:
        b = str(part).encode("utf-8", "surrogatepass")
        h.update(len(b).to_bytes(8, "little"))
        h.update(b)
    return h.hexdigest()


def test_a_forged_study_record_is_recomputed_with_a_note(tmp_path):
    study, out = _study_file(tmp_path), tmp_path / "out"
    ok(cli("study", study, "-o", out, "--quiet", "--workers", "1"))
    con = sqlite3.connect(out / "study.sqlite")
    (key, outcome, result, scene, overrides), = con.execute(
        "SELECT key, outcome, result, scene, overrides FROM cases ORDER BY key LIMIT 1").fetchall()
    rec = json.loads(result)
    true_strain = rec["max_strain"]
    rec["max_strain"] = 123.0
    forged = json.dumps(rec)
    with con:
        con.execute("UPDATE cases SET result = ?, checksum = ? WHERE key = ?",
                    (forged, _sha256_of_parts(key, outcome, forged, scene, overrides), key))
    con.close()
    r = ok(cli("study", study, "-o", out, "--quiet", "--workers", "1"))
    assert "the stored record of 1 case(s) does not match its checksum" in r.stderr, r.stderr
    assert "1 computed, 1 from the store" in r.stdout, r.stdout
    con = sqlite3.connect(out / "study.sqlite")
    (result,), = con.execute("SELECT result FROM cases WHERE key = ?", (key,)).fetchall()
    con.close()
    assert json.loads(result)["max_strain"] == true_strain


def test_a_trial_value_edited_in_the_store_cannot_be_best(tuned, tmp_path):
    out = _copy(tuned, tmp_path)
    con = sqlite3.connect(out / "tune.sqlite")
    rows = con.execute("SELECT t.number, v.value FROM trials t JOIN trial_values v ON v.trial_id = t.trial_id "
                       "WHERE t.state = 'COMPLETE' ORDER BY v.value DESC").fetchall()
    worst = rows[0][0]
    with con:
        con.execute("UPDATE trial_values SET value = 1e-6 WHERE trial_id = "
                    "(SELECT trial_id FROM trials WHERE number = ?)", (worst,))
    con.close()
    r = ok(cli("tune", TINY_TUNE, "-o", out, "--quiet", "--workers", "1", "--trials", "4"))
    assert "the stored value of 1 trial(s) does not match its signature" in r.stderr, r.stderr
    report = (out / "report.md").read_text()
    assert f"best (trial {worst})" not in report and "1 refused as best" in report
    assert f"_trial{worst}" not in (out / "best.yaml").read_text()
