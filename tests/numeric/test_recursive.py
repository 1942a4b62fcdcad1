"""The recursive Newton–Euler route equals the closed form, DH chains with a prismatic joint.

A Stanford-like arm (standard DH, joint 3 prismatic, numbers only) takes the compact
closed form; RNEA from the same chain description is a second, independent route. The
closed form keeps full double precision: 4/15 stays the double 4/15.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.model import DHLink, derive_dynamics, dh_chain
from armkit.model.compact import Fourier
from armkit.numeric.recursive import RecursiveDynamics

HALF_PI = sp.pi / 2
# Stanford arm (the Toolbox's mdl_stanford), row 5's tensor made to satisfy the triangle
# inequality (this test is about the routes, not the published data)
ROWS = [("R", 0, -HALF_PI, 0.412, 0, 9.29, (0, 0.0175, -0.1105), (0.276, 0.255, 0.071)),
        ("R", 0, HALF_PI, 0.154, 0, 5.01, (0, -1.054, 0), (0.108, 0.018, 0.1)),
        ("P", 0.0203, 0, 0, -HALF_PI, 4.25, (0, 0, -6.447), (2.51, 2.51, 0.006)),
        ("R", 0, -HALF_PI, 0, 0, 1.08, (0, 0.092, -0.054), (0.002, 0.001, 0.001)),
        ("R", 0, HALF_PI, 0, 0, 0.63, (0, 0.566, 0.003), (0.003, 0.003, 0.0004)),
        ("R", 0, 0, 0.263, 0, 0.51, (0, 0, 1.554), (0.013, 0.013, 0.0003))]


def stanford():
    links = [DHLink(j, sp.Float(a), alpha, sp.Float(d), theta, sp.Float(m),
                    tuple(sp.Float(c) for c in com), sp.diag(*[sp.Float(x) for x in inertia]))
             for j, a, alpha, d, theta, m, com, inertia in ROWS]
    return dh_chain(links, gravity=(0, 0, -9.81), name="Stanford-like")


@pytest.mark.slow  # a 6-DOF closed form
def test_closed_form_equals_recursive_newton_euler_with_a_prismatic_joint():
    robot = stanford()
    eom = derive_dynamics(robot)
    assert robot.joint_types[2] == "P" and eom.series is not None and eom.skew_check
    rng = np.random.default_rng(21)
    Q, V, A = (rng.uniform(-2, 2, (20, 6)) for _ in range(3))
    Q[:, 2] = rng.uniform(0.1, 0.9, 20)
    M, c, g, u = eom.series.evaluate(Q, V, A)
    recursive = RecursiveDynamics.of(robot)
    for name, ours, theirs in (("M", M, recursive.M(Q)), ("c", c, recursive.c(Q, V)),
                               ("g", g, recursive.g(Q)), ("u", u, recursive.u(Q, V, A))):
        scale = np.abs(theirs).max()
        assert np.abs(ours - theirs).max() <= 1e-12 * scale, name
    # the printed closed form evaluates to the same numbers (full-precision coefficients)
    printed = sp.lambdify([robot.q], eom.M, "numpy")
    np.testing.assert_allclose(printed(Q[0]), M[0], rtol=0, atol=1e-12 * np.abs(M).max())


def test_coefficients_keep_full_double_precision():
    value = Fourier.constant(1, 4 / 15).to_sympy(sp.symbols("q1:2"))
    assert float(value) == 4 / 15 and str(value) == "0.26666666666666666"
    tiny = (Fourier.constant(2, 1.0) + Fourier.wave(2, 1).scale(1e-14)).to_sympy(
        sp.symbols("q1 q2"))
    assert len(tiny.args) == 2  # a real 1e-14 term is kept, not cut at 1e-11


def _builtin(name: str, tip: str):
    from armkit.model.urdf import read_urdf, urdf_robot
    from armkit.spec.builtin import BUILTIN_DIR

    return urdf_robot(read_urdf(BUILTIN_DIR / "robots" / f"{name}.urdf", tip=tip))


def _routes_agree(robot, Q, V, A):
    """Check the compiled kernels against the NumPy routine (M, c, g, u; one state = a row)."""
    fast = RecursiveDynamics.of(robot)
    slow = RecursiveDynamics.of(robot, backend="numpy")
    assert fast.compiled and not slow.compiled
    results = {}
    for name, ours, theirs in (("M", fast.M(Q), slow.M(Q)), ("c", fast.c(Q, V), slow.c(Q, V)),
                               ("g", fast.g(Q), slow.g(Q)),
                               ("u", fast.u(Q, V, A), slow.u(Q, V, A))):
        scale = np.abs(theirs).max()
        assert scale > 0 and np.abs(ours - theirs).max() <= 1e-12 * scale, name
        results[name] = ours
    M = results["M"]
    assert np.array_equal(M, np.swapaxes(M, -1, -2))  # CRBA fills both triangles alike
    assert np.linalg.eigvalsh(M).min() > 0
    for k in (0, len(Q) - 1):  # one state: the same numbers as its row of the batch
        np.testing.assert_array_equal(fast.M(Q[k]), M[k])
        np.testing.assert_array_equal(fast.u(Q[k], V[k], A[k]), results["u"][k])
        np.testing.assert_array_equal(fast.c(Q[k], V[k]), results["c"][k])
        np.testing.assert_array_equal(fast.g(Q[k]), results["g"][k])
    # leading batch axes and broadcasting, as for the NumPy routine
    grid = Q[:6].reshape(2, 3, -1)
    np.testing.assert_array_equal(fast.M(grid), M[:6].reshape(2, 3, *M.shape[1:]))
    np.testing.assert_allclose(fast.u(grid, 0.0, 0.0), slow.g(grid), rtol=0,
                               atol=1e-12 * np.abs(results["g"]).max())


@pytest.mark.parametrize("name, tip", [("panda", "panda_hand"), ("ur5", "tool0")])
def test_compiled_kernels_equal_the_numpy_routine(name, tip):
    robot = _builtin(name, tip)
    rng = np.random.default_rng(5)
    Q, V, A = (rng.uniform(-np.pi, np.pi, (24, robot.n)) for _ in range(3))
    _routes_agree(robot, Q, V, A)


def test_compiled_kernels_with_a_prismatic_joint():
    rng = np.random.default_rng(8)
    Q, V, A = (rng.uniform(-2, 2, (24, 6)) for _ in range(3))
    Q[:, 2] = rng.uniform(0.1, 0.9, 24)
    _routes_agree(stanford(), Q, V, A)


def test_large_batches_are_split_over_threads_with_the_same_numbers():
    from armkit.numeric.compile import PARALLEL_MIN_BATCH

    robot = _builtin("panda", "panda_hand")
    fast = RecursiveDynamics.of(robot)
    rng = np.random.default_rng(9)
    Q, V, A = (rng.uniform(-np.pi, np.pi, (PARALLEL_MIN_BATCH + 3, 7)) for _ in range(3))
    u, M = fast.u(Q, V, A), fast.M(Q)
    np.testing.assert_array_equal(u[-5:], fast.u(Q[-5:], V[-5:], A[-5:]))
    np.testing.assert_array_equal(M[-5:], fast.M(Q[-5:]))
    np.testing.assert_array_equal(M[:5], fast.M(Q[:5]))


def test_an_unknown_backend_is_refused():
    with pytest.raises(ValueError, match="backend"):
        _ = RecursiveDynamics.of(stanford(), backend="fortran").compiled  # type: ignore[arg-type]


def test_one_state_of_other_types_takes_the_general_path():
    fast = RecursiveDynamics.of(_builtin("panda", "panda_hand"))
    rng = np.random.default_rng(4)
    wide = rng.uniform(-2, 2, (3, 14))
    q, dq, ddq = (np.ascontiguousarray(row[::2]) for row in wide)
    u, M = fast.u(q, dq, ddq), fast.M(q)
    strided = [row[::2] for row in wide]  # not contiguous
    np.testing.assert_array_equal(fast.u(*strided), u)
    np.testing.assert_array_equal(fast.M(strided[0]), M)
    np.testing.assert_array_equal(fast.u(q.tolist(), dq.tolist(), ddq.tolist()), u)
    frozen = q.copy()
    frozen.flags.writeable = False
    np.testing.assert_array_equal(fast.M(frozen), M)
    np.testing.assert_array_equal(fast.g(np.zeros(7, dtype=int)), fast.g(np.zeros(7)))
    with pytest.raises(ValueError):
        fast.u(q[:6], dq[:6], ddq[:6])
    with pytest.raises(ValueError):
        fast.M(q[:6])


def test_without_numba_the_numpy_routine_evaluates(monkeypatch):
    from armkit.errors import ModelError
    from armkit.numeric import recursive

    robot = stanford()
    rng = np.random.default_rng(6)
    Q = rng.uniform(0.1, 0.9, (5, 6))
    expected = RecursiveDynamics.of(robot, backend="numpy").M(Q)
    monkeypatch.setattr(recursive, "_KERNELS", [None])  # as if numba were not installed
    fallback = RecursiveDynamics.of(robot)
    assert not fallback.compiled
    np.testing.assert_array_equal(fallback.M(Q), expected)
    with pytest.raises(ModelError, match="numba is not installed"):
        _ = RecursiveDynamics.of(robot, backend="numba").compiled
