"""The output folder of a run: checked before any work, claimed while the run writes.

* `check_output_dir(path, where)` refuses, with one located message, a path that names an
  existing file, lies under a file, is too long, or whose nearest existing folder is not
  writable. Nothing is created: call it before the simulation starts.
* `claim_output_dir(path, where)` (a context manager) creates the folder (only now, when the
  input has been accepted), takes an exclusive lock on the folder itself (fcntl.flock on its
  descriptor, so nothing is left behind; a second run into the same folder refuses at once instead of mixing its files with the
  first's), removes the temporary files that an interrupted atomic write left behind, and marks
  the run in progress in ``DIR/.fuzzycloth-run.json`` (pid, host, start time, command). The
  marker is removed when the run completes; a marker found by the next run means that run was
  killed or crashed, and the next run says so on stderr (and in `previous_incomplete`).
"""
from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import socket
import stat
import sys
import time
from pathlib import Path

from . import limits
from .atomic import TMP_MARK, kind_of, write_text
from .errors import InputError, Location, Problem

MARKER = ".fuzzycloth-run.json"


def check_entry(root: str | Path, rel: str | Path, where: Location | None = None, *, folder: bool = False) -> Path:
    """root/rel, if writing it cannot leave `root` or write into something that is not a file:
    each part below `root` is looked at with lstat (never followed); a symbolic link is refused, the
    parts on the way must be folders, and the entry itself, if it exists, a regular file (a folder
    with folder=True). A missing part ends the check (what is created there is created by the run).
    InputError (one message, at `where`, default the entry's path) otherwise."""
    root = Path(root)
    parts = Path(rel).parts
    q = root
    for i, part in enumerate(parts):
        q = q / part
        loc = where or Location(limits.excerpt(str(q)))
        try:
            st = os.lstat(q)
        except FileNotFoundError:
            break
        except OSError as e:
            raise InputError(Problem(loc, f"cannot look at '{limits.excerpt(str(q), 200)}' "
                                          f"({e.strerror or type(e).__name__})")) from None
        shown = limits.excerpt(str(q), 200)
        if stat.S_ISLNK(st.st_mode):
            raise InputError(Problem(loc, f"'{shown}' is a symbolic link; fuzzycloth does not follow links inside "
                                          "its output folder (its writes would land elsewhere): remove the link, "
                                          "or choose another folder"))
        want_folder = folder or i < len(parts) - 1
        if want_folder and not stat.S_ISDIR(st.st_mode):
            raise InputError(Problem(loc, f"'{shown}' is {kind_of(st.st_mode)}, not a folder; remove it, or choose "
                                          "another folder"))
        if not want_folder and not stat.S_ISREG(st.st_mode):
            raise InputError(Problem(loc, f"'{shown}' is {kind_of(st.st_mode)}, not a regular file; fuzzycloth "
                                          "writes only regular files: remove it, or choose another folder"))
    return root / rel


def check_entries(root: Path, entries: dict, where: Location | None) -> None:
    """check_entry for each name of `entries` ({name: "file" | "folder"}) that the folder holds."""
    for name, what in entries.items():
        check_entry(root, name, where, folder=what == "folder")


def check_output_dir(path: str | Path, where: Location | None = None, *, entries: dict | None = None) -> Path:
    """The output folder if a run may write there; InputError (one message) otherwise.
    `entries` ({name: "file" | "folder"}): the command's own entries in the folder, checked with
    `check_entry` (a planted link or a FIFO there is refused now, before any work)."""
    p = Path(path)
    loc = where or Location(limits.excerpt(str(path)))
    s = str(path)
    if len(s) > limits.PATH_CHARS.value:
        raise InputError(Problem(loc, limits.PATH_CHARS.exceeded("the output folder's name", len(s))))
    if any(len(part.encode("utf-8", "surrogatepass")) > 255 for part in p.parts):
        raise InputError(Problem(loc, "a part of the output folder's name is longer than 255 bytes"))
    if "\0" in s:
        raise InputError(Problem(loc, "the output folder's name contains a NUL character"))
    shown = limits.excerpt(s, 200)
    if p.exists() and not p.is_dir():
        raise InputError(Problem(loc, f"'{shown}' is an existing file, not a folder; choose a folder for the "
                                      "outputs (it is created if missing)"))
    probe = p
    while not probe.exists():
        if probe.is_symlink():
            raise InputError(Problem(loc, f"'{limits.excerpt(str(probe), 200)}' is a broken symbolic link"))
        parent = probe.parent
        if parent == probe:
            break
        probe = parent
    if probe.exists() and not probe.is_dir():
        raise InputError(Problem(loc, f"'{shown}' lies under '{limits.excerpt(str(probe), 200)}', which is a file, "
                                      "not a folder"))
    if probe.exists() and not os.access(probe, os.W_OK | os.X_OK):
        what = "the output folder" if probe == p else f"'{limits.excerpt(str(probe), 200)}', where it would be created,"
        raise InputError(Problem(loc, f"cannot write into {what}: permission denied; choose another folder with -o"))
    if p.is_dir():
        _probe_write(p, loc)
        check_entries(p, entries or {}, loc)
    return p


def check_output_file(path: str | Path, where: Location | None = None) -> Path:
    """The file a command writes with -o FILE, if it may be written there; InputError (one message,
    at `where`, default `-o FILE`) otherwise. Its folder is created if missing, as an output folder
    is; checked before any work, so a bad name costs nothing and leaves nothing behind."""
    p = Path(path)
    loc = where or Location(f"-o {limits.excerpt(str(path))}")
    s = str(path)
    if len(s) > limits.PATH_CHARS.value:
        raise InputError(Problem(loc, limits.PATH_CHARS.exceeded("the file's name", len(s))))
    if len(p.name.encode("utf-8", "surrogatepass")) > 255:
        raise InputError(Problem(loc, "the file's name is longer than 255 bytes, the most a file system allows; "
                                      "choose a shorter name"))
    if p.is_dir():
        raise InputError(Problem(loc, f"'{limits.excerpt(str(path), 200)}' is a folder; give the name of the file "
                                      "to write"))
    check_output_dir(p.parent, loc)   # its folder: under a file, unwritable, a broken link, ... one message
    try:
        st = os.lstat(p)
    except FileNotFoundError:
        return p
    except OSError as e:
        raise InputError(Problem(loc, f"cannot look at '{limits.excerpt(s, 200)}' ({e.strerror or type(e).__name__})"
                                      )) from None
    if not stat.S_ISREG(st.st_mode):   # a device, FIFO or socket is never replaced by a regular file
        hint = (f" (it points to '{limits.excerpt(os.readlink(p), 200)}'); give that file's own path, or a new name"
                if stat.S_ISLNK(st.st_mode) else "; give the name of a regular file, or a new name")
        raise InputError(Problem(loc, f"'{limits.excerpt(s, 200)}' is {kind_of(st.st_mode)}, not a regular file: "
                                      f"fuzzycloth writes a new file and renames it into place, which would replace "
                                      f"it{hint}"))
    return p


def _probe_write(p: Path, loc: Location) -> None:
    """Create and remove one temporary file in the folder: a folder the permission bits allow
    may still take no files (/proc/self/fd, /sys, a read-only mount): refused now, in one
    message, not with a traceback when the run's first file is written."""
    import tempfile
    try:
        fd, name = tempfile.mkstemp(prefix="." + TMP_MARK + "-probe-", dir=p)
    except OSError as e:
        raise InputError(Problem(loc, f"cannot write a file into '{limits.excerpt(str(p), 200)}' "
                                      f"({e.strerror or type(e).__name__}); choose another folder with -o")) from None
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)


def read_marker(path: str | Path) -> dict | None:
    """The in-progress marker of the folder (a run still going, or one that was killed), or None.
    Only a regular file is read (a link is not followed, a FIFO not waited on)."""
    m = Path(path) / MARKER
    try:
        st = os.lstat(m)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 65536:
            return {"unreadable": True}
        return json.loads(m.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {"unreadable": True}


def _describe(marker: dict) -> str:
    if marker.get("unreadable"):
        return "a run whose marker is unreadable"
    started = marker.get("started")
    when = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(started)) if isinstance(started, (int, float)) else "?"
    return f"pid {marker.get('pid', '?')} on {marker.get('host', '?')}, started {when}"


def clean_temporaries(path: str | Path) -> list[str]:
    """Remove the temporary files an interrupted atomic write left in the folder, and anything
    else planted under a temporary's name that is not a folder (a link is removed, never followed)."""
    removed = []
    for p in Path(path).iterdir():
        if not (p.name.startswith(".") and TMP_MARK in p.name):
            continue
        with contextlib.suppress(OSError):
            if not stat.S_ISDIR(p.lstat().st_mode):
                p.unlink()
                removed.append(p.name)
    return removed


class Claim:
    """What `claim_output_dir` found and did: `previous_incomplete` (the marker of a killed run,
    or None) and `removed_temporaries`."""

    def __init__(self, path: Path, previous: dict | None, removed: list[str]):
        self.path, self.previous_incomplete, self.removed_temporaries = path, previous, removed


@contextlib.contextmanager
def claim_output_dir(path: str | Path, where: Location | None = None, *, note=None, entries: dict | None = None):
    p = check_output_dir(path, where)
    loc = where or Location(limits.excerpt(str(path)))
    created = [q for q in [p, *p.parents] if not q.exists()]
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd = os.open(p, os.O_RDONLY | os.O_DIRECTORY)  # the folder itself is locked: no lock file left behind
    except OSError as e:
        raise InputError(Problem(loc, f"cannot create the output folder: {e.strerror}")) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            if e.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                raise
            other = read_marker(p)
            who = f" ({_describe(other)})" if other else ""
            raise InputError(Problem(loc, f"another run{who} is writing into '{limits.excerpt(str(p), 200)}'; "
                                          "wait for it to finish or choose another folder with -o")) from None
        check_entries(p, entries or {}, loc)   # again, now that the folder is ours
        previous = read_marker(p)
        removed = clean_temporaries(p)
        if previous is not None:
            msg = (f"note: '{p}' holds the outputs of a run that did not finish ({_describe(previous)}; killed or "
                   "crashed): its files may be partial or missing; this run replaces them")
            (note or (lambda m: print(m, file=sys.stderr)))(msg)
        try:
            write_text(p / MARKER, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                               "started": time.time(), "argv": sys.argv[:20]}) + "\n")
        except OSError as e:
            raise InputError(Problem(loc, f"cannot write a file into '{limits.excerpt(str(p), 200)}' "
                                          f"({e.strerror or type(e).__name__}); choose another folder with -o")) from None
        try:
            yield Claim(p, previous, removed)
        except InputError:
            # refused before it wrote anything: leave the folder as it was (or not at all)
            with contextlib.suppress(FileNotFoundError):
                (p / MARKER).unlink()
            if created:
                with contextlib.suppress(OSError):
                    for q in created:
                        q.rmdir()
            raise
        with contextlib.suppress(FileNotFoundError):
            (p / MARKER).unlink()
    finally:
        os.close(fd)  # releases the lock
