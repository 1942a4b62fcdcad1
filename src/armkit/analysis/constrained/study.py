"""The whole constrained-dynamics analysis of one robot and constraint set, as one record.

:func:`study` runs, in order: the constraint Jacobian; configurations sampled on
:math:`h(q) = 0`; the completion D (given, or chosen by
:func:`~armkit.analysis.constrained.choice.choose_completion`); the symbolic inverse
blocks; where A drops rank and where det [A; D] vanishes, and whether either happens on
the manifold; the reduced dynamics with the generic and/or the model inertia; and
numeric identity checks (A E = I, A F = 0, D E = 0, D F = I, F^T M F ≻ 0).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.constrained.choice import (
    choose_completion,
    describe_rows,
    normalized_det,
    nullspace_completion,
    trial_values,
)
from armkit.analysis.constrained.constraints import Completion, Constraints, complete
from armkit.analysis.constrained.numeric import NumericConstraints
from armkit.analysis.constrained.reduced import ReducedDynamics, reduced_dynamics
from armkit.analysis.constrained.singular import (
    Family,
    Inequality,
    Reachability,
    Survey,
    manifold_samples,
    rank_drop_families,
    reachability,
    survey,
    zero_set,
)
from armkit.errors import ModelError
from armkit.model.dynamics import derive_dynamics
from armkit.model.equations import EquationsOfMotion
from armkit.model.robot import Robot
from armkit.model.symbols import generic_inertia
from armkit.numeric.evaluate import numeric_function


@dataclass(frozen=True, eq=False)
class Study:
    """Everything :func:`study` found (see the module docstring)."""

    constraints: Constraints
    completion: Completion
    meanings: tuple[str, ...]
    d_reason: str
    d_given: bool
    values: Mapping[sp.Symbol, float]
    trial: tuple[sp.Symbol, ...]
    samples: np.ndarray
    minors: tuple[sp.Expr, ...]
    rank_families: tuple[Family, ...] | None
    rank_reach: tuple[Reachability, ...]
    det_families: tuple[Family, ...]
    det_unsolved: tuple[sp.Expr, ...]
    det_reach: tuple[Reachability, ...]
    survey: Survey | None
    nullspace_D: sp.ImmutableMatrix | None
    generic: ReducedDynamics | None
    model: ReducedDynamics | None
    identities: Mapping[str, float] = field(default_factory=dict)
    positive_definite: Mapping[str, bool] = field(default_factory=dict)

    @property
    def primary(self) -> ReducedDynamics:
        """The generic reduced dynamics when asked for, else the model's."""
        red = self.generic if self.generic is not None else self.model
        if red is None:
            raise ModelError("the study holds no reduced dynamics")
        return red


def _symbols_of(*items: sp.Basic | sp.MatrixBase, exclude: Sequence[sp.Symbol] = ()
                ) -> list[sp.Symbol]:
    found: set = set()
    for item in items:
        found |= set(item.free_symbols)
    return sorted(found - set(exclude), key=lambda s: s.name)


def identity_errors(completion: Completion, samples: np.ndarray,
                    values: Mapping[sp.Symbol, float]) -> dict[str, float]:
    """Largest entry of A E - I, A F, D E and D F - I over ``samples`` (symbolic E, F)."""
    cons = completion.constraints
    q = cons.q
    m, k = cons.m, cons.n - cons.m
    pieces = {"AE - I": sp.Matrix(cons.A) * sp.Matrix(completion.E) - sp.eye(m),
              "AF": sp.Matrix(cons.A) * sp.Matrix(completion.F),
              "DE": sp.Matrix(completion.D) * sp.Matrix(completion.E),
              "DF - I": sp.Matrix(completion.D) * sp.Matrix(completion.F) - sp.eye(k)}
    out = {}
    square = numeric_function(completion.square, [q], params=values, what="[A; D]")(samples)
    keep = normalized_det(square) > 1e-6
    for name, matrix in pieces.items():
        f = numeric_function(matrix, [q], params=values, what=name)
        out[name] = float(np.abs(f(samples[keep])).max()) if keep.any() else float("nan")
    return out


def _positive_definite(red: ReducedDynamics, samples: np.ndarray,
                       values: Mapping[sp.Symbol, float], rng: np.random.Generator) -> bool:
    """F^T M F ≻ 0 at the samples, with M the model's or random SPD generic values."""
    comp = red.completion
    q = comp.constraints.q
    F = numeric_function(comp.F, [q], params=values, what="F")
    square = numeric_function(comp.square, [q], params=values, what="[A; D]")(samples)
    pts = samples[normalized_det(square) > 1e-6]
    if not len(pts):
        return False
    Fv = F(pts)
    if red.inertia == "generic":
        n = comp.constraints.n
        X = rng.normal(size=(len(pts), n, n))
        Mv = X @ np.swapaxes(X, 1, 2) + 0.1 * np.eye(n)
    else:
        Mv = numeric_function(red.M, [q], params=values, what="M")(pts)
        if np.linalg.eigvalsh(Mv).min() <= 0:
            return False
    Mr = np.swapaxes(Fv, 1, 2) @ Mv @ Fv
    return bool(np.linalg.eigvalsh(0.5 * (Mr + np.swapaxes(Mr, 1, 2))).min() > 0)


def _completion_rows(robot: Robot | None, constraints: Constraints, D: sp.MatrixBase | None,
                     scoring: np.ndarray, values: Mapping[sp.Symbol, float],
                     rng: np.random.Generator) -> tuple[sp.Matrix, tuple[str, ...], str, bool]:
    """``(D, meanings, reason, given)``: the given D read, or one chosen on the robot.

    The robot's parameters without a value get trial values (drawn from ``rng`` only
    when some are missing).
    """
    q = constraints.q
    if D is not None:
        D_matrix, row_values = sp.Matrix(D), dict(values)
        if robot is not None:
            rates = [sp.Matrix(p).jacobian(sp.Matrix(q)) for p in robot.points.values()]
            row_values = trial_values(_symbols_of(*rates, exclude=q), values, rng)
        meanings = describe_rows(robot, constraints, D_matrix, row_values, rng)
        return D_matrix, meanings, "given in the spec", True
    if robot is None:
        raise ModelError("give [constraints] D or a [robot] to choose D from")
    robot_values = trial_values(_symbols_of(*robot.points.values(), exclude=q), values, rng)
    choice = choose_completion(robot, constraints, scoring, robot_values)
    return sp.Matrix(choice.D), choice.meanings, choice.reason, False


def _reduced(completion: Completion, inertia: str, model_eom: EquationsOfMotion | None
             ) -> tuple[ReducedDynamics | None, ReducedDynamics | None]:
    """Return ``(generic, model)``: the generic reduced dynamics when asked, the model's if any."""
    generic = model = None
    if inertia == "generic":
        generic = reduced_dynamics(completion, generic_inertia(completion.constraints.n),
                                   inertia="generic")
    if model_eom is not None:
        velocity = model_eom.c if model_eom.friction is None else (
            sp.Matrix(model_eom.c) + sp.Matrix(model_eom.friction))   # joint friction with c
        model = reduced_dynamics(completion, model_eom.M, velocity, model_eom.g, "model")
    if generic is None and model is None:
        raise ModelError("inertia 'model' needs a [robot] with mass data for every link")
    return generic, model


def _definiteness(reduced: Sequence[ReducedDynamics | None], samples: np.ndarray,
                  values: Mapping[sp.Symbol, float], robot: Robot | None,
                  rng: np.random.Generator) -> dict[str, bool]:
    """Whether each reduced inertia is positive definite at the samples."""
    out: dict[str, bool] = {}
    for red in reduced:
        if red is None:
            continue
        symbols = _symbols_of(red.M, exclude=red.q) if red.inertia == "model" else []
        all_values = trial_values(symbols, dict(values) | dict(robot.params if robot else {}),
                                  rng)
        out[red.inertia] = _positive_definite(red, samples, all_values, rng)
    return out


def study(constraints: Constraints, robot: Robot | None, *, D: sp.MatrixBase | None = None,
          inertia: str = "model", params: Mapping[sp.Symbol, float] | None = None,
          inequalities: Sequence[Inequality] = (), rng: np.random.Generator | None = None,
          samples: int = 300) -> Study:
    """Run the analysis of the module docstring.

    Parameters
    ----------
    constraints : Constraints
    robot : Robot or None
        Needed to choose D, read the pseudo-velocity and for the model inertia.
    D : matrix, optional
        A given completion ((n - m) x n); chosen when omitted.
    inertia : {"model", "generic"}
        The primary inertia; with ``"generic"`` the model's reduced dynamics is added
        when the robot has inertial data.
    params : mapping
        Numeric parameter values; symbols without one get trial values in [0.5, 1.5].
    inequalities : sequence of (lhs, op, rhs)
        A parameter region for the reachability questions.

    Raises
    ------
    ModelError
        Without D and without a robot to choose it on, when no candidate set completes A,
        or with ``inertia="model"`` and no inertial robot.
    SingularConfigurationError
        When det [A; D] vanishes identically.
    """
    rng = rng or np.random.default_rng(20200911)
    params = dict(params or {})
    model_eom = derive_dynamics(robot) if robot is not None and robot.inertial else None
    q, n = constraints.q, constraints.n
    base = _symbols_of(constraints.h, *([] if D is None else [sp.Matrix(D)]), exclude=q)
    values = trial_values(base, params, rng)
    trial = tuple(s for s in base if s not in params)
    num = NumericConstraints.from_symbolic(constraints.h, constraints.A, q, values)
    pts = manifold_samples(num.project, n, rng, samples)
    scoring = pts if len(pts) >= 10 else rng.uniform(-np.pi, np.pi, (samples, n))
    D_matrix, meanings, reason, given = _completion_rows(robot, constraints, D, scoring,
                                                         values, rng)
    completion = complete(constraints, D_matrix)
    minors, rank_fams = rank_drop_families(constraints.A, q)
    det_fams, det_unsolved = zero_set(completion.det, q)
    rank_reach = tuple(reachability(constraints.h, f, q, values, inequalities, rng)
                       for f in (rank_fams or []))
    det_reach = tuple(reachability(constraints.h, f, q, values, inequalities, rng)
                      for f in det_fams)
    numc = NumericConstraints.from_completion(completion, values)
    surv = survey(pts, numc.A, numc.D) if len(pts) else None
    generic, model = _reduced(completion, inertia, model_eom)
    checked = pts if len(pts) else scoring
    identities = identity_errors(completion, checked, values)
    pd = _definiteness((generic, model), checked, values, robot, rng)
    return Study(constraints, completion, tuple(meanings), reason, given, values, trial, pts,
                 tuple(minors), None if rank_fams is None else tuple(rank_fams), rank_reach,
                 tuple(det_fams), tuple(det_unsolved), det_reach, surv,
                 nullspace_completion(constraints), generic, model, identities, pd)
