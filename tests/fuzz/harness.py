"""Run one fuzzed input through fuzzycloth in-process and judge the outcome.

The property: exit 0, or exit 2 where every stderr line is a located message
(`path:line:col: ...`, or `--set ITEM: ...` for an override), within a time bound, with no
traceback and nothing written (beside the input, in the working folder or in the source
tree). A `--set` input is judged through `load_scene`, which is what `run` calls before any
work (so no simulation runs). Rule files, scenes, study and tuning files and `.fis`/`.fll`/
`.fcl` files are judged through the CLI (`check_text`); an interrupted tuning through
subprocesses (tests/fuzz/interrupt.py).
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import signal
import tempfile
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path

from .mutate import ROOT

LOCATED = re.compile(r"^[^:\n]+:\d+:\d+: |^--set [^\n]*: |^--input: |^-o [^\n]*: |^output folder [^\n]*: ")
TIME_BOUND = int(os.environ.get("FUZZ_TIME_BOUND", "20"))


class Hang(Exception):
    pass


@dataclass
class FuzzResult:
    kind: str                 # ok | rejected | traceback | hang | unlocated | wrote | memory
    code: int | None
    stdout: str
    stderr: str
    detail: str = ""

    @property
    def good(self) -> bool:
        return self.kind in ("ok", "rejected")


def _alarm(signum, frame):
    raise Hang()


@contextlib.contextmanager
def _bounded(seconds: int):
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def _listing(d: Path) -> set:
    return {str(p.relative_to(d)) for p in d.rglob("*")}


def _judge(code, out, err, before, after, extra="") -> FuzzResult:
    if after != before:
        return FuzzResult("wrote", code, out, err, f"new files: {sorted(after - before)[:5]}")
    if "Traceback" in err or "Traceback" in out:
        return FuzzResult("traceback", code, out, err, extra)
    if code == 0:
        return FuzzResult("ok", code, out, err)
    if code != 2:
        return FuzzResult("traceback", code, out, err, f"exit {code} {extra}")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    bad = [ln for ln in lines if not LOCATED.match(ln)]
    if not lines or bad:
        return FuzzResult("unlocated", code, out, err, (bad or ["(no message)"])[0][:300])
    return FuzzResult("rejected", code, out, err)


SKIP_DIRS = {".git", "__pycache__", ".hypothesis", ".pytest_cache"}


def _tree(root: Path) -> set:
    """(path, size, mtime) of every file under root but its tests/ (the source tree: a write into
    it is a finding; tests/ is left out, since the fuzzer keeps its breakers there and a
    developer edits tests while a campaign runs)."""
    out = set()
    for d, dirs, files in os.walk(root):
        dirs[:] = [x for x in dirs if x not in SKIP_DIRS and not (d == str(root) and x == "tests")]
        for f in files:
            p = os.path.join(d, f)
            with contextlib.suppress(OSError):
                st = os.lstat(p)
                out.add((os.path.relpath(p, root), st.st_size, st.st_mtime_ns))
    return out


FOREIGN = (".fis", ".fll", ".fcl")
LAYOUT = {   # where a fuzzed file of each kind is written, beside copies of the files it names
    "rules": "fuzzed.yaml", "scene": "configs/fuzzed.yaml", "study": "configs/studies/fuzzed.yaml",
    "tune": "configs/tuning/fuzzed.yaml", ".fis": "fuzzed.fis", ".fll": "fuzzed.fll", ".fcl": "fuzzed.fcl"}
COPIED = ["rules/paper.yaml", "rules/paper_scaled.yaml", "rules/tri5.yaml", "configs/paper_flag.yaml",
          "configs/hanging_cloth.yaml"]


def _lay_out(tmp: Path, kind: str) -> Path:
    """The fuzzed file's path in `tmp`, with the shipped files a scene, study or tuning file names
    (../rules/paper.yaml, ../paper_flag.yaml, ../../rules/*.yaml) copied where they are in the
    repository."""
    if kind in ("scene", "study", "tune"):
        for rel in COPIED if kind != "scene" else ["rules/paper.yaml"]:
            (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(ROOT / rel, tmp / rel)
    path = tmp / LAYOUT[kind]
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _cli(argv: list[str], cwd: Path, time_bound: int, show_warnings: bool = False):
    """fuzzycloth.cli.main(argv) in-process, in `cwd`: (exit code, stdout, stderr, 'hang' |
    'memory' | ''). `show_warnings`: every Python warning is written to stderr as
    `Category: message (file:line)`."""
    from fuzzycloth import cli
    out, err = io.StringIO(), io.StringIO()
    old = os.getcwd()
    code, stop = None, ""
    try:
        os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _bounded(time_bound), \
                warnings.catch_warnings():
            if show_warnings:
                warnings.simplefilter("always")
                warnings.showwarning = lambda m, c, f, ln, file=None, line=None: err.write(
                    f"{c.__name__}: {m} ({f}:{ln})\n")
            try:
                code = cli.main(argv)
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else 1
    except Hang:
        stop = "hang"
    except MemoryError:
        stop = "memory"
    except Exception:  # noqa: BLE001 - the fuzzer records every crash
        err.write(traceback.format_exc())
        code = 1
    finally:
        os.chdir(old)
    return code, out.getvalue(), err.getvalue(), stop


def commands(kind: str, path: Path, out: Path, text: str) -> list[list[str]]:
    """The commands a fuzzed file goes through: `check`; a foreign rule file that passes it is
    also converted (`rules convert`, to .yaml or another foreign format) into `out`. (`rules
    show`/`study`/`tune` build evaluators or run cases: seconds each, left to other tests.)"""
    argv = [["check", str(path)]]
    if kind in FOREIGN:
        targets = [".yaml"] + [s for s in FOREIGN if s != kind]
        target = targets[sum(text.encode("utf-8", "surrogatepass")) % len(targets)]
        argv.append(["rules", "convert", str(path), "-o", str(out / f"converted{target}")])
    return argv


def check_text(kind: str, text: str, time_bound: int = TIME_BOUND) -> FuzzResult:
    """`text` written as a file of `kind` (rules, scene, study, tune, .fis, .fll, .fcl) beside
    the files it names, through `fuzzycloth check` (and `rules convert` for a foreign rule file
    check accepts) in-process. Nothing may be written outside the output folder of convert
    (and nothing there unless convert succeeded): not beside the file, not in the working
    folder, not in the source tree."""
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        tmp = Path(tmp)
        path = _lay_out(tmp, kind)
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        work, out_dir = tmp / "cwd", tmp / "out"
        work.mkdir()
        source_before = _tree(ROOT)
        outcome = None
        for argv in commands(kind, path, out_dir, text):
            before = _listing(tmp)
            code, out, err, stop = _cli(argv, work, time_bound)
            err = err.replace(str(tmp), "TMP")
            if stop == "hang":
                return FuzzResult("hang", None, out, err, f"{argv[0]}: > {time_bound} s")
            if stop == "memory":
                return FuzzResult("memory", None, out, err, argv[0])
            after = _listing(tmp)
            if code == 0:
                after = {p for p in after if p != "out" and not p.startswith("out/")}
                before = {p for p in before if p != "out" and not p.startswith("out/")}
            outcome = _judge(code, out, err, before, after, " ".join(argv[:2]))
            if outcome.kind != "ok":
                break
        if outcome.good and _tree(ROOT) != source_before:
            changed = sorted(p for p, *_ in _tree(ROOT) ^ source_before)[:5]
            return FuzzResult("wrote", outcome.code, outcome.stdout, outcome.stderr, f"source tree changed: {changed}")
        return outcome


def check_overrides(items: list[str], time_bound: int = TIME_BOUND) -> FuzzResult:
    """`load_scene(configs/paper_flag.yaml, items)`, what `run --set ...` does before any work."""
    from fuzzycloth.errors import InputError
    from fuzzycloth.scene.config import load_scene
    out, err = io.StringIO(), io.StringIO()
    code = 0
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        tmp = Path(tmp)
        before = _listing(tmp)
        cwd = os.getcwd()
        try:
            os.chdir(tmp)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _bounded(time_bound):
                try:
                    load_scene(ROOT / "configs" / "paper_flag.yaml", items)
                except InputError as e:
                    for p in e.problems:
                        print(p, file=err)
                    code = 2
        except Hang:
            return FuzzResult("hang", None, out.getvalue(), err.getvalue(), f"> {time_bound} s")
        except MemoryError:
            return FuzzResult("memory", None, "", "")
        except Exception:  # noqa: BLE001
            err.write(traceback.format_exc())
            code = 1
        finally:
            os.chdir(cwd)
        return _judge(code, out.getvalue(), err.getvalue(), before, _listing(tmp))
