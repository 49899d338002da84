"""The signed on-disk cache that the evaluator and its grid tables keep their entries in
(``$FUZZYCLOTH_CACHE`` or ``~/.cache/fuzzycloth``; ``FUZZYCLOTH_CACHE=off``: none).

An entry is never trusted blindly: it is read only from a regular file (opened without
following a symbolic link and without blocking, checked with fstat: a FIFO, device, directory
or link is refused unread) of bounded size (limits.CACHE_ENTRY_BYTES), read once into memory;
an HMAC with this install's secret key (SECRET_NAME in the cache folder, SECRET_BYTES random
bytes, mode 0600) covers its arrays and metadata, so an edit cannot be made consistent from
public data alone. What an entry must hold is checked by its reader (`read_entry`'s `parse`):
the evaluator's and the grid's own. An entry that fails is removed (whatever it is: a directory
too) with a note on stderr, and the caller rebuilds it. fuzzycloth.signing signs stored records
with the same key.
"""
from __future__ import annotations

import contextlib
import hashlib
import hmac
import io
import os
import sys
import zipfile
from pathlib import Path

import numpy as np

from . import limits
from .atomic import atomic_path


def read_entry(key: str, parse, what: str = "evaluator cache entry"):
    """(entry, None) for the verified entry `key` (`parse(data, secret)` reads and checks its
    bytes, raising BadCacheEntry or anything else to refuse it); (None, None) when there is no
    entry or no cache folder; (None, reason) when the entry was refused and removed."""
    d = cache_dir()
    if d is None:
        return None, None
    path = d / f"{key}.npz"
    try:
        os.lstat(path)
    except OSError:
        return None, None      # no entry (a dangling link is an entry: lstat sees it)
    try:
        secret = install_secret(d, create=False)
        if secret is None:
            raise BadCacheEntry("this install's cache key is missing or unusable, so the entry cannot be verified")
        return parse(read_regular(path, limits.CACHE_ENTRY_BYTES.value), secret), None
    except Exception as e:  # noqa: BLE001 - whatever is wrong with it, the entry is not used
        reason = e.reason if isinstance(e, BadCacheEntry) else f"unreadable ({type(e).__name__})"
        print(f"note: {what} {path} rejected ({reason}); rebuilding it", file=sys.stderr)
        remove_entry(path)
        return None, reason


def cache_dir() -> Path | None:
    env = os.environ.get("FUZZYCLOTH_CACHE")
    if env == "off":
        return None
    return Path(env) if env else Path.home() / ".cache" / "fuzzycloth"


def write_entry(key: str, meta: str, arrays: dict) -> None:
    """Write a cache entry `key`.npz (its metadata JSON and arrays, signed with this install's
    secret) atomically into the cache folder; no cache folder, or one that cannot be written,
    is not an error."""
    d = cache_dir()
    if d is None:
        return
    try:
        d.mkdir(parents=True, exist_ok=True)
        secret = install_secret(d, create=True)
        if secret is None:
            return
        signature = checksum(key, meta, arrays, secret)
        path = d / f"{key}.npz"
        remove_entry(path, only_if_not_file=True)   # os.replace cannot replace a directory
        buf = io.BytesIO()   # built in memory (an entry is small): a failed write cannot leave numpy's zip half-closed
        np.savez(buf, meta=np.array(meta), checksum=np.array(signature), **arrays)
        with atomic_path(path) as tmp:  # a failed write leaves no stray file
            tmp.write_bytes(buf.getvalue())
    except OSError:
        pass  # no cache is not an error


class BadCacheEntry(Exception):
    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


SECRET_NAME = "secret.key"
SECRET_BYTES = 32


def install_secret(d: Path, create: bool) -> bytes | None:
    """This install's cache key: SECRET_NAME in the cache folder, SECRET_BYTES from
    secrets.token_bytes, mode 0600, owned by this user. Created once (atomically: written
    beside, then hard-linked into place, so two processes agree on one key); a key file that
    is not exactly that (a link, wrong size, readable by others) is replaced when `create`,
    which invalidates every entry (they are rebuilt). None when there is none to use."""
    import secrets
    path = d / SECRET_NAME
    try:
        return read_secret(path)
    except FileNotFoundError:
        pass
    except (OSError, BadCacheEntry):
        if not create:
            return None
        remove_entry(path)
    if not create:
        return None
    tmp = d / f".{SECRET_NAME}.{os.getpid()}.{secrets.token_hex(4)}"
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o600)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(secrets.token_bytes(SECRET_BYTES))
        try:
            os.link(tmp, path)
        except FileExistsError:
            pass            # another process made it first: use theirs
    finally:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
    try:
        return read_secret(path)
    except (OSError, BadCacheEntry):
        return None


def read_secret(path: Path) -> bytes:
    data = read_regular(path, SECRET_BYTES, check=lambda st: (
        "it is readable or writable by others" if st.st_mode & 0o077 else
        "it belongs to another user" if hasattr(os, "getuid") and st.st_uid != os.getuid() else None))
    if len(data) != SECRET_BYTES:
        raise BadCacheEntry(f"the cache key {path} is not {SECRET_BYTES} bytes")
    return data


def read_regular(path: Path, max_bytes: int, check=None) -> bytes:
    """The bytes of a regular file of at most max_bytes, read once; BadCacheEntry for anything
    else (a symbolic link is not followed, a FIFO or device is not waited on or read)."""
    import stat
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        if os.path.islink(path):
            raise BadCacheEntry("it is a symbolic link, not a regular file") from None
        raise e
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                    else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode)
                    else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a file")
            raise BadCacheEntry(f"it is {kind}, not a regular file")
        if st.st_size > max_bytes:
            raise BadCacheEntry(limits.CACHE_ENTRY_BYTES.exceeded("the entry", st.st_size))
        if check is not None and (why := check(st)):
            raise BadCacheEntry(why)
        chunks, got = [], 0
        while got <= max_bytes:
            b = os.read(fd, min(1 << 20, max_bytes + 1 - got))
            if not b:
                break
            chunks.append(b)
            got += len(b)
        if got > max_bytes:
            raise BadCacheEntry(limits.CACHE_ENTRY_BYTES.exceeded("the entry", got))
        return b"".join(chunks)
    finally:
        os.close(fd)


def remove_entry(path: Path, only_if_not_file: bool = False) -> None:
    """Remove whatever is at path (a file, link, FIFO, device node or directory tree; a link
    is removed, never what it points to). With only_if_not_file, a regular file is left."""
    import shutil
    import stat
    try:
        st = os.lstat(path)
    except OSError:
        return
    if only_if_not_file and stat.S_ISREG(st.st_mode):
        return
    with contextlib.suppress(OSError):
        if stat.S_ISDIR(st.st_mode):
            shutil.rmtree(path)
        else:
            os.unlink(path)


def checksum(key: str, meta: str, arrays: dict, secret: bytes) -> str:
    """HMAC-SHA256 of the key, the metadata and every array, keyed by this install's secret."""
    h = hmac.new(secret, key.encode(), hashlib.sha256)
    h.update(meta.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name], dtype="<f8")
        h.update(name.encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def member_header(zf: zipfile.ZipFile, member: str):
    """(shape, dtype) of an .npy member, read from its header alone (nothing allocated)."""
    with zf.open(member) as fh:
        version = np.lib.format.read_magic(fh)
        if version == (1, 0):
            shape, _, dtype = np.lib.format.read_array_header_1_0(fh)
        elif version == (2, 0):
            shape, _, dtype = np.lib.format.read_array_header_2_0(fh)
        else:
            raise BadCacheEntry(f"member {member} has an unknown .npy version {version}")
    return shape, dtype
