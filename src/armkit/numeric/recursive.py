r"""Recursive Newton–Euler dynamics of numeric chains: one routine for every model.

The chain description of a robot (``Robot.chain``, :mod:`armkit.model.chain`) becomes
plain arrays (:class:`ChainArrays`), and one generic NumPy routine, vectorized over the
batch, runs the recursive Newton–Euler
algorithm (Siciliano et al., Sec. 7.5; Featherstone's RNEA) over a batch of states:

* forward: each body's angular velocity and acceleration and its origin's linear
  acceleration, propagated parent -> joint frame (:math:`O_i`) -> moved frame (rotation
  about / shift along the axis) -> body frame (:math:`B_i`), gravity as a base
  acceleration :math:`-g`;
* backward: :math:`f_i = m_i a_{ci} + \sum f_{child}`,
  :math:`n_i = I_i\dot\omega_i + \omega_i\times I_i\omega_i + c_i\times m_i a_{ci} + \dots`,
  the joint torque :math:`u_i = a_i^T n_i` (revolute) or :math:`a_i^T f_i` (prismatic)
  about / along the axis.

So nothing is generated or compiled per model: ``u(q, dq, ddq)``, ``g(q)`` (zero
velocity and acceleration), ``c(q, dq)`` (zero acceleration, no gravity) and ``M(q)``
(column ``j``: unit acceleration of joint ``j``, no velocity, no gravity) are evaluated in
full double precision from the same numbers as the symbolic model.

With numba (the default backend ``"auto"``) the same algorithms run compiled, one
kernel for every model (:mod:`armkit.numeric.recursive_kernel`: RNEA for u, c, g, the
composite rigid body algorithm for M), compiled once per machine into numba's cache
(``NUMBA_CACHE_DIR``); large batches are split over one thread per core. The NumPy
routine here is the reference, and the route without numba (``backend="numpy"``).
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
import sympy as sp

from armkit.errors import ModelError


@dataclass(frozen=True, eq=False)
class ChainArrays:
    """A numeric chain as arrays (all float64; ``n`` joints).

    Attributes
    ----------
    prismatic : ndarray of bool, shape (n,)
    origin_R, after_R : ndarray, shape (n, 3, 3)
        Rotations of :math:`O_i` and :math:`B_i`.
    origin_p, after_p : ndarray, shape (n, 3)
        Translations of :math:`O_i` and :math:`B_i`.
    axis : ndarray, shape (n, 3)
        Unit joint axes in the joint frames.
    mass : ndarray, shape (n,)
    com : ndarray, shape (n, 3)
        Body COMs in the body frames.
    inertia : ndarray, shape (n, 3, 3)
        Inertia tensors at the COMs, body axes.
    gravity : ndarray, shape (3,)
    tool : ndarray, shape (4, 4)
        The tip frame in the last body frame.
    """

    prismatic: np.ndarray
    origin_R: np.ndarray
    origin_p: np.ndarray
    axis: np.ndarray
    after_R: np.ndarray
    after_p: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    gravity: np.ndarray
    tool: np.ndarray

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.mass)

    @staticmethod
    def of(robot) -> "ChainArrays":
        """Return the arrays of a robot with a chain description and numeric parameters.

        Raises
        ------
        ModelError
            Without a chain description, or when a parameter has no value.
        """
        if not robot.chain or len(robot.chain_bodies) != robot.n:
            raise ModelError("the recursive route needs a chain description (DH or URDF)")

        def numbers(value) -> np.ndarray:
            matrix = sp.Matrix(robot.numeric(sp.Matrix(value) if isinstance(
                value, sp.MatrixBase) else sp.Matrix([value])))
            try:
                return np.array(matrix.tolist(), dtype=float)
            except TypeError:
                raise ModelError(f"the chain needs numeric values for "
                                 f"{', '.join(sorted(map(str, matrix.free_symbols)))}") from None

        origins = [numbers(j.origin) for j in robot.chain]
        afters = [numbers(j.after) for j in robot.chain]
        axes = [numbers(j.axis).ravel() for j in robot.chain]
        bodies = robot.chain_bodies
        return ChainArrays(
            prismatic=np.array([j.joint == "P" for j in robot.chain]),
            origin_R=np.array([o[:3, :3] for o in origins]),
            origin_p=np.array([o[:3, 3] for o in origins]),
            axis=np.array([a / np.linalg.norm(a) for a in axes]),
            after_R=np.array([b[:3, :3] for b in afters]),
            after_p=np.array([b[:3, 3] for b in afters]),
            mass=np.array([numbers(b.mass)[0, 0] for b in bodies]),
            com=np.array([numbers(b.com).ravel() for b in bodies]),
            inertia=np.array([numbers(b.inertia) for b in bodies]),
            gravity=numbers(robot.gravity).ravel(), tool=numbers(robot.tool))


def _rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues' rotations about a unit axis, batched: shape ``angle.shape + (3, 3)``."""
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    c, s = np.cos(angle)[..., None, None], np.sin(angle)[..., None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _apply(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R v`` for batched or fixed rotations and batched vectors."""
    return np.einsum("...ij,...j->...i", R, v)


def _applyT(R: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R^T v``."""
    return np.einsum("...ji,...j->...i", R, v)


def _forward(arrays: ChainArrays, q, dq, ddq, base):
    """Forward pass: per body the force and moment about its origin, and its placement."""
    A = arrays
    batch = q.shape[0]
    w, dw = np.zeros((batch, 3)), np.zeros((batch, 3))
    acc = np.broadcast_to(-base, (batch, 3)).copy()
    forces, moments, placements = [], [], []
    for i in range(A.n):
        u, oR, op, aR, ap = A.axis[i], A.origin_R[i], A.origin_p[i], A.after_R[i], A.after_p[i]
        wJ, dwJ = _applyT(oR, w), _applyT(oR, dw)
        aJ = _applyT(oR, acc + np.cross(dw, op) + np.cross(w, np.cross(w, op)))
        if A.prismatic[i]:
            d = q[:, i, None] * u
            wM, dwM = wJ, dwJ
            aM = (aJ + np.cross(dwJ, d) + np.cross(wJ, np.cross(wJ, d))
                  + 2.0 * dq[:, i, None] * np.cross(wJ, u) + ddq[:, i, None] * u)
            Rm, pm = np.broadcast_to(np.eye(3), (batch, 3, 3)), d
        else:
            Rm = _rotation(u, q[:, i])
            wM = _applyT(Rm, wJ) + dq[:, i, None] * u
            dwM = _applyT(Rm, dwJ) + dq[:, i, None] * np.cross(_applyT(Rm, wJ), u) \
                + ddq[:, i, None] * u
            aM, pm = _applyT(Rm, aJ), np.zeros((batch, 3))
        w, dw = _applyT(aR, wM), _applyT(aR, dwM)
        acc = _applyT(aR, aM + np.cross(dwM, ap) + np.cross(wM, np.cross(wM, ap)))
        c, inertia = A.com[i], A.inertia[i]
        F = A.mass[i] * (acc + np.cross(dw, c) + np.cross(w, np.cross(w, c)))
        N = _apply(inertia, dw) + np.cross(w, _apply(inertia, w)) + np.cross(c, F)
        forces.append(F)
        moments.append(N)
        placements.append((oR @ Rm @ aR, op + _apply(oR, pm + _apply(Rm, ap))))
    return forces, moments, placements


def _rnea(arrays: ChainArrays, q, dq, ddq, base) -> np.ndarray:
    """Joint forces (batch, n) for states (batch, n) and base acceleration ``base`` (3,)."""
    A = arrays
    forces, moments, placements = _forward(A, q, dq, ddq, base)
    out = np.empty_like(q)
    f, m = np.zeros_like(forces[0]), np.zeros_like(forces[0])
    for i in range(A.n - 1, -1, -1):
        f, m = forces[i] + f, moments[i] + m
        fM = _apply(A.after_R[i], f)
        mM = _apply(A.after_R[i], m) + np.cross(A.after_p[i], fM)
        out[:, i] = (fM if A.prismatic[i] else mM) @ A.axis[i]
        R, p = placements[i]
        f = _apply(R, f)
        m = _apply(R, m) + np.cross(p, f)
    return out


_KERNELS: list = []
_PARALLEL_MIN_BATCH = 4096
"""Batches at least this large are split over one thread per core (the kernels release
the GIL), as in :mod:`armkit.numeric.compile`."""


def _kernels():
    """``(rnea_batch, crba_batch, rnea_one, crba_one)`` of the kernels, or None (no numba)."""
    if not _KERNELS:
        kernels = None
        if importlib.util.find_spec("numba") is not None:
            from armkit.numeric import recursive_kernel as k

            # compile (or load from numba's cache) the one signature every call uses, then
            # stop compiling: other types raise TypeError at once (see RecursiveDynamics._one)
            C = k.pack(np.zeros(1, bool), np.eye(3)[None], np.zeros((1, 3)),
                       np.eye(3)[:1], np.eye(3)[None], np.zeros((1, 3)), np.ones(1),
                       np.zeros((1, 3)), np.eye(3)[None], np.zeros(3))
            zero = np.zeros((1, 1))
            k.rnea_batch(C, zero, zero, zero, 1.0, np.empty((1, 1)))
            k.crba_batch(C, zero, np.empty((1, 1, 1)))
            k.rnea_one(C, zero[0], zero[0], zero[0], 1.0)
            k.crba_one(C, zero[0])
            kernels = (k.rnea_batch, k.crba_batch, k.rnea_one, k.crba_one)
            for kernel in kernels:
                kernel.disable_compile()
        _KERNELS.append(kernels)
    return _KERNELS[0]


def _flat(x, shape: tuple, n: int) -> np.ndarray:
    """``x`` broadcast to ``shape``, as a C-contiguous writable float64 (count, n) array."""
    a = np.asarray(x, dtype=float)
    if a.shape != shape:
        a = np.broadcast_to(a, shape)
    a = a.reshape(-1, n)
    if not (a.flags.c_contiguous and a.flags.writeable):
        a = np.array(a, order="C")
    return a


def _split(kernel, out: np.ndarray, *arrays) -> None:
    """Run ``kernel(C, *rows, out rows)`` over the batch, on every core when it is large."""
    count = out.shape[0]
    if count < _PARALLEL_MIN_BATCH:
        kernel(*arrays, out)
        return
    from armkit.numeric.compile import thread_pool

    C, *batched = arrays
    pool, workers = thread_pool()
    edges = np.linspace(0, count, workers + 1).astype(int)
    jobs = [pool.submit(kernel, C, *(a[i:j] if isinstance(a, np.ndarray) else a
                                     for a in batched), out[i:j])
            for i, j in zip(edges[:-1], edges[1:], strict=True)]
    for job in jobs:
        job.result()


@dataclass(frozen=True, eq=False)
class RecursiveDynamics:
    """Batched M(q), c(q, dq), g(q) and u(q, dq, ddq) of a numeric chain by RNEA.

    Every function takes arrays with last axis n (leading batch axes) and returns
    ``batch + (n,)`` or ``batch + (n, n)``.

    Attributes
    ----------
    arrays : ChainArrays
    backend : {"auto", "numba", "numpy"}
        ``"auto"``: the compiled kernels when numba is installed, else the NumPy routine;
        ``"numpy"``: the NumPy routine (the reference).
    """

    arrays: ChainArrays
    backend: Literal["auto", "numba", "numpy"] = "auto"

    @staticmethod
    def of(robot, backend: Literal["auto", "numba", "numpy"] = "auto") -> "RecursiveDynamics":
        """Return the recursive dynamics of ``robot`` (see :meth:`ChainArrays.of`)."""
        return RecursiveDynamics(ChainArrays.of(robot), backend)

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.arrays.n

    @cached_property
    def compiled(self) -> bool:
        """Whether the compiled kernels evaluate (numba installed, backend not ``"numpy"``)."""
        if self.backend not in ("auto", "numba", "numpy"):
            raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got "
                             f"{self.backend!r}")
        if self.backend == "numpy":
            return False
        if _kernels() is None:
            if self.backend == "numba":
                raise ModelError("backend 'numba' asked for, but numba is not installed")
            return False
        return True

    @cached_property
    def _constants(self) -> np.ndarray:
        from armkit.numeric.recursive_kernel import pack

        A = self.arrays
        return pack(A.prismatic, A.origin_R, A.origin_p, A.axis, A.after_R, A.after_p,
                    A.mass, A.com, A.inertia, A.gravity)

    @cached_property
    def _one(self):
        """``(rnea_one, crba_one, constants)``, or None: the one-state kernels.

        They take exactly 1-D, C-contiguous, writable float64 arrays and raise TypeError
        at once for anything else (they no longer compile), ValueError for a wrong length;
        the general path then takes the call.
        """
        return (*_kernels()[2:], self._constants) if self.compiled else None

    def _run(self, q, dq, ddq, gravity: bool) -> np.ndarray:
        one = self._one
        if one is not None:
            try:
                return one[0](one[2], q, dq, ddq, 1.0 if gravity else 0.0)
            except (TypeError, ValueError):
                pass
        q = np.asarray(q, dtype=float)
        shape = np.broadcast_shapes(q.shape, np.shape(dq), np.shape(ddq))
        if self.compiled:
            Q, V, A = (_flat(x, shape, self.n) for x in (q, dq, ddq))
            out = np.empty(Q.shape)
            _split(_kernels()[0], out, self._constants, Q, V, A, 1.0 if gravity else 0.0)
            return out.reshape(shape)
        Q, V, A = (np.broadcast_to(np.asarray(x, dtype=float), shape).reshape(-1, self.n)
                   for x in (q, dq, ddq))
        base = self.arrays.gravity if gravity else np.zeros(3)
        return _rnea(self.arrays, Q, V, A, base).reshape(shape)

    def u(self, q, dq, ddq) -> np.ndarray:
        """Inverse dynamics ``M ddq + c + g``."""
        return self._run(q, dq, ddq, True)

    def g(self, q) -> np.ndarray:
        """Gravity terms."""
        zero = np.zeros(np.shape(q))
        return self._run(q, zero, zero, True)

    def c(self, q, dq) -> np.ndarray:
        """Coriolis and centrifugal terms."""
        return self._run(q, dq, np.zeros(np.shape(q)), False)

    def M(self, q) -> np.ndarray:
        """Inertia matrix.

        Compiled: the composite rigid body algorithm (exactly symmetric). NumPy: column
        j is the forces of a unit acceleration of joint j, the forward pass run once per
        column on the batch stacked ``n`` times.
        """
        one = self._one
        if one is not None:
            try:  # one state, as in _run
                return one[1](one[2], q)
            except (TypeError, ValueError):
                pass
        n = self.n
        q = np.asarray(q, dtype=float)
        if self.compiled:
            Q = _flat(q, q.shape, n)
            out = np.empty((Q.shape[0], n, n))
            _split(_kernels()[1], out, self._constants, Q)
            return out.reshape(q.shape + (n,))
        flat = q.reshape(-1, n)
        count = flat.shape[0]
        stacked = np.tile(flat, (n, 1))
        unit = np.repeat(np.eye(n), count, axis=0)
        columns = _rnea(self.arrays, stacked, np.zeros_like(stacked), unit, np.zeros(3))
        M = columns.reshape(n, count, n).transpose(1, 2, 0)
        return M.reshape(q.shape + (n,))

    def jacobian(self, q) -> np.ndarray:
        r"""Geometric Jacobian of the tip, linear over angular velocity, base frame.

        Column k: :math:`(z_k \times (p - o_k), z_k)` (revolute) or :math:`(z_k, 0)`
        (prismatic), from the numeric forward kinematics; shape ``batch + (6, n)``.
        """
        q = np.asarray(q, dtype=float)
        A, n = self.arrays, self.n
        flat = q.reshape(-1, n)
        R = np.broadcast_to(np.eye(3), (flat.shape[0], 3, 3))
        p = np.zeros((flat.shape[0], 3))
        axes, points = [], []
        for i in range(n):
            p = p + _apply(R, A.origin_p[i])
            R = R @ A.origin_R[i]
            axes.append(_apply(R, A.axis[i]))
            points.append(p)
            if A.prismatic[i]:
                p = p + flat[:, i, None] * axes[-1]
            else:
                R = R @ _rotation(A.axis[i], flat[:, i])
            p = p + _apply(R, A.after_p[i])
            R = R @ A.after_R[i]
        tip = p + _apply(R, A.tool[:3, 3])
        J = np.zeros((flat.shape[0], 6, n))
        for k in range(n):
            if A.prismatic[k]:
                J[:, :3, k] = axes[k]
            else:
                J[:, :3, k] = np.cross(axes[k], tip - points[k])
                J[:, 3:, k] = axes[k]
        return J.reshape(q.shape[:-1] + (6, n))


__all__ = ["ChainArrays", "RecursiveDynamics"]
