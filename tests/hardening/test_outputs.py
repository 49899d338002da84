"""Outputs that cannot mislead, through the real CLI.

* a bad -o (an existing file, a folder under a file, an unwritable folder) is one message,
  exit 2, before any work, and nothing is created;
* a run killed (SIGKILL) at several moments leaves either no folder, or complete files with
  the in-progress marker (the run is recognisably incomplete); never a marker-less folder
  without its summary; the next run into it says so, removes the leftover temporaries and
  finishes clean;
* two runs into one folder: the second refuses while the first writes.
"""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fuzzycloth.errors import InputError
from fuzzycloth.outdir import MARKER, claim_output_dir

ROOT = Path(__file__).resolve().parents[2]
FLAG = ROOT / "configs" / "paper_flag.yaml"
QUICK = ["--quiet", "--set", "reference.method=none", "--set", "outputs.plots=[]", "--set", "outputs.cloth_times=[]"]


def cli(*args, **kw):
    return subprocess.run([sys.executable, "-m", "fuzzycloth", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=600, **kw)


def start(out, duration):
    return subprocess.Popen([sys.executable, "-m", "fuzzycloth", "run", str(FLAG), "-o", str(out), *QUICK,
                             "--set", f"stepper.duration={duration}"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def test_output_that_is_a_file(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    r = cli("run", FLAG, "-o", f, *QUICK)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.startswith(f"-o {f}: ") and "is an existing file" in r.stderr and r.stderr.count("\n") == 1
    r = cli("run", FLAG, "-o", f / "sub" / "deeper", *QUICK)
    assert r.returncode == 2 and "which is a file, not a folder" in r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


# the commands that write one file with -o FILE (a new user found the first four ending in a
# FileExistsError traceback, exit 1, when FILE's folder was a file)
ONE_FILE = {
    "convert": ("rules", "convert", "paper", "-o", "{}.fis"),
    "eval": ("rules", "eval", "paper", "--grid", "5", "-o", "{}.csv"),
    "plot": ("rules", "plot", "paper", "-o", "{}.png"),
    "curve": ("rules", "curve", "paper", "--points", "5", "-o", "{}.csv"),
    "explain": ("rules", "explain", "paper", "--input", "effective_force=1", "-o", "{}.png"),
}


@pytest.mark.parametrize("command", sorted(ONE_FILE))
def test_a_one_file_output_in_a_bad_place_is_one_message(tmp_path, command):
    """-o FILE under a file, or naming a folder: one message at -o, exit 2, before any work, nothing
    created; a FILE whose folder is missing is written, the folder created (as a run's -o is)."""
    args = ONE_FILE[command]
    f = tmp_path / "afile"
    f.write_text("x")
    under = [a.format(f / "sub" / "out") if "{}" in a else a for a in args]
    r = cli(*under)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.startswith("-o ") and f"lies under '{f}', which is a file, not a folder" in r.stderr, r.stderr
    assert r.stderr.count("\n") == 1, r.stderr
    folder = [a.format(tmp_path / "dir") if "{}" in a else a for a in args]
    Path(folder[-1]).mkdir()
    r = cli(*folder)
    assert r.returncode == 2 and "is a folder; give the name of the file to write" in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", Path(folder[-1]).name]
    assert f.read_text() == "x" and list(Path(folder[-1]).iterdir()) == []
    fresh = [a.format(tmp_path / "new" / "deeper" / "out") if "{}" in a else a for a in args]
    r = cli(*fresh)
    assert r.returncode == 0, r.stderr
    assert Path(fresh[-1]).is_file() and Path(fresh[-1]).stat().st_size > 0


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_output_folder_not_writable(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        r = cli("run", FLAG, "-o", ro / "out", *QUICK)
        assert r.returncode == 2 and "permission denied" in r.stderr and "Traceback" not in r.stderr
        assert list(ro.iterdir()) == []
    finally:
        ro.chmod(0o700)


def test_rejected_run_creates_no_folder(tmp_path):
    out = tmp_path / "new" / "out"
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.dt=-1")
    assert r.returncode == 2
    assert not (tmp_path / "new").exists()


def _assert_consistent(out: Path) -> bool:
    """What a run left is never misleading; returns whether it is marked incomplete."""
    if not out.exists():
        return False
    visible = {p.name for p in out.iterdir() if not p.name.startswith(".")}
    incomplete = (out / MARKER).exists()
    for p in out.iterdir():
        assert not p.name.startswith(".") or p.name == MARKER or ".fuzzycloth-tmp-" in p.name, p.name
    if "summary.json" in visible:
        s = json.loads((out / "summary.json").read_text())     # complete JSON, never half of it
        assert s["steps"] >= 1
    if "probes.csv" in visible:
        text = (out / "probes.csv").read_text()
        assert text.endswith("\n")
        rows = list(csv.reader(text.splitlines()))
        assert len({len(r) for r in rows}) == 1                 # no half-written row
    if not incomplete:
        assert "summary.json" in visible, visible                # unmarked means finished
    return incomplete


@pytest.mark.parametrize("moment", ["at once", "marker seen", "probes seen", "0.5 s", "1.5 s"])
def test_killed_run_is_recognisable(tmp_path, moment):
    out = tmp_path / "out"
    proc = start(out, duration=40)
    t0 = time.monotonic()
    while proc.poll() is None and time.monotonic() - t0 < 120:
        if moment == "at once" \
                or (moment == "marker seen" and (out / MARKER).exists()) \
                or (moment == "probes seen" and (out / "probes.csv").exists()) \
                or (moment.endswith(" s") and time.monotonic() - t0 >= float(moment.split()[0])):
            break
        time.sleep(0.002)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    killed = proc.returncode == -signal.SIGKILL
    incomplete = _assert_consistent(out)
    if killed and moment in ("marker seen", "probes seen"):
        assert incomplete                                         # killed while writing: marked
    if out.exists():
        (out / ".probes.fuzzycloth-tmp-left.csv").write_bytes(b"")  # as a kill mid-write leaves it
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.duration=0.05")
    assert r.returncode == 0, r.stderr
    if incomplete and killed:
        assert "holds the outputs of a run that did not finish" in r.stderr, r.stderr
    names = sorted(p.name for p in out.iterdir())
    assert names == ["energy.csv", "probes.csv", "summary.json"], names     # temporaries and marker gone
    assert json.loads((out / "summary.json").read_text())["steps"] == 5


def test_next_run_says_the_previous_was_incomplete(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / MARKER).write_text(json.dumps({"pid": 12345, "host": "h", "started": 0}))
    (out / ".summary.fuzzycloth-tmp-abc.json").write_bytes(b"")
    r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.duration=0.05")
    assert r.returncode == 0, r.stderr
    assert "holds the outputs of a run that did not finish (pid 12345 on h" in r.stderr
    assert sorted(p.name for p in out.iterdir()) == ["energy.csv", "probes.csv", "summary.json"]


def test_second_writer_refuses_while_the_first_writes(tmp_path):
    out = tmp_path / "out"
    with claim_output_dir(out):                                  # a run in progress (this process)
        r = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.duration=0.05")
        assert r.returncode == 2 and "another run (pid" in r.stderr and "is writing into" in r.stderr
        assert sorted(p.name for p in out.iterdir()) == [MARKER]  # nothing of the second run
    assert list(out.iterdir()) == []
    with pytest.raises(InputError):
        with claim_output_dir(out):
            with claim_output_dir(out):
                pass


def test_two_real_runs_into_one_folder(tmp_path):
    out = tmp_path / "out"
    a = start(out, duration=60)
    t0 = time.monotonic()
    while not (out / MARKER).exists() and a.poll() is None and time.monotonic() - t0 < 120:
        time.sleep(0.005)
    b = cli("run", FLAG, "-o", out, *QUICK, "--set", "stepper.duration=0.07")
    first_done = a.poll() is not None
    a_out, a_err = a.communicate(timeout=600)
    assert a.returncode == 0, a_err
    if not first_done:
        assert b.returncode == 2 and "is writing into" in b.stderr, b.stderr
        s = json.loads((out / "summary.json").read_text())
        assert s["steps"] == 6000                                # the first run's files, all of them
        assert sum(1 for _ in open(out / "probes.csv")) == 6002  # header + 6001 rows, none of b's
    assert not (out / MARKER).exists()
