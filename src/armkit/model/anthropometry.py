r"""A "human-like" planar 2R arm from a published anthropometric table.

Segment masses, centre-of-mass positions and radii of gyration are Dempster's (1955)
cadaver data as tabulated by D. A. Winter, *Biomechanics and Motor Control of Human
Movement*, 4th ed., Wiley 2009, Table 4.1 (fractions of body mass and of segment
length); segment lengths are fractions of body height from Winter's Fig. 4.1 (after
Drillis and Contini, 1966). The arm is link 1 = upper arm (glenohumeral joint to elbow
axis) and link 2 = forearm and hand taken together (elbow axis to ulnar styloid, with
the hand's mass included), as a 2R model of a human arm moving in a vertical plane.

For a segment of length :math:`L` and the table's fractions (mass :math:`P`, COM from
the proximal joint :math:`r`, radius of gyration about the COM :math:`k`):

.. math::
    m = P\,m_{body}, \qquad d = r L, \qquad I_c = m (k L)^2 .

Examples
--------
>>> arm = human_arm(body_mass=75.0, height=1.75)
>>> round(arm.forearm_hand.mass, 3), round(arm.forearm_hand.com, 4)
(1.65, 0.1743)
>>> round(arm.forearm_hand.inertia + arm.forearm_hand.mass * arm.forearm_hand.com**2, 4)
0.0737
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping, Sequence

import sympy as sp

from armkit.errors import PhysicalValueError
from armkit.model.robot import PlanarLink, Robot, planar_chain

SOURCE = ("D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed., Wiley "
          "2009, Table 4.1 (Dempster 1955) and Fig. 4.1 (Drillis and Contini 1966)")
"""The published table the fractions below come from."""


@dataclass(frozen=True)
class SegmentFractions:
    """One row of the anthropometric table (dimensionless fractions).

    Attributes
    ----------
    mass : float
        Segment mass / body mass.
    com_proximal : float
        Distance of the COM from the proximal joint / segment length.
    gyration_com : float
        Radius of gyration about the COM / segment length.
    length : float
        Segment length / body height.
    endpoints : str
        The anatomical landmarks that define the segment length.
    """

    mass: float
    com_proximal: float
    gyration_com: float
    length: float
    endpoints: str


WINTER_TABLE: Mapping[str, SegmentFractions] = MappingProxyType({
    "upper_arm": SegmentFractions(0.028, 0.436, 0.322, 0.186,
                                  "glenohumeral joint / elbow axis"),
    "forearm": SegmentFractions(0.016, 0.430, 0.303, 0.146, "elbow axis / ulnar styloid"),
    "hand": SegmentFractions(0.006, 0.506, 0.297, 0.108,
                             "wrist axis / knuckle II middle finger"),
    "forearm_hand": SegmentFractions(0.022, 0.682, 0.468, 0.146,
                                     "elbow axis / ulnar styloid (hand mass included)"),
})
"""Winter (2009), Table 4.1 and Fig. 4.1: the rows used by :func:`human_arm`."""


@dataclass(frozen=True)
class Segment:
    """Physical parameters of one arm segment.

    Attributes
    ----------
    name : str
    mass : float
        [kg]
    length : float
        Joint-to-joint (or joint-to-landmark) length [m].
    com : float
        COM distance from the proximal joint along the segment [m].
    inertia : float
        Moment of inertia about the COM, normal to the plane of motion [kg m^2].
    """

    name: str
    mass: float
    length: float
    com: float
    inertia: float

    @staticmethod
    def from_table(name: str, body_mass: float, height: float,
                   table: Mapping[str, SegmentFractions] = WINTER_TABLE) -> "Segment":
        """Scale the table row ``name`` to a body of ``body_mass`` [kg] and ``height`` [m]."""
        row = table[name]
        length = row.length * height
        mass = row.mass * body_mass
        return Segment(name, mass, length, row.com_proximal * length,
                       mass * (row.gyration_com * length) ** 2)


@dataclass(frozen=True)
class HumanArm:
    """A 2R human-like arm: upper arm and forearm-with-hand (build with :func:`human_arm`).

    Attributes
    ----------
    body_mass : float
        [kg]
    height : float
        Body height [m].
    upper_arm, forearm_hand : Segment
    """

    body_mass: float
    height: float
    upper_arm: Segment
    forearm_hand: Segment

    PARAMETER_NAMES = ("l1", "d1", "m1", "I1", "l2", "d2", "m2", "I2")
    """Conventional symbol names, in the order of :meth:`values`."""

    def values(self) -> tuple[float, ...]:
        """``(l1, d1, m1, I1, l2, d2, m2, I2)`` in SI units."""
        a, b = self.upper_arm, self.forearm_hand
        return (a.length, a.com, a.mass, a.inertia, b.length, b.com, b.mass, b.inertia)

    def params(self, names: Sequence[str] = PARAMETER_NAMES) -> dict[str, float]:
        """``{name: value}`` for the link parameters, under the given symbol names."""
        if len(names) != len(self.PARAMETER_NAMES):
            raise ValueError(f"expected {len(self.PARAMETER_NAMES)} names "
                             f"{self.PARAMETER_NAMES}, got {len(names)}")
        return dict(zip(names, self.values(), strict=True))

    def robot(self, gravity: float | None = 9.81, *, symbolic: bool = True) -> Robot:
        """Return the arm as a planar 2R chain in a vertical plane (gravity along ``-y``).

        Parameters
        ----------
        gravity : float or None
            Magnitude of gravity [m/s^2]; ``None`` for a horizontal plane.
        symbolic : bool
            Keep the link parameters as symbols (with the values in ``robot.params``),
            so that derivations stay general; else put the numbers in.
        """
        names = self.PARAMETER_NAMES + ("g0",)
        symbols = {name: sp.Symbol(name, positive=True) for name in names}
        values = dict(zip(names, self.values() + (gravity or 0.0,), strict=True))
        v = symbols if symbolic else {k: sp.Float(x) for k, x in values.items()}
        links = [PlanarLink("R", v["l1"], v["d1"], v["m1"], v["I1"]),
                 PlanarLink("R", v["l2"], v["d2"], v["m2"], v["I2"])]
        g = (0, -v["g0"]) if gravity is not None else (0, 0)
        params = {symbols[k]: x for k, x in values.items()} if symbolic else {}
        return planar_chain(links, gravity=g, params=params, name="human-like 2R arm")


def human_arm(body_mass: float = 75.0, height: float = 1.75) -> HumanArm:
    """Return the 2R arm of a person of ``body_mass`` [kg] and ``height`` [m].

    Raises
    ------
    PhysicalValueError
        Unless both are positive and finite.
    """
    for label, value in (("body mass", body_mass), ("height", height)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise PhysicalValueError(f"{label} must be a positive number, got {value!r}")
    return HumanArm(float(body_mass), float(height),
                    Segment.from_table("upper_arm", body_mass, height),
                    Segment.from_table("forearm_hand", body_mass, height))
