r"""A controller's model of the robot that differs from the robot: scaled link parameters.

Regulation and collision detection run on the true robot while the controller (or the
observer) computes with its own model. :func:`mismatched_robot` builds that model: each
link's mass and inertia tensor multiplied by a factor (a uniformly denser or lighter link,
its centre of mass unchanged), and named parameters multiplied by their own factors
(``m2`` 20 % light, ``d2`` 10 % long). With every factor 1 it is the robot itself.
"""

from __future__ import annotations

from dataclasses import replace
from types import MappingProxyType
from typing import Mapping, Sequence

import sympy as sp

from armkit.errors import ModelError
from armkit.model.robot import Robot
from armkit.model.symbols import as_expr


def mismatched_robot(robot: Robot, link_factors: Sequence[float] | None = None,
                     parameter_factors: Mapping[sp.Symbol, float] | None = None) -> Robot:
    """Return the robot as a controller with wrong link parameters believes it to be.

    Parameters
    ----------
    robot : Robot
        The true robot.
    link_factors : sequence of float, optional
        One factor per body: its mass and inertia tensor are multiplied by it.
    parameter_factors : mapping of sympy.Symbol to float, optional
        Factors on the numeric values of named parameters (``robot.params``).

    Returns
    -------
    Robot
        ``robot`` itself when every factor is 1.

    Raises
    ------
    ModelError
        When the number of link factors is not the number of bodies, or a named parameter
        has no numeric value.

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink
    >>> arm = planar_chain([PlanarLink("R", 1, 0.5, 2, 0.1)])
    >>> mismatched_robot(arm, [0.5]).bodies[0].mass
    1
    """
    factors = list(link_factors) if link_factors is not None else [1.0] * len(robot.bodies)
    if len(factors) != len(robot.bodies):
        raise ModelError(f"expected {len(robot.bodies)} link factors (one per body), got "
                         f"{len(factors)}")
    named = dict(parameter_factors or {})
    missing = [str(s) for s in named if s not in robot.params]
    if missing:
        raise ModelError("model factors for parameters without a value: " + ", ".join(missing))
    if all(f == 1 for f in factors) and all(f == 1 for f in named.values()):
        return robot
    bodies = tuple(body if f == 1 else replace(body, mass=as_expr(f) * body.mass,
                                               inertia=(as_expr(f) * body.inertia).as_immutable())
                   for body, f in zip(robot.bodies, factors, strict=True))
    params = {k: v * named.get(k, 1.0) for k, v in robot.params.items()}
    return replace(robot, bodies=bodies, params=MappingProxyType(params),
                   name=f"{robot.name} (controller's model)")


__all__ = ["mismatched_robot"]
