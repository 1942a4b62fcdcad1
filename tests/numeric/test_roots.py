"""Interval enclosures and the certified root and norm-bound searches."""

from __future__ import annotations

import numpy as np
import sympy as sp

from armkit.numeric.intervals import interval_function
from armkit.numeric.roots import certified_norm_bound, certified_roots

x, y = sp.symbols("x y")


def test_enclosure_holds_every_sampled_value():
    rng = np.random.default_rng(3)
    exprs = [sp.sin(x + y) * x**2 - 3 * sp.cos(2 * y), sp.cos(x) ** 3 + x * y - 1]
    f = interval_function(exprs, [x, y])
    exact = sp.lambdify([x, y], exprs, "numpy")
    lo = rng.uniform(-5, 5, (200, 2))
    hi = lo + rng.uniform(0, 3, (200, 2))
    b_lo, b_hi = f(lo, hi)
    points = lo[:, None] + rng.uniform(0, 1, (200, 50, 2)) * (hi - lo)[:, None]
    values = np.stack(exact(points[..., 0], points[..., 1]), axis=-1)
    assert (values >= b_lo[:, None] - 1e-12).all() and (values <= b_hi[:, None] + 1e-12).all()


def test_cosine_enclosure_is_tight_on_small_boxes():
    f = interval_function([sp.cos(x)], [x])
    lo = np.linspace(-7, 7, 300)[:, None]
    b_lo, b_hi = f(lo, lo + 1e-3)
    grid = np.cos(lo + np.linspace(0, 1e-3, 20))
    assert np.allclose(b_lo[:, 0], grid.min(axis=1), atol=1e-6)
    assert np.allclose(b_hi[:, 0], grid.max(axis=1), atol=1e-6)


def test_every_root_of_a_circle_and_a_line_is_found_and_none_else():
    found = certified_roots([x**2 + y**2 - 1, y - x], [x, y], [-3, -3], [3, 3])
    assert found.complete
    expected = np.array([[-1, -1], [1, 1]]) / np.sqrt(2)
    np.testing.assert_allclose(found.roots, expected, atol=1e-14)
    for root, box in zip(found.roots, found.boxes, strict=True):
        assert ((box[0] <= root) & (root <= box[1])).all()


def test_no_root_is_proved_absent():
    found = certified_roots([sp.cos(x) + 2], [x], [-10], [10])
    assert found.complete and len(found.roots) == 0


def test_norm_bound_brackets_the_dense_grid_maximum():
    A = sp.Matrix([[2 * sp.cos(x) + sp.cos(x + y), sp.cos(x + y)],
                   [sp.cos(x + y), sp.cos(x + y)]])
    bound = certified_norm_bound(A, [x, y], [-np.pi, -np.pi], [np.pi, np.pi], rtol=1e-4)
    f = sp.lambdify([x, y], A, "numpy")
    grid = np.linspace(-np.pi, np.pi, 51)
    best = max(np.linalg.norm(np.array(f(a, b), dtype=float), 2) for a in grid for b in grid)
    exact = 2 + np.sqrt(2)  # at x = y = 0: [[3, 1], [1, 1]]
    assert best <= exact + 1e-12
    assert bound.lower <= exact + 1e-12 <= bound.upper + 2e-12
    assert bound.upper <= bound.lower * (1 + 1e-4) + 1e-12
