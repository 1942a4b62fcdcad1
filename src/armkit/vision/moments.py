r"""Image moments of a planar object and their interaction matrices, derived symbolically.

The moments of the image region :math:`\mathcal R` are
:math:`m_{ij} = \iint_{\mathcal R} u^i v^j \,du\,dv` in the image-plane coordinates of the
point features (``u = λ X/Z``). For a polygon they are exact by Green's theorem
(:func:`polygon_moments`).

**Interaction matrix of** :math:`m_{ij}` (Chaumette 2004). The object lies in the plane
:math:`A X + B Y + C Z = 1`, so every point of it has :math:`1/Z = A x + B y + C` with
:math:`x = u/\lambda, y = v/\lambda`. A region moving with the image velocity field
:math:`(\dot u, \dot v)` of the points (the point interaction matrix) has

.. math::

    \dot m_{ij} = \iint_{\mathcal R} \Big( \frac{\partial f}{\partial u}\dot u
        + \frac{\partial f}{\partial v}\dot v
        + f \big(\frac{\partial \dot u}{\partial u} + \frac{\partial \dot v}{\partial v}\big)
        \Big) du\,dv, \qquad f = u^i v^j .

The integrand is a polynomial in ``u, v`` for each velocity component; every monomial
:math:`u^a v^b` integrates to :math:`m_{ab}`, so each row of the interaction matrix is a
linear combination of moments with coefficients in ``A, B, C, λ``
(:func:`moment_interaction_row`; it reproduces Chaumette's closed form, see the tests).

**Features** (:func:`moment_feature`) are functions of the moments; their matrices follow by
the chain rule. Names: ``area`` (:math:`a = m_{00}`), ``xg``, ``yg`` (centroid),
``mIJ``, ``muIJ`` (centred), ``nIJ`` (:math:`\mu_{ij}/a`), ``alpha``
(:math:`\tfrac12\operatorname{atan2}(2\mu_{11}, \mu_{20}-\mu_{02})`), and the decoupled set of
Tahri & Chaumette (2005): ``an`` (:math:`a_n = Z^* \sqrt{a^*/a}`), ``xn``
(:math:`a_n x_g/\lambda`), ``yn``, and the invariants to image translation, rotation and
scale ``px`` (:math:`I_1/I_3^2`) and ``py`` (:math:`a I_2 / I_3^3`) with
:math:`I_1 = (\mu_{20}-\mu_{02})^2 + 4\mu_{11}^2`,
:math:`I_2 = (\mu_{03}-3\mu_{21})^2 + (\mu_{30}-3\mu_{12})^2`,
:math:`I_3 = \mu_{20}+\mu_{02}`. ``Z_d`` and ``a_d`` (:math:`Z^*, a^*`) are the desired
depth and area.

Examples
--------
>>> m = polygon_moments([[0, 0], [2, 0], [2, 1], [0, 1]], order=1)
>>> m[0, 0], m[1, 0], m[0, 1]
(2.0, 2.0, 1.0)
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from math import comb
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp
from numpy.typing import ArrayLike

from armkit.errors import ModelError

MOMENT_FEATURES = ("area", "xg", "yg", "alpha", "an", "xn", "yn", "px", "py")
"""Named moment features (besides ``mIJ``, ``muIJ`` and ``nIJ``)."""
_INDEXED = re.compile(r"^(m|mu|n)(\d)(\d)$")
_FACTOR_OPS = 40
_CANCEL_OPS = 160   # cancel costs ~0.3 s per entry of this size; larger ones stay as given
MAX_ORDER = 5
"""Highest order of a moment feature (``mIJ``/``muIJ``/``nIJ`` with I + J <= 5)."""


# -------------------------------------------------------------------------------------------
# exact moments of a polygon (Green's theorem)
# -------------------------------------------------------------------------------------------
def polygon_moments(vertices: ArrayLike, order: int) -> dict[tuple[int, int], float]:
    r"""Return the moments :math:`m_{ij}`, ``i + j <= order``, of a simple polygon.

    Green's theorem turns each moment into a sum over the edges (Steger 1996):

    .. math::

        m_{pq} = \frac{1}{(p+q+2)(p+q+1)\binom{p+q}{p}} \sum_k (x_k y_{k+1} - x_{k+1} y_k)
                 \sum_{i=0}^{p}\sum_{j=0}^{q} \binom{i+j}{i}\binom{p+q-i-j}{p-i}
                 x_k^{i} x_{k+1}^{p-i} y_k^{j} y_{k+1}^{q-j}.

    The vertices may go either way round: the result is for the region's positive area.

    Parameters
    ----------
    vertices : array-like, shape (N, 2)
        The polygon's corners ``(u, v)`` in order, N >= 3.
    order : int
    """
    P = np.asarray(vertices, dtype=float)
    if P.ndim != 2 or P.shape[1] != 2 or len(P) < 3:
        raise ModelError(f"a polygon needs at least 3 vertices (N, 2), got shape {P.shape}")
    x0, y0 = P[:, 0], P[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    cross = x0 * y1 - x1 * y0
    if cross.sum() < 0:
        return polygon_moments(P[::-1], order)
    if cross.sum() == 0:
        raise ModelError("the polygon has zero area in the image")
    moments = {}
    for p in range(order + 1):
        for q in range(order + 1 - p):
            total = np.zeros_like(cross)
            for i in range(p + 1):
                for j in range(q + 1):
                    total += (comb(i + j, i) * comb(p + q - i - j, p - i)
                              * x0**i * x1**(p - i) * y0**j * y1**(q - j))
            moments[p, q] = float((cross * total).sum()
                                  / ((p + q + 2) * (p + q + 1) * comb(p + q, p)))
    return moments


def plane_of_points(points: ArrayLike, tol: float = 1e-9) -> np.ndarray:
    """Return ``(A, B, C)`` of the plane ``A X + B Y + C Z = 1`` through camera-frame points.

    Raises
    ------
    armkit.errors.ModelError
        If the points are not coplanar, or their plane passes through the camera centre.
    """
    P = np.asarray(points, dtype=float)
    centred = P - P.mean(axis=0)
    _, s, Vt = np.linalg.svd(centred)
    scale = max(float(s[0]), 1e-300)
    if len(P) < 3 or s[1] <= tol * scale:
        raise ModelError("the polygon's vertices are collinear: they span no plane")
    if s[2] > 1e-4 * scale:
        raise ModelError(f"the polygon's vertices are not coplanar (out-of-plane spread "
                         f"{s[2] / scale:.3g} of the size)")
    normal = Vt[2]
    offset = float(normal @ P.mean(axis=0))
    if abs(offset) <= tol * float(np.linalg.norm(P, axis=1).max()):
        raise ModelError("the object's plane passes through the camera centre: it is seen "
                         "edge-on")
    return normal / offset


# -------------------------------------------------------------------------------------------
# symbolic interaction matrix of m_ij
# -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MomentSymbols:
    """Symbols: the plane ``A, B, C``, the focal length, ``Z_d``, ``a_d`` and ``m_ij``."""

    A: sp.Symbol
    B: sp.Symbol
    C: sp.Symbol
    focal: sp.Expr
    Z_d: sp.Symbol
    a_d: sp.Symbol

    def m(self, i: int, j: int) -> sp.Symbol:
        """Return the symbol ``m_ij`` (real)."""
        return sp.Symbol(f"m{i}{j}", real=True)

    def moment_values(self, moments: Mapping[tuple[int, int], float]) -> dict[sp.Symbol, float]:
        """Return the substitution of numeric moments."""
        return {self.m(i, j): float(value) for (i, j), value in moments.items()}


def moment_symbols(focal: sp.Expr) -> MomentSymbols:
    """Return the moment symbols for the focal length ``focal``."""
    A, B, C = sp.symbols("A B C", real=True)
    return MomentSymbols(A, B, C, focal, sp.Symbol("Z_d", positive=True),
                         sp.Symbol("a_d", positive=True))


@lru_cache(maxsize=64)
def _interaction_row(i: int, j: int, focal: sp.Expr) -> tuple[tuple[tuple[int, int, sp.Expr],
                                                                    ...], ...]:
    """Return, per velocity component, ``(a, b, coefficient)`` of ``m_ab`` in ``dm_ij``."""
    u, v = sp.symbols("u v", real=True)
    A, B, C = sp.symbols("A B C", real=True)
    lam = focal
    inv_z = A * u / lam + B * v / lam + C
    # image velocity of the point (u, v) for each camera velocity component (point matrix)
    du = [-lam * inv_z, 0, u * inv_z, u * v / lam, -(lam + u**2 / lam), v]
    dv = [0, -lam * inv_z, v * inv_z, lam + v**2 / lam, -u * v / lam, -u]
    f = u**i * v**j
    rows = []
    for k in range(6):
        integrand = sp.expand(sp.diff(f, u) * du[k] + sp.diff(f, v) * dv[k]
                              + f * (sp.diff(du[k], u) + sp.diff(dv[k], v)))
        poly = sp.Poly(integrand, u, v) if integrand != 0 else None
        terms = () if poly is None else tuple(
            (a, b, sp.factor(c)) for (a, b), c in poly.terms())
        rows.append(terms)
    return tuple(rows)


def moment_interaction_row(i: int, j: int, symbols: MomentSymbols) -> sp.Matrix:
    """Return the symbolic 1x6 interaction matrix of ``m_ij`` (module docstring)."""
    rows = _interaction_row(i, j, symbols.focal)
    base = sp.symbols("A B C", real=True)
    swap = dict(zip(base, (symbols.A, symbols.B, symbols.C), strict=True))
    entries = [sp.Add(*(c.subs(swap) * symbols.m(a, b) for a, b, c in terms))
               for terms in rows]
    return sp.Matrix([entries])


# -------------------------------------------------------------------------------------------
# features
# -------------------------------------------------------------------------------------------
def _centred(i: int, j: int, s: MomentSymbols) -> sp.Expr:
    xg, yg = s.m(1, 0) / s.m(0, 0), s.m(0, 1) / s.m(0, 0)
    return sp.Add(*(comb(i, k) * comb(j, m) * (-xg)**(i - k) * (-yg)**(j - m) * s.m(k, m)
                    for k in range(i + 1) for m in range(j + 1)))


def moment_feature(name: str, s: MomentSymbols) -> sp.Expr:
    """Return the expression of a named moment feature in the symbols ``m_ij``.

    Raises
    ------
    armkit.errors.ModelError
        For an unknown name (the message lists the known ones).
    """
    a = s.m(0, 0)
    mu = lambda i, j: _centred(i, j, s)  # noqa: E731
    match = _INDEXED.match(name)
    if match:
        kind, i, j = match.group(1), int(match.group(2)), int(match.group(3))
        if i + j > MAX_ORDER:
            raise ModelError(f"moment {name!r}: order at most {MAX_ORDER}")
        if kind == "m":
            return s.m(i, j)
        return mu(i, j) if kind == "mu" else mu(i, j) / a
    I1 = (mu(2, 0) - mu(0, 2))**2 + 4 * mu(1, 1)**2
    I2 = (mu(0, 3) - 3 * mu(2, 1))**2 + (mu(3, 0) - 3 * mu(1, 2))**2
    I3 = mu(2, 0) + mu(0, 2)
    an = s.Z_d * sp.sqrt(s.a_d / a)
    table: dict[str, sp.Expr] = {
        "area": a, "xg": s.m(1, 0) / a, "yg": s.m(0, 1) / a,
        "alpha": sp.atan2(2 * mu(1, 1), mu(2, 0) - mu(0, 2)) / 2,
        "an": an, "xn": an * s.m(1, 0) / a / s.focal, "yn": an * s.m(0, 1) / a / s.focal,
        "px": I1 / I3**2, "py": a * I2 / I3**3,
    }
    if name not in table:
        raise ModelError(f"unknown moment feature {name!r}; known: "
                         + ", ".join(MOMENT_FEATURES) + ", mIJ, muIJ, nIJ")
    return table[name]


def required_order(names: Sequence[str]) -> int:
    """Return the highest moment order the features use (their J needs one order more)."""
    order = 1
    for name in names:
        match = _INDEXED.match(name)
        if match:
            order = max(order, int(match.group(2)) + int(match.group(3)))
        elif name in ("alpha", "px"):
            order = max(order, 2)
        elif name == "py":
            order = max(order, 3)
    return order


@dataclass(frozen=True)
class MomentFeatures:
    """A list of moment features with symbolic and compiled interaction matrices.

    Attributes
    ----------
    names : tuple of str
    expressions : sympy.Matrix, shape (m, 1)
        The features in the symbols ``m_ij`` (and ``Z_d, a_d, λ``).
    gradient : sympy.Matrix, shape (m, K)
        ``∂f/∂m`` for the K moments up to ``order``.
    L : sympy.Matrix, shape (K, 6)
        The interaction matrices of those moments, in ``m_ij``, ``A, B, C`` and λ.
    J : sympy.Matrix, shape (m, 6)
        ``gradient * L`` (chain rule); an entry of at most 160 operations is put over a
        common denominator (at most 40: also factored), a larger one is kept as a sum.
    order : int
        The moments the features use go up to this order; ``L`` uses one more.
    """

    names: tuple[str, ...]
    symbols: MomentSymbols
    expressions: sp.Matrix
    gradient: sp.Matrix
    L: sp.Matrix
    J: sp.Matrix
    order: int
    constants: tuple[sp.Symbol, ...]
    value_function: Callable
    gradient_function: Callable
    L_function: Callable

    def _args(self, moments: Mapping[tuple[int, int], float], plane: ArrayLike,
              constants: Mapping[sp.Symbol, float]) -> list[float]:
        A, B, C = (float(x) for x in np.asarray(plane, dtype=float))
        try:
            values = [float(moments[i, j]) for i, j in _indices(self.order + 1)]
        except KeyError as exc:
            raise ModelError(f"moment m{exc.args[0]} is missing (give moments up to order "
                             f"{self.order + 1})") from None
        missing = [str(x) for x in self.constants if x not in constants]
        if missing:
            raise ModelError("no numeric value for " + ", ".join(missing))
        return values + [A, B, C] + [float(constants[x]) for x in self.constants]

    def value(self, moments: Mapping[tuple[int, int], float],
              constants: Mapping[sp.Symbol, float]) -> np.ndarray:
        """Return the feature values, shape (m,)."""
        args = self._args(moments, (0.0, 0.0, 0.0), constants)
        return np.asarray(self.value_function(*args), dtype=float).reshape(-1)

    def interaction_matrix(self, moments: Mapping[tuple[int, int], float], plane: ArrayLike,
                           constants: Mapping[sp.Symbol, float]) -> np.ndarray:
        """Return the numeric ``(m, 6)`` interaction matrix ``∂f/∂m · L``.

        ``plane`` is ``(A, B, C)``; ``constants`` holds λ (if a symbol), ``Z_d``, ``a_d``.
        """
        args = self._args(moments, plane, constants)
        G = np.asarray(self.gradient_function(*args), dtype=float).reshape(len(self.names), -1)
        L = np.asarray(self.L_function(*args), dtype=float).reshape(-1, 6)
        return G @ L


def _indices(order: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(order + 1) for j in range(order + 1 - i)]


def _moment_args(s: MomentSymbols, order: int) -> list[sp.Symbol]:
    return [s.m(i, j) for i, j in _indices(order)]


def _compact(entry: sp.Expr) -> sp.Expr:
    """Cancel a small entry (factor a very small one); keep a large one as the chain rule."""
    size = sp.count_ops(entry)
    if size <= _FACTOR_OPS:
        return sp.factor(sp.cancel(entry))
    return sp.cancel(entry) if size <= _CANCEL_OPS else entry


def moment_features(names: Sequence[str], symbols: MomentSymbols, compact: bool = True
                    ) -> MomentFeatures:
    """Return the features ``names`` with their symbolic J (chain rule through ``m_ij``).

    ``compact = False`` skips putting the entries of J over a common denominator (the
    numeric functions do not use J, so they are the same).

    Raises
    ------
    armkit.errors.ModelError
        For an unknown name or no name.
    """
    if not names:
        raise ModelError("give at least one moment feature")
    exprs = sp.Matrix([moment_feature(n, symbols) for n in names])
    order = required_order(names)
    ms = [symbols.m(i, j) for i, j in _indices(order)]
    L = sp.Matrix.vstack(*(moment_interaction_row(i, j, symbols) for i, j in _indices(order)))
    gradient = exprs.jacobian(sp.Matrix(ms))
    J = gradient * L
    if compact:
        J = J.applyfunc(_compact)
    plane = {symbols.A, symbols.B, symbols.C}
    constants = tuple(sorted((exprs.free_symbols | L.free_symbols)
                             - set(_moment_args(symbols, order + 1)) - plane, key=str))
    args = _moment_args(symbols, order + 1) + [symbols.A, symbols.B, symbols.C, *constants]
    return MomentFeatures(tuple(names), symbols, exprs, gradient, L, J, order,
                          constants,  # type: ignore[arg-type]
                          sp.lambdify(args, exprs, modules="numpy"),
                          sp.lambdify(args, gradient, modules="numpy"),
                          sp.lambdify(args, L, modules="numpy"))


__all__ = ["MAX_ORDER", "MOMENT_FEATURES", "MomentFeatures", "MomentSymbols",
           "moment_feature", "moment_features", "moment_interaction_row", "moment_symbols",
           "plane_of_points", "polygon_moments", "required_order"]
