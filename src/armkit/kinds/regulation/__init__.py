"""The ``regulation`` kind: PD, PD + gravity and PD + constant gravity to a fixed goal.

:func:`~.inputs.read` checks the spec into a :class:`~.inputs.RegulationInputs`,
:func:`~.solve.solve` finds every equilibrium with a certificate, the Lyapunov function, the
gain condition and confirms each equilibrium in simulation. See ``docs/regulation.md``.
"""

from armkit.kinds.base import Kind
from armkit.kinds.regulation.inputs import RegulationInputs, read
from armkit.kinds.regulation.solve import solve
from armkit.spec import KIND_SECTIONS

KIND: Kind = Kind(name="regulation", sections=KIND_SECTIONS["regulation"], read=read,
                  solve=solve)

__all__ = ["KIND", "RegulationInputs", "read", "solve"]
