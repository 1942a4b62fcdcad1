r"""Ellipse features: the image of a circle or a sphere and its five normalized moments.

A circle (centre :math:`P_0`, unit normal :math:`n`, radius :math:`R`, camera frame) and a
sphere (centre :math:`P_0`, radius :math:`R`) are seen as an ellipse. With the ray
:math:`m = (x, y, 1)` (normalized coordinates ``x = u/λ``) the image is the conic
:math:`m^T Q m = 0`:

.. math::

    Q_\text{circle} = d^2 I - d\,(n P_0^T + P_0 n^T) + (|P_0|^2 - R^2)\, n n^T,
    \quad d = n\cdot P_0, \qquad
    Q_\text{sphere} = P_0 P_0^T - (|P_0|^2 - R^2)\, I .

The ellipse :math:`(p - c)^T W (p - c) \le 1` has the area :math:`\pi/\sqrt{\det W}` and the
centred second moments :math:`\mu = \tfrac{a}{4} W^{-1}`; its odd centred moments vanish.
The features are the centroid and the normalized moments
:math:`s = (x_g, y_g, n_{20}, n_{11}, n_{02})`, :math:`n_{ij} = \mu_{ij}/a` (Chaumette 2004),
in image-plane coordinates. Their interaction matrix is that of the moments
(:mod:`armkit.vision.moments`) with the plane :math:`1/Z = A x + B y + C` of the circle, or,
for the sphere, of its limb circle: :math:`(A, B, C) = P_0 / (|P_0|^2 - R^2)`.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
from numpy.typing import ArrayLike

from armkit.errors import ModelError

ELLIPSE_FEATURE_NAMES = ("xg", "yg", "n20", "n11", "n02")
"""The five normalized moments of an ellipse, the rows of its interaction matrix."""


@dataclass(frozen=True)
class ImageEllipse:
    """An image ellipse and the plane its interaction matrix uses.

    Attributes
    ----------
    centre : ndarray, shape (2,)
        ``(u_g, v_g)`` [image-plane unit].
    second : ndarray, shape (2, 2)
        Centred second moments over the area, ``[[n20, n11], [n11, n02]]``.
    area : float
    plane : tuple of float
        ``(A, B, C)`` [1/m].
    """

    centre: np.ndarray
    second: np.ndarray
    area: float
    plane: tuple[float, float, float]

    @property
    def value(self) -> np.ndarray:
        """``(xg, yg, n20, n11, n02)``, shape (5,)."""
        n = self.second
        return np.array([self.centre[0], self.centre[1], n[0, 0], n[0, 1], n[1, 1]])

    def moments(self, order: int = 3) -> dict[tuple[int, int], float]:
        """Return the raw moments ``m_ij`` (``i + j <= order``) of the elliptic region."""
        a = self.area
        mu = {(0, 0): a, (2, 0): a * self.second[0, 0], (1, 1): a * self.second[0, 1],
              (0, 2): a * self.second[1, 1]}
        # a uniform ellipse: fourth moments are 2/3 of the Gaussian ones with the same mu_2
        mu.update({(4, 0): 2 * mu[2, 0]**2 / a, (0, 4): 2 * mu[0, 2]**2 / a,
                   (3, 1): 2 * mu[2, 0] * mu[1, 1] / a, (1, 3): 2 * mu[0, 2] * mu[1, 1] / a,
                   (2, 2): 2 * (mu[2, 0] * mu[0, 2] + 2 * mu[1, 1]**2) / (3 * a)})
        xg, yg = self.centre
        out = {}
        for p in range(order + 1):
            for q in range(order + 1 - p):
                out[p, q] = sum(comb(p, k) * comb(q, m) * xg**(p - k) * yg**(q - m)
                                * mu.get((k, m), 0.0)
                                for k in range(p + 1) for m in range(q + 1))
        return out


def _ellipse_from_conic(Q: np.ndarray, focal: float, plane: np.ndarray) -> ImageEllipse:
    Q = np.asarray(Q, dtype=float)
    Q0, b, c = Q[:2, :2], Q[:2, 2], Q[2, 2]
    if np.linalg.det(Q0) <= 0:
        raise ModelError("the image of the object is not an ellipse (it is not entirely in "
                         "front of the camera)")
    centre = -np.linalg.solve(Q0, b)
    k = c - b @ np.linalg.solve(Q0, b)
    W = Q0 / -k
    if np.any(np.linalg.eigvalsh(W) <= 0):
        Q0, k, W = -Q0, -k, -W
        if np.any(np.linalg.eigvalsh(W) <= 0):
            raise ModelError("the image conic is not a real ellipse")
    area = float(np.pi / np.sqrt(np.linalg.det(W)))
    second = np.linalg.inv(W) / 4.0
    return ImageEllipse(focal * centre, focal**2 * second, focal**2 * area,
                        (float(plane[0]), float(plane[1]), float(plane[2])))


def circle_ellipse(centre: ArrayLike, normal: ArrayLike, radius: float, focal: float
                   ) -> ImageEllipse:
    """Return the image ellipse of a circle (camera frame, module docstring).

    Raises
    ------
    armkit.errors.ModelError
        If the normal is zero, the circle's plane passes through the camera centre, or the
        circle is not in front of the camera.
    """
    P0, n = np.asarray(centre, dtype=float), np.asarray(normal, dtype=float)
    if not np.linalg.norm(n) > 0:
        raise ModelError("the circle's normal must be a nonzero vector")
    n = n / np.linalg.norm(n)
    d = float(n @ P0)
    if abs(d) <= 1e-12 * np.linalg.norm(P0):
        raise ModelError("the circle's plane passes through the camera centre (edge-on)")
    Q = (d**2 * np.eye(3) - d * (np.outer(n, P0) + np.outer(P0, n))
         + (P0 @ P0 - radius**2) * np.outer(n, n))
    return _ellipse_from_conic(Q, focal, n / d)


def sphere_ellipse(centre: ArrayLike, radius: float, focal: float) -> ImageEllipse:
    """Return the image ellipse of a sphere (camera frame, module docstring).

    Raises
    ------
    armkit.errors.ModelError
        If the camera centre is inside the sphere.
    """
    P0 = np.asarray(centre, dtype=float)
    k = float(P0 @ P0 - radius**2)
    if k <= 0:
        raise ModelError("the camera centre is inside the sphere")
    return _ellipse_from_conic(np.outer(P0, P0) - k * np.eye(3), focal, P0 / k)


__all__ = ["ELLIPSE_FEATURE_NAMES", "ImageEllipse", "circle_ellipse", "sphere_ellipse"]
