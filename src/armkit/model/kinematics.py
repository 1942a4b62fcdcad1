"""Symbolic kinematics of a :class:`~armkit.model.robot.Robot`.

Points, Jacobians, their time derivatives (Siciliano et al., Sec. 3.1).
"""

from __future__ import annotations

from typing import Literal

import sympy as sp

from armkit.model.robot import Robot
from armkit.symbolic.derivative import time_derivative as symbolic_time_derivative
from armkit.symbolic.types import IM


def point_jacobian(robot: Robot, point: sp.MatrixBase) -> IM:
    """Jacobian ``dp/dq`` of a point given as an expression of ``q``, shape (rows, n)."""
    return IM(sp.Matrix(point).jacobian(sp.Matrix(robot.q)))


def tip_position(robot: Robot, dims: int | None = None) -> IM:
    """Return the tip position: ``(x, y)`` for planar robots, ``(x, y, z)`` otherwise."""
    dims = dims or (2 if robot.planar else 3)
    return IM(robot.tip[:dims, 0])


def geometric_jacobian(robot: Robot) -> IM:
    """Return the 6 x n geometric Jacobian of the tip: linear velocity over angular velocity."""
    linear = point_jacobian(robot, robot.tip)
    angular = robot.bodies[-1].angular_jacobian
    return IM(sp.Matrix(linear).col_join(sp.Matrix(angular)))


def task_jacobian(robot: Robot, task: Literal["position", "pose"] = "position") -> IM:
    """Return the analytic task Jacobian of the tip.

    ``"position"``: ``(x, y)`` (planar) or ``(x, y, z)``; ``"pose"`` on a planar robot:
    ``(x, y, phi)`` with ``phi`` the absolute angle of the last body; ``"pose"`` on a
    spatial robot: the 6 x n geometric Jacobian (linear, then angular velocity of the tip
    in the base frame).
    """
    if task == "pose" and not robot.planar:
        return geometric_jacobian(robot)
    J = point_jacobian(robot, tip_position(robot))
    if task == "pose":
        J = IM(sp.Matrix(J).col_join(sp.Matrix(robot.bodies[-1].angular_jacobian[2, :])))
    return J


def time_derivative(matrix: sp.MatrixBase, robot: Robot) -> IM:
    r"""Time derivative along the motion, :math:`\sum_i \partial_{q_i}(\cdot)\,\dot q_i`.

    :func:`armkit.symbolic.derivative.time_derivative` with the joint symbols
    ``robot.q`` and ``robot.dq``.
    """
    return symbolic_time_derivative(matrix, robot.q, robot.dq)
