"""Reading a ``cartesian-inertia`` spec into a frozen record: robot, ``[evaluate]``, answers.

``[evaluate]`` (optional: without it the problem is symbolic only) keys: ``q`` (required
in it), ``forces = [[Fx, Fy], ...]``, ``task = "position" |
"pose"``, ``skeleton = [[x(q), y(q)], ...]`` (points drawn as the robot), ``grid = [[min,
max], [min, max]]`` (joint ranges of the figures over configurations), ``grid_points``.
``[reference]`` holds stated answers: the names of :data:`KNOWN`, the elements ``Mp11``,
``Mp12``, ... and the body energies ``T1``, ``T2``, .... Every key is read here, so
``armkit check`` refuses what ``armkit solve`` would; see ``docs/cartesian-inertia.md``
and ``docs/spec-format.md``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Literal, cast

import numpy as np
import sympy as sp

from armkit.analysis.cartesian.inertia import Task, task_coordinates
from armkit.kinds.dynamics.parameters import (
    inertia_sum,
    missing_values_message,
    needed_parameters,
)
from armkit.model.robot import Robot
from armkit.numeric.arrays import frozen
from armkit.spec import robot_from_spec
from armkit.spec.document import Spec
from armkit.spec.table import Table
from armkit.symbolic.types import IM

EVALUATE_KEYS = ("q", "forces", "task", "skeleton", "grid", "grid_points")
SYMBOLIC_MATRICES = ("M", "J", "Jinv", "Mp")
SYMBOLIC_SCALARS = ("detJ", "T")
NUMERIC = ("M_value", "J_value", "Jinv_value", "Mp_value", "detJ_value", "Mp_eigenvalues")
BOOLEANS = ("isotropic", "parallel")
NUMBERS = ("accel_gain",)
LISTS = ("singular",)
ELEMENT = re.compile(r"^Mp(\d)(\d)$")
BODY_ENERGY = re.compile(r"^T(\d+)$")
KNOWN = (*SYMBOLIC_MATRICES, *SYMBOLIC_SCALARS, "Mp11", "Mp12", "Mp22", "T1", "T2", *NUMERIC,
         *BOOLEANS, *NUMBERS, *LISTS)
"""The ``[reference]`` names of every spec (plus ``Mp<i><j>`` and ``T<i>`` up to its size)."""

ReferenceKind = Literal["matrix", "expr", "numeric", "boolean", "number", "list"]


def reference_kind(name: str) -> ReferenceKind | None:
    """Return how a reference is read and compared, ``None`` for an unknown name.

    Examples
    --------
    >>> reference_kind("Mp12"), reference_kind("M_value"), reference_kind("speed")
    ('expr', 'numeric', None)
    """
    if name in SYMBOLIC_MATRICES:
        return "matrix"
    if name in SYMBOLIC_SCALARS or ELEMENT.match(name) or BODY_ENERGY.match(name):
        return "expr"
    if name in NUMERIC:
        return "numeric"
    if name in BOOLEANS:
        return "boolean"
    if name in NUMBERS:
        return "number"
    if name in LISTS:
        return "list"
    return None


@dataclass(frozen=True)
class StatedAnswer:
    """One ``[reference]`` answer, parsed.

    Attributes
    ----------
    name : str
    kind : {"matrix", "expr", "numeric", "boolean", "number", "list"}
        See :func:`reference_kind`.
    value : sympy.Matrix, sympy.Expr, ndarray, bool, float or tuple of sympy.Expr
    """

    name: str
    kind: ReferenceKind
    value: Any


@dataclass(frozen=True)
class CartesianInertiaInputs:
    """What :func:`read` found in a ``cartesian-inertia`` spec.

    Attributes
    ----------
    spec : Spec
    robot : Robot
        With the mass (and inertia) of every link or body.
    q : ndarray, shape (n,), or None
        The evaluation configuration q* [rad or m]; ``None`` without ``[evaluate]`` (a
        purely symbolic problem: no numbers, no figures).
    forces : ndarray, shape (k, m)
        Tip forces whose accelerations are computed [N].
    task : {"position", "pose"}
    skeleton : ImmutableMatrix, shape (points, 2), or None
        Points drawn as the robot, expressions of ``q`` (``None``: joints and tip).
    grid : ndarray, shape (min(n, 2), 2), or None
        ``[min, max]`` of the first joints in the figures over configurations.
    grid_points : int
        Samples per joint of the ellipse grid.
    references : tuple of StatedAnswer
        In the order written.
    """

    spec: Spec
    robot: Robot
    q: np.ndarray | None
    forces: np.ndarray
    task: Task
    skeleton: IM | None
    grid: np.ndarray | None
    grid_points: int
    references: tuple[StatedAnswer, ...] = ()


def task_size(robot: Robot, task: Task) -> int:
    """Return the number of task coordinates: 2 (planar) or 3, plus the angle for ``"pose"``.

    A spatial ``"pose"`` has 6 (linear and angular velocity of the tip).
    """
    if task == "pose" and not robot.planar:
        return 6
    return (2 if robot.planar else 3) + (1 if task == "pose" else 0)


def read(spec: Spec) -> CartesianInertiaInputs:
    """Read and check the kind-specific sections (builds the robot, derives nothing).

    Raises
    ------
    SpecError
        Located at the offending key.
    """
    robot = robot_from_spec(spec, dynamics=True)
    if not robot.inertial:
        raise spec.error(("robot",), "cartesian-inertia needs the mass (and inertia) of every "
                         "link or body")
    ev = spec.table("evaluate")
    ev.check_keys(EVALUATE_KEYS)
    task = _task(ev, robot)
    m = task_size(robot, task)
    symbolic_only = "evaluate" not in spec.data
    q = None if symbolic_only else ev.vector("q", length=robot.n)
    forces = ev.matrix("forces", np.vstack([np.eye(m), np.ones((1, m))]))
    if forces.shape[1] != m:
        raise ev.error("forces", f"[evaluate] forces must have {m} components each (the task "
                       f"dimension), got {forces.shape[1]}")
    skeleton = _skeleton(spec, ev, robot, task)
    grid = ev.matrix("grid", None)
    rows = min(robot.n, 2)
    if grid is not None and (grid.shape != (rows, 2) or np.any(grid[:, 0] >= grid[:, 1])):
        raise ev.error("grid", f"[evaluate] grid must be {min(robot.n, 2)} rows [min, max] with "
                       "min < max (ranges of the first joints)")
    points = ev.integer("grid_points", 5, minimum=2, maximum=25)
    references = _references(spec, robot, m)
    _numbers_available(spec, references, robot, task, symbolic_only)
    return CartesianInertiaInputs(spec, robot, None if q is None else frozen(q),
                                  frozen(forces), task, skeleton,
                                  None if grid is None else frozen(grid), points, references)


def _numbers_available(spec: Spec, references: tuple[StatedAnswer, ...], robot: Robot,
                       task: Task, symbolic_only: bool) -> None:
    """Refuse a stated number that armkit could not compute, at the line that states it."""
    numeric = [r for r in references if r.kind in ("numeric", "boolean", "number")]
    if not numeric:
        return
    if symbolic_only:
        raise spec.error(("reference", numeric[0].name), f"'{numeric[0].name}' is a value at "
                         "a configuration: give it in [evaluate] q = [...] (or leave the "
                         "stated number out for a symbolic problem)")
    if not has_numbers(robot, task):
        names = sorted(s.name for s in unvalued_parameters(robot, task))
        raise spec.error(("reference", numeric[0].name), missing_values_message(
            f"'{numeric[0].name}'", names) if names else f"'{numeric[0].name}' needs numeric "
            "values of every parameter (give them in [params])")


def _task(ev: Table, robot: Robot) -> Task:
    task = cast(Task, ev.string("task", "position", choices=["position", "pose"]))
    m = task_size(robot, task)
    if m > robot.n:
        raise ev.error("task", f"the tip {task} has {m} coordinates but the robot has "
                       f"{robot.n} joints: M_p = (J M^-1 J^T)^-1 does not exist (J M^-1 J^T "
                       "is singular everywhere); use a task with at most n coordinates")
    return task


def _skeleton(spec: Spec, ev: Table, robot: Robot, task: Task) -> IM | None:
    """Read ``skeleton``; refuse symbols without values when the figures will be drawn."""
    qnames = spec.names(**{s.name: s for s in robot.q})
    skeleton = ev.expr_matrix("skeleton", qnames, None)
    if skeleton is None:
        return None
    if skeleton.cols != 2:
        raise ev.error("skeleton", "[evaluate] skeleton must be a list of [x, y] points")
    unvalued = sorted(s.name for s in skeleton.free_symbols - set(robot.q) - set(robot.params))
    if unvalued and has_numbers(robot, task):
        raise ev.error("skeleton", missing_values_message("skeleton", unvalued))
    return IM(skeleton)


def unvalued_parameters(robot: Robot, task: Task) -> set[sp.Symbol]:
    """Return the parameters of ``M(q)`` and ``p(q)`` that have no numeric value."""
    p = task_coordinates(robot, task)
    found = set(p.free_symbols) | set(inertia_sum(robot).free_symbols)
    return found - set(robot.q) - set(robot.dq) - set(robot.params)


def has_numbers(robot: Robot, task: Task) -> bool:
    """Whether ``M(q)``, ``J(q)`` and ``p(q)`` can be evaluated with the given parameters.

    When they cannot, the problem is solved symbolically only (and no figure is drawn).
    """
    p = task_coordinates(robot, task)
    if p.free_symbols - set(robot.q) - set(robot.params):
        return False
    return not needed_parameters(inertia_sum(robot), robot)


def _references(spec: Spec, robot: Robot, m: int) -> tuple[StatedAnswer, ...]:
    table = spec.table("reference")
    allowed = list(KNOWN) + [f"Mp{i}{j}" for i in range(1, m + 1) for j in range(i, m + 1)]
    allowed += [f"T{i}" for i in range(1, len(robot.bodies) + 1)]
    table.check_keys(sorted(set(allowed)))
    names = spec.names(**{s.name: s for s in (*robot.q, *robot.dq)})
    stated = []
    for key in table.data:
        kind = reference_kind(key)
        if kind is not None:
            stated.append(StatedAnswer(key, kind, _stated_value(table, key, kind, names)))
    return tuple(stated)


def _stated_value(table: Table, key: str, kind: ReferenceKind, names: dict[str, sp.Basic]
                  ) -> Any:
    if kind == "matrix":
        return table.expr_matrix(key, names)
    if kind == "expr":
        return table.expr(key, names)
    if kind == "numeric":
        if table.is_matrix(key):
            return table.matrix(key)
        return (table.vector(key) if isinstance(table.raw(key), list)
                else np.array(table.number(key)))
    if kind == "boolean":
        return table.boolean(key)
    if kind == "number":
        return table.number(key)
    return tuple(table.expr_vector(key, names))
