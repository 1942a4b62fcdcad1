r"""General spatial serial chains: a joint is an origin transform plus an axis.

Every serial robot armkit builds from a chain description (URDF, and standard DH as one
way of writing it) is a sequence of :class:`ChainJoint`:

.. math::

    T_0^i = T_0^{i-1}\, O_i\, \mathrm{Motion}_i(q_i)\, B_i,

with :math:`O_i` the joint's origin in the previous body frame, :math:`\mathrm{Motion}_i`
a rotation about (revolute) or a translation along (prismatic) the unit ``axis`` given in
the joint frame, and :math:`B_i` a constant transform after the motion. A URDF joint has
:math:`O_i` = its ``<origin>`` and :math:`B_i = I`; a standard DH row has :math:`O_i = I`,
axis :math:`z` and :math:`B_i = R_z(\theta_i) T_z(d_i) T_x(a_i) R_x(\alpha_i)`. Each body's
inertial data (:class:`ChainBody`) is given in its own frame :math:`T_0^i`.

:func:`armkit.model.spatial.spatial_chain` builds a :class:`~armkit.model.robot.Robot`
from such a description
(the symbolic frames of the general route); the numeric routes (the compact route of
:mod:`armkit.model.compact` and the compiled kernels) read ``Robot.chain`` directly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import sympy as sp

from armkit.symbolic.types import IM


@dataclass(frozen=True)
class ChainJoint:
    """One joint of a spatial chain: origin, axis, motion, constant after the motion.

    Attributes
    ----------
    joint : {"R", "P"}
    origin : ImmutableMatrix, shape (4, 4)
        Joint frame in the previous body frame (before the motion).
    axis : ImmutableMatrix, shape (3, 1)
        Unit axis of rotation or translation, in the joint frame.
    after : ImmutableMatrix, shape (4, 4)
        Constant transform from the moved joint frame to the body frame.
    name : str
    """

    joint: Literal["R", "P"]
    origin: IM = field(default_factory=lambda: IM(sp.eye(4)))
    axis: IM = field(default_factory=lambda: IM([0, 0, 1]))
    after: IM = field(default_factory=lambda: IM(sp.eye(4)))
    name: str = ""


@dataclass(frozen=True)
class ChainBody:
    """Inertial data of one body of a chain, in the body's own frame.

    Attributes
    ----------
    mass : sympy.Expr
        [kg]
    com : ImmutableMatrix, shape (3, 1)
        Center of mass [m].
    inertia : ImmutableMatrix, shape (3, 3)
        Inertia tensor at the COM, body axes [kg m^2].
    name : str
    """

    mass: sp.Expr
    com: IM
    inertia: IM
    name: str = ""


def skew(u: sp.MatrixBase) -> sp.Matrix:
    """Return the cross-product matrix ``[u]x`` of a 3-vector."""
    return sp.Matrix([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])


def axis_rotation(axis: sp.MatrixBase, angle: sp.Expr) -> sp.Matrix:
    r"""Rotation by ``angle`` about the unit ``axis`` (Rodrigues).

    :math:`R = I + \sin\theta\,[u]_\times + (1 - \cos\theta)\,[u]_\times^2`; an axis along
    x, y or z gives the elementary rotation exactly.
    """
    u = sp.Matrix(axis)
    K = skew(u)
    return sp.eye(3) + sp.sin(angle) * K + (1 - sp.cos(angle)) * (K * K)


def joint_motion(joint: ChainJoint, q: sp.Expr) -> sp.Matrix:
    """Return the 4x4 motion of ``joint`` at ``q`` (rotation about or shift along the axis)."""
    u = sp.Matrix(joint.axis)
    if joint.joint == "R":
        top = axis_rotation(u, q).row_join(sp.zeros(3, 1))
    else:
        top = sp.eye(3).row_join(u * q)
    return top.col_join(sp.Matrix([[0, 0, 0, 1]]))


__all__ = ["ChainBody", "ChainJoint", "axis_rotation", "joint_motion", "skew"]
