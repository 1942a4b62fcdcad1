"""Reading a ``dynamics`` spec into a frozen record: the robot, ``[evaluate]``, ``[reference]``.

Every key is read here through the located table readers, so a bad value is one
``FILE:LINE: ...`` error from ``armkit check`` as well as from ``armkit solve``. The keys
are listed in ``docs/spec-format.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal, Mapping

import numpy as np
import sympy as sp

from armkit.kinds.dynamics.parameters import evaluation_needs
from armkit.model import Robot
from armkit.model.coefficients import coefficient_names
from armkit.spec import robot_from_spec
from armkit.spec.document import Spec
from armkit.spec.table import Table

EVALUATE_KEYS = ("q", "dq", "ddq")
SYMBOLIC_REFERENCES = ("M", "c", "g", "S", "M_in_coefficients", "c_in_coefficients",
                       "g_in_coefficients")
NUMERIC_REFERENCES = ("M_value", "c_value", "g_value", "u_value")
REFERENCE_KEYS = (*SYMBOLIC_REFERENCES, *NUMERIC_REFERENCES, "coefficients", "skew_check")

StatedKind = Literal["symbolic", "numeric", "coefficient", "claim"]


@dataclass(frozen=True)
class StatedAnswer:
    """One answer of ``[reference]``, parsed.

    Attributes
    ----------
    name : str
        The key (``"M"``, ``"c_value"``, ``"skew_check"``) or ``"coefficients.a2"``.
    kind : {"symbolic", "numeric", "coefficient", "claim"}
        How it is compared: a formula, numbers, one dynamic coefficient, a yes/no claim.
    value : sympy.Matrix, ndarray, sympy.Expr or bool
    """

    name: str
    kind: StatedKind
    value: Any


@dataclass(frozen=True)
class DynamicsInputs:
    """What :func:`read` found in a ``dynamics`` spec.

    Attributes
    ----------
    spec : Spec
    robot : Robot
        With mass data for every link or body.
    state : mapping of str to ndarray
        ``q`` (and ``dq``, ``ddq``) of ``[evaluate]``, each shape (n,) [rad or m, per s,
        per s^2]; empty when nothing is evaluated.
    references : tuple of StatedAnswer
        The ``[reference]`` answers in the order written.
    """

    spec: Spec
    robot: Robot
    state: Mapping[str, np.ndarray]
    references: tuple[StatedAnswer, ...] = ()


def read(spec: Spec) -> DynamicsInputs:
    """Check and read the robot, ``[evaluate]`` and ``[reference]`` sections.

    Raises
    ------
    SpecError
        Located at the offending key, e.g. ``[evaluate]`` when the evaluation needs
        numeric values for parameters that ``[params]`` does not give.
    """
    robot = robot_from_spec(spec, dynamics=True)
    if not robot.inertial:
        raise spec.error(("robot",), "kind 'dynamics' needs mass (and com, inertia) for "
                         "every link")
    state = _state(spec, robot.n)
    if state:
        missing = evaluation_needs(robot)
        if missing:
            raise spec.error(("evaluate",), missing)
    return DynamicsInputs(spec, robot, MappingProxyType(state), _references(spec, robot))


def _state(spec: Spec, n: int) -> dict[str, np.ndarray]:
    evaluate = spec.table("evaluate")
    evaluate.check_keys(EVALUATE_KEYS)
    state = {}
    for key in EVALUATE_KEYS:
        if key in evaluate:
            value = evaluate.vector(key, length=n)
            value.setflags(write=False)
            state[key] = value
    if state and "q" not in state:
        raise evaluate.error(None, "[evaluate] needs q when dq or ddq is given")
    return state


def _references(spec: Spec, robot: Robot) -> tuple[StatedAnswer, ...]:
    reference = spec.table("reference")
    reference.check_keys(REFERENCE_KEYS)
    coefficients = coefficient_names()
    names = spec.names(**robot.variables(), **coefficients)
    stated: list[StatedAnswer] = []
    for key in reference.data:
        if key in SYMBOLIC_REFERENCES:
            value = (reference.expr_matrix(key, names) if reference.is_matrix(key)
                     else sp.Matrix(reference.expr_vector(key, names)))
            stated.append(StatedAnswer(key, "symbolic", value))
        elif key in NUMERIC_REFERENCES:
            value = (reference.matrix(key) if reference.is_matrix(key)
                     else reference.vector(key))
            stated.append(StatedAnswer(key, "numeric", value))
        elif key == "coefficients":
            stated.extend(_coefficients(spec, reference.table(key)))
        else:  # skew_check
            stated.append(StatedAnswer(key, "claim", reference.boolean(key)))
    return tuple(stated)


def _coefficients(spec: Spec, table: Table) -> list[StatedAnswer]:
    return [StatedAnswer(f"coefficients.{name}", "coefficient", table.expr(name, spec.names()))
            for name in table.data]
