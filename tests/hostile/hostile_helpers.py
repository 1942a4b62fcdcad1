"""Shared helpers of the hostile-input corpus (issue 20)."""

from __future__ import annotations

import contextlib
import io
import os
from pathlib import Path

from armkit.cli import main

GOOD = ('armkit = 1\nkind = "dynamics"\ntitle = "one link"\n'
        '[[robot.planar]]\njoint = "R"\nlength = 1.0\nmass = 1.0\n')


def run(argv: list[str]) -> tuple[int, str, str]:
    """Run ``armkit argv`` in-process; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(argv)
    return status, out.getvalue(), err.getvalue()


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every entry under ``folder``: files by content, links by target, folders as b"/"."""
    found: dict[str, bytes] = {}
    if not os.path.lexists(folder):
        return found
    for root, dirs, files in os.walk(folder, followlinks=False):
        for name in dirs + files:
            path = Path(root) / name
            key = str(path.relative_to(folder))
            if path.is_symlink():
                found[key] = b"-> " + os.fsencode(os.readlink(path))
            elif path.is_dir():
                found[key] = b"/"
            else:
                found[key] = path.read_bytes()
    return found
