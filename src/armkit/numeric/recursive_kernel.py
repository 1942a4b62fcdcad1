r"""numba kernels of the recursive dynamics (:mod:`armkit.numeric.recursive`), compiled once.

The same chain, in spatial-vector form (Featherstone, *Rigid Body Dynamics Algorithms*,
Ch. 5–6), each body's quantities in its own frame :math:`B_i`:

* the placement of :math:`B_i` in its parent, rotation :math:`E_i` and origin :math:`p_i`,
  is ``E0 + sin(q) E1 + (1 - cos(q)) E2`` and ``p0 + sin(q) p1 + (1 - cos(q)) p2`` for a
  revolute joint (Rodrigues' formula multiplied out with the fixed frames, :func:`pack`),
  ``E0`` and ``p0 + q p1`` for a prismatic one;
* the joint's motion subspace :math:`S_i = (s_\omega, s_v)` is constant in :math:`B_i`:
  :math:`(z, r \times z)` for a revolute joint (axis :math:`z` through the point
  :math:`r`), :math:`(0, z)` for a prismatic one;
* each body's spatial inertia is its mass :math:`m`, first moment :math:`h = m c` and
  rotational inertia :math:`J` about the origin of :math:`B_i`.

:func:`rnea_batch` is the recursive Newton–Euler algorithm (``u``; ``c`` and ``g`` with
zero acceleration / velocity and with or without gravity as a base acceleration),
:func:`crba_batch` the composite rigid body algorithm for ``M`` (one backward pass of
composite inertias, then each column by walking to the base: no ``n`` inverse-dynamics
calls). Plain loops over scalars, released GIL, no fast-math: the numbers agree with the
NumPy routine to round-off. One state is a batch of one.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# columns of the packed constants (one row per joint, see pack)
_E0, _E1, _E2, _P0, _P1, _P2, _SW, _SV, _M, _H, _J = 0, 9, 18, 27, 30, 33, 36, 39, 42, 43, 46
_PRISMATIC, _GRAVITY = 55, 56  # 1.0 for a prismatic joint; gravity in the first row
WIDTH = 59


def pack(prismatic, origin_R, origin_p, axis, after_R, after_p, mass, com, inertia, gravity):
    """Return the constants of the kernels, shape (n, WIDTH)."""
    n = len(mass)
    C = np.zeros((n, WIDTH))
    for i in range(n):
        oR, op, u, aR, ap = origin_R[i], origin_p[i], axis[i], after_R[i], after_p[i]
        K = np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])
        z = aR.T @ u  # the axis in the body frame (fixed by the joint's own motion)
        if prismatic[i]:
            C[i, _E0:_E1] = (oR @ aR).ravel()
            C[i, _P0:_P1] = op + oR @ ap
            C[i, _P1:_P2] = oR @ u
            C[i, _SV:_M] = z
            C[i, _PRISMATIC] = 1.0
        else:
            C[i, _E0:_E1] = (oR @ aR).ravel()
            C[i, _E1:_E2] = (oR @ K @ aR).ravel()
            C[i, _E2:_P0] = (oR @ K @ K @ aR).ravel()
            C[i, _P0:_P1] = op + oR @ ap
            C[i, _P1:_P2] = oR @ K @ ap
            C[i, _P2:_SW] = oR @ K @ K @ ap
            r = -(aR.T @ ap)  # the joint frame's origin (on the axis) in the body frame
            C[i, _SW:_SV] = z
            C[i, _SV:_M] = np.cross(r, z)
        c = com[i]
        C[i, _M] = mass[i]
        C[i, _H:_J] = mass[i] * c
        C[i, _J:_PRISMATIC] = (inertia[i] + mass[i] * (c @ c * np.eye(3)
                                                      - np.outer(c, c))).ravel()
    C[0, _GRAVITY:] = gravity
    return C


@numba.njit(cache=True, nogil=True)
def _placements(C, Q, b, E, p):  # pragma: no cover (compiled)
    """Fill ``E`` (n, 3, 3) and ``p`` (n, 3) for the state in row ``b`` of ``Q``."""
    for i in range(C.shape[0]):
        x = Q[b, i]
        if C[i, _PRISMATIC] != 0.0:
            for r in range(3):
                for k in range(3):
                    E[i, r, k] = C[i, _E0 + 3 * r + k]
                p[i, r] = C[i, _P0 + r] + x * C[i, _P1 + r]
        else:
            s = math.sin(x)
            v = 1.0 - math.cos(x)
            for r in range(3):
                for k in range(3):
                    j = 3 * r + k
                    E[i, r, k] = C[i, _E0 + j] + s * C[i, _E1 + j] + v * C[i, _E2 + j]
                p[i, r] = C[i, _P0 + r] + s * C[i, _P1 + r] + v * C[i, _P2 + r]


@numba.njit(cache=True, nogil=True, inline="always")
def _inertia_times(inertia, w0, w1, w2, v0, v1, v2):  # pragma: no cover (compiled)
    """Return the spatial force ``I (w, v) = (J w + h x v, m v - h x w)``.

    ``inertia`` is ``(m, h0, h1, h2, J00, J01, ..., J22)``: mass, first moment and
    rotational inertia about the frame's origin.
    """
    m, h0, h1, h2, j00, j01, j02, j10, j11, j12, j20, j21, j22 = inertia
    x0 = h1 * v2 - h2 * v1
    x1 = h2 * v0 - h0 * v2
    x2 = h0 * v1 - h1 * v0
    y0 = h1 * w2 - h2 * w1
    y1 = h2 * w0 - h0 * w2
    y2 = h0 * w1 - h1 * w0
    return (j00 * w0 + j01 * w1 + j02 * w2 + x0, j10 * w0 + j11 * w1 + j12 * w2 + x1,
            j20 * w0 + j21 * w1 + j22 * w2 + x2, m * v0 - y0, m * v1 - y1, m * v2 - y2)


@numba.njit(cache=True, nogil=True, inline="always")
def _to_parent(E, p, i, n0, n1, n2, f0, f1, f2):  # pragma: no cover (compiled)
    """Return the spatial force ``(n, f)`` of body ``i``'s origin in its parent's frame.

    ``f' = E f``, ``n' = E n + p x f'`` with the placement ``E``, ``p`` of body ``i``.
    """
    e00, e01, e02 = E[i, 0, 0], E[i, 0, 1], E[i, 0, 2]
    e10, e11, e12 = E[i, 1, 0], E[i, 1, 1], E[i, 1, 2]
    e20, e21, e22 = E[i, 2, 0], E[i, 2, 1], E[i, 2, 2]
    p0, p1, p2 = p[i, 0], p[i, 1], p[i, 2]
    x0 = e00 * f0 + e01 * f1 + e02 * f2
    x1 = e10 * f0 + e11 * f1 + e12 * f2
    x2 = e20 * f0 + e21 * f1 + e22 * f2
    y0 = p1 * x2 - p2 * x1
    y1 = p2 * x0 - p0 * x2
    y2 = p0 * x1 - p1 * x0
    return (e00 * n0 + e01 * n1 + e02 * n2 + y0, e10 * n0 + e11 * n1 + e12 * n2 + y1,
            e20 * n0 + e21 * n1 + e22 * n2 + y2, x0, x1, x2)


@numba.njit(cache=True, nogil=True)
def rnea_batch(C, Q, V, A, gravity, out):  # pragma: no cover (compiled)
    """Joint forces ``out`` (batch, n) of states ``Q, V, A`` (batch, n).

    The base accelerates by ``-gravity`` times the gravity of the constants (``gravity``
    is 1.0 or 0.0).
    """
    n = C.shape[0]
    E = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    F = np.empty((n, 6))
    g0, g1, g2 = (gravity * C[0, _GRAVITY], gravity * C[0, _GRAVITY + 1],
                  gravity * C[0, _GRAVITY + 2])
    for b in range(Q.shape[0]):
        _placements(C, Q, b, E, p)
        w0 = w1 = w2 = v0 = v1 = v2 = dw0 = dw1 = dw2 = 0.0
        dv0, dv1, dv2 = -g0, -g1, -g2
        for i in range(n):
            e00, e01, e02 = E[i, 0, 0], E[i, 0, 1], E[i, 0, 2]
            e10, e11, e12 = E[i, 1, 0], E[i, 1, 1], E[i, 1, 2]
            e20, e21, e22 = E[i, 2, 0], E[i, 2, 1], E[i, 2, 2]
            p0, p1, p2 = p[i, 0], p[i, 1], p[i, 2]
            # the parent's motion at this body's origin, in this body's axes (E^T (.))
            x0 = w1 * p2 - w2 * p1
            x1 = w2 * p0 - w0 * p2
            x2 = w0 * p1 - w1 * p0
            y0 = dw1 * p2 - dw2 * p1
            y1 = dw2 * p0 - dw0 * p2
            y2 = dw0 * p1 - dw1 * p0
            x0, x1, x2 = v0 + x0, v1 + x1, v2 + x2
            y0, y1, y2 = dv0 + y0, dv1 + y1, dv2 + y2
            a0 = e00 * w0 + e10 * w1 + e20 * w2
            a1 = e01 * w0 + e11 * w1 + e21 * w2
            a2 = e02 * w0 + e12 * w1 + e22 * w2
            c0 = e00 * dw0 + e10 * dw1 + e20 * dw2
            c1 = e01 * dw0 + e11 * dw1 + e21 * dw2
            c2 = e02 * dw0 + e12 * dw1 + e22 * dw2
            v0 = e00 * x0 + e10 * x1 + e20 * x2
            v1 = e01 * x0 + e11 * x1 + e21 * x2
            v2 = e02 * x0 + e12 * x1 + e22 * x2
            dv0 = e00 * y0 + e10 * y1 + e20 * y2
            dv1 = e01 * y0 + e11 * y1 + e21 * y2
            dv2 = e02 * y0 + e12 * y1 + e22 * y2
            # the joint: v = X v_parent + S qd, a = X a_parent + S qdd + v x S qd
            s0, s1, s2 = C[i, _SW], C[i, _SW + 1], C[i, _SW + 2]
            t0, t1, t2 = C[i, _SV], C[i, _SV + 1], C[i, _SV + 2]
            qd, qdd = V[b, i], A[b, i]
            w0, w1, w2 = a0 + s0 * qd, a1 + s1 * qd, a2 + s2 * qd
            v0, v1, v2 = v0 + t0 * qd, v1 + t1 * qd, v2 + t2 * qd
            e0 = w1 * s2 - w2 * s1
            e1 = w2 * s0 - w0 * s2
            e2 = w0 * s1 - w1 * s0
            k0 = w1 * t2 - w2 * t1
            k1 = w2 * t0 - w0 * t2
            k2 = w0 * t1 - w1 * t0
            l0 = v1 * s2 - v2 * s1
            l1 = v2 * s0 - v0 * s2
            l2 = v0 * s1 - v1 * s0
            dw0 = c0 + s0 * qdd + e0 * qd
            dw1 = c1 + s1 * qdd + e1 * qd
            dw2 = c2 + s2 * qdd + e2 * qd
            dv0 = dv0 + t0 * qdd + (k0 + l0) * qd
            dv1 = dv1 + t1 * qdd + (k1 + l1) * qd
            dv2 = dv2 + t2 * qdd + (k2 + l2) * qd
            # f = I a + v x* (I v)
            inertia = (C[i, _M], C[i, _H], C[i, _H + 1], C[i, _H + 2],
                       C[i, _J], C[i, _J + 1], C[i, _J + 2], C[i, _J + 3], C[i, _J + 4],
                       C[i, _J + 5], C[i, _J + 6], C[i, _J + 7], C[i, _J + 8])
            an0, an1, an2, af0, af1, af2 = _inertia_times(inertia, w0, w1, w2, v0, v1, v2)
            n0, n1, n2, f0, f1, f2 = _inertia_times(inertia, dw0, dw1, dw2, dv0, dv1, dv2)
            x0 = w1 * an2 - w2 * an1
            x1 = w2 * an0 - w0 * an2
            x2 = w0 * an1 - w1 * an0
            y0 = v1 * af2 - v2 * af1
            y1 = v2 * af0 - v0 * af2
            y2 = v0 * af1 - v1 * af0
            F[i, 0], F[i, 1], F[i, 2] = n0 + x0 + y0, n1 + x1 + y1, n2 + x2 + y2
            x0 = w1 * af2 - w2 * af1
            x1 = w2 * af0 - w0 * af2
            x2 = w0 * af1 - w1 * af0
            F[i, 3], F[i, 4], F[i, 5] = f0 + x0, f1 + x1, f2 + x2
        # backward: each body's force plus its children's, projected on the joint
        n0 = n1 = n2 = f0 = f1 = f2 = 0.0
        for i in range(n - 1, -1, -1):
            n0, n1, n2 = F[i, 0] + n0, F[i, 1] + n1, F[i, 2] + n2
            f0, f1, f2 = F[i, 3] + f0, F[i, 4] + f1, F[i, 5] + f2
            out[b, i] = (C[i, _SW] * n0 + C[i, _SW + 1] * n1 + C[i, _SW + 2] * n2
                         + C[i, _SV] * f0 + C[i, _SV + 1] * f1 + C[i, _SV + 2] * f2)
            n0, n1, n2, f0, f1, f2 = _to_parent(E, p, i, n0, n1, n2, f0, f1, f2)


@numba.njit(cache=True, nogil=True)
def crba_batch(C, Q, out):  # pragma: no cover (compiled)
    """Inertia matrices ``out`` (batch, n, n) of the states ``Q`` (batch, n)."""
    n = C.shape[0]
    E = np.empty((n, 3, 3))
    p = np.empty((n, 3))
    mass = np.empty(n)
    h = np.empty((n, 3))
    J = np.empty((n, 3, 3))
    d = np.empty(3)
    x = np.empty(3)
    for b in range(Q.shape[0]):
        _placements(C, Q, b, E, p)
        for i in range(n):
            mass[i] = C[i, _M]
            for r in range(3):
                h[i, r] = C[i, _H + r]
                for k in range(3):
                    J[i, r, k] = C[i, _J + 3 * r + k]
        # composite inertias, each moved into its parent's frame: rotate, then shift the origin
        for i in range(n - 1, 0, -1):
            m = mass[i]
            for r in range(3):
                d[r] = p[i, r]
                x[r] = E[i, r, 0] * h[i, 0] + E[i, r, 1] * h[i, 1] + E[i, r, 2] * h[i, 2]
            diag = 2.0 * (x[0] * d[0] + x[1] * d[1] + x[2] * d[2]) + m * (
                d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
            for r in range(3):  # E J E^T, then the parallel-axis shift by d
                for k in range(3):
                    s = 0.0
                    for a in range(3):
                        s += E[i, r, a] * (J[i, a, 0] * E[i, k, 0] + J[i, a, 1] * E[i, k, 1]
                                           + J[i, a, 2] * E[i, k, 2])
                    J[i - 1, r, k] += s - (x[r] * d[k] + d[r] * x[k] + m * d[r] * d[k])
                J[i - 1, r, r] += diag
                h[i - 1, r] += x[r] + m * d[r]
            mass[i - 1] += m
        for i in range(n):
            s0, s1, s2 = C[i, _SW], C[i, _SW + 1], C[i, _SW + 2]
            t0, t1, t2 = C[i, _SV], C[i, _SV + 1], C[i, _SV + 2]
            composite = (mass[i], h[i, 0], h[i, 1], h[i, 2], J[i, 0, 0], J[i, 0, 1],
                         J[i, 0, 2], J[i, 1, 0], J[i, 1, 1], J[i, 1, 2], J[i, 2, 0],
                         J[i, 2, 1], J[i, 2, 2])
            n0, n1, n2, f0, f1, f2 = _inertia_times(composite, s0, s1, s2, t0, t1, t2)
            out[b, i, i] = s0 * n0 + s1 * n1 + s2 * n2 + t0 * f0 + t1 * f1 + t2 * f2
            for j in range(i, 0, -1):  # carry the force to the base, one joint at a time
                n0, n1, n2, f0, f1, f2 = _to_parent(E, p, j, n0, n1, n2, f0, f1, f2)
                k = j - 1
                value = (C[k, _SW] * n0 + C[k, _SW + 1] * n1 + C[k, _SW + 2] * n2
                         + C[k, _SV] * f0 + C[k, _SV + 1] * f1 + C[k, _SV + 2] * f2)
                out[b, i, k] = value
                out[b, k, i] = value


@numba.njit(cache=True, nogil=True)
def rnea_one(C, q, dq, ddq, gravity):  # pragma: no cover (compiled)
    """One state: ``q, dq, ddq`` of shape (n,); returns the joint forces (n,)."""
    n = C.shape[0]
    if q.shape[0] != n or dq.shape[0] != n or ddq.shape[0] != n:
        raise ValueError("a state of the wrong length")
    out = np.empty((1, n))
    rnea_batch(C, q.reshape((1, n)), dq.reshape((1, n)), ddq.reshape((1, n)), gravity, out)
    return out[0]


@numba.njit(cache=True, nogil=True)
def crba_one(C, q):  # pragma: no cover (compiled)
    """One state: ``q`` of shape (n,); returns the inertia matrix (n, n)."""
    n = C.shape[0]
    if q.shape[0] != n:
        raise ValueError("a state of the wrong length")
    out = np.empty((1, n, n))
    crba_batch(C, q.reshape((1, n)), out)
    return out[0]
