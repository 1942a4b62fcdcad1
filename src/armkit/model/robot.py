"""Immutable robot models: planar chains, standard DH chains and planar bodies.

A :class:`Robot` holds, for every body, its mass, its inertia at the COM in its own
frame, and the COM position, rotation and angular-velocity Jacobian as SymPy
expressions of the joint variables ``q``. Every kinematic and dynamic quantity of
:mod:`armkit.model.kinematics` and :mod:`armkit.model.dynamics` is derived from these.
Conventions: docs/conventions.md (planar angles absolute from x0; standard DH as in
Siciliano et al., Sec. 2.8).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Literal, Mapping, Sequence

import sympy as sp

from armkit.display import RichDisplay
from armkit.errors import ModelError, PhysicalValueError
from armkit.model.chain import ChainBody, ChainJoint
from armkit.model.drive import DriveTrain
from armkit.model.phasor import Phasors
from armkit.model.symbols import as_expr, joint_symbols, t
from armkit.symbolic.types import IM

Form = Literal["planar", "dh", "bodies", "urdf"]


@dataclass(frozen=True)
class Body:
    """One rigid body of a robot.

    Attributes
    ----------
    name : str
    mass : sympy.Expr
        [kg]
    inertia : ImmutableMatrix, shape (3, 3)
        Inertia tensor at the COM in the body frame [kg m^2].
    com : ImmutableMatrix, shape (3, 1)
        COM position in the base frame [m], a function of ``q``.
    rotation : ImmutableMatrix, shape (3, 3)
        Body frame orientation in the base frame.
    angular_jacobian : ImmutableMatrix, shape (3, n)
        ``omega = angular_jacobian * dq`` in the base frame.
    com_phasors : Phasors, optional
        The COM as a phasor sum (planar chains only; enables compact closed forms).
    """

    name: str
    mass: sp.Expr
    inertia: IM
    com: IM
    rotation: IM
    angular_jacobian: IM
    com_phasors: Phasors | None = None


@dataclass(frozen=True, eq=False)
class Robot(RichDisplay):
    """An immutable robot model.

    Build it with :func:`planar_chain`, :func:`dh_chain`, :func:`planar_bodies` or
    :func:`armkit.model.robot_from_spec`.

    Attributes
    ----------
    form : {"planar", "dh", "bodies", "urdf"}
    q : tuple of sympy.Symbol
        Joint variables ``q1..qn`` (``dq``, ``ddq`` are properties).
    joint_types : tuple of str
        ``"R"`` or ``"P"`` per joint (``"G"``: a generalized coordinate of a bodies model).
    bodies : tuple of Body
    frames : tuple of ImmutableMatrix
        Homogeneous transforms ``T_0^i`` for ``i = 0..n`` (chains; empty for bodies).
    tip : ImmutableMatrix, shape (3, 1)
        Tip (tool) position in the base frame.
    tip_rotation : ImmutableMatrix, shape (3, 3)
    gravity : ImmutableMatrix, shape (3, 1)
        Gravity acceleration vector in the base frame [m/s^2].
    planar : bool
        Motion in the base x-y plane.
    points : mapping of str to ImmutableMatrix
        Named points (``"joint1"``.., ``"tip"``), each (3, 1).
    params : mapping of sympy.Symbol to float
        Numeric values of parameters (symbols not listed stay symbolic).
    drive : DriveTrain, optional
        Rotor inertias, gear ratios and joint friction (:mod:`armkit.model.drive`).
    chain : tuple of ChainJoint
        The chain description (origin, axis, constant after the motion) of spatial chains
        (DH and URDF; empty for planar forms): what the numeric routes read.
    chain_bodies : tuple of ChainBody
        Inertial data of each body in its own frame (spatial chains).
    tool : ImmutableMatrix, shape (4, 4)
        Tip frame in the last body frame (spatial chains).
    notes : tuple of str
        Plain-language statements a reader should know, reported as findings: about the
        data (a massless link, an inertia tensor that breaks the triangle inequality) and
        what the builder decided (a URDF's folded links and locked joints).
    """

    name: str
    form: Form
    q: tuple[sp.Symbol, ...]
    joint_types: tuple[str, ...]
    bodies: tuple[Body, ...]
    frames: tuple[IM, ...]
    tip: IM
    tip_rotation: IM
    gravity: IM
    planar: bool
    points: Mapping[str, IM] = field(default_factory=dict)
    params: Mapping[sp.Symbol, float] = field(default_factory=dict)
    tip_phasors: Phasors | None = None
    inertial: bool = True
    drive: DriveTrain | None = None
    chain: tuple[ChainJoint, ...] = ()
    chain_bodies: tuple[ChainBody, ...] = ()
    tool: IM = field(default_factory=lambda: IM(sp.eye(4)))
    notes: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.q)

    @property
    def dq(self) -> tuple[sp.Symbol, ...]:
        """Joint velocity symbols ``dq1..dqn``."""
        return joint_symbols(self.n)[1]

    @property
    def ddq(self) -> tuple[sp.Symbol, ...]:
        """Joint acceleration symbols ``ddq1..ddqn``."""
        return joint_symbols(self.n)[2]

    @property
    def parameters(self) -> set[sp.Symbol]:
        """Every symbol of the model other than joint variables."""
        found: set[sp.Symbol] = set()
        for body in self.bodies:
            for item in (body.mass, body.inertia, body.com):
                found |= item.free_symbols
        found |= self.tip.free_symbols | self.gravity.free_symbols
        if self.drive is not None:
            found |= self.drive.free_symbols
        return found - set(self.q)

    def variables(self) -> dict[str, sp.Symbol]:
        """``q``, ``dq``, ``ddq`` and ``t`` by name (for parsing expressions)."""
        names = {s.name: s for s in (*self.q, *self.dq, *self.ddq)}
        names["t"] = t
        return names

    def numeric(self, value):
        """Substitute the numeric parameters into an expression or matrix."""
        return value.subs(dict(self.params)) if self.params else value


# ------------------------------------------------------------------------------------------
# physical checks
# ------------------------------------------------------------------------------------------
ROUNDING_ALLOWANCE = 1e-12
"""A numeric mass, length or planar inertia at least this far below zero is refused [SI];
closer to zero it is rounding of an exact zero (e.g. ``-1.21e-122`` from a rotated tensor)
and is taken as zero."""


def _numeric_value(expr: sp.Expr, params: Mapping[sp.Symbol, float]) -> float | None:
    value = as_expr(expr).subs(dict(params)) if params else as_expr(expr)
    if value.free_symbols:
        return None
    if value.is_zero:
        return 0.0
    try:
        number = float(value)
    except TypeError:
        return None
    return 0.0 if abs(number) < ROUNDING_ALLOWANCE else number


def check_mass(mass: sp.Expr, params: Mapping, where: str) -> str | None:
    """Raise :class:`PhysicalValueError` when the mass is negative (when numeric).

    A massless link is a legal idealization (published data sets use it, e.g. link 1 of the
    Robotics Toolbox's Puma 560): the returned note says so; ``None`` otherwise.
    """
    value = _numeric_value(mass, params)
    if value is not None and value < 0:
        raise PhysicalValueError(f"{where}: mass must be >= 0, got {value:g}")
    if value is None and as_expr(mass).is_negative:
        raise PhysicalValueError(f"{where}: mass must be >= 0, got {mass}")
    if value == 0:
        return f"{where}: the link is massless (mass = 0), an idealization."
    return None


def check_inertia(tensor: sp.Matrix, params: Mapping, where: str) -> str | None:
    """Raise unless the inertia tensor is symmetric and positive semidefinite.

    A tensor whose principal moments break the triangle inequality (no rigid body has it,
    but published data sets do: the Toolbox's Puma 560 links 1 and 3) is accepted: the
    returned note names the row and the inequality; ``None`` otherwise.
    """
    import numpy as np

    if tensor != tensor.T:
        raise PhysicalValueError(f"{where}: inertia tensor must be symmetric")
    values = [_numeric_value(e, params) for e in tensor]
    if any(v is None for v in values):
        return None
    matrix = np.array(values, dtype=float).reshape(3, 3)
    eig = np.linalg.eigvalsh(matrix)
    scale = max(1e-12, float(np.abs(eig).max()))
    if eig.min() < -1e-9 * scale:
        raise PhysicalValueError(
            f"{where}: inertia tensor must be positive semidefinite (eigenvalues "
            f"{', '.join(f'{e:.4g}' for e in eig)})")
    a, b, c = sorted(float(e) for e in eig)
    if a + b < c - 1e-9 * scale:
        return (f"{where}: the principal moments {a:.4g}, {b:.4g}, {c:.4g} kg m² break the "
                f"triangle inequality ({a:.4g} + {b:.4g} < {c:.4g}: no rigid body has this "
                "tensor); accepted as given.")
    return None


def check_nonnegative(value: sp.Expr, params: Mapping, where: str) -> None:
    """Raise when a numeric length (or planar inertia) is negative.

    Values within :data:`ROUNDING_ALLOWANCE` of zero are zero.
    """
    number = _numeric_value(value, params)
    if number is not None and -1e-12 < number < 0:  # an exact 0 that rounding made -1e-125?
        exact = sp.N(as_expr(value).subs(dict(params)), 60)
        if exact.is_number and abs(exact) < sp.Float("1e-45"):
            return
    if number is not None and number < 0:
        raise PhysicalValueError(f"{where} must be >= 0, got {number:g}")


# ------------------------------------------------------------------------------------------
# elementary transforms
# ------------------------------------------------------------------------------------------
def rot_z(angle: sp.Expr) -> sp.Matrix:
    """Rotation about z by ``angle``."""
    c, s = sp.cos(angle), sp.sin(angle)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def homogeneous(rotation: sp.Matrix, position: sp.Matrix) -> sp.Matrix:
    """Return the 4x4 transform of a rotation and a translation."""
    top = rotation.row_join(position)
    return top.col_join(sp.Matrix([[0, 0, 0, 1]]))


def dh_transform(a: sp.Expr, alpha: sp.Expr, d: sp.Expr, theta: sp.Expr) -> sp.Matrix:
    r"""Return the standard DH link transform :math:`A = R_z(\theta) T_z(d) T_x(a) R_x(\alpha)`."""
    ct, st, ca, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([[ct, -st * ca, st * sa, a * ct],
                      [st, ct * ca, -ct * sa, a * st],
                      [0, sa, ca, d],
                      [0, 0, 0, 1]])


def _im(matrix) -> IM:
    return IM(matrix)


# ------------------------------------------------------------------------------------------
# planar chains
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanarLink:
    """One row of ``[[robot.planar]]``.

    For a revolute joint the link's absolute angle is the previous one plus
    ``q_i + angle``; for a prismatic joint it is the previous one plus ``angle`` and
    ``q_i`` displaces the link's origin along that direction. ``length`` (to the next
    joint or the tip) and ``com`` are measured from the link's origin along its x axis.
    """

    joint: Literal["R", "P"]
    length: sp.Expr = sp.Integer(0)
    com: sp.Expr = sp.Integer(0)
    mass: sp.Expr = sp.Integer(1)
    inertia: sp.Expr = sp.Integer(0)
    angle: sp.Expr = sp.Integer(0)


def planar_chain(links: Sequence[PlanarLink], *, gravity: Sequence = (0, 0),
                 params: Mapping[sp.Symbol, float] | None = None, name: str = "planar arm"
                 ) -> Robot:
    """Build a planar serial chain, each link along its own x axis.

    Parameters
    ----------
    links : sequence of PlanarLink
    gravity : (gx, gy)
        Gravity acceleration in the plane [m/s^2], e.g. ``(0, -g0)``.
    params : mapping, optional
        Numeric parameter values (used for physical checks and numbers).

    Raises
    ------
    ModelError
        When a joint type is not ``"R"`` or ``"P"``.
    PhysicalValueError
        When a mass, inertia or length is not physical.

    Examples
    --------
    >>> l1, l2 = sp.symbols("l1 l2", positive=True)
    >>> arm = planar_chain([PlanarLink("R", l1), PlanarLink("R", l2)])
    >>> arm.tip[:2, 0]
    Matrix([
    [l1*cos(q1) + l2*cos(q1 + q2)],
    [l1*sin(q1) + l2*sin(q1 + q2)]])
    """
    params = dict(params or {})
    n = len(links)
    q, _, _ = joint_symbols(n)
    bodies, frames, points, origin = _planar_links(links, q, params)
    g = sp.Matrix([*gravity, 0]) if len(gravity) == 2 else sp.Matrix(gravity)
    notes = _notes(check_mass(lk.mass, params, f"[[robot.planar]] row {i + 1}")
                   for i, lk in enumerate(links))
    return Robot(name=name, form="planar", q=q, joint_types=tuple(lk.joint for lk in links),
                 bodies=tuple(bodies), frames=tuple(frames), tip=frames[-1][:3, 3],
                 tip_rotation=_im(frames[-1][:3, :3]), gravity=_im(g), planar=True,
                 points=MappingProxyType(points), params=MappingProxyType(params),
                 tip_phasors=origin, notes=notes)


def _notes(found) -> tuple[str, ...]:
    """Return the notes of the physical checks that returned one."""
    return tuple(note for note in found if note)


def _planar_links(links: Sequence[PlanarLink], q: Sequence[sp.Symbol],
                  params: Mapping[sp.Symbol, float]
                  ) -> tuple[list[Body], list[IM], dict[str, IM], Phasors]:
    """Walk a planar chain link by link, checking each link as it comes.

    Returns the bodies, the frames (4x4, the base first), the named points
    (``joint1``, ..., ``tip``; (3, 1)) and the tip position as a phasor sum.
    """
    n = len(links)
    theta = sp.Integer(0)
    origin = Phasors.zero()
    bodies, frames, points = [], [_im(sp.eye(4))], {"joint1": _im(sp.zeros(3, 1))}
    omega = [0] * n
    for i, link in enumerate(links):
        where = f"[[robot.planar]] row {i + 1}"
        if link.joint not in ("R", "P"):
            raise ModelError(f"{where}: joint must be 'R' or 'P', got {link.joint!r}")
        check_mass(link.mass, params, where)
        check_nonnegative(link.inertia, params, f"{where}: inertia")
        if link.joint == "R":
            theta = theta + q[i] + link.angle
            omega[i] = 1
            base = origin
        else:
            theta = theta + link.angle
            base = origin + Phasors.polar(q[i], theta)
        com = base + Phasors.polar(link.com, theta)
        end = base + Phasors.polar(link.length, theta)
        jw = sp.Matrix([[0] * n, [0] * n, omega[:]])
        rotation = rot_z(theta)
        com_xyz = com.vector().col_join(sp.Matrix([0]))
        inertia = sp.diag(0, 0, link.inertia)
        bodies.append(Body(f"link{i + 1}", as_expr(link.mass), _im(inertia), _im(com_xyz),
                           _im(rotation), _im(jw), com))
        end_xyz = end.vector().col_join(sp.Matrix([0]))
        frames.append(_im(homogeneous(rotation, end_xyz)))
        points[f"joint{i + 2}" if i + 1 < n else "tip"] = _im(end_xyz)
        origin = end
    return bodies, frames, points, origin


# ------------------------------------------------------------------------------------------
# DH chains
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class DHLink:
    """One row of ``[[robot.dh]]`` (standard DH).

    The joint variable adds to ``theta`` for a revolute joint and to ``d`` for a
    prismatic one.
    """

    joint: Literal["R", "P"]
    a: sp.Expr = sp.Integer(0)
    alpha: sp.Expr = sp.Integer(0)
    d: sp.Expr = sp.Integer(0)
    theta: sp.Expr = sp.Integer(0)
    mass: sp.Expr = sp.Integer(1)
    com: tuple = (0, 0, 0)
    inertia: sp.Matrix = field(default_factory=lambda: sp.zeros(3, 3))


def dh_chain(links: Sequence[DHLink], *, tool: Sequence = (0, 0, 0),
             gravity: Sequence = (0, 0, 0), params: Mapping[sp.Symbol, float] | None = None,
             name: str = "DH arm") -> Robot:
    """Build a spatial serial chain from standard DH rows with inertial data.

    ``com`` (3-vector) and ``inertia`` (3x3 at the COM) are in the link's own DH frame;
    ``tool`` is the tool point in the last frame.

    Raises
    ------
    ModelError
        When a joint type is not ``"R"`` or ``"P"``.
    PhysicalValueError
        When a mass or inertia tensor is not physical.
    """
    params = dict(params or {})
    n = len(links)
    q, _, _ = joint_symbols(n)
    transform = sp.eye(4)
    frames = [_im(transform)]
    z_axes, bodies, points = [], [], {"joint1": _im(sp.zeros(3, 1))}
    notes: list[str | None] = []
    for i, link in enumerate(links):
        where = f"[[robot.dh]] row {i + 1}"
        if link.joint not in ("R", "P"):
            raise ModelError(f"{where}: joint must be 'R' or 'P', got {link.joint!r}")
        notes.append(check_mass(link.mass, params, where))
        inertia = sp.Matrix(link.inertia)
        notes.append(check_inertia(inertia, params, where))
        z_axes.append(transform[:3, 2])
        theta = link.theta + (q[i] if link.joint == "R" else 0)
        d = link.d + (q[i] if link.joint == "P" else 0)
        transform = transform * dh_transform(link.a, link.alpha, d, theta)
        frames.append(_im(transform))
        rotation = transform[:3, :3]
        com = transform[:3, 3] + rotation * sp.Matrix(link.com)
        jw = sp.zeros(3, n)
        for j in range(i + 1):
            if links[j].joint == "R":
                jw[:, j] = z_axes[j]
        bodies.append(Body(f"link{i + 1}", as_expr(link.mass), _im(inertia), _im(com),
                           _im(rotation), _im(jw)))
        points[f"joint{i + 2}" if i + 1 < n else "flange"] = _im(transform[:3, 3])
    tip = transform[:3, 3] + transform[:3, :3] * sp.Matrix(tool)
    points["tip"] = _im(tip)
    planar = all(sp.simplify(link.alpha) == 0 for link in links) and all(
        lk.joint == "R" for lk in links)
    chain = tuple(ChainJoint(lk.joint, after=_im(dh_transform(lk.a, lk.alpha, lk.d, lk.theta)))
                  for lk in links)
    return Robot(name=name, form="dh", q=q, joint_types=tuple(lk.joint for lk in links),
                 bodies=tuple(bodies), frames=tuple(frames), tip=_im(tip),
                 tip_rotation=_im(transform[:3, :3]), gravity=_im(sp.Matrix(gravity)),
                 planar=planar, points=MappingProxyType(points),
                 params=MappingProxyType(params), notes=_notes(notes), chain=chain,
                 chain_bodies=tuple(ChainBody(as_expr(lk.mass), _im(sp.Matrix(lk.com)),
                                              _im(lk.inertia)) for lk in links),
                 tool=_im(homogeneous(sp.eye(3), sp.Matrix(tool))))


# ------------------------------------------------------------------------------------------
# planar bodies from expressions
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PlanarBody:
    """One row of ``[[robot.bodies]]``: COM ``(x(q), y(q))`` and absolute angle ``θ(q)``."""

    mass: sp.Expr
    inertia: sp.Expr
    com: tuple[sp.Expr, sp.Expr]
    angle: sp.Expr = sp.Integer(0)
    name: str = ""


def planar_bodies(q: Sequence[sp.Symbol], bodies: Sequence[PlanarBody], tip: Sequence,
                  *, gravity: Sequence = (0, 0), params: Mapping[sp.Symbol, float] | None = None,
                  name: str = "planar mechanism", joint_types: Sequence[str] | None = None
                  ) -> Robot:
    """Build any planar mechanism from first principles.

    The COM and angle of each body are expressions of the generalized coordinates ``q``.
    """
    params = dict(params or {})
    q = tuple(q)
    n = len(q)
    built, points, notes = [], {}, []
    for i, body in enumerate(bodies):
        where = f"[[robot.bodies]] row {i + 1}"
        notes.append(check_mass(body.mass, params, where))
        check_nonnegative(body.inertia, params, f"{where}: inertia")
        angle = as_expr(body.angle)
        com = sp.Matrix([body.com[0], body.com[1], 0])
        jw = sp.Matrix([[0] * n, [0] * n, [sp.diff(angle, qi) for qi in q]])
        built.append(Body(body.name or f"body{i + 1}", as_expr(body.mass),
                          _im(sp.diag(0, 0, body.inertia)), _im(com), _im(rot_z(angle)),
                          _im(jw)))
        points[body.name or f"body{i + 1}"] = _im(com)
    tip_xyz = sp.Matrix([tip[0], tip[1], 0])
    points["tip"] = _im(tip_xyz)
    if joint_types is None:
        joint_types = ["G"] * n
    g = sp.Matrix([*gravity, 0]) if len(gravity) == 2 else sp.Matrix(gravity)
    return Robot(name=name, form="bodies", q=q, joint_types=tuple(joint_types),
                 bodies=tuple(built), frames=(), tip=_im(tip_xyz), tip_rotation=_im(sp.eye(3)),
                 gravity=_im(g), planar=True, points=MappingProxyType(points),
                 params=MappingProxyType(params), notes=_notes(notes))
