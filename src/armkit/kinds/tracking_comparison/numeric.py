r"""The ``tracking-comparison`` kind on a numeric model (a spatial arm with numbers only).

A spatial chain given by numbers alone (the Puma 560, a URDF robot) has no symbol to write Δu or the
dynamic coefficients in, and its M, c, g, S printed in full are thousands of operations: the
comparison is then made with the compiled dynamics (:func:`armkit.numeric.evaluate.
compile_dynamics`), Δu in the entries of M and S, the model terms evaluated at t*, and the
simulation integrated on the compiled model.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import sympy as sp

from armkit.control.parametric import ControllerFamily, ParametricModel
from armkit.control.tracking import error_symbols, fbl_minus_glb
from armkit.control.trajectory import JointTrajectory
from armkit.kinds.tracking_comparison.analysis import GeneralDifference, LawModel
from armkit.kinds.tracking_comparison.inputs import EvaluationPoint
from armkit.model.equations import EquationsOfMotion
from armkit.numeric.evaluate import NumericDynamics, compile_dynamics
from armkit.symbolic.types import IM

NUMERIC_FINDING = (
    "The model is numeric ({n} joints, no symbolic parameter): Δu is written in the entries "
    "of M and S, the dynamic coefficients and their break-even values do not exist, M, c, g "
    "and S are evaluated at t* from the compiled dynamics, and the simulation integrates the "
    "compiled model.")


def is_numeric(eom: EquationsOfMotion) -> bool:
    """Whether the model is a spatial chain with no symbolic parameter (numbers only).

    A planar numeric arm keeps the symbolic route (its M, c, g, S are short enough to show
    and to check in full).
    """
    return not eom.robot.parameters and not eom.robot.planar


def compiled_plant(eom: EquationsOfMotion) -> NumericDynamics:
    """Return the compiled M, c, g, S and friction of ``eom`` as a :class:`NumericDynamics`."""
    fast = compile_dynamics(eom, dict(eom.robot.params), backend="numpy")
    friction = fast.friction if eom.friction is not None else None
    return NumericDynamics(M=fast.M, c=fast.c, g=fast.g, S=fast.S, n=eom.robot.n,
                           friction=friction)


S_LAWS = frozenset({"glb", "slotine-li"})
"""The laws whose torque uses the Christoffel factor S(q, q̇)."""


def numeric_family(plant: NumericDynamics, laws: Sequence[str]) -> ControllerFamily:
    """Return the controllers' model: the compiled plant itself, no parameter to perturb.

    When no law of ``laws`` uses S (computed torque, PD + gravity), the controllers' S is
    not evaluated in the loop (NaN, so a use would show).
    """
    S = plant.S if S_LAWS & set(laws) else _no_S
    return ControllerFamily(ParametricModel.fixed(plant.M, plant.c, plant.g, S, plant.n),
                            "no parameters (numeric model)")


def _no_S(q: np.ndarray, dq: np.ndarray) -> np.ndarray:  # noqa: N802 - math symbol
    n = np.shape(q)[-1]
    return np.full(np.shape(q)[:-1] + (n, n), np.nan)


def entry_matrices(n: int) -> tuple[sp.Matrix, sp.Matrix]:
    """``M`` and ``S`` as matrices of their entry symbols ``M_ij``, ``S_ij``."""
    def entries(name: str) -> sp.Matrix:
        return sp.Matrix(n, n, lambda i, j: sp.Symbol(f"{name}_{i + 1}{j + 1}", real=True))

    return entries("M"), entries("S")


def numeric_difference(n: int, Kp: sp.Matrix, Kd: sp.Matrix, ok: bool) -> GeneralDifference:
    """Δu in the entries of M and S; ``ok``: the laws' difference agrees with it at t*."""
    e_sym, de_sym = error_symbols(n)
    M, S = entry_matrices(n)
    delta = fbl_minus_glb(M, S, e_sym, de_sym, Kp, Kd)
    return GeneralDifference(delta, delta, ok, "numeric, at t* with the compiled model")


def numeric_law_model(eom: EquationsOfMotion, plant: NumericDynamics,
                      trajectory: JointTrajectory, at: EvaluationPoint) -> LawModel:
    """Return M, c, g, S evaluated at the state of ``at`` (floats, no joint symbol)."""
    q = np.array(sp.Matrix(at.q).evalf(), dtype=float).ravel()
    dq = (trajectory.sample(float(at.t))[1] if at.dq is None
          else np.array(sp.Matrix(at.dq).evalf(), dtype=float).ravel())

    def exact(a: np.ndarray) -> IM:
        a = np.atleast_2d(a) if a.ndim == 2 else a.reshape(-1, 1)
        return IM(sp.Matrix(a.tolist()).applyfunc(lambda x: sp.Float(x, 15)))

    return LawModel(exact(plant.M(q)), exact(plant.c(q, dq)), exact(plant.g(q)),
                    exact(plant.S(q, dq)), (), (), (NUMERIC_FINDING.format(n=eom.robot.n),),
                    eom.friction)
