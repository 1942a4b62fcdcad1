r"""Line features: the image of a 3-D line and the interaction matrix of :math:`(\rho, \theta)`.

A 3-D line (camera frame) through the points :math:`P_1, P_2` is seen as the image line

.. math::

    u \cos\theta + v \sin\theta = \rho

in the image-plane coordinates of the point features (``u = λ X / Z``). The interpretation
plane through the camera centre and the line has the normal :math:`n = P_1 \times P_2`;
its trace in the image is :math:`n_x u + n_y v + \lambda n_z = 0`, so
:math:`(\cos\theta, \sin\theta) = (n_x, n_y) / |n_{xy}|` and
:math:`\rho = -\lambda n_z / |n_{xy}|` (the order of the two points fixes the orientation
of the normal, hence which of :math:`(\rho, \theta)` and :math:`(-\rho, \theta + \pi)` is
used; it never jumps along a motion).

The interaction matrix (Espiau, Chaumette & Rives 1992; Chaumette & Hutchinson 2007) needs
a second plane through the line, not through the camera centre, written as
:math:`1/Z = A x + B y + C` for the points of the line (``x = u/λ, y = v/λ``); any such plane
gives the same matrix. With :math:`\rho_n = \rho/\lambda`,

.. math::

    \lambda_\theta = B\cos\theta - A\sin\theta,\qquad
    \lambda_\rho = -(A \rho_n\cos\theta + B\rho_n\sin\theta + C),

    L_\rho = \lambda\,(\lambda_\rho c_\theta,\ \lambda_\rho s_\theta,\ -\lambda_\rho\rho_n,\
              (1+\rho_n^2) s_\theta,\ -(1+\rho_n^2) c_\theta,\ 0),

    L_\theta = (\lambda_\theta c_\theta,\ \lambda_\theta s_\theta,\ -\lambda_\theta\rho_n,\
              -\rho_n c_\theta,\ -\rho_n s_\theta,\ -1).

Examples
--------
>>> import numpy as np
>>> line = line_from_points([[-1.0, 0.5, 2.0], [1.0, 0.5, 2.0]], focal=1.0)
>>> round(line.rho, 6), round(line.theta, 6)
(0.25, 1.570796)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike

from armkit.errors import ModelError

LINE_FEATURE_NAMES = ("rho", "theta")
"""The rows of the line's interaction matrix, in order."""


@dataclass(frozen=True)
class ImageLine:
    """The image of a 3-D line and a plane through it (made by :func:`line_from_points`).

    Attributes
    ----------
    rho : float
        Distance parameter [image-plane unit].
    theta : float
        Angle of the line's normal from the u axis [rad], in (-pi, pi].
    plane : tuple of float
        ``(A, B, C)`` with ``1/Z = A x + B y + C`` on the line (normalized ``x, y``) [1/m].
    focal : float
    """

    rho: float
    theta: float
    plane: tuple[float, float, float]
    focal: float

    @property
    def value(self) -> np.ndarray:
        """``(rho, theta)``, shape (2,)."""
        return np.array([self.rho, self.theta])


def _normal_and_plane(P1: np.ndarray, P2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the interpretation-plane normal and ``(A, B, C)`` of a second plane."""
    n = np.cross(P1, P2)
    d = P2 - P1
    scale = float(np.linalg.norm(P1) * np.linalg.norm(P2))
    if np.linalg.norm(d) == 0.0 or np.linalg.norm(n) <= 1e-12 * scale:
        raise ModelError("the line passes through the camera centre (or its two points "
                         "coincide): its image is a point, not a line")
    if np.hypot(n[0], n[1]) <= 1e-12 * np.linalg.norm(n):
        raise ModelError("the line's interpretation plane is the image plane's parallel "
                         "through the centre: the line is at infinity in the image")
    m = np.cross(n, d)                         # the plane containing the line, normal to n
    h = float(m @ P1)
    return n, m / h


def line_from_points(points: ArrayLike, focal: float) -> ImageLine:
    """Return the image line of the 3-D line through two camera-frame points.

    Parameters
    ----------
    points : array-like, shape (2, 3)
        Two distinct points of the line [m], camera frame.
    focal : float
        Focal length λ.

    Raises
    ------
    armkit.errors.ModelError
        If the points coincide or the line passes through the camera centre.
    """
    P = np.asarray(points, dtype=float)
    if P.shape != (2, 3):
        raise ModelError(f"a line is given by two 3-D points, shape (2, 3), got {P.shape}")
    n, plane = _normal_and_plane(P[0], P[1])
    norm = float(np.hypot(n[0], n[1]))
    theta = float(np.arctan2(n[1], n[0]))
    rho = float(-focal * n[2] / norm)
    return ImageLine(rho, theta, (float(plane[0]), float(plane[1]), float(plane[2])),
                     float(focal))


def line_from_planes(planes: ArrayLike) -> np.ndarray:
    """Return two points of the line where the planes ``a X + b Y + c Z + d = 0`` meet.

    Parameters
    ----------
    planes : array-like, shape (2, 4)
        ``[[a1, b1, c1, d1], [a2, b2, c2, d2]]`` in the camera frame.

    Returns
    -------
    ndarray, shape (2, 3)
        The point of the line nearest the camera centre and that point plus the direction.

    Raises
    ------
    armkit.errors.ModelError
        If the planes are parallel.
    """
    planes = np.asarray(planes, dtype=float)
    if planes.shape != (2, 4):
        raise ModelError(f"a line is given by two planes, shape (2, 4), got {planes.shape}")
    N, d = planes[:, :3], planes[:, 3]
    direction = np.cross(N[0], N[1])
    if np.linalg.norm(direction) <= 1e-12 * np.linalg.norm(N[0]) * np.linalg.norm(N[1]):
        raise ModelError("the two planes are parallel: they do not define a line")
    A = np.vstack([N, direction])
    point = np.linalg.solve(A, np.array([-d[0], -d[1], 0.0]))
    return np.vstack([point, point + direction / np.linalg.norm(direction)])


def line_interaction_matrix(line: ImageLine) -> np.ndarray:
    """Return the numeric 2x6 interaction matrix of ``(rho, theta)`` (module docstring)."""
    A, B, C = line.plane
    lam = line.focal
    rn, c, s = line.rho / lam, np.cos(line.theta), np.sin(line.theta)
    l_theta = B * c - A * s
    l_rho = -(A * rn * c + B * rn * s + C)
    return np.array([
        [lam * l_rho * c, lam * l_rho * s, -lam * l_rho * rn, lam * (1 + rn**2) * s,
         -lam * (1 + rn**2) * c, 0.0],
        [l_theta * c, l_theta * s, -l_theta * rn, -rn * c, -rn * s, -1.0],
    ])


@dataclass(frozen=True)
class LineSymbols:
    """Symbols of the line feature: ``rho, theta`` (real), the plane ``A, B, C``, the focal."""

    rho: sp.Symbol
    theta: sp.Symbol
    A: sp.Symbol
    B: sp.Symbol
    C: sp.Symbol
    focal: sp.Expr

    def values(self, line: ImageLine) -> dict[sp.Symbol, float]:
        """Return the substitution of a numeric image line."""
        A, B, C = line.plane
        return {self.rho: line.rho, self.theta: line.theta, self.A: A, self.B: B, self.C: C}


def line_symbols(focal: sp.Expr) -> LineSymbols:
    """Return the symbols of the line feature for the focal length ``focal``."""
    rho, theta, A, B, C = sp.symbols("rho theta A B C", real=True)
    return LineSymbols(rho, theta, A, B, C, focal)


def line_interaction_matrix_symbolic(symbols: LineSymbols) -> sp.Matrix:
    """Return the symbolic 2x6 interaction matrix of ``(rho, theta)`` (module docstring)."""
    lam = symbols.focal
    rn = symbols.rho / lam
    c, s = sp.cos(symbols.theta), sp.sin(symbols.theta)
    A, B, C = symbols.A, symbols.B, symbols.C
    l_theta = B * c - A * s
    l_rho = -(A * rn * c + B * rn * s + C)
    return sp.Matrix([
        [lam * l_rho * c, lam * l_rho * s, -lam * l_rho * rn, lam * (1 + rn**2) * s,
         -lam * (1 + rn**2) * c, 0],
        [l_theta * c, l_theta * s, -l_theta * rn, -rn * c, -rn * s, -1],
    ]).applyfunc(sp.expand)


__all__ = ["LINE_FEATURE_NAMES", "ImageLine", "LineSymbols", "line_from_planes",
           "line_from_points", "line_interaction_matrix", "line_interaction_matrix_symbolic",
           "line_symbols"]
