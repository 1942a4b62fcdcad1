r"""Cartesian inertia in numbers: at one configuration or batched over many.

The numeric route does not use the symbolic :math:`M_p`: it evaluates :math:`M(q)` and
:math:`J(q)`, forms the mobility :math:`\Lambda^{-1} = J M^{-1} J^T` with a linear solve
and inverts it only when :math:`J` has full rank (smallest singular value above
``tol`` times the largest). At a singular configuration :math:`M_p` is reported as not
existing, and the mobility (still well defined) gives the tip acceleration of a force.

Ellipses (Asada 1983; Yoshikawa 1985; Siciliano et al., Sec. 7.9):

* **inertia ellipse**: :math:`\{v : v^T M_p v = 1\}` (tip velocities of unit kinetic
  energy), semi-axes :math:`1/\sqrt{\lambda_i}` along the eigenvectors of :math:`M_p`;
* **force-acceleration ellipse**: :math:`\{M_p^{-1} F : \|F\| = 1\}`, semi-axes
  :math:`1/\lambda_i` along the same axes;
* **dynamic manipulability ellipse**: :math:`\{J M^{-1}\tau : \|\tau\| = 1\}` (at rest,
  no gravity), semi-axes the singular values of :math:`J M^{-1}`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.cartesian.inertia import CartesianInertia
from armkit.analysis.cartesian.spatial import inertia_at
from armkit.errors import MissingValueError, ModelError
from armkit.numeric.arrays import frozen
from armkit.numeric.evaluate import numeric_function
from armkit.numeric.recursive import RecursiveDynamics

RANK_TOL = 1e-9
"""Relative smallest singular value of J below which a configuration is singular."""
ISOTROPY_RTOL = 1e-6
"""Relative spread of the eigenvalues of M_p below which it is called isotropic."""
PARALLEL_TOL = 1e-9
"""Relative size of the acceleration component normal to F below which they are parallel."""


def clean(array: np.ndarray, rtol: float = 1e-14) -> np.ndarray:
    """Round-off residues (below ``rtol`` times the largest entry) set to zero."""
    array = np.array(array, dtype=float)
    scale = float(np.abs(array).max(initial=0.0))
    array[np.abs(array) <= rtol * scale] = 0.0
    return array


@dataclass(frozen=True)
class CartesianFunctions:
    """Compiled, batched ``M(q)``, ``J(q)`` and ``p(q)``: arrays with last axis ``n``."""

    M: Callable[[np.ndarray], np.ndarray]
    J: Callable[[np.ndarray], np.ndarray]
    p: Callable[[np.ndarray], np.ndarray]
    n: int
    m: int

    @staticmethod
    def compile(ci: CartesianInertia, params: Mapping[sp.Symbol, float] | None = None
                ) -> "CartesianFunctions":
        """Compile the functions of ``ci`` with the robot's (or the given) parameters.

        Raises
        ------
        SpecError
            When a parameter has no numeric value.
        """
        q = ci.robot.q
        params = dict(ci.robot.params if params is None else params)
        if ci.M is None:  # the numeric route: M(q) summed in numbers, configuration by one
            robot = ci.robot if dict(ci.robot.params) == params else replace(
                ci.robot, params=MappingProxyType(params))
            missing = _unvalued(robot)
            if missing:
                raise MissingValueError(f"M(q) needs numeric values for {', '.join(missing)} "
                                        "(give them in [params])")
            M = _numeric_inertia(robot)
        else:
            M = numeric_function(ci.M, [q], params=params, what="M(q)")
        J = numeric_function(ci.J, [q], params=params, what="J(q)")
        p = numeric_function(ci.p, [q], params=params, what="p(q)")
        return CartesianFunctions(M, J, lambda x: p(x)[..., 0], ci.robot.n, ci.m)


def _numeric_inertia(robot) -> Callable[[np.ndarray], np.ndarray]:
    """``M(q)`` in numbers, batched: by the recursive route for a numeric chain.

    A robot with a chain description (DH or URDF) and numeric parameters takes
    :class:`armkit.numeric.recursive.RecursiveDynamics` (the links, in full double
    precision, over the whole batch at once), plus the drive's reflected inertia
    :math:`B_m`; any other robot the sum over its bodies at each configuration
    (:func:`armkit.analysis.cartesian.spatial.inertia_at`).
    """
    try:  # NumPy's routine: the analyses evaluate a few configurations, and the
        # compiled kernels would cost their first compile (seconds) for them
        links = RecursiveDynamics.of(robot, backend="numpy")
    except ModelError:
        return _pointwise(lambda x: inertia_at(robot, x), robot.n)
    rotors = (numeric_function(robot.drive.reflected_inertia, [robot.q],
                               params=dict(robot.params), what="B_m")
              if robot.drive is not None else None)

    def M(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        value = links.M(x)
        if rotors is not None:
            value = value + rotors(x)
        return 0.5 * (value + np.swapaxes(value, -1, -2))
    return M


def _pointwise(function: Callable[[np.ndarray], np.ndarray], n: int
               ) -> Callable[[np.ndarray], np.ndarray]:
    """Batch a function of one configuration (shape (n,)) over leading axes."""
    def batched(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        flat = x.reshape(-1, n)
        out = np.stack([function(row) for row in flat])
        return out.reshape(x.shape[:-1] + out.shape[1:])
    return batched


def _unvalued(robot) -> list[str]:
    """Names of the parameters of the bodies (and drives) left without a value."""
    found = set(robot.parameters) - set(robot.params)
    return sorted(s.name for s in found)


@dataclass(frozen=True)
class CartesianInertiaValue:
    """The numbers at one configuration.

    Attributes
    ----------
    q : ndarray, shape (n,)
    M : ndarray, shape (n, n)
    J : ndarray, shape (m, n)
    detJ : float
        ``det J`` (square) or ``det(J J^T)`` (redundant).
    mobility : ndarray, shape (m, m)
        ``J M^-1 J^T`` (exists everywhere).
    singular : bool
        ``J`` loses rank here.
    singular_values : ndarray, shape (m,)
        Of ``J``, descending.
    Mp : ndarray, shape (m, m) or None
        ``None`` at a singular configuration.
    Jinv : ndarray or None
        ``J^-1`` (square and nonsingular only).
    """

    q: np.ndarray
    M: np.ndarray
    J: np.ndarray
    detJ: float
    mobility: np.ndarray
    singular: bool
    singular_values: np.ndarray
    Mp: np.ndarray | None
    Jinv: np.ndarray | None


def mobility_matrix(M: np.ndarray, J: np.ndarray) -> np.ndarray:
    """``J M^-1 J^T`` (batched over leading axes), symmetrized."""
    X = np.linalg.solve(M, np.swapaxes(J, -1, -2))
    G = J @ X
    return 0.5 * (G + np.swapaxes(G, -1, -2))


def evaluate(functions: CartesianFunctions, q: Sequence[float] | np.ndarray, *,
             tol: float = RANK_TOL) -> CartesianInertiaValue:
    """Evaluate at one configuration ``q``, shape (n,) (a singular one gives ``Mp = None``)."""
    x = np.asarray(q, dtype=float)
    M = functions.M(x)
    J = functions.J(x)
    G = clean(mobility_matrix(M, J))
    sv = np.linalg.svd(J, compute_uv=False)
    singular = bool(sv[-1] <= tol * max(sv[0], 1.0)) if sv.size else True
    square = J.shape[0] == J.shape[1]
    detJ = float(np.linalg.det(J)) if square else float(np.linalg.det(J @ J.T))
    Mp = Jinv = None
    if not singular:
        Mp = np.linalg.inv(G)
        Mp = clean(0.5 * (Mp + Mp.T))
        if square:
            Jinv = np.linalg.inv(J)
    return CartesianInertiaValue(frozen(x), frozen(M), frozen(J), detJ, frozen(G),
                                 singular, frozen(sv),
                                 None if Mp is None else frozen(Mp),
                                 None if Jinv is None else frozen(Jinv))


@dataclass(frozen=True)
class InertiaEllipse:
    """Principal axes of the Cartesian inertia at one configuration.

    Attributes
    ----------
    eigenvalues : ndarray, shape (m,)
        Of ``M_p``, ascending [kg] (``inf`` along a singular direction).
    axes : ndarray, shape (m, m)
        Unit eigenvectors (columns), shared by ``M_p`` and the mobility.
    velocity_semi_axes : ndarray, shape (m,)
        ``1/sqrt(eigenvalue)``: the ellipse ``v^T M_p v = 1`` (tip velocities of unit
        kinetic energy times two).
    acceleration_semi_axes : ndarray, shape (m,)
        ``1/eigenvalue``: tip acceleration per unit force [m/s^2 per N].
    isotropy_index : float
        Smallest over largest eigenvalue of ``M_p`` (1 when isotropic, 0 when singular).
    """

    eigenvalues: np.ndarray
    axes: np.ndarray
    velocity_semi_axes: np.ndarray
    acceleration_semi_axes: np.ndarray
    isotropy_index: float

    @property
    def isotropic(self) -> bool:
        """Whether ``M_p`` is a multiple of the identity (within :data:`ISOTROPY_RTOL`)."""
        return bool(1.0 - self.isotropy_index <= ISOTROPY_RTOL)


def inertia_ellipse(mobility: np.ndarray) -> InertiaEllipse:
    """Principal axes from the mobility ``J M^-1 J^T`` (works at singular points too).

    Examples
    --------
    >>> e = inertia_ellipse(np.diag([2.0, 0.5]))
    >>> e.eigenvalues.tolist(), e.acceleration_semi_axes.tolist()
    ([0.5, 2.0], [2.0, 0.5])
    """
    mu, vectors = np.linalg.eigh(np.asarray(mobility, dtype=float))
    order = np.argsort(mu)[::-1]  # largest mobility = smallest inertia first
    mu, vectors = mu[order], vectors[:, order]
    scale = max(float(np.abs(mu).max(initial=0.0)), 1e-300)
    mu = np.where(mu <= RANK_TOL * scale, 0.0, mu)
    with np.errstate(divide="ignore"):
        eig = np.where(mu > 0, 1.0 / np.where(mu > 0, mu, 1.0), np.inf)
    index = float(mu.min() / mu.max()) if mu.max() > 0 else 0.0
    return InertiaEllipse(frozen(eig), frozen(vectors), frozen(np.sqrt(mu)),
                          frozen(mu), index)


def dynamic_manipulability(M: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Semi-axes (descending) and axes (columns) of ``{J M^-1 tau : |tau| = 1}``."""
    JMinv = np.linalg.solve(np.asarray(M, float).T, np.asarray(J, float).T).T
    U, s, _ = np.linalg.svd(JMinv)
    return frozen(s), frozen(U[:, : s.size])


@dataclass(frozen=True)
class ForceResponse:
    """Tip acceleration at rest (no gravity, no velocity terms) under a tip force.

    Attributes
    ----------
    force : ndarray, shape (m,)
        [N]
    acceleration : ndarray, shape (m,)
        ``M_p^-1 F = J M^-1 J^T F`` [m/s^2].
    parallel : bool
        Same direction as the force (normal component below :data:`PARALLEL_TOL`).
    angle_deg : float
        Angle between force and acceleration [deg].
    gain : float
        ``|acceleration| / |force|`` [m/s^2 per N].
    """

    force: np.ndarray
    acceleration: np.ndarray
    parallel: bool
    angle_deg: float
    gain: float


def force_response(mobility: np.ndarray, force: Sequence[float], *, tol: float = PARALLEL_TOL
                   ) -> ForceResponse:
    """Acceleration of the tip under ``force`` and whether it is parallel to it.

    Examples
    --------
    >>> r = force_response(np.diag([2.0, 2.0]), [1.0, 1.0])
    >>> r.acceleration.tolist(), r.parallel
    ([2.0, 2.0], True)
    """
    F = np.asarray(force, dtype=float)
    a = np.asarray(mobility, dtype=float) @ F
    nf, na = float(np.linalg.norm(F)), float(np.linalg.norm(a))
    if nf == 0.0 or na == 0.0:
        return ForceResponse(frozen(F), frozen(a), False, float("nan"),
                             na / nf if nf else float("nan"))
    cos = float(np.clip(a @ F / (na * nf), -1.0, 1.0))
    normal = a - (a @ F) / (nf * nf) * F
    parallel = bool(np.linalg.norm(normal) <= tol * na and cos > 0)
    return ForceResponse(frozen(F), frozen(a), parallel, float(np.degrees(np.arccos(cos))),
                         na / nf)


def evaluate_grid(functions: CartesianFunctions, qs: np.ndarray) -> dict[str, np.ndarray]:
    """Batched tip positions, mobility matrices and isotropy indices over ``qs`` (k, n)."""
    qs = np.asarray(qs, dtype=float)
    M, J, p = functions.M(qs), functions.J(qs), functions.p(qs)
    G = mobility_matrix(M, J)
    mu = np.linalg.eigvalsh(G)
    top, bottom = np.clip(mu[..., 0], 0, None), np.asarray(mu[..., -1], dtype=float)
    index = np.divide(top, bottom, out=np.zeros(np.shape(bottom)), where=bottom > 0)
    return {"p": p, "mobility": G, "isotropy_index": index}
