"""Run one fuzzed input through fuzzycloth in-process and judge the outcome.

The property (issue 9): exit 0, or exit 2 where every stderr line is a located message
(`path:line:col: ...`, or `--set ITEM: ...` for an override), within a time bound, with no
traceback and nothing written. A `--set` input is judged through `load_scene`, which is
what `run` calls before any work (so no simulation runs).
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
from dataclasses import dataclass
from pathlib import Path

from .mutate import ROOT

LOCATED = re.compile(r"^[^:\n]+:\d+:\d+: |^--set [^\n]*: |^--input: |^-o [^\n]*: |^output folder [^\n]*: ")
TIME_BOUND = int(os.environ.get("FUZZ_TIME_BOUND", "20"))


class Hang(Exception):
    pass


@dataclass
class Outcome:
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


def _judge(code, out, err, before, after, extra="") -> Outcome:
    if after != before:
        return Outcome("wrote", code, out, err, f"new files: {sorted(after - before)[:5]}")
    if "Traceback" in err or "Traceback" in out:
        return Outcome("traceback", code, out, err, extra)
    if code == 0:
        return Outcome("ok", code, out, err)
    if code != 2:
        return Outcome("traceback", code, out, err, f"exit {code} {extra}")
    lines = [ln for ln in err.splitlines() if ln.strip()]
    bad = [ln for ln in lines if not LOCATED.match(ln)]
    if not lines or bad:
        return Outcome("unlocated", code, out, err, (bad or ["(no message)"])[0][:300])
    return Outcome("rejected", code, out, err)


def check_text(kind: str, text: str, time_bound: int = TIME_BOUND) -> Outcome:
    """`fuzzycloth check` on `text` written as a rule file or a scene (a scene beside a copy of
    rules/paper.yaml at ../rules/, as in the repository)."""
    from fuzzycloth import cli
    with tempfile.TemporaryDirectory(prefix="fuzz-") as tmp:
        tmp = Path(tmp)
        if kind == "scene":
            (tmp / "rules").mkdir()
            shutil.copy(ROOT / "rules" / "paper.yaml", tmp / "rules" / "paper.yaml")
            (tmp / "configs").mkdir()
            path = tmp / "configs" / "fuzzed.yaml"
        else:
            path = tmp / "fuzzed.yaml"
        path.write_bytes(text.encode("utf-8", "surrogatepass"))
        work = tmp / "cwd"
        work.mkdir()
        before = _listing(tmp)
        out, err = io.StringIO(), io.StringIO()
        cwd = os.getcwd()
        code, extra = None, ""
        try:
            os.chdir(work)
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), _bounded(time_bound):
                try:
                    code = cli.main(["check", str(path)])
                except SystemExit as e:
                    code = e.code if isinstance(e.code, int) else 1
        except Hang:
            return Outcome("hang", None, out.getvalue(), err.getvalue(), f"> {time_bound} s")
        except MemoryError:
            return Outcome("memory", None, out.getvalue(), err.getvalue())
        except Exception:  # noqa: BLE001 - the fuzzer records every crash
            err.write(traceback.format_exc())
            code = 1
        finally:
            os.chdir(cwd)
        return _judge(code, out.getvalue(), err.getvalue().replace(str(tmp), "TMP"), before, _listing(tmp), extra)


def check_overrides(items: list[str], time_bound: int = TIME_BOUND) -> Outcome:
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
            return Outcome("hang", None, out.getvalue(), err.getvalue(), f"> {time_bound} s")
        except MemoryError:
            return Outcome("memory", None, "", "")
        except Exception:  # noqa: BLE001
            err.write(traceback.format_exc())
            code = 1
        finally:
            os.chdir(cwd)
        return _judge(code, out.getvalue(), err.getvalue(), before, _listing(tmp))
