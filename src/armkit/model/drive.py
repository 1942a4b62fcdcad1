r"""Drive train and joint friction: reflected rotor inertia, viscous and Coulomb friction.

Each joint may carry a motor of rotor inertia :math:`I_{m,i}` (about its own axis) behind a
reduction of ratio :math:`k_{r,i}` (motor angle :math:`= k_{r,i} q_i`), viscous friction
:math:`F_{v,i}` and Coulomb friction :math:`F_{s,i}`, all referred to the joint side. With
them the model reads

.. math::

    (M(q) + B_m)\,\ddot q + c(q, \dot q) + g(q) + F_v \dot q + F_s\,\mathrm{sgn}(\dot q) = u,
    \qquad B_m = \mathrm{diag}(k_{r,i}^2 I_{m,i}).

**Simplification.** The full model of a rotor carried by the links (Siciliano et al.,
Sec. 7.2; De Luca's Robotics 2 slides, "dynamic model of robots with elastic/rigid
transmissions") adds the rotor's own mass to the link it sits on and the coupling terms
:math:`k_{r,i} I_{m,i}\, z_{m,i}^T J_{\omega,i-1}` between a rotor's spin and the motion of
the links that carry it (gyroscopic terms). For large reductions these are smaller than
:math:`k_{r,i}^2 I_{m,i}` by a factor :math:`k_{r,i}`, and they are neglected here, as in
the Robotics Toolbox (its ``Jm * G**2`` on the diagonal of ``inertia`` and in ``rne``). The
reflected inertia is constant, so the Christoffel symbols, :math:`c`, :math:`S` and
:math:`g` are those of the links alone.

**Asymmetric Coulomb friction** (the Toolbox's ``Tc = [Tc+, Tc-]``): a joint may give the
torque :math:`F_s^+ \ge 0` for :math:`\dot q > 0` and :math:`F_s^- \le 0` for
:math:`\dot q < 0`; it is written
.. math::

    \tfrac12(F_s^+ - F_s^-)\,\mathrm{sgn}(\dot q)
    + \tfrac12(F_s^+ + F_s^-)\,|\mathrm{sgn}(\dot q)|,

which is :math:`F_s\,\mathrm{sgn}(\dot q)` when :math:`F_s^- = -F_s^+`. At
:math:`\dot q = 0` the Coulomb torque is zero (no stiction), as in the Toolbox.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import sympy as sp

from armkit.errors import PhysicalValueError
from armkit.model.symbols import as_expr
from armkit.symbolic.types import IM

ZERO = sp.Integer(0)
ONE = sp.Integer(1)


@dataclass(frozen=True)
class JointDrive:
    r"""The drive of one joint (all joint-side, SI units).

    Attributes
    ----------
    motor_inertia : sympy.Expr
        Rotor inertia about its axis :math:`I_m` [kg m^2].
    gear_ratio : sympy.Expr
        Reduction :math:`k_r` (motor angle per joint angle [1], or [rad/m] for a prismatic
        joint driven through a screw); its sign does not matter.
    viscous : sympy.Expr
        :math:`F_v` [N m s/rad or N s/m].
    coulomb : sympy.Expr
        :math:`F_s^+ \ge 0`, the Coulomb torque when :math:`\dot q > 0` [N m or N].
    coulomb_negative : sympy.Expr
        :math:`F_s^- \le 0`, the Coulomb torque when :math:`\dot q < 0` (symmetric
        friction: ``-coulomb``).
    """

    motor_inertia: sp.Expr = ZERO
    gear_ratio: sp.Expr = ONE
    viscous: sp.Expr = ZERO
    coulomb: sp.Expr = ZERO
    coulomb_negative: sp.Expr | None = None

    @property
    def symmetric(self) -> bool:
        """Whether the Coulomb friction is the same both ways."""
        return self.coulomb_negative is None or sp.simplify(
            self.coulomb_negative + self.coulomb) == 0

    @property
    def reflected(self) -> sp.Expr:
        """Reflected rotor inertia :math:`k_r^2 I_m`."""
        return self.gear_ratio**2 * self.motor_inertia

    def friction(self, dq: sp.Symbol) -> sp.Expr:
        r"""Return the friction torque :math:`F_v\dot q + F_s\,\mathrm{sgn}(\dot q)` at ``dq``."""
        sign = sp.sign(dq)
        if self.symmetric:
            return self.viscous * dq + self.coulomb * sign
        negative = self.coulomb_negative if self.coulomb_negative is not None else -self.coulomb
        odd = (self.coulomb - negative) / 2
        even = (self.coulomb + negative) / 2
        return self.viscous * dq + odd * sign + even * sp.Abs(sign)


@dataclass(frozen=True)
class DriveTrain:
    """The drives of every joint of a robot, in joint order.

    Examples
    --------
    >>> dq1, dq2 = sp.symbols("dq1 dq2", real=True)
    >>> drive = DriveTrain((JointDrive(sp.Rational(1, 10), 10), JointDrive(viscous=2)))
    >>> drive.reflected_inertia
    Matrix([
    [10, 0],
    [ 0, 0]])
    >>> drive.friction((dq1, dq2)).T
    Matrix([[0, 2*dq2]])
    """

    joints: tuple[JointDrive, ...]

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def reflected_inertia(self) -> IM:
        r""":math:`B_m = \mathrm{diag}(k_{r,i}^2 I_{m,i})`, shape (n, n)."""
        return IM(sp.diag(*(joint.reflected for joint in self.joints)))

    def friction(self, dq: Sequence[sp.Symbol]) -> IM:
        r"""Return :math:`F_v \dot q + F_s\,\mathrm{sgn}(\dot q)`, shape (n, 1)."""
        return IM([joint.friction(v) for joint, v in zip(self.joints, dq, strict=True)])

    @property
    def has_rotors(self) -> bool:
        """Whether some joint has a reflected rotor inertia."""
        return any(joint.reflected != 0 for joint in self.joints)

    @property
    def has_friction(self) -> bool:
        """Whether some joint has viscous or Coulomb friction."""
        return any(j.viscous != 0 or j.coulomb != 0 or (j.coulomb_negative or 0) != 0
                   for j in self.joints)

    @property
    def free_symbols(self) -> set[sp.Symbol]:
        """Every symbol the drives depend on."""
        found: set[sp.Symbol] = set()
        for joint in self.joints:
            for value in (joint.motor_inertia, joint.gear_ratio, joint.viscous, joint.coulomb,
                          joint.coulomb_negative):
                if value is not None:
                    found |= as_expr(value).free_symbols
        return found

    def key(self) -> str:
        """Return a text identifying the drives (for content keys of caches)."""
        return repr([tuple(sp.srepr(v) for v in (j.motor_inertia, j.gear_ratio, j.viscous,
                                                  j.coulomb, j.coulomb_negative))
                     for j in self.joints])


def check_drive(joint: JointDrive, params: Mapping[sp.Symbol, float], where: str) -> None:
    """Raise :class:`PhysicalValueError` when a numeric drive value is not physical.

    Rotor inertia, viscous friction and :math:`F_s^+` must be ``>= 0``, :math:`F_s^-` ``<= 0``.
    """
    for name, value, sign in (("motor_inertia", joint.motor_inertia, 1),
                              ("viscous", joint.viscous, 1), ("coulomb", joint.coulomb, 1),
                              ("coulomb (for dq < 0)", joint.coulomb_negative, -1)):
        if value is None:
            continue
        number = as_expr(value).subs(dict(params)) if params else as_expr(value)
        if number.free_symbols:
            continue
        if sign * float(number) < 0:
            expected = ">= 0" if sign > 0 else "<= 0"
            raise PhysicalValueError(f"{where}: {name} must be {expected}, got {float(number):g}")


def drive_or_none(joints: Sequence[JointDrive]) -> DriveTrain | None:
    """Return a :class:`DriveTrain` when some joint has a drive term, else ``None``."""
    drive = DriveTrain(tuple(joints))
    return drive if drive.has_rotors or drive.has_friction else None


__all__ = ["DriveTrain", "JointDrive", "check_drive", "drive_or_none"]
