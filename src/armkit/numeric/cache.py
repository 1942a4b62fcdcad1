"""On-disk caches keyed by a model's content: derivations and generated kernels.

The cache lives in ``$ARMKIT_CACHE_DIR`` or else ``~/.cache/armkit``. A robot's key is the
SHA-256 of everything its dynamics depend on (form, joint types, every body's mass,
inertia, COM, rotation and angular Jacobian, gravity, tip, numeric parameters) plus
:data:`CACHE_VERSION`, so a changed model or a changed derivation code never reads a
stale entry. Entries are written atomically (temporary file, then rename).
"""

from __future__ import annotations

import hashlib
import pickle
import time
from pathlib import Path

import sympy as sp
from sympy.core.cache import clear_cache

import armkit.model
from armkit.model.dynamics import EquationsOfMotion, derive_dynamics
from armkit.model.series import ClosedFormTooLarge
from armkit.store import cache_dir, source_digest, write_atomic
from armkit.symbolic.printed import expression_digest
from armkit.version import __version__

CACHE_VERSION = "armkit-dynamics-4"
"""Bump when the derivation's output form changes (the key also hashes the source of the
derivation modules, :data:`DERIVATION_MODULES`, so an edited derivation never reads a
stale entry)."""

DERIVATION_MODULES = ("model/dynamics.py", "model/compact.py", "model/phasor.py",
                      "model/robot.py", "model/kinematics.py", "model/drive.py",
                      "model/chain.py", "model/series.py", "model/equations.py",
                      "model/spatial.py", "symbolic/factor.py", "symbolic/tidy.py",
                      "symbolic/trig.py", "symbolic/derivative.py")
"""The modules (relative to the ``armkit`` package) whose source is part of every key."""

SLOW_DERIVATION_S = 0.5
"""Derivations at least this slow [s] are stored on disk by :func:`cached_dynamics`."""


def _code_digest() -> str:
    if not _CODE:
        package = Path(armkit.model.__file__).parent.parent
        _CODE.append(source_digest(*(package / name for name in DERIVATION_MODULES)))
    return _CODE[0]


_CODE: list = []


def content_key(robot, *extra: str) -> str:
    """Return a hex digest identifying the robot's dynamics (and ``extra`` strings)."""
    digest = hashlib.sha256(f"{CACHE_VERSION}\0{__version__}".encode())
    digest.update(_code_digest().encode())
    parts = [robot.form, repr(robot.joint_types), _part(robot.q), _part(robot.gravity),
             _part(robot.tip)]
    for body in robot.bodies:
        parts += [_part(x) for x in (body.mass, body.inertia, body.com, body.rotation,
                                     body.angular_jacobian)]
    if robot.drive is not None:
        parts.append(robot.drive.key())
    for joint in robot.chain:
        parts += [joint.joint, _part(joint.origin), _part(joint.axis), _part(joint.after)]
    for link in robot.chain_bodies:
        parts += [_part(x) for x in (link.mass, link.com, link.inertia)]
    parts += [f"{_part(k)}={float(v)!r}"
              for k, v in sorted(robot.params.items(), key=lambda kv: str(kv[0]))]
    for part in (*parts, *extra):
        digest.update(part.encode())
        digest.update(b"\0")
    return digest.hexdigest()


def _part(value) -> str:
    """Return the key part of a SymPy value: its structural digest (else its ``srepr``)."""
    found = expression_digest(value)
    return f"#{found[0]}" if found is not None else sp.srepr(value)


def load_expressions(data: bytes):
    """Unpickle SymPy values exactly as they were stored (no re-evaluation).

    SymPy rebuilds a pickled expression through its constructors, which by default
    evaluate again: a derivation kept in a deliberately unevaluated form (nested products
    of coefficients and velocities, as the derivation builds them) would come back
    flattened and re-ordered, a different expression than the cold run's, and rebuilding it
    costs several times the reading. Under ``evaluate(False)`` every node is rebuilt from
    its stored arguments as is. SymPy's construction cache is cleared before (so no node
    comes from an earlier evaluated construction) and after (so no later evaluated
    construction returns a node built here).
    """
    clear_cache()
    try:
        with sp.evaluate(False):
            return pickle.loads(data)
    finally:
        clear_cache()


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

    Raises
    ------
    ClosedFormTooLarge
        When the closed form is over its budget (remembered as well: a slow attempt that
        ended so is not made again for the same robot and code).
    """
    path = cache_dir() / "dynamics" / f"{content_key(robot)}.pickle"
    too_large = path.with_suffix(".too-large")
    if too_large.exists():  # a previous run found the closed form over its budget
        try:
            terms = int(too_large.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            too_large.unlink(missing_ok=True)
        else:
            raise ClosedFormTooLarge(terms)
    if path.exists():
        try:
            fields = load_expressions(path.read_bytes())
            return EquationsOfMotion(robot=robot, **fields)
        except (OSError, pickle.UnpicklingError, EOFError, TypeError, AttributeError):
            path.unlink(missing_ok=True)  # unreadable entry: derive again
    start = time.perf_counter()
    try:
        eom = derive_dynamics(robot)
    except ClosedFormTooLarge as exc:  # remembered: the next run does not try again
        if time.perf_counter() - start >= min_seconds:
            try:
                write_atomic(too_large, str(exc.terms).encode())
            except OSError:
                pass
        raise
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
