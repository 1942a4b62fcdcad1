"""Reading a ``constrained-dynamics`` spec into one frozen record.

Every key of the kind's sections, ``[reference]`` included, is read here through the
located :class:`armkit.spec.Table` readers, so a bad value is one ``FILE:LINE: ...``
error before any derivation starts. The keys are listed in ``docs/spec-format.md``; the
method is in ``docs/constrained-dynamics.md``.

Sections: ``[constraints] h, D, assume, joints``; ``[dynamics] inertia``;
``[evaluate] q, v, u``; ``[simulate] T, dt, torque, q0, v0, alpha, beta`` with
``[simulate.hybrid] v, lambda, Kv``; ``[reference]``
(:mod:`armkit.kinds.constrained_dynamics.stated`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Literal, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.constrained.singular import Inequality
from armkit.kinds.constrained_dynamics.stated import StatedReferences, read_references
from armkit.model.robot import Robot
from armkit.model.symbols import joint_symbols, t
from armkit.numeric.arrays import frozen
from armkit.spec import Spec, Table, robot_from_spec
from armkit.symbolic.parser import parse_expression
from armkit.symbolic.types import IM

CONSTRAINT_KEYS = {"h", "D", "assume", "joints"}
DYNAMICS_KEYS = {"inertia"}
EVALUATE_KEYS = {"q", "v", "u"}
SIMULATE_KEYS = {"T", "dt", "torque", "q0", "v0", "alpha", "beta", "hybrid"}
HYBRID_KEYS = {"v", "lambda", "Kv"}
MAX_STEPS = 200_000
MAX_DURATION = 3600.0  # s of simulated time
"""Largest number of integration steps ``T/dt`` a ``[simulate]`` section may ask for
(each of the three simulations samples its trajectory every ``dt``)."""
_COMPARISON = re.compile(r"(<=|>=|<|>)")


@dataclass(frozen=True)
class Evaluation:
    r"""The ``[evaluate]`` point: a configuration, and optionally a velocity and torques.

    Attributes
    ----------
    q : array, shape (n,)  [rad]
    v : array, shape (n - m,), or None
        Pseudo-velocity :math:`v = D(q)\dot q` (zero when only ``u`` is given).
    u : array, shape (n,), or None  [N m]
        Joint torques; with them the reduced acceleration and the constraint force are
        evaluated.
    """

    q: np.ndarray
    v: np.ndarray | None = None
    u: np.ndarray | None = None


@dataclass(frozen=True)
class HybridControl:
    """``[simulate.hybrid]``: the references of the hybrid force/velocity controller.

    Attributes
    ----------
    v : tuple of sympy.Expr, length n - m
        Desired pseudo-velocity as functions of ``t``.
    lam : tuple of sympy.Expr, length m
        Desired constraint force as functions of ``t``.
    Kv : array, shape (n - m, n - m)
        Velocity gain.
    """

    v: tuple[sp.Expr, ...]
    lam: tuple[sp.Expr, ...]
    Kv: np.ndarray


@dataclass(frozen=True)
class Simulation:
    """``[simulate]``: the run integrated by the reduced and the multiplier models.

    Attributes
    ----------
    T, dt : float  [s]
        Duration and sampling step.
    alpha, beta : float
        Baumgarte gains of the multiplier model.
    torque : tuple of sympy.Expr, length n
        Joint torques as functions of ``q``, ``dq`` and ``t`` [N m].
    q0 : array, shape (n,)
        A guess of the initial configuration (projected onto h(q) = 0).
    v0 : array, shape (n - m,)
        Initial pseudo-velocity.
    hybrid : HybridControl or None
    """

    T: float
    dt: float
    alpha: float
    beta: float
    torque: tuple[sp.Expr, ...]
    q0: np.ndarray
    v0: np.ndarray
    hybrid: HybridControl | None = None


@dataclass(frozen=True)
class ConstrainedInputs:
    """What :func:`read` found in a ``constrained-dynamics`` spec.

    Attributes
    ----------
    spec : Spec
    robot : Robot or None
    q : tuple of sympy.Symbol, length n
    h : tuple of sympy.Expr, length m
        The constraints :math:`h(q) = 0`.
    D : ImmutableMatrix, shape (n - m, n), or None
        A given completion; armkit chooses one when ``None``.
    inequalities : tuple of (lhs, op, rhs)
        The parameter region of ``[constraints] assume``.
    inertia : {"generic", "model"}
    params : mapping of sympy.Symbol to float
        The ``[params]`` values.
    evaluate : Evaluation or None
    simulate : Simulation or None
    references : StatedReferences
    """

    spec: Spec
    robot: Robot | None
    q: tuple[sp.Symbol, ...]
    h: tuple[sp.Expr, ...]
    D: IM | None
    inequalities: tuple[Inequality, ...]
    inertia: Literal["generic", "model"]
    params: Mapping[sp.Symbol, float]
    evaluate: Evaluation | None
    simulate: Simulation | None
    references: StatedReferences


def _joint_count(cons: Table, robot: Robot | None) -> int:
    if robot is None:
        return cons.integer("joints", minimum=2, maximum=12)
    if "joints" in cons and cons.integer("joints") != robot.n:
        raise cons.error("joints", f"[constraints] joints = {cons.integer('joints')} but "
                         f"the robot has {robot.n} joints")
    return robot.n


def _read_h(cons: Table, names: Mapping[str, sp.Basic], q: Sequence[sp.Symbol]
            ) -> tuple[sp.Expr, ...]:
    n = len(q)
    h = cons.expr_vector("h", names)
    if not 1 <= len(h) < n:
        raise cons.error("h", f"[constraints] h must hold between 1 and {n - 1} constraints "
                         f"for {n} joints, got {len(h)}")
    for i, e in enumerate(h):
        if not e.free_symbols & set(q):
            raise cons.error("h", f"[constraints] h[{i}] does not depend on q1..q{n}")
    rank = _generic_rank(h, q)
    if rank < len(h):
        raise cons.error("h", f"[constraints] the {len(h)} constraints are dependent or "
                         f"contradictory: their Jacobian dh/dq has rank {rank} at generic "
                         "configurations (e.g. two constraints on the same joint sum)")
    return tuple(h)


def _generic_rank(h: Sequence[sp.Expr], q: Sequence[sp.Symbol]) -> int:
    """Return the largest rank of dh/dq at three seeded random points (all symbols drawn)."""
    jacobian = sp.Matrix(list(h)).jacobian(list(q))
    symbols = sorted(jacobian.free_symbols, key=str)
    rng = np.random.default_rng(20)
    best = 0
    for _ in range(3):
        values = {s: sp.Float(v) for s, v in zip(symbols, rng.uniform(0.3, 1.7, len(symbols)),
                                                  strict=True)}
        try:
            numeric = np.array(jacobian.subs(values).evalf(), dtype=float)
        except (TypeError, ValueError):  # not real at this point: try another
            continue
        if np.all(np.isfinite(numeric)):
            best = max(best, int(np.linalg.matrix_rank(numeric)))
    return best if best else len(h)


def _inequalities(spec: Spec, table: Table, names: Mapping[str, sp.Basic]
                  ) -> tuple[Inequality, ...]:
    raw = table.raw("assume", [])
    raw = [raw] if isinstance(raw, str) else raw
    if not isinstance(raw, list) or not all(isinstance(x, str) for x in raw):
        raise table.error("assume", "[constraints] assume must be a list of inequalities "
                          "such as [\"l1 < k\", \"k < l1 + l2\"]")
    out: list[Inequality] = []
    for i, text in enumerate(raw):
        parts = _COMPARISON.split(text)
        if len(parts) < 3:
            raise table.error("assume", f"[constraints] assume[{i}] {text!r} has no <, >, "
                              "<= or >=")
        line = spec.line_of(("constraints", "assume", i))
        exprs = [parse_expression(p, names, source=spec.source, line=line,
                                  what=f"[constraints] assume[{i}]") for p in parts[::2]]
        for lhs, op, rhs in zip(exprs, parts[1::2], exprs[1:], strict=False):
            out.append((lhs, op, rhs))
    return tuple(out)


def _read_inertia(spec: Spec, robot: Robot | None) -> Literal["generic", "model"]:
    dyn = spec.table("dynamics")
    dyn.check_keys(DYNAMICS_KEYS)
    default = "model" if robot is not None and robot.inertial else "generic"
    inertia = dyn.string("inertia", default, choices=["generic", "model"])
    if inertia == "model" and (robot is None or not robot.inertial):
        raise dyn.error("inertia", "[dynamics] inertia = \"model\" needs a [robot] with mass "
                        "data for every link (or use \"generic\")")
    return "model" if inertia == "model" else "generic"


def _symbols(*items: sp.Basic | IM | None) -> set[sp.Symbol]:
    found: set[sp.Symbol] = set()
    for item in items:
        if item is not None:
            found |= item.free_symbols
    return found


def _dynamics_symbols(robot: Robot) -> set[sp.Symbol]:
    """Symbols of the robot's M(q), c(q, dq), g(q) and potential energy."""
    items = [item for body in robot.bodies
             for item in (body.mass, body.inertia, body.com, body.rotation)]
    return _symbols(*items, robot.gravity) - set(robot.q)


def _read_evaluate(spec: Spec, robot: Robot | None, n: int, h: Sequence[sp.Expr],
                   D: IM | None) -> Evaluation | None:
    ev = spec.table("evaluate")
    ev.check_keys(EVALUATE_KEYS)
    read = {key: frozen(ev.vector(key, length=size), dtype=None)
            for key, size in (("q", n), ("v", n - len(h)), ("u", n)) if key in ev}
    if not read:
        return None
    if "q" not in read:
        raise ev.error(None, "[evaluate] needs q when v or u is given")
    if robot is not None and robot.inertial:
        # symbols of h and D get trial values; the robot's dynamics needs the others
        missing = _dynamics_symbols(robot) - set(spec.params) - _symbols(*h, D)
        if missing:
            raise ev.error(None, "[evaluate] needs numeric values in [params] for "
                           f"{', '.join(sorted(s.name for s in missing))} (the robot's "
                           "dynamics is evaluated at q)")
    return Evaluation(read["q"], read.get("v"), read.get("u"))


def _missing_values(spec: Spec, table: Table, key: str, exprs: Sequence[sp.Expr],
                    known: set[sp.Symbol]) -> None:
    missing = _symbols(*exprs) - known - set(spec.params)
    if missing:
        raise table.error(key, f"{table.where(key)} needs numeric values in [params] for "
                          f"{', '.join(sorted(s.name for s in missing))}")


def _read_hybrid(spec: Spec, sim: Table, k: int, m: int) -> HybridControl:
    hyb = sim.table("hybrid")
    hyb.check_keys(HYBRID_KEYS)
    names = spec.names(t=t)
    v = hyb.expr_vector("v", names, length=k)
    lam = hyb.expr_vector("lambda", names, length=m)
    gain = frozen(hyb.gains("Kv", k, 10.0 * np.eye(k)), dtype=None)
    _missing_values(spec, hyb, "v", v, {t})
    _missing_values(spec, hyb, "lambda", lam, {t})
    return HybridControl(tuple(v), tuple(lam), gain)


def _read_simulate(spec: Spec, robot: Robot | None, h: Sequence[sp.Expr], D: IM | None
                   ) -> Simulation:
    sim = spec.table("simulate")
    sim.check_keys(SIMULATE_KEYS)
    if robot is None or not robot.inertial:
        raise sim.error(None, "[simulate] needs a [robot] with mass data for every link")
    n, m = robot.n, len(h)
    q, dq, _ = joint_symbols(n)
    needed = _symbols(*h, D) | robot.parameters
    missing = sorted(s.name for s in needed - set(q) - set(spec.params))
    if missing:
        raise sim.error(None, f"[simulate] needs numeric values in [params] for "
                        f"{', '.join(missing)}")
    names = spec.names(t=t, **{s.name: s for s in (*q, *dq)})
    T, dt = sim.number("T", 3.0, positive=True), sim.number("dt", 0.01, positive=True)
    alpha = sim.number("alpha", 20.0, nonnegative=True)
    beta = sim.number("beta", 20.0, nonnegative=True)
    torque = sim.expr_vector("torque", names, [sp.Integer(0)] * n, length=n)
    q0 = frozen(sim.vector("q0", np.zeros(n), length=n), dtype=None)
    v0 = frozen(sim.vector("v0", np.zeros(n - m), length=n - m), dtype=None)
    if dt > T:
        raise sim.error("dt", f"[simulate] dt = {dt:g} is longer than T = {T:g}")
    if T > MAX_DURATION:  # the integrator's own steps follow the dynamics, not dt
        raise sim.error("T", f"[simulate] T = {T:g} s is too long (expected at most "
                        f"{MAX_DURATION:g} s of simulated time: the integrator takes steps "
                        "on the robot's time scale whatever dt is)")
    steps = T / dt
    if steps > MAX_STEPS:
        raise sim.error("dt", f"[simulate] T/dt = {steps:.3g} steps is too many (expected at "
                        f"most {MAX_STEPS} steps, got T = {T:g} s, dt = {dt:g} s)")
    _missing_values(spec, sim, "torque", torque, {t, *q, *dq})
    hybrid = _read_hybrid(spec, sim, n - m, m) if "hybrid" in sim else None
    return Simulation(T, dt, alpha, beta, tuple(torque), q0, v0, hybrid)


def read(spec: Spec) -> ConstrainedInputs:
    """Read and check every section of the kind and ``[reference]`` (cheap: no derivation).

    Raises
    ------
    SpecError
        At the line of the first bad value.
    """
    cons = spec.table("constraints", required=True)
    cons.check_keys(CONSTRAINT_KEYS)
    robot = robot_from_spec(spec, dynamics=True) if "robot" in spec.data else None
    n = _joint_count(cons, robot)
    q = joint_symbols(n)[0]
    names = spec.names(**{s.name: s for s in q})
    h = _read_h(cons, names, q)
    D = (IM(cons.expr_matrix("D", names, None, shape=(n - len(h), n))) if "D" in cons
         else None)
    if D is None and robot is None:
        raise cons.error("h", "give [constraints] D, or a [robot] for armkit to choose D from")
    inertia = _read_inertia(spec, robot)
    evaluate = _read_evaluate(spec, robot, n, h, D)
    simulate = _read_simulate(spec, robot, h, D) if "simulate" in spec.data else None
    inequalities = _inequalities(spec, cons, spec.names())
    references = read_references(spec, robot, n, len(h))
    return ConstrainedInputs(spec, robot, tuple(q), h, D, inequalities, inertia, spec.params,
                             evaluate, simulate, references)
