"""Write files so that a reader never sees half of one: write beside, then rename.

The temporary file is hidden and named ``.NAME.fuzzycloth-tmp-XXXX``; it is removed when the
write fails, and one left by a killed process is recognised (and removed) by the next run
into the folder (`fuzzycloth.outdir.clean_temporaries`).
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

TMP_MARK = ".fuzzycloth-tmp-"


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path in the same folder; on success it replaces `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}{TMP_MARK}", suffix=path.suffix)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the file the usual mode
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text(path: str | Path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)
