"""The output folder of ``armkit solve``: a manifest, foreign-file refusal, atomic swaps.

armkit records every file it writes into ``DIR/.armkit-manifest.json`` (its path relative
to DIR, its size and SHA-256). A later run may replace DIR only when DIR holds exactly
what that manifest lists, unchanged: any other file, folder or link (a user's notes, the
spec being solved, a report edited by hand) is *foreign*, and the run is refused with
the first foreign entry named, before anything is solved. A folder holding
``results.json`` but no manifest (an armkit older than 0.3, or another program's output)
is foreign too: armkit cannot tell what in it is its own.

The new output is written into a hidden staging folder beside DIR and moved into place
by renames only once complete; every :class:`OSError` on the way (read-only folder,
``/proc``, a name too long, a full disk, a file where a folder is needed) becomes one
:class:`OutputDirectoryError` line naming DIR, and the previous DIR is left as it was.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import shutil
import stat
import tempfile
import time
from pathlib import Path
from typing import Iterable

from armkit.errors import ArmkitError

MANIFEST = ".armkit-manifest.json"
"""The manifest's name inside the output folder."""
FORMAT = 1


class OutputDirectoryError(ArmkitError, ValueError):
    """The output directory cannot be (re)placed safely, or writing it failed."""


def os_error_text(exc: OSError) -> str:
    """Return ``exc`` as a short phrase without Python's ``[Errno N]`` prefix."""
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENAMETOOLONG:
        reason = "file name too long"
    elif exc.errno == errno.ENOSPC:
        reason = "no space left on the device"
    return reason


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _entries(folder: Path) -> Iterable[tuple[str, os.stat_result]]:
    """Yield ``(relative posix path, lstat)`` of everything under ``folder``, sorted."""
    stack = [""]
    while stack:
        prefix = stack.pop()
        base = folder / prefix if prefix else folder
        children = sorted(os.listdir(base))
        subfolders = []
        for name in children:
            relative = f"{prefix}/{name}" if prefix else name
            info = os.lstat(folder / relative)
            yield relative, info
            if stat.S_ISDIR(info.st_mode):
                subfolders.append(relative)
        stack.extend(reversed(subfolders))


def write_manifest(folder: Path, version: str) -> dict:
    """List every file and folder under ``folder`` in its manifest; return the manifest."""
    files, folders = {}, []
    for relative, info in _entries(folder):
        if relative == MANIFEST:
            continue
        if stat.S_ISDIR(info.st_mode):
            folders.append(relative)
        else:
            files[relative] = {"bytes": info.st_size, "sha256": _sha256(folder / relative)}
    manifest = {"armkit": version, "format": FORMAT, "folders": folders, "files": files}
    (folder / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    return manifest


def _read_manifest(folder: Path) -> dict | None:
    path = folder / MANIFEST
    if not path.is_file() or path.is_symlink():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (ValueError, UnicodeDecodeError):
        return None
    ok = (isinstance(data, dict) and isinstance(data.get("files"), dict)
          and isinstance(data.get("folders"), list))
    return data if ok else None


def first_foreign(folder: Path) -> str | None:
    """Return why ``folder`` holds something armkit did not write (first entry), or None."""
    manifest = _read_manifest(folder)
    if manifest is None:
        first = next(iter(_entries(folder)), None)
        if first is None:
            return None
        if (folder / "results.json").is_file():
            return ("holds results.json but no armkit manifest (an older armkit's output or "
                    f"another program's; first entry '{first[0]}')")
        return f"holds '{first[0]}', which armkit did not write"
    files, folders = manifest["files"], set(manifest["folders"])
    for relative, info in _entries(folder):
        if relative == MANIFEST:
            continue
        if stat.S_ISDIR(info.st_mode) and relative in folders:
            continue
        entry = files.get(relative)
        if not stat.S_ISREG(info.st_mode) or not isinstance(entry, dict):
            return f"holds '{relative}', which armkit did not write"
        if info.st_size != entry.get("bytes") or _sha256(folder / relative) != entry.get(
                "sha256"):
            return f"holds '{relative}', changed since armkit wrote it"
    return None


def _symlink_text(target: Path) -> str:
    try:
        real = target.resolve(strict=True)
    except RuntimeError:
        return "is a symbolic link in a loop"
    except OSError:
        return "is a dangling symbolic link"
    what = "a folder" if real.is_dir() else "a file"
    return f"is a symbolic link to {what} ({real}); give the real path"


def check_target(target: Path, inputs: Iterable[Path] = ()) -> None:
    """Raise :class:`OutputDirectoryError` unless ``target`` may be (re)placed.

    ``inputs`` are the spec files being solved: a target holding one is refused by name.
    """
    try:
        _check_target(target, list(inputs))
    except OSError as exc:
        raise OutputDirectoryError(f"{target}: cannot use as the output folder "
                                   f"({os_error_text(exc)})") from None


def _check_target(target: Path, inputs: list[Path]) -> None:
    if target.is_symlink():
        raise OutputDirectoryError(f"{target}: {_symlink_text(target)} (armkit writes only "
                                   "into a real folder: choose another -o DIR)")
    resolved = target.resolve()
    cwd = Path.cwd().resolve()
    if resolved == cwd or resolved in cwd.parents:
        raise OutputDirectoryError(f"{target}: refusing to replace the current directory "
                                   "or one above it (choose another -o DIR)")
    for spec in inputs:
        real = spec.resolve()
        if real == resolved or resolved in real.parents:
            raise OutputDirectoryError(f"{target}: holds the spec being solved ({spec}): "
                                       "refusing to replace it (choose another -o DIR)")
    if target.exists() and not target.is_dir():
        raise OutputDirectoryError(f"{target}: exists and is a file, not a folder (choose "
                                   "another -o DIR or remove it)")
    parent = target.parent if str(target.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        raise OutputDirectoryError(f"{target}: {parent} is a file, not a folder")
    name_max = _name_max(parent)
    if name_max and len(os.fsencode(target.name)) > name_max:
        raise OutputDirectoryError(f"{target}: the folder name is too long (expected at most "
                                   f"{name_max} bytes, got {len(os.fsencode(target.name))})")
    if target.is_dir():
        foreign = first_foreign(target)
        if foreign:
            raise OutputDirectoryError(f"{target}: {foreign}: refusing to replace it "
                                       "(move it away or choose another -o DIR)")


def _name_max(parent: Path) -> int:
    probe = parent
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    try:
        return int(os.pathconf(probe, "PC_NAME_MAX"))
    except (OSError, ValueError):
        return 255


def make_staging(target: Path) -> Path:
    """Create the hidden staging folder beside ``target`` (with the umask's permissions)."""
    parent = target.parent if str(target.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".armkit-staging-", dir=parent))
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(staging, 0o777 & ~mask)
    except OSError as exc:
        raise OutputDirectoryError(f"{target}: cannot write the output folder here "
                                   f"({os_error_text(exc)})") from None
    return staging


def move_into_place(staging: Path, target: Path) -> None:
    """Replace ``target`` by ``staging`` with renames; the old one is kept until done.

    The old folder is checked against its manifest again after it was renamed away (a
    file added meanwhile is not lost: the old folder is put back and the run refused).
    """
    backup = None
    try:
        if target.exists():
            backup = target.parent / f".armkit-old-{os.getpid()}-{time.monotonic_ns()}"
            os.rename(target, backup)
            foreign = first_foreign(backup)
            if foreign:
                os.rename(backup, target)
                backup = None
                raise OutputDirectoryError(f"{target}: {foreign} (added while solving): "
                                           "refusing to replace it")
        os.rename(staging, target)
    except OSError as exc:
        if backup is not None and not target.exists():
            os.rename(backup, target)
        raise OutputDirectoryError(f"{target}: cannot move the new output into place "
                                   f"({os_error_text(exc)}); the previous one is unchanged"
                                   ) from None
    if backup is not None:
        shutil.rmtree(backup, ignore_errors=True)
