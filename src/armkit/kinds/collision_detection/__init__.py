"""The ``collision-detection`` kind: the momentum-based residual during a tracked motion.

:func:`~.inputs.read` checks the spec into a :class:`~.inputs.CollisionInputs`,
:func:`~.solve.solve` runs the motion with the contact and reports detection, isolation,
false alarms and the force estimate. See ``docs/collision-detection.md``.
"""

from armkit.kinds.base import Kind
from armkit.kinds.collision_detection.inputs import CollisionInputs, read
from armkit.kinds.collision_detection.solve import solve
from armkit.spec import KIND_SECTIONS

KIND: Kind = Kind(name="collision-detection", sections=KIND_SECTIONS["collision-detection"],
                  read=read, solve=solve)

__all__ = ["KIND", "CollisionInputs", "read", "solve"]
