"""Signatures of the records fuzzycloth stores and trusts later (a study's cases, a tuning's
trial values): HMAC-SHA256 with this install's secret key, the key the evaluator cache signs its
entries with (``secret.key`` in the cache folder, mode 0600; `signed_cache.install_secret`).

A checksum computed from a record alone detects damage, but not an edit whose checksum was
recomputed; a signature needs the key, which is not in the store, so it detects both. A record
signed by another install (a store copied from another machine) does not verify either, and is
treated like a damaged one. Without a cache folder (``FUZZYCLOTH_CACHE=off``) there is no key:
records then carry a plain SHA-256 of their parts, which detects damage only.
"""
from __future__ import annotations

import hashlib
import hmac

_KEYS: dict = {}


def install_key() -> bytes | None:
    """This install's secret key (created if missing), or None when there is no cache folder to hold it."""
    from .signed_cache import cache_dir, install_secret
    d = cache_dir()
    if d is None:
        return None
    if d not in _KEYS:
        try:
            d.mkdir(parents=True, exist_ok=True)
            _KEYS[d] = install_secret(d, create=True)
        except OSError:
            _KEYS[d] = None
    return _KEYS[d]


def sign(key: bytes | None, *parts) -> str:
    """The signature of `parts` (each as text, length-prefixed, so no two lists of parts collide)."""
    h = hmac.new(key, digestmod=hashlib.sha256) if key is not None else hashlib.sha256()
    for part in parts:
        b = str(part).encode("utf-8", "surrogatepass")
        h.update(len(b).to_bytes(8, "little"))
        h.update(b)
    return h.hexdigest()


def verify(key: bytes | None, signature, *parts) -> bool:
    """Whether `signature` is the signature of `parts` with `key` (compared in constant time)."""
    return isinstance(signature, str) and hmac.compare_digest(sign(key, *parts), signature)
