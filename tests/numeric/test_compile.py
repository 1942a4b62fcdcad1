"""Compiled kernels equal their symbolic sources; the caches return what was stored."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from armkit.errors import MissingValueError
from armkit.model import PlanarBody, PlanarLink, derive_dynamics, planar_bodies, planar_chain
from armkit.model.kinematics import geometric_jacobian, time_derivative
from armkit.numeric import cache as cache_module
from armkit.numeric.compile import PARALLEL_MIN_BATCH, compile_matrix, numba_available
from armkit.numeric.evaluate import compile_dynamics, substitute

BACKENDS = ["numpy"] + ([pytest.param("numba", marks=pytest.mark.slow)]  # compiles kernels
                        if numba_available() else [])


def lambdified(matrix, groups, params=None):
    """Evaluate ``matrix`` by an independent oracle over a batch.

    ``sympy.lambdify`` of the plain matrix, no code generator of armkit's, entry by entry.
    """
    m = substitute(sp.Matrix(matrix), params)
    flat = [s for g in groups for s in g]
    func = sp.lambdify(flat, list(m), modules="numpy")

    def evaluate(*arrays):
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
        columns = [np.broadcast_to(a, batch + a.shape[-1:])[..., i] for a in arrays
                   for i in range(a.shape[-1])]
        values = [np.broadcast_to(np.asarray(v, dtype=float), batch) for v in func(*columns)]
        return np.stack(values, axis=-1).reshape(batch + m.shape)

    return evaluate


@pytest.fixture(autouse=True, scope="module")
def temporary_cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("ARMKIT_CACHE_DIR", str(tmp_path_factory.mktemp("armkit-cache")))
        yield


def planar_rpr():
    l1, l2, l3, d1, d2, d3 = sp.symbols("l1 l2 l3 d1 d2 d3", positive=True)
    m1, m2, m3, I1, I2, I3, g0 = sp.symbols("m1 m2 m3 I1 I2 I3 g0", positive=True)
    params = {l1: 0.9, l2: 0.3, l3: 0.7, d1: 0.4, d2: 0.1, d3: 0.35, m1: 2.0, m2: 1.5,
              m3: 0.8, I1: 0.2, I2: 0.05, I3: 0.1, g0: 9.81}
    return planar_chain([PlanarLink("R", l1, d1, m1, I1),
                         PlanarLink("P", l2, d2, m2, I2, -sp.pi / 2),
                         PlanarLink("R", l3, d3, m3, I3, sp.Rational(1, 3))],
                        gravity=(0, -g0), params=params)


def bodies_rp():
    q1, q2 = sp.symbols("q1 q2", real=True)
    c1, s1 = sp.cos(q1), sp.sin(q1)
    bodies = [PlanarBody(2, sp.Rational(1, 5), (c1 / 2, s1 / 2), q1),
              PlanarBody(1, sp.Rational(1, 10), ((q2 - sp.Rational(1, 4)) * c1,
                                                (q2 - sp.Rational(1, 4)) * s1), q1)]
    return planar_bodies((q1, q2), bodies, (q2 * c1, q2 * s1), gravity=(0, -9.81),
                         joint_types=("R", "P"))


def puma():
    from armkit.bench.dynamics import puma560

    return puma560()


def sources(robot):
    eom = derive_dynamics(robot)
    q, dq, ddq = robot.q, robot.dq, robot.ddq
    J = geometric_jacobian(robot)
    return {"M": (eom.M, [q]), "c": (eom.c, [q, dq]), "g": (eom.g, [q]),
            "S": (eom.S, [q, dq]), "u": (eom.u, [q, dq, ddq]), "J": (J, [q]),
            "Jdot": (time_derivative(J, robot), [q, dq])}


def random_inputs(groups, rng, batch=7):
    return [rng.uniform(-2.5, 2.5, (batch, len(g))) for g in groups]


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("make", [planar_rpr, bodies_rp], ids=["planar RPR", "bodies RP"])
def test_every_compiled_function_equals_its_source(make, backend):
    robot = make()
    rng = np.random.default_rng(21)
    fast = compile_dynamics(robot, backend=backend)
    for name, (matrix, groups) in sources(robot).items():
        arrays = random_inputs(groups, rng)
        reference = lambdified(matrix, groups, params=robot.params)(*arrays)
        f = fast.functions[name]
        np.testing.assert_allclose(f(*arrays), reference, rtol=1e-10, atol=1e-10,
                                   err_msg=name)
        # exact SymPy evaluation at one state (not through any code generator)
        values = dict(zip([s for g in groups for s in g],
                          np.concatenate([a[0] for a in arrays]), strict=True))
        exact = np.array(sp.Matrix(matrix).subs(dict(robot.params)).subs(values).evalf(),
                         dtype=float)
        np.testing.assert_allclose(f(*[a[0] for a in arrays]), exact, rtol=1e-10, atol=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize("backend", BACKENDS)
def test_puma_compiled_functions_equal_their_sources(backend):
    robot = puma()
    rng = np.random.default_rng(22)
    # S and Jdot of the Puma are left to the planar robots above (same generator) to keep
    # the suite fast; u fuses M, c and g
    wanted = ["M", "u"] if backend == "numba" else ["M", "c", "g", "J"]
    table = sources(robot)
    for name in wanted:
        matrix, groups = table[name]
        arrays = random_inputs(groups, rng)
        f = compile_matrix(matrix, groups, backend=backend)
        np.testing.assert_allclose(f(*arrays), lambdified(matrix, groups)(*arrays),
                                   rtol=1e-10, atol=1e-10, err_msg=name)


def test_batches_broadcast_and_threaded_batches_agree():
    x, y = sp.symbols("x y")
    matrix = sp.Matrix([[sp.cos(2 * x - y) * y, sp.sin(x + 3 * y)], [x**2, sp.cos(x)]])
    f = compile_matrix(matrix, [(x,), (y,)])
    rng = np.random.default_rng(3)
    big = rng.uniform(-3, 3, (PARALLEL_MIN_BATCH + 5, 1))
    other = rng.uniform(-3, 3, (1,))
    out = f(big, other)  # second input broadcast over the batch
    assert out.shape == (PARALLEL_MIN_BATCH + 5, 2, 2)
    reference = lambdified(matrix, [(x,), (y,)])(big, np.broadcast_to(other, big.shape))
    np.testing.assert_allclose(out, reference, rtol=1e-12, atol=1e-12)
    grid = f(rng.uniform(-1, 1, (3, 4, 1)), rng.uniform(-1, 1, (3, 4, 1)))
    assert grid.shape == (3, 4, 2, 2)
    with pytest.raises(ValueError, match="last axis 1"):
        f(np.zeros((2, 2)), np.zeros((2, 1)))


@pytest.mark.parametrize("backend", ["numba", "numpy"])
def test_out_buffer_is_filled_and_checked(backend):
    x, y = sp.symbols("x y")
    matrix = sp.Matrix([[sp.cos(2 * x - y) * y, sp.sin(x + 3 * y)], [x**2, sp.cos(x)]])
    f = compile_matrix(matrix, [(x,), (y,)], backend=backend)
    rng = np.random.default_rng(4)
    for batch in [(7,), (PARALLEL_MIN_BATCH + 3,), (2, 3)]:
        a, b = rng.uniform(-3, 3, batch + (1,)), rng.uniform(-3, 3, batch + (1,))
        out = np.full(batch + (2, 2), np.nan)
        assert f(a, b, out=out) is out
        np.testing.assert_array_equal(out, f(a, b))
    one = np.empty((1, 2, 2))
    np.testing.assert_array_equal(f(np.array([0.3]), np.array([0.2]), out=one[0]),
                                  f(np.array([0.3]), np.array([0.2])))
    for bad in [np.empty((7, 2, 2), dtype=np.float32), np.empty((7, 4)),
                np.empty((2, 2, 7)).transpose(2, 0, 1), np.empty((6, 2, 2))]:
        with pytest.raises(ValueError, match="out must be"):
            f(np.zeros((7, 1)), np.zeros((7, 1)), out=bad)


def test_missing_parameter_is_a_missing_value_error():
    x, k = sp.symbols("x k")
    with pytest.raises(MissingValueError, match="needs numeric values for k"):
        compile_matrix(sp.Matrix([k * x]), [(x,)], what="force")


def test_compile_dynamics_is_cached_in_memory():
    robot = planar_rpr()
    assert compile_dynamics(robot, backend="numpy") is compile_dynamics(robot, backend="numpy")


def test_derivation_cache_round_trip(tmp_path, monkeypatch):
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    robot = planar_rpr()
    first = cache_module.cached_dynamics(robot, min_seconds=0.0)
    stored = list((tmp_path / "dynamics").glob("*.pickle"))
    assert len(stored) == 1
    again = cache_module.cached_dynamics(robot, min_seconds=0.0)
    assert again.M == first.M and again.c == first.c and again.christoffel == first.christoffel
    other = planar_chain([PlanarLink("R", 1, 0.5, 1, 0.1)])
    assert cache_module.content_key(other) != cache_module.content_key(robot)
    stored[0].write_bytes(b"not a pickle")  # a damaged entry is derived again
    assert cache_module.cached_dynamics(robot, min_seconds=10.0).M == first.M


@pytest.mark.slow
def test_one_state_kernel_agrees_and_other_inputs_go_the_general_way():
    x, y = sp.symbols("x y")
    matrix = sp.Matrix([[sp.cos(2 * x - y) * y, sp.sin(x + 3 * y)], [x**2, sp.cos(x)]])
    f = compile_matrix(matrix, [(x, y), (y,)], backend="numba")
    rng = np.random.default_rng(5)
    batch = rng.uniform(-4, 4, (9, 2)), rng.uniform(-4, 4, (9, 1))
    expected = f(*batch)
    first = f(batch[0][0].copy(), batch[1][0].copy())  # compiles the one-state kernel
    assert f._one_ready
    np.testing.assert_allclose(first, expected[0], rtol=1e-14, atol=1e-14)
    for k in range(9):
        np.testing.assert_allclose(f(batch[0][k].copy(), batch[1][k].copy()), expected[k],
                                   rtol=1e-14, atol=1e-14)
    a, b = batch[0][3], batch[1][3]
    readonly = a.copy()
    readonly.flags.writeable = False
    strided = np.repeat(a, 2)[::2]
    for args in [(a.tolist(), b), (readonly, b), (strided, b), (a.astype(np.float32), b),
                 (a, b.tolist())]:
        np.testing.assert_allclose(f(*args), expected[3], rtol=1e-6, atol=1e-6)
    with pytest.raises(ValueError, match="last axis 2"):
        f(np.zeros(3), np.zeros(1))
    with pytest.raises(ValueError, match="expected 2 input arrays"):
        f(np.zeros(2))
    assert f(np.zeros(2), np.zeros(1)).shape == (2, 2)


def test_equal_matrices_compile_once_per_process():
    x, y, k = sp.symbols("x y k")
    first = compile_matrix(sp.Matrix([[k * sp.cos(x) + y]]), [(x, y)], params={k: 2.0},
                           backend="numpy")
    a, b = sp.symbols("a b")  # other names, the same function of the inputs' positions
    again = compile_matrix(sp.Matrix([[2 * sp.cos(a) + b]]), [(a, b)], backend="numpy")
    assert again is first
    other = compile_matrix(sp.Matrix([[k * sp.cos(x) + y]]), [(x, y)], params={k: 3.0},
                           backend="numpy")
    assert other is not first
    np.testing.assert_allclose(other(np.array([0.0, 1.0])) - first(np.array([0.0, 1.0])), 1.0)


def test_generated_sources_are_kept_on_disk_by_content(tmp_path, monkeypatch):
    from armkit.numeric.compile import source_key, stored_key
    from armkit.store import read_entry

    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    x, y, k = sp.symbols("x y k", real=True)
    matrix = sp.Matrix([[sum(sp.cos(i * x + y) * y**i / (i + 1) for i in range(1, 20)) * k]])
    f = compile_matrix(matrix, [(x, y)], params={k: 0.3}, backend="numpy")
    parts = source_key(matrix, [(x, y)], {k: 0.3}, "numpy")
    assert parts is not None
    entry = read_entry("kernel-sources", stored_key(parts))
    assert entry["source"] == f.source and entry["operations"] == f.operations
    assert source_key(matrix, [(x, y)], {k: 0.4}, "numpy") != parts  # other values
    assert source_key(matrix, [(y, x)], {k: 0.3}, "numpy") != parts  # other input order
    assert compile_matrix(matrix, [(x, y)], params={k: 0.3}, backend="numpy") is f


@pytest.mark.slow  # compiles two numba kernels
@pytest.mark.skipif(not numba_available(), reason="numba is not installed")
def test_emitted_bodies_compute_what_the_python_statements_do():
    from armkit.numeric import straight

    x, y, z = sp.symbols("x y z", real=True)
    matrix = sp.Matrix([[x**3 - 2 * y / z, -(x * y) ** 2 + x**-2],
                        [sp.cos(x) * sp.sin(2 * x + y) / 3, 1.5 - z * sp.cos(y) ** 4]])
    f = compile_matrix(matrix, [(x, y), (z,)], backend="numba")
    assert f.compiler == "llvm" and "NATIVE = ((" in f.source  # compiled by LLVM directly
    rng = np.random.default_rng(3)
    a, b = rng.uniform(0.5, 2.0, (300, 2)), rng.uniform(0.5, 2.0, (300, 1))
    expected = lambdified(matrix, [(x, y), (z,)])(a, b)
    np.testing.assert_allclose(f(a, b), expected, rtol=1e-13)
    np.testing.assert_allclose(f(a[7], b[7]), expected[7], rtol=1e-13)  # one-state kernel
    serial, one = f._module.numba_kernels()  # numba's lowering of the same statements
    out = np.empty((300, 4))
    serial(a, b, out)
    np.testing.assert_allclose(out.reshape(300, 2, 2), expected, rtol=1e-13)
    single = np.empty((2, 2))
    one(a[7], b[7], single)
    np.testing.assert_allclose(single, expected[7], rtol=1e-13)
    assert not straight.supported([], ["math.sqrt(_a0_0)"])
    assert not straight.supported([("_t0", "_a0_0 ** 0.5")], ["_t0"])


@pytest.mark.slow  # compiles a numba kernel
@pytest.mark.skipif(not numba_available(), reason="numba is not installed")
def test_other_bodies_are_compiled_by_numba():
    x, y = sp.symbols("x y", real=True)
    matrix = sp.Matrix([[sp.sqrt(x**2 + 1) * sp.cos(y), sp.sign(y)]])
    f = compile_matrix(matrix, [(x, y)], backend="numba")
    assert f.compiler == "numba" and "NATIVE = None" in f.source
    states = np.random.default_rng(4).uniform(-3, 3, (50, 2))
    expected = lambdified(matrix, [(x, y)])(states)
    np.testing.assert_allclose(f(states), expected, rtol=1e-14)
    np.testing.assert_allclose(f(states[3]), expected[3], rtol=1e-14)
