"""Build a :class:`~armkit.model.robot.Robot` from a chain description (:mod:`armkit.model.chain`).

The symbolic frames of the general route, ``T_0^i = T_0^{i-1} O_i Motion_i(q_i) B_i``, the
bodies' COMs, rotations and angular Jacobians in the base frame; the robot also carries
the description itself (``Robot.chain``, ``Robot.chain_bodies``) for the numeric routes.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Literal, Mapping, Sequence

import sympy as sp

from armkit.errors import ModelError
from armkit.model.chain import ChainBody, ChainJoint, joint_motion
from armkit.model.robot import Body, Robot
from armkit.model.symbols import as_expr, joint_symbols
from armkit.symbolic.types import IM


def spatial_chain(joints: Sequence[ChainJoint], bodies: Sequence[ChainBody], *,
                  tool: sp.MatrixBase | None = None, gravity: Sequence = (0, 0, 0),
                  params: Mapping[sp.Symbol, float] | None = None, name: str = "arm",
                  form: Literal["urdf", "dh"] = "urdf", planar: bool = False):
    """Build a :class:`~armkit.model.robot.Robot` from a chain description.

    Parameters
    ----------
    joints : sequence of ChainJoint
    bodies : sequence of ChainBody
        One per joint, body ``i`` moving with joint ``i``.
    tool : Matrix, shape (4, 4), optional
        Tip frame in the last body frame (default: the last body frame).
    gravity : (gx, gy, gz)
        [m/s^2], base frame.

    Raises
    ------
    ModelError
        When the joint and body counts differ or a joint type is not ``"R"`` or ``"P"``.
    """
    if len(joints) != len(bodies):
        raise ModelError(f"a chain needs one body per joint, got {len(joints)} joints and "
                         f"{len(bodies)} bodies")
    n = len(joints)
    q, _, _ = joint_symbols(n)
    transform = sp.eye(4)
    frames = [IM(transform)]
    axes: list[tuple[str, sp.Matrix]] = []
    built, points = [], {"joint1": IM(sp.Matrix(joints[0].origin)[:3, 3]) if joints
                         else IM(sp.zeros(3, 1))}
    for i, (joint, body) in enumerate(zip(joints, bodies, strict=True)):
        if joint.joint not in ("R", "P"):
            raise ModelError(f"joint {i + 1}: joint must be 'R' or 'P', got {joint.joint!r}")
        placed = transform * sp.Matrix(joint.origin)
        axes.append((joint.joint, placed[:3, :3] * sp.Matrix(joint.axis)))
        transform = placed * joint_motion(joint, q[i]) * sp.Matrix(joint.after)
        frames.append(IM(transform))
        rotation = transform[:3, :3]
        com = transform[:3, 3] + rotation * sp.Matrix(body.com)
        jw = sp.zeros(3, n)
        for j, (kind, z) in enumerate(axes):
            if kind == "R":
                jw[:, j] = z
        built.append(Body(body.name or joint.name or f"link{i + 1}", as_expr(body.mass),
                          IM(body.inertia), IM(com), IM(rotation), IM(jw)))
        if i + 1 < n:
            points[f"joint{i + 2}"] = IM((transform * sp.Matrix(joints[i + 1].origin))[:3, 3])
    points["flange"] = IM(transform[:3, 3])
    tip_frame = transform * (sp.Matrix(tool) if tool is not None else sp.eye(4))
    points["tip"] = IM(tip_frame[:3, 3])
    return Robot(name=name, form=form, q=q, joint_types=tuple(j.joint for j in joints),
                 bodies=tuple(built), frames=tuple(frames), tip=IM(tip_frame[:3, 3]),
                 tip_rotation=IM(tip_frame[:3, :3]), gravity=IM(sp.Matrix(gravity)),
                 planar=planar, points=MappingProxyType(points),
                 params=MappingProxyType(dict(params or {})), chain=tuple(joints),
                 chain_bodies=tuple(bodies),
                 tool=IM(sp.Matrix(tool) if tool is not None else sp.eye(4)))


__all__ = ["spatial_chain"]
