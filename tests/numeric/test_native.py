"""Kernels compiled by LLVM directly: the NumPy backend's values, machine code kept on disk."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

pytest.importorskip("llvmlite")

from armkit.numeric import compile as compile_module  # noqa: E402
from armkit.numeric import native  # noqa: E402
from armkit.numeric.compile import compile_matrix  # noqa: E402


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """Give a fresh cache folder and no kernel kept in memory from another test."""
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compile_module, "_COMPILED_MATRICES", {})
    monkeypatch.setattr(compile_module, "_STORED", {})
    monkeypatch.setattr(native, "_LOADED", {})
    return tmp_path


def _matrix():
    q1, q2, q3, v = sp.symbols("q1 q2 q3 v", real=True)
    matrix = sp.Matrix([
        [sp.cos(q1) * sp.sin(q2 - 2 * q3) * v**2, 3 * sp.sin(q1 + q2 + q3) - v / 7],
        [sp.cos(2 * q1) ** 3 / (2 + sp.sin(q3)), -(v * sp.cos(q2)) ** -2 + 1.25 * q1]])
    return matrix, [(q1, q2, q3), (v,)]


def _states(rng, n):
    q = rng.uniform(-7, 7, (n, 3))
    q[:5, 0] = [1e5, -1e5 * 1.5, 3e7, np.inf, np.nan]  # the libm fallback and its edges
    q[5:9, 1] = [0.0, -0.0, np.pi / 2, -np.pi]
    return q, rng.uniform(0.5, 2.0, (n, 1))


def test_native_kernels_equal_the_numpy_backend(cache):
    matrix, groups = _matrix()
    fast = compile_matrix(matrix, groups, backend="numba")
    assert fast.compiler == "llvm"
    slow = compile_matrix(matrix, groups, backend="numpy")
    q, v = _states(np.random.default_rng(11), 1000)  # blocks of 256 and a remainder
    with np.errstate(invalid="ignore"):  # NumPy's sin(inf) warns
        got, want = fast(q, v), slow(q, v)
    assert np.array_equal(np.isnan(got), np.isnan(want))  # nan and inf propagate alike
    finite = ~np.isnan(want)
    np.testing.assert_allclose(got[finite], want[finite], rtol=2e-13, atol=1e-13)
    for k in (0, 3, 4, 7, 999):  # the one-state kernel is the same function with n = 1
        one = fast(q[k].copy(), v[k].copy())
        np.testing.assert_array_equal(one, got[k])
    threaded = fast(np.tile(q, (5, 1)), np.tile(v, (5, 1)))  # split over threads
    np.testing.assert_array_equal(threaded[2000:3000], got)


def test_machine_code_is_read_back_from_disk(cache, monkeypatch):
    matrix, groups = _matrix()
    fast = compile_matrix(matrix, groups, backend="numba", remember=False)
    digest = compile_module._source_digest(fast.source)
    path = native.machine_path(cache / "kernels", digest)
    assert path.exists()
    q, v = _states(np.random.default_rng(12), 300)
    expected = fast(q, v)
    monkeypatch.setattr(native, "_LOADED", {})  # as a new process

    def no_compiling(ir):
        raise AssertionError("compiled again although the machine code was on disk")

    monkeypatch.setattr(native, "_object_code", no_compiling)
    kernel, _ = native.native_kernel(cache / "kernels", digest, *fast._module.NATIVE)
    out = np.empty((300, 4))
    q, v = np.ascontiguousarray(q), np.ascontiguousarray(v)
    kernel(300, *(id(a) + native.DATA_OFFSET for a in (q, v, out)))
    np.testing.assert_array_equal(out.reshape(300, 2, 2), expected)


@pytest.mark.parametrize("damage", ["truncated", "flipped", "empty", "foreign"])
def test_a_damaged_machine_code_file_is_compiled_again(cache, monkeypatch, damage):
    matrix, groups = _matrix()
    fast = compile_matrix(matrix, groups, backend="numba", remember=False)
    digest = compile_module._source_digest(fast.source)
    path = native.machine_path(cache / "kernels", digest)
    good = path.read_bytes()
    bad = {"truncated": good[:len(good) // 2], "empty": b"",
           "flipped": good[:-100] + bytes([good[-100] ^ 0xFF]) + good[-99:],
           "foreign": b"\x7fELF" + good[4:]}[damage]
    path.write_bytes(bad)
    monkeypatch.setattr(native, "_LOADED", {})
    compiled = []
    real = native._object_code
    monkeypatch.setattr(native, "_object_code", lambda ir: compiled.append(ir) or real(ir))
    kernel, _ = native.native_kernel(cache / "kernels", digest, *fast._module.NATIVE)
    assert len(compiled) == 1
    assert native._read_object(path) is not None  # written again, intact
    q, v = _states(np.random.default_rng(13), 40)
    out = np.empty((40, 4))
    kernel(40, *(id(a) + native.DATA_OFFSET for a in (q, v, out)))
    np.testing.assert_array_equal(out.reshape(40, 2, 2), fast(q, v))


def test_native_entry_points_refuse_what_they_cannot_read(cache):
    matrix, groups = _matrix()
    fast = compile_matrix(matrix, groups, backend="numba")
    q, v = _states(np.random.default_rng(14), 12)
    with pytest.raises(TypeError):
        fast.kernel(q, v, np.empty((12, 4), dtype=np.float32))
    with pytest.raises(TypeError):
        fast.kernel(q, v, np.empty((12, 3)))
    with pytest.raises(ValueError):
        fast.kernel(q[:5], v, np.empty((12, 4)))
    out = np.empty((12, 4))
    fast.kernel(np.asfortranarray(q), v.tolist(), out)  # copied first
    np.testing.assert_array_equal(out.reshape(12, 2, 2), fast(q, v))
    np.testing.assert_array_equal(fast._single(q[7].copy(), v[7].copy()), fast(q, v)[7])
    for args in [(q[0, :2].copy(), v[0].copy()), (q[0].astype(np.float32), v[0].copy()),
                 (q[0].copy(), v[:2, 0].copy()), (q[:2, 0], v[0].copy()), (q[0].tolist(), v[0]),
                 (q[0].copy(),), (q[0].copy(), v[0].copy(), v[0].copy()),
                 (q[:1].copy(), v[0].copy()), (object(), v[0].copy()),
                 (q[0].astype(">f8"), v[0].copy()), (q[0].view(np.matrix), v[0].copy())]:
        with pytest.raises(TypeError):
            fast._single(*args)
    # the public call still takes any of these
    np.testing.assert_array_equal(fast(q[7].tolist(), v[7]), fast(q, v)[7])


def test_module_ir_holds_the_fastmath_flags_and_exact_constants():
    ir = native.module_ir("kx", (2,), [(0, 1)], [("_t0", "0.1*_a0_0 + _s0_1")], ["-_t0**3"])
    assert "fmul contract reassoc nsz arcp double" in ir
    assert "nnan" not in ir and "ninf" not in ir and " fast " not in ir
    assert "0x3FB999999999999A" in ir  # 0.1 to the last bit
    assert "call double @sin" in ir  # the libm fallback of large angles
