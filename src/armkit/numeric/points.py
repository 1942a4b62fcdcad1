"""The drawn points of an arm (base, joints, tip) as a batched numeric function of ``q``.

Used to animate simulations and to draw a robot: the polyline through the robot's named
points (:attr:`armkit.model.Robot.points`, in their order: ``joint1 .. jointn``, then the
flange and the tip), starting at the base origin.
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np
import sympy as sp

from armkit.model.robot import Robot
from armkit.numeric.evaluate import numeric_function


def chain_points(robot: Robot, params: Mapping[sp.Symbol, float] | None = None
                 ) -> Callable[[np.ndarray], np.ndarray]:
    """Return ``f(q)`` with shape ``batch + (P, 3)``: base origin, then the robot's points [m].

    ``params`` (default: the robot's own) give the lengths their numbers.

    Raises
    ------
    MissingValueError
        When a length of the robot has no numeric value.

    Examples
    --------
    >>> from armkit.model import PlanarLink, planar_chain
    >>> robot = planar_chain([PlanarLink("R", length=1), PlanarLink("R", length=1)])
    >>> chain_points(robot)(np.array([0.0, np.pi / 2])).round(12).tolist()
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    """
    columns = [sp.zeros(3, 1), *(sp.Matrix(point) for point in robot.points.values())]
    matrix = sp.Matrix.hstack(*columns).T
    values = {**robot.params, **(params or {})}
    f = numeric_function(matrix, [robot.q], params=values, what="the arm's points")

    def points(q: np.ndarray) -> np.ndarray:
        return np.asarray(f(np.asarray(q, dtype=float)), dtype=float)

    return points


__all__ = ["chain_points"]
