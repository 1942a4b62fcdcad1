r"""Cartesian (operational-space) inertia of a robot at its tip, symbolically.

For a task :math:`p(q) \in \mathbb{R}^m` with Jacobian :math:`J(q) = \partial p/\partial q`
(:math:`m \le n`), the Cartesian inertia matrix is (Khatib 1987; Siciliano et al.,
Sec. 7.8; De Luca's Robotics 2 slides, "Dynamic model in the Cartesian space")

.. math::

    M_p(q) = \bigl(J(q) M^{-1}(q) J^T(q)\bigr)^{-1},

which for a square nonsingular :math:`J` equals :math:`J^{-T} M J^{-1}`. With the adjugate
:math:`\operatorname{adj} J = (\det J) J^{-1}` the square case is written without a
division inside the matrix,

.. math::

    M_p = \frac{1}{(\det J)^2}\,(\operatorname{adj} J)^T M \operatorname{adj} J ,

and the redundant case as :math:`M_p = \det M\,\operatorname{adj}G / \det G` with
:math:`G = J \operatorname{adj}(M) J^T = \det M\, J M^{-1} J^T`. The inverse
:math:`M_p^{-1} = J M^{-1} J^T` (the *mobility*) exists at every configuration, also at
a singular one, and is what maps a tip force to the tip acceleration at rest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import sympy as sp

from armkit.analysis.cartesian.spatial import Decoupling, decoupling
from armkit.display import RichDisplay
from armkit.model.dynamics import EquationsOfMotion, derive_dynamics
from armkit.model.kinematics import task_jacobian, tip_position
from armkit.model.robot import Robot
from armkit.symbolic.budgets import CARTESIAN_SYMBOLIC_INVERSION, CARTESIAN_TIDY
from armkit.symbolic.tidy import ratio, tidy, tidy_matrix
from armkit.symbolic.types import IM

Task = Literal["position", "pose"]

MAX_SYMBOLIC_OPS = 800
"""Largest operation count of ``G = J adj(M) J^T`` for which the redundant-case ``M_p`` is
formed symbolically (above it only ``M_p^{-1}`` is kept symbolic; numbers are unaffected)."""
MAX_SYMBOLIC_JOINTS = 3
"""Redundant arms with more joints get ``M_p`` and ``M_p^{-1}`` in numbers only."""


@dataclass(frozen=True, eq=False)
class CartesianInertia(RichDisplay):
    r"""The symbolic Cartesian inertia of a robot (build it with :func:`cartesian_inertia`).

    Attributes
    ----------
    robot : Robot
    eom : EquationsOfMotion
    task : {"position", "pose"}
    p : ImmutableMatrix, shape (m, 1)
        Task coordinates as functions of ``q`` [m, rad].
    J : ImmutableMatrix, shape (m, n)
        Task Jacobian :math:`\partial p/\partial q`.
    M : ImmutableMatrix, shape (n, n)
        Joint-space inertia matrix.
    detJ : sympy.Expr
        :math:`\det J` when ``J`` is square, else :math:`\det(J J^T)`.
    Jinv : ImmutableMatrix or None
        :math:`J^{-1}` (square case, away from singularities), else ``None``.
    numerator : ImmutableMatrix or None
        Square case: :math:`(\operatorname{adj}J)^T M \operatorname{adj}J`, so that
        ``Mp = numerator / detJ**2``. Redundant case: :math:`G = J \operatorname{adj}(M) J^T`
        (``None`` beyond :data:`MAX_SYMBOLIC_JOINTS` joints).
    mobility : ImmutableMatrix or None
        :math:`M_p^{-1} = J M^{-1} J^T` (``None`` when too large to keep).
    Mp : ImmutableMatrix or None
        :math:`M_p(q)`; ``None`` when the redundant-case expression exceeds
        :data:`MAX_SYMBOLIC_OPS` (the numbers are still computed).
    route : str
        Empty for the symbolic route; else why :math:`M` and :math:`M_p` are left to numbers
        (:mod:`armkit.analysis.cartesian.spatial`; then ``eom``, ``M``, ``Jinv``,
        ``numerator``, ``mobility`` and ``Mp`` are ``None``).
    decoupling : Decoupling or None
        The factored :math:`\det J = \det J_{11} \det J_{22}` of a spatial arm with a
        spherical wrist (numeric route).
    """

    robot: Robot
    eom: EquationsOfMotion | None
    task: Task
    p: IM
    J: IM
    M: IM | None
    detJ: sp.Expr
    Jinv: IM | None
    numerator: IM | None
    mobility: IM | None
    Mp: IM | None
    route: str = ""
    decoupling: Decoupling | None = None

    @property
    def numeric_route(self) -> bool:
        """Whether M and M_p are left to numbers (``route`` says why)."""
        return bool(self.route)

    @property
    def m(self) -> int:
        """Task dimension."""
        return self.J.rows

    @property
    def square(self) -> bool:
        """Whether the task dimension equals the number of joints."""
        return self.J.rows == self.J.cols

    @property
    def denominator(self) -> sp.Expr:
        """Return ``(det J)**2``, so that ``Mp = numerator / denominator`` (square case).

        In the redundant case ``det G / det M`` is not kept: meaningful for square J only.
        """
        return sp.factor(self.detJ ** 2)


def task_coordinates(robot: Robot, task: Task = "position") -> IM:
    r"""Return the task vector ``p(q)``: tip position (and last body angle for "pose").

    The angle of a planar chain is read off its angular Jacobian (constant rows):
    :math:`\\phi = \\sum_i J_{\\omega,i} q_i` up to a constant offset. A spatial orientation
    has no such coordinates: for a spatial "pose" task ``p`` is the tip position and the
    task Jacobian is the geometric one (linear, then angular velocity).
    """
    p = sp.Matrix(tip_position(robot))
    if task == "pose" and robot.planar:
        jw = sp.Matrix(robot.bodies[-1].angular_jacobian[2, :])
        p = p.col_join(sp.Matrix([[sum(jw[i] * robot.q[i] for i in range(robot.n))]]))
    return IM(p)


def cartesian_inertia(robot: Robot, task: Task = "position",
                      eom: EquationsOfMotion | None = None) -> CartesianInertia:
    r"""Derive :math:`M_p(q)` and its ingredients for ``robot`` at the tip.

    Parameters
    ----------
    robot : Robot
        Any robot of :mod:`armkit.model` with inertial data.
    task : {"position", "pose"}
        ``"position"``: tip position (2-D planar, 3-D spatial); ``"pose"``: planar
        position and orientation (3-D).
    eom : EquationsOfMotion, optional
        Reuse an already derived model.

    Raises
    ------
    ValueError
        When the task has more coordinates than the robot has joints (``M_p`` does not
        exist: :math:`J M^{-1} J^T` is singular everywhere).

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink
    >>> arm = planar_chain([PlanarLink("R", 1, 0, 1), PlanarLink("R", 1, 1, 2)])
    >>> ci = cartesian_inertia(arm)          # all mass at the tip: M_p = m I
    >>> ci.detJ
    sin(q2)
    >>> ci.Mp
    Matrix([
    [2, 0],
    [0, 2]])
    """
    J = sp.Matrix(task_jacobian(robot, task))
    m, n = J.shape
    if m > n:
        raise ValueError(f"the task has {m} coordinates but the robot only {n} joints: "
                         "J M^-1 J^T is singular everywhere, so M_p does not exist")
    p = task_coordinates(robot, task)
    route = numeric_route_reason(robot, J)
    if route:
        detJ, found = _decoupled_determinant(robot, task, m, n)
        return CartesianInertia(robot, None, task, p, IM(J), None, detJ, None, None, None,
                                None, route, found)
    eom = eom if eom is not None else derive_dynamics(robot)
    M = sp.Matrix(eom.M)
    parts = _square_case(J, M) if m == n else _redundant_case(J, M, n)
    return CartesianInertia(robot, eom, task, p, IM(J), IM(M), *parts)


def numeric_route_reason(robot: Robot, J: sp.MatrixBase) -> str:
    """Return why ``M_p`` of ``robot`` is left to numbers, empty when it is derived symbolically.

    Spatial arms beyond :data:`~armkit.symbolic.budgets.CARTESIAN_SYMBOLIC_INVERSION`.
    """
    if robot.planar:
        return ""
    ops = sum(sp.count_ops(e) for e in J)
    if robot.n <= 3 and CARTESIAN_SYMBOLIC_INVERSION.allows(ops):
        return ""
    return (f"a spatial arm with {robot.n} joints and a task Jacobian of {ops} operations "
            f"(symbolic inversion up to 3 joints and {CARTESIAN_SYMBOLIC_INVERSION.max_ops} "
            "operations): M(q*) + B_m and M_p(q*) = (J M^-1 J^T)^-1 in numbers, without "
            "deriving the symbolic M(q) or inverting it")


def _decoupled_determinant(robot: Robot, task: Task, m: int, n: int
                           ) -> tuple[sp.Expr, Decoupling | None]:
    """Return ``det J`` (or ``det(J J^T)``) from the wrist decoupling, NaN without one."""
    found = decoupling(robot)
    if found is None:
        return sp.nan, None
    if m == n == 6:
        return found.det_arm * found.det_wrist, found
    if m == 3 and found.tip_at_wrist:
        return found.det_arm**2, found
    return sp.nan, found


_Parts = tuple[sp.Expr, IM | None, IM | None, IM | None, IM | None]
"""``detJ, Jinv, numerator, mobility, Mp`` of :class:`CartesianInertia`."""


def _square_case(J: sp.Matrix, M: sp.Matrix) -> _Parts:
    r"""Return the parts of a square task: :math:`J^{-1}`, and :math:`M_p` by the adjugate.

    :math:`M_p = (\operatorname{adj} J)^T M \operatorname{adj} J / (\det J)^2`; the mobility
    :math:`J \operatorname{adj}(M) J^T / \det M` when :math:`M` and :math:`J` are small.
    """
    detJ = tidy(J.det(method="berkowitz"), CARTESIAN_TIDY)
    adj = J.adjugate(method="berkowitz").applyfunc(lambda e: tidy(e, CARTESIAN_TIDY))
    Jinv = IM(adj.applyfunc(lambda e: ratio(e, detJ)))
    numerator = tidy_matrix(adj.T * M * adj, CARTESIAN_TIDY)
    denominator = sp.factor(detJ ** 2)
    Mp = IM(numerator.applyfunc(lambda e: e / denominator))
    mobility = None
    if sum(sp.count_ops(e) for e in (*M, *J)) <= MAX_SYMBOLIC_OPS // 2:
        detM = tidy(M.det(method="berkowitz"), CARTESIAN_TIDY)
        G = tidy_matrix(J * M.adjugate(method="berkowitz") * J.T, CARTESIAN_TIDY)
        mobility = IM(G.applyfunc(lambda e: e / detM))
    return detJ, Jinv, numerator, mobility, Mp


def _redundant_case(J: sp.Matrix, M: sp.Matrix, n: int) -> _Parts:
    r"""Return the parts with :math:`M_p = \det M \operatorname{adj} G / \det G`.

    :math:`G = J \operatorname{adj}(M) J^T`; beyond :data:`MAX_SYMBOLIC_JOINTS` joints only
    :math:`\det(J J^T)` is kept, beyond :data:`MAX_SYMBOLIC_OPS` no symbolic :math:`M_p`.
    """
    detJ = tidy(sp.Matrix(J * J.T).det(method="berkowitz"), CARTESIAN_TIDY)
    if n > MAX_SYMBOLIC_JOINTS:   # adj(M) of a 4x4 or larger trigonometric matrix: too costly
        return detJ, None, None, None, None
    detM = tidy(M.det(method="berkowitz"), CARTESIAN_TIDY)
    G = tidy_matrix(J * M.adjugate(method="berkowitz") * J.T, CARTESIAN_TIDY)
    size = sum(sp.count_ops(e) for e in G)
    mobility = IM(G.applyfunc(lambda e: e / detM)) if size <= 4 * MAX_SYMBOLIC_OPS else None
    Mp = None
    if size <= MAX_SYMBOLIC_OPS:
        detG = tidy(sp.Matrix(G).det(method="berkowitz"), CARTESIAN_TIDY)
        adjG = tidy_matrix(sp.Matrix(G).adjugate(method="berkowitz"), CARTESIAN_TIDY)
        Mp = IM(adjG.applyfunc(lambda e: detM * e / detG))
    return detJ, None, G, mobility, Mp
