"""URDF arms beside Pinocchio loading the same file: batched M and u, per-call latency.

* UR5 (``robots/ur5.urdf``, 6 DOF): armkit's closed form compiled
  (:func:`armkit.numeric.evaluate.compile_dynamics`: Fourier sums, CSE, numba) against a
  Python loop over ``pin.crba`` / ``pin.rnea`` and ``pin.rneaInParallel`` on every core;
* Panda (``robots/panda.urdf``, 7 DOF, fingers locked): its closed form is over budget, so
  armkit's recursive route (:mod:`armkit.numeric.recursive`: compiled RNEA for u and the
  composite rigid body algorithm for M, one numba kernel for every chain) against the same
  anchors, and against the NumPy routine it replaces (vectorized over the batch), timed in
  the same run.

Both sides are checked to agree before they are timed; every anchor runs in the same
process and run.
"""

from __future__ import annotations

import importlib.util
import os
import time

import numpy as np

from armkit.bench.dynamics import best_of, row
from armkit.spec.builtin import BUILTIN_DIR


def _pinocchio_model(path, locked):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    ids = [model.getJointId(name) for name in locked]
    return pin.buildReducedModel(model, ids, pin.neutral(model)) if ids else model


def _anchors(model, Q, V, A, calls: int) -> dict:
    import pinocchio as pin

    data = model.createData()
    n = Q.shape[1]
    threads = os.cpu_count() or 1
    pool = pin.ModelPool(model, threads)
    QT, VT, AT = (np.asfortranarray(x.T) for x in (Q, V, A))
    tau = np.zeros((n, len(Q)), order="F")

    def crba_loop():
        for q in Q:
            pin.crba(model, data, q)

    def rnea_loop():
        for q, v, a in zip(Q, V, A, strict=True):
            pin.rnea(model, data, q, v, a)

    q0, v0, a0 = Q[0].copy(), V[0].copy(), A[0].copy()
    return dict(
        crba=best_of(crba_loop, 2), rnea=best_of(rnea_loop, 2),
        parallel=best_of(lambda: pin.rneaInParallel(threads, pool, QT, VT, AT, tau)),
        threads=threads,
        single_M=best_of(lambda: [pin.crba(model, data, q0) for _ in range(calls)]) / calls,
        single_u=best_of(lambda: [pin.rnea(model, data, q0, v0, a0)
                                  for _ in range(calls)]) / calls,
        M0=np.triu(pin.crba(model, data, q0)) + np.triu(pin.crba(model, data, q0), 1).T,
        u0=pin.rnea(model, data, q0, v0, a0).copy())


def _ours(M_fn, u_fn, Q, V, A, calls: int) -> dict:
    M_fn(Q), u_fn(Q, V, A)  # one untimed call each, as for the anchors
    q0, v0, a0 = Q[0].copy(), V[0].copy(), A[0].copy()
    return dict(M=best_of(lambda: M_fn(Q)), u=best_of(lambda: u_fn(Q, V, A)),
                single_M=best_of(lambda: [M_fn(q0) for _ in range(calls)]) / calls,
                single_u=best_of(lambda: [u_fn(q0, v0, a0) for _ in range(calls)]) / calls,
                M0=M_fn(q0), u0=u_fn(q0, v0, a0))


def _rows(label: str, route: str, ours: dict, theirs: dict | None, batch: int,
          setup: str) -> list[dict]:
    if theirs is None:
        skipped = "pinocchio is not installed"
        return [row(f"batched M(q), {label}, {batch} states", "pin.crba loop", ours["M"], None,
                    skipped),
                row(f"batched inverse dynamics, {label}, {batch} states", "pin.rnea loop",
                    ours["u"], None, skipped)]
    for key in ("M0", "u0"):  # the same model on both sides, or no timing
        scale = max(1.0, float(np.abs(theirs[key]).max()))
        if not np.abs(ours[key] - theirs[key]).max() <= 1e-9 * scale:
            raise AssertionError(f"{label}: {key} differs from Pinocchio's")
    rate = batch / 1e6
    return [
        row(f"batched M(q), {label}, {batch} states", "Python loop over pin.crba", ours["M"],
            theirs["crba"], f"{rate / ours['M']:.3g} M states/s vs "
            f"{rate / theirs['crba']:.3g} M/s; {route}; {setup}"),
        row(f"batched inverse dynamics, {label}, {batch} states", "Python loop over pin.rnea",
            ours["u"], theirs["rnea"], f"{rate / ours['u']:.3g} M states/s vs "
            f"{rate / theirs['rnea']:.3g} M/s"),
        row(f"batched inverse dynamics, {label}, {batch} states",
            f"pin.rneaInParallel ({theirs['threads']} threads)", ours["u"], theirs["parallel"],
            f"{rate / theirs['parallel']:.3g} M states/s (anchor)"),
        row(f"per-call latency M(q), {label}", "pin.crba per call", ours["single_M"],
            theirs["single_M"], f"ours {ours['single_M'] * 1e6:.3g} us vs "
            f"{theirs['single_M'] * 1e6:.3g} us"),
        row(f"per-call latency inverse dynamics, {label}", "pin.rnea per call",
            ours["single_u"], theirs["single_u"], f"ours {ours['single_u'] * 1e6:.3g} us vs "
            f"{theirs['single_u'] * 1e6:.3g} us"),
    ]


def _states(batch: int, n: int):
    rng = np.random.default_rng(0)
    return tuple(rng.uniform(-np.pi, np.pi, (batch, n)) for _ in range(3))


def ur5(quick: bool) -> list[dict]:
    """Time the UR5's compiled closed form beside Pinocchio."""
    from armkit.model.dynamics import derive_dynamics
    from armkit.model.urdf import read_urdf, urdf_robot
    from armkit.numeric.evaluate import compile_dynamics

    path = BUILTIN_DIR / "robots" / "ur5.urdf"
    chain = read_urdf(path, tip="tool0")
    start = time.perf_counter()
    eom = derive_dynamics(urdf_robot(chain))
    derived = time.perf_counter() - start
    fast = compile_dynamics(eom)
    batch = 20_000 if quick else 100_000
    Q, V, A = _states(batch, 6)
    M_fn, u_fn = fast.functions["M"], fast.u
    M_fn(Q[:8]), u_fn(Q[:8], V[:8], A[:8])  # compile (or load numba's disk cache)
    setup = (f"closed form derived in {derived:.1f} s, compiled/loaded in "
             f"{time.perf_counter() - start - derived:.1f} s")
    calls = 2_000 if quick else 20_000
    ours = _ours(M_fn, u_fn, Q, V, A, calls)
    theirs = _anchors(_pinocchio_model(path, chain.locked), Q, V, A, calls) if _has_pin() \
        else None
    route = f"closed form, {M_fn.compiler or M_fn.backend}, {M_fn.operations} ops after CSE"
    return _rows("UR5 (URDF)", route, ours, theirs, batch, setup)


def panda(quick: bool) -> list[dict]:
    """Time the Panda's recursive route beside Pinocchio and beside the NumPy routine."""
    from armkit.model.urdf import read_urdf, urdf_robot
    from armkit.numeric.recursive import RecursiveDynamics

    path = BUILTIN_DIR / "robots" / "panda.urdf"
    chain = read_urdf(path, tip="panda_hand")
    recursive = RecursiveDynamics.of(urdf_robot(chain))
    batch = 2_000 if quick else 10_000
    Q, V, A = _states(batch, 7)
    start, cpu = time.perf_counter(), time.process_time()
    recursive.M(Q[:2]), recursive.u(Q[:2], V[:2], A[:2])  # compile (or load numba's cache)
    if recursive.compiled:
        route = "recursive, compiled (RNEA; CRBA for M)"
        setup = (f"kernels compiled/loaded in {time.perf_counter() - start:.2f} s "
                 f"({time.process_time() - cpu:.2f} s CPU), once for every chain")
    else:
        route, setup = "recursive Newton-Euler, NumPy over the batch", "numba is not installed"
    calls = 2_000 if quick else 20_000
    ours = _ours(recursive.M, recursive.u, Q, V, A, calls)
    theirs = _anchors(_pinocchio_model(path, chain.locked), Q, V, A, calls) if _has_pin() \
        else None
    rows = _rows("Panda (URDF)", route, ours, theirs, batch, setup)
    if recursive.compiled:
        rows += _before(recursive, ours, Q, V, A, batch, 20 if quick else 100)
    return rows


def _before(recursive, ours: dict, Q, V, A, batch: int, calls: int) -> list[dict]:
    """Return the rows against the NumPy routine (the route before the kernels)."""
    from armkit.numeric.recursive import RecursiveDynamics

    numpy_route = RecursiveDynamics(recursive.arrays, "numpy")
    before = _ours(numpy_route.M, numpy_route.u, Q, V, A, calls)
    for key in ("M0", "u0"):
        scale = max(1.0, float(np.abs(before[key]).max()))
        if not np.abs(ours[key] - before[key]).max() <= 1e-12 * scale:
            raise AssertionError(f"Panda: {key} differs from the NumPy routine's")
    label, anchor = "Panda (URDF)", "the NumPy recursive routine (before)"
    return [
        row(f"batched M(q), {label}, {batch} states", anchor, ours["M"], before["M"],
            f"NumPy: {len(Q) / before['M'] / 1e6:.3g} M states/s"),
        row(f"batched inverse dynamics, {label}, {batch} states", anchor, ours["u"],
            before["u"], f"NumPy: {len(Q) / before['u'] / 1e6:.3g} M states/s"),
        row(f"per-call latency M(q), {label}", anchor, ours["single_M"], before["single_M"],
            f"NumPy {before['single_M'] * 1e6:.3g} us"),
        row(f"per-call latency inverse dynamics, {label}", anchor, ours["single_u"],
            before["single_u"], f"NumPy {before['single_u'] * 1e6:.3g} us"),
    ]


def _has_pin() -> bool:
    return importlib.util.find_spec("pinocchio") is not None


def benchmarks(quick: bool) -> list[dict]:
    """Every URDF benchmark (see the module docstring)."""
    return [*ur5(quick), *panda(quick)]
