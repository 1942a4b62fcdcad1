r"""Certified numerics on a box: every root of a square system, and the supremum of a norm.

:func:`certified_roots` finds **all** solutions of :math:`F(x) = 0` in a box by branch and
bound with the Krawczyk test (Krawczyk 1969; Moore, Kearfott & Cloud, *Introduction to
Interval Analysis*, 2009, Sec. 8.4). For a box :math:`X` with centre :math:`c`, a point
matrix :math:`Y \approx J_F(c)^{-1}` and the interval Jacobian :math:`J_F(X)`,

.. math:: K(X) = c - Y F(c) + (I - Y J_F(X))(X - c).

Every root in :math:`X` lies in :math:`K(X)`; if :math:`K(X) \subset \operatorname{int} X`,
:math:`X` holds exactly one root; if :math:`0 \notin F(X)` or :math:`K(X) \cap X = \emptyset`,
none. Boxes that are neither are cut in two until they are decided or smaller than
``min_width`` (then reported as *undecided*: the certificate is complete only when none is
left). Enclosures come from :func:`armkit.numeric.intervals.interval_function`.

:func:`certified_norm_bound` brackets :math:`\sup_{x \in X} \|A(x)\|_2`: the lower end is the
largest norm met at box centres, the upper end the largest :math:`\|\,|A|(X)\,\|_2` of the
boxes not yet discarded (entrywise magnitude bounds; :math:`\|A\|_2 \le \|B\|_2` whenever
:math:`|A| \le B`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import sympy as sp

from armkit.numeric.arrays import frozen
from armkit.numeric.intervals import interval_function

BISECTION_POINT = 0.5 + 1e-3 * (np.sqrt(5) - 2)
"""Where a box is cut along its widest side (off centre, so a root at a symmetric point,
such as q = 0, never lies on a cut)."""


@dataclass(frozen=True)
class RootCertificate:
    """The roots of :func:`certified_roots` and what proves that there are no others.

    Attributes
    ----------
    roots : ndarray, shape (k, n)
        The roots, polished by Newton's method (read-only).
    boxes : ndarray, shape (k, 2, n)
        Per root the box in which the Krawczyk test proved it the only one.
    undecided : ndarray, shape (m, 2, n)
        Boxes neither excluded nor proved to hold one root (empty: the list is complete).
    examined : int
        Boxes examined.
    method : str
        One line naming the test.
    """

    roots: np.ndarray
    boxes: np.ndarray
    undecided: np.ndarray
    examined: int
    method: str

    @property
    def complete(self) -> bool:
        """Whether every part of the box was decided (the roots are all the roots)."""
        return len(self.undecided) == 0


def _krawczyk(center: np.ndarray, radius: np.ndarray, F_center: tuple[np.ndarray, np.ndarray],
              J_box: tuple[np.ndarray, np.ndarray], J_center: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the Krawczyk boxes (centre, radius) of a batch, and which were usable."""
    n = center.shape[-1]
    usable = np.linalg.cond(J_center) < 1e12
    Y = np.zeros_like(J_center)
    Y[usable] = np.linalg.inv(J_center[usable])
    Jm, Jr = 0.5 * (J_box[0] + J_box[1]), 0.5 * (J_box[1] - J_box[0])
    Fm, Fr = 0.5 * (F_center[0] + F_center[1]), 0.5 * (F_center[1] - F_center[0])
    absY = np.abs(Y)
    Am = np.eye(n) - Y @ Jm
    Ar = absY @ Jr
    k_center = center - np.einsum("bij,bj->bi", Y, Fm)
    k_radius = (np.einsum("bij,bj->bi", absY, Fr)
                + np.einsum("bij,bj->bi", np.abs(Am) + Ar, radius))
    k_radius = k_radius * (1 + 1e-12) + 1e-300
    return k_center, k_radius, usable


def _newton(F, J, x: np.ndarray, steps: int = 8) -> np.ndarray:
    for _ in range(steps):
        lo, hi = F(x[None], x[None])
        value = 0.5 * (lo + hi)[0]
        jlo, jhi = J(x[None], x[None])
        jac = (0.5 * (jlo + jhi)[0]).reshape(len(x), len(x))
        try:
            step = np.linalg.solve(jac, value)
        except np.linalg.LinAlgError:
            break
        x = x - step
        if np.abs(step).max() < 1e-16 * (1 + np.abs(x).max()):
            break
    return x


def certified_roots(equations: Sequence[sp.Expr], variables: Sequence[sp.Symbol],
                    lower: Sequence[float], upper: Sequence[float], *,
                    min_width: float = 1e-9, max_boxes: int = 400_000) -> RootCertificate:
    """Find every root of ``equations = 0`` in the box ``[lower, upper]``.

    Parameters
    ----------
    equations : sequence of sympy.Expr
        ``n`` functions of the ``n`` variables (numbers for everything else).
    variables : sequence of sympy.Symbol
    lower, upper : sequence of float
        The box.
    min_width : float
        Boxes narrower than this on every side are left undecided [units of x].
    max_boxes : int
        Most boxes examined; what is left then is undecided.

    Returns
    -------
    RootCertificate

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> found = certified_roots([sp.cos(x) - x / 2], [x], [-10.0], [10.0])
    >>> found.complete, np.round(found.roots[:, 0], 6).tolist()
    (True, [1.029867])
    """
    n = len(variables)
    F = interval_function(list(equations), variables)
    jac = sp.Matrix(list(equations)).jacobian(sp.Matrix(list(variables)))
    J = interval_function(list(jac), variables)
    queue = np.stack([np.asarray(lower, float), np.asarray(upper, float)])[None]
    roots: list[np.ndarray] = []
    boxes: list[np.ndarray] = []
    undecided: list[np.ndarray] = []
    examined = 0
    while len(queue):
        examined += len(queue)
        lo, hi = queue[:, 0], queue[:, 1]
        f_lo, f_hi = F(lo, hi)
        alive = ((f_lo <= 0) & (f_hi >= 0)).all(axis=1)
        lo, hi = lo[alive], hi[alive]
        if not len(lo):
            break
        center, radius = 0.5 * (lo + hi), 0.5 * (hi - lo)
        j_box = tuple(a.reshape(-1, n, n) for a in J(lo, hi))
        jc_lo, jc_hi = J(center, center)
        k_center, k_radius, usable = _krawczyk(center, radius, F(center, center),
                                                (j_box[0], j_box[1]),
                                                (0.5 * (jc_lo + jc_hi)).reshape(-1, n, n))
        inside = usable & (np.abs(k_center - center) + k_radius < radius).all(axis=1)
        k_lo, k_hi = k_center - k_radius, k_center + k_radius
        new_lo = np.where(usable[:, None], np.maximum(lo, k_lo), lo)
        new_hi = np.where(usable[:, None], np.minimum(hi, k_hi), hi)
        empty = (new_lo > new_hi).any(axis=1)
        for b in np.flatnonzero(inside):
            root = _newton(F, J, k_center[b])
            if not ((root >= lo[b]) & (root <= hi[b])).all():
                root = k_center[b]
            roots.append(root)
            boxes.append(np.stack([lo[b], hi[b]]))
        rest = ~inside & ~empty
        new_lo, new_hi = new_lo[rest], new_hi[rest]
        width = new_hi - new_lo
        small = width.max(axis=1) < min_width
        undecided.extend(np.stack([new_lo[small], new_hi[small]], axis=1))
        new_lo, new_hi, width = new_lo[~small], new_hi[~small], width[~small]
        if examined + 2 * len(new_lo) > max_boxes:
            undecided.extend(np.stack([new_lo, new_hi], axis=1))
            break
        queue = _bisect(new_lo, new_hi, width)
    order = np.lexsort(np.array(roots).T[::-1]) if roots else np.array([], int)
    return RootCertificate(
        roots=frozen(np.array(roots).reshape(-1, n)[order]),
        boxes=frozen(np.array(boxes).reshape(-1, 2, n)[order]),
        undecided=frozen(np.array(undecided).reshape(-1, 2, n)), examined=examined,
        method=("interval branch and bound with the Krawczyk test: every box either "
                "excluded (0 not in F(X), or K(X) disjoint from X) or proved to hold exactly "
                "one root (K(X) inside X)"))


def _bisect(lo: np.ndarray, hi: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Cut each box across its widest side at :data:`BISECTION_POINT`: shape (2B, 2, n)."""
    axis = width.argmax(axis=1)
    rows = np.arange(len(lo))
    cut = lo[rows, axis] + BISECTION_POINT * width[rows, axis]
    left_hi, right_lo = hi.copy(), lo.copy()
    left_hi[rows, axis] = cut
    right_lo[rows, axis] = cut
    return np.concatenate([np.stack([lo, left_hi], axis=1), np.stack([right_lo, hi], axis=1)])


@dataclass(frozen=True)
class NormBound:
    r"""A certified bracket of :math:`\sup_{x \in X}\|A(x)\|_2`.

    Attributes
    ----------
    lower : float
        The largest norm met (attained at ``argmax``).
    upper : float
        A proved upper bound.
    argmax : ndarray, shape (n,)
    examined : int
        Boxes examined.
    """

    lower: float
    upper: float
    argmax: np.ndarray
    examined: int


def certified_norm_bound(matrix: sp.MatrixBase, variables: Sequence[sp.Symbol],
                         lower: Sequence[float], upper: Sequence[float], *,
                         rtol: float = 1e-3, max_boxes: int = 200_000) -> NormBound:
    r"""Bracket the largest spectral norm of ``matrix(x)`` over the box ``[lower, upper]``.

    Branch and bound: boxes whose upper bound is below ``(1 + rtol)`` times the best norm
    met are dropped, the others cut in two, until none is left or ``max_boxes`` were
    examined (then ``upper`` is the largest bound still open).

    Examples
    --------
    >>> x = sp.Symbol("x")
    >>> bound = certified_norm_bound(sp.Matrix([[sp.cos(x), 0], [0, 0.5]]), [x], [-3.0], [3.0])
    >>> round(bound.lower, 6), bound.upper <= 1.001 + 1e-9
    (1.0, True)
    """
    n = len(variables)
    rows, cols = sp.Matrix(matrix).shape
    A = interval_function(list(sp.Matrix(matrix)), variables)
    queue = np.stack([np.asarray(lower, float), np.asarray(upper, float)])[None]
    best, argmax, examined, upper_open = -np.inf, queue[0, 0].copy(), 0, -np.inf
    while len(queue):
        examined += len(queue)
        lo, hi = queue[:, 0], queue[:, 1]
        center = 0.5 * (lo + hi)
        c_lo, c_hi = A(center, center)
        norms = np.linalg.norm((0.5 * (c_lo + c_hi)).reshape(-1, rows, cols), 2, axis=(1, 2))
        if norms.max() > best:
            best, argmax = float(norms.max()), center[norms.argmax()].copy()
        b_lo, b_hi = A(lo, hi)
        magnitude = np.maximum(np.abs(b_lo), np.abs(b_hi)).reshape(-1, rows, cols)
        bounds = np.linalg.norm(magnitude, 2, axis=(1, 2))
        open_ = bounds > best * (1 + rtol)
        if not open_.any():
            upper_open = max(upper_open, float(bounds.max()))
            break
        upper_open = max(upper_open, float(bounds[~open_].max()) if (~open_).any() else -np.inf)
        lo, hi = lo[open_], hi[open_]
        if examined + 2 * len(lo) > max_boxes:
            upper_open = max(upper_open, float(bounds[open_].max()))
            break
        queue = _bisect(lo, hi, hi - lo)
    upper_value = max(upper_open, best)
    return NormBound(lower=best, upper=float(upper_value), argmax=frozen(argmax[:n]),
                     examined=examined)


__all__ = ["BISECTION_POINT", "NormBound", "RootCertificate", "certified_norm_bound",
           "certified_roots"]
