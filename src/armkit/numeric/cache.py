"""On-disk caches keyed by a model's content: derivations and generated kernels.

The cache lives in ``$ARMKIT_CACHE_DIR`` or else ``~/.cache/armkit``. A robot's key is the
SHA-256 of everything its dynamics depend on (form, joint types, every body's mass,
inertia, COM, rotation and angular Jacobian, gravity, tip, numeric parameters) plus
:data:`CACHE_VERSION`, so a changed model or a changed derivation code never reads a
stale entry. Entries are written atomically (temporary file, then rename).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
import time
from pathlib import Path

import sympy as sp

from armkit.model.dynamics import EquationsOfMotion, derive_dynamics

CACHE_VERSION = "armkit-dynamics-4"
"""Bump when the derivation's output form changes (the key also hashes the source of the
derivation modules, :data:`DERIVATION_MODULES`, so an edited derivation never reads a
stale entry)."""

DERIVATION_MODULES = ("dynamics.py", "compact.py", "phasor.py", "simplify.py", "robot.py",
                      "kinematics.py", "drive.py", "chain.py", "series.py", "equations.py",
                      "spatial.py")

SLOW_DERIVATION_S = 0.5
"""Derivations at least this slow [s] are stored on disk by :func:`cached_dynamics`."""


def cache_dir() -> Path:
    """Return the cache root: ``$ARMKIT_CACHE_DIR`` if set, else ``~/.cache/armkit``."""
    root = os.environ.get("ARMKIT_CACHE_DIR")
    return Path(root) if root else Path.home() / ".cache" / "armkit"


def _code_digest() -> str:
    if not _CODE:
        digest = hashlib.sha256()
        here = Path(__file__).parent
        for name in DERIVATION_MODULES:
            try:
                digest.update((here / name).read_bytes())
            except OSError:
                digest.update(name.encode())
        _CODE.append(digest.hexdigest())
    return _CODE[0]


_CODE: list = []


def content_key(robot, *extra: str) -> str:
    """Return a hex digest identifying the robot's dynamics (and ``extra`` strings)."""
    digest = hashlib.sha256(CACHE_VERSION.encode())
    digest.update(_code_digest().encode())
    parts = [robot.form, repr(robot.joint_types), sp.srepr(robot.q), sp.srepr(robot.gravity),
             sp.srepr(robot.tip)]
    for body in robot.bodies:
        parts += [sp.srepr(x) for x in (body.mass, body.inertia, body.com, body.rotation,
                                        body.angular_jacobian)]
    if robot.drive is not None:
        parts.append(robot.drive.key())
    for joint in robot.chain:
        parts += [joint.joint, sp.srepr(joint.origin), sp.srepr(joint.axis),
                  sp.srepr(joint.after)]
    for link in robot.chain_bodies:
        parts += [sp.srepr(x) for x in (link.mass, link.com, link.inertia)]
    parts += [f"{sp.srepr(k)}={float(v)!r}"
              for k, v in sorted(robot.params.items(), key=lambda kv: str(kv[0]))]
    for part in (*parts, *extra):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()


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


def cached_dynamics(robot, *, min_seconds: float = SLOW_DERIVATION_S):
    """``derive_dynamics(robot)``, read from disk when a previous slow run stored it.

    Parameters
    ----------
    robot : Robot
    min_seconds : float
        Store the result when deriving took at least this long [s].

    Returns
    -------
    EquationsOfMotion
    """
    path = cache_dir() / "dynamics" / f"{content_key(robot)}.pickle"
    if path.exists():
        try:
            fields = pickle.loads(path.read_bytes())
            return EquationsOfMotion(robot=robot, **fields)
        except (OSError, pickle.UnpicklingError, EOFError, TypeError, AttributeError):
            path.unlink(missing_ok=True)  # unreadable entry: derive again
    start = time.perf_counter()
    eom = derive_dynamics(robot)
    if time.perf_counter() - start >= min_seconds:
        fields = dict(M=eom.M, c=eom.c, g=eom.g, S=eom.S, christoffel=eom.christoffel,
                      kinetic=eom.kinetic, potential=eom.potential, torque=eom.torque,
                      friction=eom.friction, rotor_inertia=eom.rotor_inertia,
                      skew=eom.skew, series=eom.series)
        try:
            write_atomic(path, pickle.dumps(fields, protocol=pickle.HIGHEST_PROTOCOL))
        except OSError:
            pass  # a read-only cache only costs time
    return eom
