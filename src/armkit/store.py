"""armkit's on-disk cache: where it lives, atomic writes, and entries keyed by content.

The cache lives in ``$ARMKIT_CACHE_DIR`` or else ``~/.cache/armkit``; each user of it keeps
its entries in its own folder (``dynamics``, ``kernels``, ``urdf``, ``printed`` ...). An
entry's key is a SHA-256 over everything its value depends on plus :data:`STORE_VERSION`
and the armkit release, so a changed input, a changed armkit or a changed format never
reads a stale entry. Entries are written atomically (a temporary file, then a rename), so
concurrent runs never see half an entry; an unreadable entry is deleted and recomputed.
A cache that cannot be written (read-only, full) only costs time.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable

from armkit.version import __version__

STORE_VERSION = "armkit-store-1"
"""Bump when the layout of the entries of :func:`remembered` changes."""

_MISSING = object()


def cache_dir() -> Path:
    """Return the cache root: ``$ARMKIT_CACHE_DIR`` if set, else ``~/.cache/armkit``."""
    root = os.environ.get("ARMKIT_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "armkit"


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary sibling and a rename (never half-written)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    try:
        with os.fdopen(handle, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def source_digest(*files: str | Path) -> str:
    """Return the SHA-256 of the bytes of ``files`` (a missing file counts by its name).

    Part of a key when an entry depends on armkit's own code: an edited module never
    reads an entry its old version wrote.
    """
    digest = hashlib.sha256()
    for name in files:
        try:
            digest.update(Path(name).read_bytes())
        except OSError:
            digest.update(str(name).encode())
        digest.update(b"\0")
    return digest.hexdigest()


def entry_key(parts: Iterable[str | bytes]) -> str:
    """Return the hex SHA-256 of ``parts`` (with the store format and armkit's release)."""
    digest = hashlib.sha256(f"{STORE_VERSION}\0{__version__}\0".encode())
    for part in parts:
        digest.update(part if isinstance(part, bytes) else part.encode())
        digest.update(b"\0")
    return digest.hexdigest()


def read_entry(folder: str, key: str) -> Any:
    """Return the value stored under ``folder/key``, or :data:`MISSING` when there is none.

    A damaged entry is deleted (and reported missing).
    """
    path = cache_dir() / folder / f"{key}.pickle"
    try:
        data = path.read_bytes()
    except OSError:
        return MISSING
    try:
        return pickle.loads(data)
    except Exception:  # a damaged or foreign entry of any kind: compute it again
        path.unlink(missing_ok=True)
        return MISSING


def write_entry(folder: str, key: str, value: Any) -> None:
    """Store ``value`` under ``folder/key`` (silently skipped when the cache is not writable)."""
    try:
        write_atomic(cache_dir() / folder / f"{key}.pickle",
                     pickle.dumps(value, protocol=pickle.HIGHEST_PROTOCOL))
    except (OSError, pickle.PicklingError, TypeError, AttributeError, RecursionError):
        pass  # an unwritable cache or an unpicklable value only costs time


def remembered(folder: str, parts: Iterable[str | bytes], compute: Callable[[], Any]) -> Any:
    """Return ``compute()``, read from ``folder`` when an earlier run stored it under ``parts``.

    ``parts`` must name everything the value depends on (:func:`entry_key` adds armkit's
    release and the store format).
    """
    key = entry_key(parts)
    found = read_entry(folder, key)
    if found is not MISSING:
        return found
    value = compute()
    write_entry(folder, key, value)
    return value


MISSING: Any = _MISSING
"""What :func:`read_entry` returns for an absent entry."""

__all__ = ["MISSING", "STORE_VERSION", "cache_dir", "entry_key", "read_entry", "remembered",
           "source_digest", "write_atomic", "write_entry"]
