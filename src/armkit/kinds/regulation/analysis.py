r"""The computations of a ``regulation`` problem: equilibria, gain condition, Lyapunov, runs.

* the search box: the given joint range, else every real equilibrium's box
  :math:`|q_d - q|_\infty \le \|K_P^{-1}\|_\infty \sup_q \|g - \hat\gamma\|_\infty` (the
  supremum bounded by interval arithmetic over one period of the revolute joints);
* every equilibrium in it with a certificate (:func:`armkit.numeric.roots.certified_roots`);
* :math:`\alpha`, the certified bracket of :math:`\sup_q\|\partial(g - \hat\gamma)/\partial
  q\|_2` (:func:`armkit.numeric.roots.certified_norm_bound`), and the condition
  :math:`\lambda_{\min}(K_P) > \alpha`;
* stability of each equilibrium from :math:`\nabla^2 W` and a simulation from a nearby start.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.control.model_error import mismatched_robot
from armkit.control.regulation import NumericRegulation, Regulation
from armkit.kinds.regulation.inputs import RegulationInputs
from armkit.model import derive_dynamics
from armkit.numeric.evaluate import compile_dynamics
from armkit.numeric.intervals import interval_function
from armkit.numeric.roots import NormBound, RootCertificate, certified_norm_bound, certified_roots
from armkit.sim.regulation import Runs, closed_loop_rate, simulate_feedback
from armkit.symbolic.solve import SolveOutcome, bounded_solve

CONVERGED_TOLERANCE = 1e-3
"""Distance [rad] within which a simulated final state counts as at an equilibrium (its
velocity below ten times that [rad/s])."""
REST_TOLERANCE = 1e-9
"""Largest acceleration [rad/s^2] of the simulated robot at rest at a solved equilibrium."""


def build_regulation(inputs: RegulationInputs) -> Regulation:
    """Return the :class:`Regulation` of the spec (true robot, controller model, gains)."""
    from armkit.control.regulation import exact_matrix

    eom = derive_dynamics(inputs.robot)
    model_robot = mismatched_robot(inputs.robot, inputs.scale.links, inputs.scale.parameters)
    model = eom if model_robot is inputs.robot else derive_dynamics(model_robot)
    return Regulation(eom, model, inputs.law, exact_matrix(inputs.Kp), exact_matrix(inputs.Kd),
                      inputs.qd)


@dataclass(frozen=True)
class SearchBox:
    r"""Where the equilibria are searched, and why that box holds all of them.

    Attributes
    ----------
    lower, upper : ndarray, shape (n,)
    reason : str
    gravity_bound : float or None
        :math:`\\sup_q\\|g - \\hat\\gamma\\|_\\infty` [N m] when the box is derived.
    """

    lower: np.ndarray
    upper: np.ndarray
    reason: str
    gravity_bound: float | None = None


def period_box(n: int) -> tuple[np.ndarray, np.ndarray]:
    """One period of every revolute joint, ``[-pi, pi]^n``."""
    return np.full(n, -np.pi), np.full(n, np.pi)


def search_box(reg: Regulation, inputs: RegulationInputs, cells: int = 8) -> SearchBox:
    """Return the given range, or the box that provably holds every real equilibrium."""
    if inputs.q_min is not None and inputs.q_max is not None:
        return SearchBox(np.array(inputs.q_min), np.array(inputs.q_max), "the given joint range")
    n = len(reg.q)
    enclose = interval_function(list(reg.gravity - reg.compensation), reg.q)
    lo, hi = period_box(n)
    edges = [np.linspace(lo[i], hi[i], cells + 1) for i in range(n)]
    grids = np.meshgrid(*[np.arange(cells)] * n, indexing="ij")
    index = np.stack([g.reshape(-1) for g in grids], axis=1)
    box_lo = np.stack([edges[i][index[:, i]] for i in range(n)], axis=1)
    box_hi = np.stack([edges[i][index[:, i] + 1] for i in range(n)], axis=1)
    g_lo, g_hi = enclose(box_lo, box_hi)
    bound = float(np.maximum(np.abs(g_lo), np.abs(g_hi)).max(axis=0).max())
    Kp_inv = np.linalg.inv(np.array(reg.Kp, dtype=float))
    radius = float(np.abs(Kp_inv).sum(axis=1).max()) * bound + 0.1
    qd = np.array(reg.qd, dtype=float).reshape(-1)
    return SearchBox(qd - radius, qd + radius,
                     "every real equilibrium: |q_d - q|_inf <= ||Kp^-1||_inf "
                     f"sup|g - gamma|_inf = {radius - 0.1:.6g} rad (+0.1 rad margin)", bound)


def find_equilibria(reg: Regulation, box: SearchBox) -> RootCertificate:
    """Every equilibrium in ``box``, with its Krawczyk certificate."""
    return certified_roots(list(reg.equations), reg.q, list(box.lower), list(box.upper))


def gain_bound(reg: Regulation, box: SearchBox) -> NormBound:
    r"""Bracket :math:`\alpha = \sup\|\partial(g - \hat\gamma)/\partial q\|_2`.

    Over one period of the revolute joints (the supremum over every configuration), or the
    given range when a joint is prismatic.
    """
    n = len(reg.q)
    lower, upper = period_box(n)
    revolute = np.array([j == "R" for j in reg.eom.robot.joint_types])
    lower = np.where(revolute & (box.upper - box.lower >= 2 * np.pi), lower, box.lower)
    upper = np.where(revolute & (box.upper - box.lower >= 2 * np.pi), upper, box.upper)
    return certified_norm_bound(reg.perturbation_jacobian, reg.q, list(lower), list(upper))


@dataclass(frozen=True)
class Equilibrium:
    """One equilibrium: where, how well it solves the equations, its stiffness and stability."""

    q: np.ndarray
    residual: float
    stiffness_eigenvalues: np.ndarray
    stable: bool
    error: np.ndarray


def classify(numeric: NumericRegulation, roots: np.ndarray) -> list[Equilibrium]:
    r"""Residual, :math:`\nabla^2 W` eigenvalues and stability of each root."""
    found = []
    for q in roots:
        eig = np.linalg.eigvalsh(numeric.stiffness(q))
        found.append(Equilibrium(q=q, residual=float(np.abs(numeric.residual(q)).max()),
                                 stiffness_eigenvalues=eig, stable=bool(eig.min() > 0),
                                 error=numeric.qd - q))
    return found


@dataclass(frozen=True)
class Confirmation:
    """The simulations: one from near each equilibrium, the last from ``q0``."""

    starts: np.ndarray
    runs: Runs
    reached: list[int | None]
    at_rest_acceleration: list[float]
    confirmed: list[bool]
    final_distance: list[float]


def nearest(equilibria: list[Equilibrium], q: np.ndarray, dq: np.ndarray) -> int | None:
    """Return the index of the equilibrium the state ``(q, dq)`` has settled at, if any."""
    if not np.isfinite(q).all() or np.abs(dq).max() > 10 * CONVERGED_TOLERANCE:
        return None
    for k, eq in enumerate(equilibria):
        if np.abs(q - eq.q).max() < CONVERGED_TOLERANCE:
            return k
    return None


def nearby_start(numeric: NumericRegulation, eq: Equilibrium, offset: float,
                 others: list[Equilibrium]) -> np.ndarray:
    """Return a start near ``eq``: along the unstable direction if any, else all joints ``+offset``.

    The offset is at most a quarter of the distance to the nearest other equilibrium.
    """
    gaps = [np.abs(o.q - eq.q).max() for o in others if o is not eq]
    offset = min([offset, *(0.25 * g for g in gaps)])
    H = numeric.stiffness(eq.q)
    _, vectors = np.linalg.eigh(H)
    direction = np.ones_like(eq.q) if eq.stable else vectors[:, 0] / np.abs(vectors[:, 0]).max()
    return eq.q + offset * direction


def confirm(inputs: RegulationInputs, reg: Regulation, numeric: NumericRegulation,
            equilibria: list[Equilibrium], quick: bool) -> Confirmation:
    """Simulate from near each equilibrium and from ``q0``; check rest at each equilibrium.

    ``quick`` does not shorten these runs (a shorter one would not show them settle).
    """
    plant = compile_dynamics(reg.eom, dict(inputs.robot.params), backend="numpy")
    settings = inputs.simulate
    n = len(reg.q)
    starts = np.array([nearby_start(numeric, eq, settings.offset, equilibria)
                       for eq in equilibria]
                      + [np.array(settings.q0)]).reshape(-1, n)
    dq0 = np.zeros_like(starts)
    dq0[-1] = settings.dq0
    rest = []
    for eq in equilibria:
        q = eq.q[None]
        zero = np.zeros_like(q)
        rest.append(float(np.abs(plant.forward(q, zero, numeric.torque(q, zero))).max()))
    probes = np.concatenate([starts, *(eq.q[None] for eq in equilibria)])
    rate = closed_loop_rate(plant, numeric.Kp, numeric.Kd, probes)
    T = settings.T  # also with --quick: a shorter run would not show the equilibria settle
    runs = simulate_feedback(plant, numeric.torque, starts, dq0, T=T, dt=settings.dt,
                             rate=rate, record_every=max(1, int(round(0.01 / settings.dt))))
    reached = [nearest(equilibria, runs.q[b, -1], runs.dq[b, -1]) for b in range(len(starts))]
    confirmed = []
    for k, eq in enumerate(equilibria):
        moved_on = reached[k] != k
        confirmed.append(rest[k] < REST_TOLERANCE and (reached[k] == k if eq.stable
                                                       else moved_on))
    distance = []
    for b, where in enumerate(reached):
        target = equilibria[where].q if where is not None else numeric.qd
        distance.append(float(np.abs(runs.q[b, -1] - target).max()))
    return Confirmation(starts, runs, reached, rest, confirmed, distance)


def symbolic_equilibria(reg: Regulation) -> SolveOutcome:
    """SymPy's solution of the equilibrium equations (1-2 joints, bounded effort)."""
    n = len(reg.q)
    if n > 2:
        return SolveOutcome(None, "not attempted: more than 2 joints")
    equations = [sp.nsimplify(e, rational=True) for e in reg.equations]
    if transcendental(equations, reg.q):
        return SolveOutcome(None, "not attempted: the equations hold q both outside and inside "
                            "sin/cos (transcendental, no closed form in general)")
    real = [sp.Symbol(f"{s.name}", real=True) for s in reg.q]
    equations = [e.subs(dict(zip(reg.q, real, strict=True))) for e in equations]
    outcome = bounded_solve(equations, real, max_ops=400, max_unknowns=2, timeout=4.0)
    if outcome.solutions is None:
        return outcome
    back = dict(zip(real, reg.q, strict=True))
    solutions = [{back.get(k, k): v for k, v in s.items()} for s in outcome.solutions]
    return SolveOutcome(solutions, outcome.note)


def transcendental(equations: list[sp.Expr], q: tuple[sp.Symbol, ...]) -> bool:
    """Whether some joint variable appears both inside a sin/cos and outside any."""
    for qi in q:
        inside = any(f.has(qi) for e in equations for f in e.atoms(sp.sin, sp.cos))
        bare = any(sp.Poly(e.subs({f: sp.Dummy() for f in e.atoms(sp.sin, sp.cos)}),
                           qi).degree() > 0 if e.has(qi) else False for e in equations)
        if inside and bare:
            return True
    return False


def gain_condition(reg: Regulation, bound: NormBound) -> dict[str, float | bool | str]:
    r"""Return the condition for a unique equilibrium, :math:`\lambda_{\min}(K_P) > \alpha`."""
    kp_min = float(np.linalg.eigvalsh(np.array(reg.Kp, dtype=float)).min())
    verdict = ("holds" if kp_min > bound.upper else
               "fails" if kp_min <= bound.lower else "undecided")
    return {"Kp_min": kp_min, "alpha": bound.upper, "alpha_attained": bound.lower,
            "satisfied": kp_min > bound.upper, "verdict": verdict}


__all__ = ["Confirmation", "Equilibrium", "SearchBox", "build_regulation", "classify",
           "confirm", "find_equilibria", "gain_bound", "gain_condition", "search_box",
           "symbolic_equilibria"]
