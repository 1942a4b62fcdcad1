"""Symbolic UR5 derivations beside the Robotics Toolbox's symbolic ``rne`` and skidy.

* **UR5, the Toolbox's DH parameters, numbers** (``rtb.models.DH.UR5``: standard DH rows,
  masses and centres of mass, no inertia tensors, no motor terms): armkit's
  :func:`~armkit.model.dynamics.derive_dynamics` (M, c, g: the Fourier route) against
  ``DH.UR5(symbolic=True).rne(q, qd, qdd)`` with SymPy symbols for q, q̇, q̈. The Toolbox's
  ``inertia``, ``gravload`` and ``coriolis`` refuse symbols (they fill float arrays), so
  its M and g are built from ``rne`` as ``inertia`` does numerically: column i of M is
  ``rne(q, 0, e_i, gravity=0)``, g is ``rne(q, 0, 0)``.
* **The same arm with symbolic parameters** (lengths a, d, masses and COM coordinates as
  symbols, zero entries kept as exact zeros), joints 1-3 (the arm without its wrist) and,
  in the full run, all six: armkit's generic route (bounded tidying) against the
  Toolbox's ``rne`` on a ``DHRobot`` built from the same symbols.
* **UR5 from ``robots/ur5.urdf``** (the ROS-Industrial description, different inertials
  from the Toolbox's DH model): armkit's URDF route against skidy's
  ``closed_form_inv_dyn_body_fixed`` (``simplify=False``, one process; the full run also
  tries skidy's default ``simplify=True``) on the same file. skidy's reader snaps numbers
  within 1e-4 of 0, ±1, π/2 … by default (the file's ``1.57079632679`` becomes π/2), so
  the two agree to about 1e-11, not to round-off.

Every side runs in a child process (spawn) with a time limit and fresh SymPy caches;
armkit's side calls ``derive_dynamics.__wrapped__`` (not its in-memory cache, nor the
on-disk :func:`~armkit.numeric.cache.cached_dynamics`) with ``ARMKIT_CACHE_DIR`` pointed at
a new empty directory, so no side reads a derivation from a cache. Only the derivation is
timed; each child then counts operations (``sympy.count_ops``, a tree count) and distinct
nodes (:func:`armkit.bench.trees.evaluate`, shared subtrees once) and evaluates its result
at the same random states (q, q̇, q̈ in [-π, π]); the parent compares u = M q̈ + c + g, M
and g of the two sides: a disagreement beyond :data:`TOLERANCE` (relative to the largest
value) fails the module, so a timing is never reported for two different robots. A side
that hits its limit is reported as "not finished within N s" (for the anchor: the speedup
is then a lower bound); an anchor that raises is reported with its error; a missing
package is reported as skipped.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from armkit.bench.dynamics import fresh_sympy, row, run_limited
from armkit.bench.trees import evaluate, split_u_M_g, state_env

TOLERANCE = 1e-9
"""Largest relative difference [-] between two sides' u, M or g at the random states."""

STATES = 5
"""Random states at which both sides are evaluated."""


@dataclass(frozen=True)
class DHArm:
    """A revolute arm in standard DH rows with inertial data (SI units).

    ``alpha_half_pi[i] * pi / 2`` is the twist of row i; ``com`` is in the link's own DH
    frame, ``inertia`` the principal moments at the COM in that frame [kg m^2].
    """

    name: str
    a: tuple[float, ...]
    d: tuple[float, ...]
    alpha_half_pi: tuple[int, ...]
    mass: tuple[float, ...]
    com: tuple[tuple[float, float, float], ...]
    inertia: tuple[tuple[float, float, float], ...]

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.a)


UR5_TOOLBOX = DHArm(
    name="UR5 (Toolbox DH parameters)",
    a=(0, -0.42500, -0.39225, 0, 0, 0), d=(0.089459, 0, 0, 0.10915, 0.09465, 0.0823),
    alpha_half_pi=(1, 0, 0, 1, -1, 0), mass=(3.7000, 8.3930, 2.33, 1.2190, 1.2190, 0.1897),
    com=((0, -0.02561, 0.00193), (0.2125, 0, 0.11336), (0.15, 0, 0.0265),
         (0, -0.0018, 0.01634), (0, -0.0018, 0.01634), (0, 0, -0.001159)),
    inertia=((0, 0, 0),) * 6)
"""``roboticstoolbox.models.DH.UR5`` (Toolbox 1.5) as published: no inertia tensors."""

SYMBOLIC_KINDS = ("numbers", "masses", "all")
"""Which parameters :func:`parameters` makes symbols: none, the masses, or the lengths,
masses and COM coordinates (the twists and inertia tensors stay numbers)."""


def parameters(arm: DHArm, kind: str = "numbers") -> tuple[list[tuple], dict[str, float]]:
    """Return each row's ``(a, d, mass, com)`` as SymPy values, and the symbols' values.

    A zero stays an exact zero (as a textbook writes ``a1 = 0``); a symbol is named
    ``a2``, ``d1``, ``m3``, ``r2x`` and is real (masses positive).
    """
    if kind not in SYMBOLIC_KINDS:
        raise ValueError(f"kind must be one of {SYMBOLIC_KINDS}, got {kind!r}")
    values: dict[str, float] = {}

    def value(name: str, number: float, symbolic: bool, **assumptions) -> sp.Expr:
        if number == 0:
            return sp.Integer(0)
        if not symbolic:
            return sp.Float(number)
        values[name] = float(number)
        return sp.Symbol(name, **assumptions)

    rows = []
    for i in range(arm.n):
        geometry = kind == "all"
        rows.append((value(f"a{i + 1}", arm.a[i], geometry, real=True),
                     value(f"d{i + 1}", arm.d[i], geometry, real=True),
                     value(f"m{i + 1}", arm.mass[i], kind != "numbers", positive=True),
                     tuple(value(f"r{i + 1}{axis}", arm.com[i][k], geometry, real=True)
                           for k, axis in enumerate("xyz"))))
    return rows, values


def random_states(n: int, count: int = STATES, seed: int = 0) -> np.ndarray:
    """Return ``count`` random ``(q, dq, ddq)`` rows, shape (count, 3 n), in [-pi, pi]."""
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, (count, 3 * n))


# ------------------------------------------------------------------------------------------
# the sides, each run in a child process
# ------------------------------------------------------------------------------------------
def armkit_dh_robot(arm: DHArm, kind: str = "numbers"):
    """Build ``arm`` as an armkit DH chain (gravity -9.81 z); also return the symbols' values."""
    from armkit.model.robot import DHLink, dh_chain

    rows, values = parameters(arm, kind)
    links = [DHLink("R", a, arm.alpha_half_pi[i] * sp.pi / 2, d, 0, m, com,
                    sp.diag(*[sp.Float(x) for x in arm.inertia[i]]))
             for i, (a, d, m, com) in enumerate(rows)]
    return dh_chain(links, gravity=(0, 0, -9.81), name=arm.name), values


@contextlib.contextmanager
def _empty_cache():
    """Point ``ARMKIT_CACHE_DIR`` at a new empty directory for the block."""
    previous = os.environ.get("ARMKIT_CACHE_DIR")
    with tempfile.TemporaryDirectory(prefix="armkit-bench-cache-") as folder:
        os.environ["ARMKIT_CACHE_DIR"] = folder
        try:
            yield
        finally:
            if previous is None:
                os.environ.pop("ARMKIT_CACHE_DIR", None)
            else:
                os.environ["ARMKIT_CACHE_DIR"] = previous


def armkit_side(source, states: np.ndarray, kind: str = "numbers") -> dict:
    """Derive M, c, g by armkit (no cache); time, count and evaluate them at ``states``.

    ``source`` is a :class:`DHArm` or the path of a URDF (tip ``tool0``).
    """
    from armkit.model.dynamics import derive_dynamics

    if isinstance(source, DHArm):
        robot, values = armkit_dh_robot(source, kind)
    else:
        from armkit.model.urdf import load_urdf

        robot, values = load_urdf(source, tip="tool0"), {}
    with _empty_cache():
        fresh_sympy()
        start = time.perf_counter()
        eom = derive_dynamics.__wrapped__(robot)  # not the in-memory cache either
        seconds = time.perf_counter() - start
    ops = {key: int(sp.count_ops(getattr(eom, key))) for key in ("M", "c", "g", "u")}
    flat = [*eom.u, *eom.M, *eom.g]
    symbols = set().union(*(e.free_symbols for e in flat))
    found, nodes = evaluate(flat, state_env(robot.q, robot.dq, robot.ddq, states, values, symbols))
    return dict(seconds=seconds, ops=ops, nodes=nodes,
                values=split_u_M_g(found, robot.n, len(states)))


def toolbox_robot(arm: DHArm, kind: str = "numbers"):
    """Build ``arm`` as a symbolic Toolbox ``DHRobot`` (``DH.UR5(symbolic=True)`` for the UR5)."""
    import roboticstoolbox as rtb
    import spatialmath.base.symbolic as sym

    if arm == UR5_TOOLBOX and kind == "numbers":
        robot = rtb.models.DH.UR5(symbolic=True)
        _check_same(robot, arm)
        return robot, {}
    rows, values = parameters(arm, kind)
    links = [rtb.RevoluteDH(a=a, d=d, alpha=arm.alpha_half_pi[i] * sym.pi() / 2, m=m,
                            r=list(com), I=list(arm.inertia[i]), G=1)
             for i, (a, d, m, com) in enumerate(rows)]
    return rtb.DHRobot(links, name=arm.name, symbolic=True), values


def _check_same(robot, arm: DHArm) -> None:
    """Refuse to time the Toolbox's UR5 if its parameters are not :data:`UR5_TOOLBOX`'s."""
    for i, link in enumerate(robot.links):
        published = (link.a, link.d, link.m, *link.r, float(link.alpha))
        ours = (arm.a[i], arm.d[i], arm.mass[i], *arm.com[i], arm.alpha_half_pi[i] * np.pi / 2)
        if not np.allclose(np.array(published, dtype=float), ours, rtol=0, atol=1e-12) or \
                np.any(np.asarray(link.I, dtype=float)) or link.Jm or np.any(link.B):
            raise AssertionError(f"the Toolbox's UR5 row {i + 1} differs from UR5_TOOLBOX")


def toolbox_side(arm: DHArm, states: np.ndarray, kind: str = "numbers") -> dict:
    """Time the Toolbox's symbolic ``rne`` of ``arm``; build M and g from ``rne`` too."""
    fresh_sympy()
    robot, values = toolbox_robot(arm, kind)
    n = arm.n
    q, dq, ddq = (sp.symbols(f"{name}1:{n + 1}", real=True) for name in ("q", "dq", "ddq"))
    start = time.perf_counter()
    tau = robot.rne(q, dq, ddq)
    seconds = time.perf_counter() - start
    zero, start = [0] * n, time.perf_counter()
    columns = [robot.rne(q, zero, [int(j == i) for j in range(n)], gravity=[0, 0, 0])
               for i in range(n)]
    gravity = robot.rne(q, zero, zero)
    mg_seconds = time.perf_counter() - start
    M = [columns[j][i] for i in range(n) for j in range(n)]
    ops = {"u": int(sp.count_ops(list(tau))), "M": int(sp.count_ops(M)),
           "g": int(sp.count_ops(list(gravity)))}
    flat = [*tau, *M, *gravity]
    symbols = set().union(*(sp.sympify(e).free_symbols for e in flat))
    found, nodes = evaluate(flat, state_env(q, dq, ddq, states, values, symbols))
    return dict(seconds=seconds, mg_seconds=mg_seconds, ops=ops, nodes=nodes,
                values=split_u_M_g(found, n, len(states)))


def root_first(urdf_text: str) -> str:
    """Declare the URDF's root link, and the joints that hang from it, first.

    skidy's URDF reader (0.0.1) takes the links in file order, the first as the fixed
    base, and looks a fixed parent joint up among the joints declared before it;
    ``robots/ur5.urdf`` declares ``world`` and ``world_joint`` last, and skidy fails on it
    with ``KeyError: 'world_joint'``. Moving the declarations changes nothing else
    (comments are not kept).
    """
    import xml.etree.ElementTree as ET

    robot = ET.fromstring(urdf_text)
    links = [e for e in robot if e.tag == "link"]
    joints = [e for e in robot if e.tag == "joint"]
    children = {c.get("link") for j in joints for c in j.findall("child")}
    roots = [e for e in links if e.get("name") not in children]
    if len(roots) != 1:
        raise ValueError(f"a URDF needs one root link, found {len(roots)}")
    root = roots[0].get("name")
    first = [roots[0], *(j for j in joints
                         if any(p.get("link") == root for p in j.findall("parent")))]
    for element in first:
        robot.remove(element)
    for k, element in enumerate(first):
        robot.insert(k, element)
    return ET.tostring(robot, encoding="unicode")


def skidy_side(urdf: str, states: np.ndarray, simplify: bool = False) -> dict:
    """Time skidy's closed-form inverse dynamics of a URDF; count and evaluate M, g, Q.

    skidy's own defaults otherwise (numbers near 0, ±1, π/2 … snapped, as its reader does
    by default); ``parallel=False`` (one process, as every other side here).
    """
    import io

    from skidy import robot_from_urdf

    fresh_sympy()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "robot.urdf"
        path.write_text(root_first(Path(urdf).read_text()))
        skd = robot_from_urdf(str(path))
    with contextlib.redirect_stdout(io.StringIO()):  # skidy prints its progress
        start = time.perf_counter()
        skd.closed_form_inv_dyn_body_fixed(simplify=simplify, parallel=False)
        seconds = time.perf_counter() - start
    n = len(skd.q)
    ops = {"M": int(sp.count_ops(skd.M)), "g": int(sp.count_ops(skd.Qgrav))}
    flat = [*skd.Q, *skd.M, *skd.Qgrav]
    symbols = set().union(*(e.free_symbols for e in flat))
    env = state_env(list(skd.q), list(skd.qd), list(skd.q2d), states, {}, symbols)
    found, nodes = evaluate(flat, env)
    return dict(seconds=seconds, ops=ops, nodes=nodes, values=split_u_M_g(found, n, len(states)))


# ------------------------------------------------------------------------------------------
# rows
# ------------------------------------------------------------------------------------------
def agreement(ours: dict, theirs: dict) -> dict[str, float]:
    """Largest difference of u, M and g, relative to the largest value (at least 1)."""
    found = {}
    for key in ("u", "M", "g"):
        a, b = ours["values"][key], theirs["values"][key]
        found[key] = float(np.abs(a - b).max() / max(1.0, float(np.abs(b).max())))
    return found


def _checked(label: str, ours: dict, theirs: dict) -> str:
    errors = agreement(ours, theirs)
    worst = max(errors.values())
    if not worst <= TOLERANCE:
        raise AssertionError(f"{label}: armkit and the anchor disagree at the random states "
                             f"(relative differences {errors}): not the same robot")
    return (f"agree at {STATES} random states: u {errors['u']:.1e}, M {errors['M']:.1e}, "
            f"g {errors['g']:.1e} (relative)")


def _run(function, args, limit: float) -> dict | str:
    """Return a side's result, or a sentence saying why there is none."""
    start = time.perf_counter()
    try:
        result = run_limited(function, args, limit)
    except Exception as exc:  # an anchor that breaks is reported, not fatal
        return (f"failed after {time.perf_counter() - start:.0f} s (child process): "
                f"{type(exc).__name__}: {exc}")
    return f"not finished within {limit:.0f} s" if result is None else result


def _ops(side: dict) -> str:
    return ", ".join(f"{key} {value:,}" for key, value in side["ops"].items())


def _row(name: str, anchor: str, ours: dict | str, theirs: dict | str, limit: float,
         extra: str = "") -> dict:
    if isinstance(ours, str):
        return row(name, anchor, None, theirs["seconds"] if isinstance(theirs, dict) else None,
                   f"armkit {ours}")
    mine = f"ops ours: {_ops(ours)} ({ours['nodes']:,} distinct nodes)"
    if isinstance(theirs, str):
        lower = theirs.startswith("not finished")
        return row(name, anchor, ours["seconds"], limit if lower else None,
                   f"{mine}; anchor {theirs}", lower_bound=lower)
    detail = (f"{mine}; anchor: {_ops(theirs)} ({theirs['nodes']:,} distinct nodes){extra}; "
              f"{_checked(name, ours, theirs)}")
    return row(name, anchor, ours["seconds"], theirs["seconds"], detail)


def _has(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def toolbox_rows(quick: bool) -> list[dict]:
    """Time the Toolbox's UR5 (numbers) and its symbolic-parameter variant beside ours."""
    limit = 120.0 if quick else 900.0
    cases = [(UR5_TOOLBOX, "numbers", "numeric parameters"),
             (first_joints(UR5_TOOLBOX, 3), "all", "symbolic a, d, masses, COMs")]
    if not quick:
        cases.append((UR5_TOOLBOX, "all", "symbolic a, d, masses, COMs"))
    rows = []
    for arm, kind, what in cases:
        name = f"symbolic M, c, g: {arm.name}, {what}"
        anchor = "rtb DHRobot.rne, SymPy q, qd, qdd (no simplification)"
        states = random_states(arm.n)
        ours = _run(armkit_side, (arm, states, kind), limit)
        if not _has("roboticstoolbox"):
            rows.append(row(name, anchor, ours["seconds"] if isinstance(ours, dict) else None,
                            None, "roboticstoolbox-python is not installed"))
            continue
        theirs = _run(toolbox_side, (arm, states, kind), limit)
        extra = "" if isinstance(theirs, str) else \
            f"; its M and g from {arm.n + 1} more rne calls in {theirs['mg_seconds']:.2g} s"
        rows.append(_row(name, anchor, ours, theirs, limit, extra))
    return rows


def first_joints(arm: DHArm, k: int) -> DHArm:
    """Return the arm's first ``k`` rows (e.g. the UR5 without its wrist)."""
    return DHArm(f"{arm.name}, joints 1-{k}", arm.a[:k], arm.d[:k], arm.alpha_half_pi[:k],
                 arm.mass[:k], arm.com[:k], arm.inertia[:k])


def skidy_rows(quick: bool) -> list[dict]:
    """Time the URDF UR5 beside skidy (``simplify=False``; the full run also ``True``)."""
    from armkit.spec.builtin import BUILTIN_DIR

    path = str(BUILTIN_DIR / "robots" / "ur5.urdf")
    limit = 300.0 if quick else 600.0
    states = random_states(6)
    name = "symbolic M, c, g: UR5 (robots/ur5.urdf)"
    ours = _run(armkit_side, (path, states), limit)
    if not _has("skidy"):
        return [row(name, "skidy", ours["seconds"] if isinstance(ours, dict) else None, None,
                    "skidy is not installed (pip install skidy)")]
    rows = []
    for simplify in (False,) if quick else (False, True):
        anchor = f"skidy closed_form_inv_dyn_body_fixed (simplify={simplify}, one process)"
        theirs = _run(skidy_side, (path, states, simplify), limit)
        rows.append(_row(name, anchor, ours, theirs, limit))
    return rows


def benchmarks(quick: bool) -> list[dict]:
    """Every symbolic UR5 benchmark (see the module docstring)."""
    return [*toolbox_rows(quick), *skidy_rows(quick)]
