"""Write files so that a reader never sees half of one: write beside, then rename.

The temporary file is hidden and named ``.NAME.fuzzycloth-tmp-XXXX``; it is removed when the
write fails, and one left by a killed process is recognised (and removed) by the next run
into the folder (`fuzzycloth.outdir.clean_temporaries`).

A write that fails (a file-size limit, a full disk, a name too long) raises `WriteFailed`, one
located message (an `InputError`, so the CLI prints it and exits 2, and an `OSError` for code that
treats a failed write as optional): the temporary is removed and the file, if it existed, is as
it was. An existing target that is not a regular file or a link (a device, a FIFO, a socket) is
never replaced.
"""
from __future__ import annotations

import contextlib
import os
import stat
import tempfile
from pathlib import Path

from .errors import InputError, Location, Problem

TMP_MARK = ".fuzzycloth-tmp-"


class WriteFailed(InputError, OSError):
    """A file could not be written; nothing of it was left half-written."""

    def __init__(self, path: Path, why: str, errno: int | None = None):
        from . import limits
        super().__init__(Problem(Location(limits.excerpt(str(path), 200)), why))
        self.errno = errno


def _failed(path: Path, e: OSError) -> WriteFailed:
    return WriteFailed(path, f"cannot write the file ({e.strerror or type(e).__name__}); nothing was written "
                             "(a file already there is as it was)", e.errno)


def kind_of(mode: int) -> str:
    """What a file of this st_mode is, in a message's words."""
    return ("a symbolic link" if stat.S_ISLNK(mode) else "a folder" if stat.S_ISDIR(mode)
            else "a FIFO (named pipe)" if stat.S_ISFIFO(mode) else "a character device" if stat.S_ISCHR(mode)
            else "a block device" if stat.S_ISBLK(mode) else "a socket" if stat.S_ISSOCK(mode)
            else "a regular file" if stat.S_ISREG(mode) else "not a regular file")


def _refuse_special(path: Path) -> None:
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        raise WriteFailed(path, f"it is {kind_of(mode)}, not a regular file; fuzzycloth writes only regular files "
                                "and does not replace it")


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path in the same folder; on success it replaces `path`."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        _refuse_special(path)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem[:100]}{TMP_MARK}", suffix=path.suffix[:20])
    except OSError as e:
        raise _failed(path, e) from None
    os.close(fd)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
        yield Path(tmp)
        _refuse_special(path)
        os.replace(tmp, path)
    except WriteFailed:
        raise
    except OSError as e:
        raise _failed(path, e) from None
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)


def write_text(path: str | Path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
