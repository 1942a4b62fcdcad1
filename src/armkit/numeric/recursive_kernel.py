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


@numba.njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):  # pragma: no cover (compiled)
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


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
            # the parent's motion at this body's origin, in this body's axes (E^T (.))
            x0, x1, x2 = _cross(w0, w1, w2, p[i, 0], p[i, 1], p[i, 2])
            y0, y1, y2 = _cross(dw0, dw1, dw2, p[i, 0], p[i, 1], p[i, 2])
            x0, x1, x2 = v0 + x0, v1 + x1, v2 + x2
            y0, y1, y2 = dv0 + y0, dv1 + y1, dv2 + y2
            a0 = E[i, 0, 0] * w0 + E[i, 1, 0] * w1 + E[i, 2, 0] * w2
            a1 = E[i, 0, 1] * w0 + E[i, 1, 1] * w1 + E[i, 2, 1] * w2
            a2 = E[i, 0, 2] * w0 + E[i, 1, 2] * w1 + E[i, 2, 2] * w2
            c0 = E[i, 0, 0] * dw0 + E[i, 1, 0] * dw1 + E[i, 2, 0] * dw2
            c1 = E[i, 0, 1] * dw0 + E[i, 1, 1] * dw1 + E[i, 2, 1] * dw2
            c2 = E[i, 0, 2] * dw0 + E[i, 1, 2] * dw1 + E[i, 2, 2] * dw2
            v0 = E[i, 0, 0] * x0 + E[i, 1, 0] * x1 + E[i, 2, 0] * x2
            v1 = E[i, 0, 1] * x0 + E[i, 1, 1] * x1 + E[i, 2, 1] * x2
            v2 = E[i, 0, 2] * x0 + E[i, 1, 2] * x1 + E[i, 2, 2] * x2
            dv0 = E[i, 0, 0] * y0 + E[i, 1, 0] * y1 + E[i, 2, 0] * y2
            dv1 = E[i, 0, 1] * y0 + E[i, 1, 1] * y1 + E[i, 2, 1] * y2
            dv2 = E[i, 0, 2] * y0 + E[i, 1, 2] * y1 + E[i, 2, 2] * y2
            # the joint: v = X v_parent + S qd, a = X a_parent + S qdd + v x S qd
            s0, s1, s2 = C[i, _SW], C[i, _SW + 1], C[i, _SW + 2]
            t0, t1, t2 = C[i, _SV], C[i, _SV + 1], C[i, _SV + 2]
            qd, qdd = V[b, i], A[b, i]
            w0, w1, w2 = a0 + s0 * qd, a1 + s1 * qd, a2 + s2 * qd
            v0, v1, v2 = v0 + t0 * qd, v1 + t1 * qd, v2 + t2 * qd
            e0, e1, e2 = _cross(w0, w1, w2, s0, s1, s2)
            k0, k1, k2 = _cross(w0, w1, w2, t0, t1, t2)
            l0, l1, l2 = _cross(v0, v1, v2, s0, s1, s2)
            dw0 = c0 + s0 * qdd + e0 * qd
            dw1 = c1 + s1 * qdd + e1 * qd
            dw2 = c2 + s2 * qdd + e2 * qd
            dv0 = dv0 + t0 * qdd + (k0 + l0) * qd
            dv1 = dv1 + t1 * qdd + (k1 + l1) * qd
            dv2 = dv2 + t2 * qdd + (k2 + l2) * qd
            # f = I a + v x* (I v), I x = (J x_w + h x x_v, m x_v - h x x_w)
            m, h0, h1, h2 = C[i, _M], C[i, _H], C[i, _H + 1], C[i, _H + 2]
            j = _J
            x0, x1, x2 = _cross(h0, h1, h2, v0, v1, v2)
            y0, y1, y2 = _cross(h0, h1, h2, w0, w1, w2)
            an0 = C[i, j] * w0 + C[i, j + 1] * w1 + C[i, j + 2] * w2 + x0
            an1 = C[i, j + 3] * w0 + C[i, j + 4] * w1 + C[i, j + 5] * w2 + x1
            an2 = C[i, j + 6] * w0 + C[i, j + 7] * w1 + C[i, j + 8] * w2 + x2
            af0, af1, af2 = m * v0 - y0, m * v1 - y1, m * v2 - y2
            x0, x1, x2 = _cross(h0, h1, h2, dv0, dv1, dv2)
            y0, y1, y2 = _cross(h0, h1, h2, dw0, dw1, dw2)
            n0 = C[i, j] * dw0 + C[i, j + 1] * dw1 + C[i, j + 2] * dw2 + x0
            n1 = C[i, j + 3] * dw0 + C[i, j + 4] * dw1 + C[i, j + 5] * dw2 + x1
            n2 = C[i, j + 6] * dw0 + C[i, j + 7] * dw1 + C[i, j + 8] * dw2 + x2
            f0, f1, f2 = m * dv0 - y0, m * dv1 - y1, m * dv2 - y2
            x0, x1, x2 = _cross(w0, w1, w2, an0, an1, an2)
            y0, y1, y2 = _cross(v0, v1, v2, af0, af1, af2)
            F[i, 0], F[i, 1], F[i, 2] = n0 + x0 + y0, n1 + x1 + y1, n2 + x2 + y2
            x0, x1, x2 = _cross(w0, w1, w2, af0, af1, af2)
            F[i, 3], F[i, 4], F[i, 5] = f0 + x0, f1 + x1, f2 + x2
        # backward: each body's force plus its children's, projected on the joint
        n0 = n1 = n2 = f0 = f1 = f2 = 0.0
        for i in range(n - 1, -1, -1):
            n0, n1, n2 = F[i, 0] + n0, F[i, 1] + n1, F[i, 2] + n2
            f0, f1, f2 = F[i, 3] + f0, F[i, 4] + f1, F[i, 5] + f2
            out[b, i] = (C[i, _SW] * n0 + C[i, _SW + 1] * n1 + C[i, _SW + 2] * n2
                         + C[i, _SV] * f0 + C[i, _SV + 1] * f1 + C[i, _SV + 2] * f2)
            x0 = E[i, 0, 0] * f0 + E[i, 0, 1] * f1 + E[i, 0, 2] * f2
            x1 = E[i, 1, 0] * f0 + E[i, 1, 1] * f1 + E[i, 1, 2] * f2
            x2 = E[i, 2, 0] * f0 + E[i, 2, 1] * f1 + E[i, 2, 2] * f2
            y0, y1, y2 = _cross(p[i, 0], p[i, 1], p[i, 2], x0, x1, x2)
            a0 = E[i, 0, 0] * n0 + E[i, 0, 1] * n1 + E[i, 0, 2] * n2 + y0
            a1 = E[i, 1, 0] * n0 + E[i, 1, 1] * n1 + E[i, 1, 2] * n2 + y1
            a2 = E[i, 2, 0] * n0 + E[i, 2, 1] * n1 + E[i, 2, 2] * n2 + y2
            n0, n1, n2, f0, f1, f2 = a0, a1, a2, x0, x1, x2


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
            m = mass[i]
            x0, x1, x2 = _cross(h[i, 0], h[i, 1], h[i, 2], t0, t1, t2)
            y0, y1, y2 = _cross(h[i, 0], h[i, 1], h[i, 2], s0, s1, s2)
            n0 = J[i, 0, 0] * s0 + J[i, 0, 1] * s1 + J[i, 0, 2] * s2 + x0
            n1 = J[i, 1, 0] * s0 + J[i, 1, 1] * s1 + J[i, 1, 2] * s2 + x1
            n2 = J[i, 2, 0] * s0 + J[i, 2, 1] * s1 + J[i, 2, 2] * s2 + x2
            f0, f1, f2 = m * t0 - y0, m * t1 - y1, m * t2 - y2
            out[b, i, i] = s0 * n0 + s1 * n1 + s2 * n2 + t0 * f0 + t1 * f1 + t2 * f2
            for j in range(i, 0, -1):  # carry the force to the base, one joint at a time
                x0 = E[j, 0, 0] * f0 + E[j, 0, 1] * f1 + E[j, 0, 2] * f2
                x1 = E[j, 1, 0] * f0 + E[j, 1, 1] * f1 + E[j, 1, 2] * f2
                x2 = E[j, 2, 0] * f0 + E[j, 2, 1] * f1 + E[j, 2, 2] * f2
                y0, y1, y2 = _cross(p[j, 0], p[j, 1], p[j, 2], x0, x1, x2)
                a0 = E[j, 0, 0] * n0 + E[j, 0, 1] * n1 + E[j, 0, 2] * n2 + y0
                a1 = E[j, 1, 0] * n0 + E[j, 1, 1] * n1 + E[j, 1, 2] * n2 + y1
                a2 = E[j, 2, 0] * n0 + E[j, 2, 1] * n1 + E[j, 2, 2] * n2 + y2
                n0, n1, n2, f0, f1, f2 = a0, a1, a2, x0, x1, x2
                k = j - 1
                value = (C[k, _SW] * n0 + C[k, _SW + 1] * n1 + C[k, _SW + 2] * n2
                         + C[k, _SV] * f0 + C[k, _SV + 1] * f1 + C[k, _SV + 2] * f2)
                out[b, i, k] = value
                out[b, k, i] = value
