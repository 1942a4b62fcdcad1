"""Sines and cosines of joint angles for the generated numba kernels (compiled once per machine).

``trig_columns(x, column, start, count, t, line)`` fills ``t[line, i], t[line + 1, i]`` with
the sine and cosine of ``x[start + i, column]``, branch-free, so LLVM vectorizes the loop
(Cody-Waite reduction by pi/2 and fdlibm's kernel polynomials, within 2 ulp of libm;
``|x| > 1e5``, inf and nan fall back to libm; one call per joint angle and block of states,
so a kernel has no array slices for numba to type);
``trig_one(v)`` returns ``(sin v, cos v)`` by the same arithmetic. Every generated kernel
calls these two (:mod:`armkit.numeric.compile`), so they are compiled, and kept in numba's
disk cache, once for all models instead of once per kernel. Importing this module needs
numba.
"""

from __future__ import annotations

import math

import numba
import numpy

_JIT = numba.njit(cache=True, nogil=True, fastmath={"contract"})


@_JIT
def trig_columns(x, column, start, count, t, line):  # pragma: no cover - compiled by numba
    """Fill ``t[line, i], t[line + 1, i]`` with the sine and cosine of ``x[start + i, column]``."""
    s = t[line]  # 1-D views: the loop vectorizes as over plain vectors
    c = t[line + 1]
    col = x[start:start + count, column]
    for i in range(count):
        v = col[i]
        k = math.floor(v * 0.6366197723675814 + 0.5)
        r = ((v - k * 1.57079632673412561417) - k * 6.07710050630396597660e-11
             - k * 2.02226624871116645580e-21)
        z = r * r
        sn = r + (z * r) * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03
             + z * (-1.98412698298579493134e-04 + z * (2.75573137070700676789e-06
             + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))))
        cs = 1.0 - (0.5 * z - (z * z) * (4.16666666666666019037e-02
             + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
             + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09
             + z * -1.13596475577881948265e-11))))))
        n = numpy.int64(k)
        a = cs if n & 1 else sn
        b = sn if n & 1 else cs
        s[i] = -a if n & 2 else a
        c[i] = -b if (n + 1) & 2 else b
    for i in range(count):
        v = col[i]
        if not abs(v) <= 1e5:
            s[i] = math.sin(v)
            c[i] = math.cos(v)


@_JIT
def trig_one(v):  # pragma: no cover - compiled by numba
    """Return ``(sin v, cos v)``."""
    if not abs(v) <= 1e5:
        return math.sin(v), math.cos(v)
    k = math.floor(v * 0.6366197723675814 + 0.5)
    r = ((v - k * 1.57079632673412561417) - k * 6.07710050630396597660e-11
         - k * 2.02226624871116645580e-21)
    z = r * r
    sn = r + (z * r) * (-1.66666666666666324348e-01 + z * (8.33333333332248946124e-03
         + z * (-1.98412698298579493134e-04 + z * (2.75573137070700676789e-06
         + z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))))
    cs = 1.0 - (0.5 * z - (z * z) * (4.16666666666666019037e-02
         + z * (-1.38888888888741095749e-03 + z * (2.48015872894767294178e-05
         + z * (-2.75573143513906633035e-07 + z * (2.08757232129817482790e-09
         + z * -1.13596475577881948265e-11))))))
    n = numpy.int64(k)
    a = cs if n & 1 else sn
    b = sn if n & 1 else cs
    return (-a if n & 2 else a), (-b if (n + 1) & 2 else b)


__all__ = ["trig_columns", "trig_one"]
