"""The ``identification`` kind: dynamic coefficients from (simulated) torque measurements.

See ``docs/identification.md`` for the method and the results, ``docs/spec-format.md`` for
the keys.
"""

from armkit.kinds.base import Kind
from armkit.kinds.identification.inputs import IdentificationInputs, read
from armkit.kinds.identification.solve import solve
from armkit.spec import KIND_SECTIONS

KIND: Kind[IdentificationInputs] = Kind(name="identification",
                                        sections=KIND_SECTIONS["identification"], read=read,
                                        solve=solve)

__all__ = ["KIND", "read", "solve"]
