"""Dynamics benchmarks beside their anchors (``docs/performance.md``).

* symbolic planar nR: :func:`armkit.model.derive_dynamics` vs ``sympy.physics.mechanics``
  (Kane and Lagrange) followed by ``trigsimp`` of the mass matrix and forcing vector;
* symbolic Puma 560 (numeric parameters): the Fourier route vs a plain recursive
  Newton–Euler expansion (time and operation count);
* batched M(q) and inverse dynamics over 10^5 states vs a Python loop over Pinocchio's
  ``crba``/``rnea`` and ``rneaInParallel`` on every core; per-call latency.

Each anchor runs in the same process and run as armkit's side, except the
``sympy.physics.mechanics`` anchors, which run in a child process with a time limit: a
run that hits the limit is reported with ``anchor_s`` equal to the limit and says so (the
speedup is then a lower bound). Missing anchors are reported as skipped.
"""

from __future__ import annotations

import importlib.util
import multiprocessing
import time
from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.model.robot import DHLink, PlanarLink, dh_chain, planar_chain

# Puma 560, standard DH (Corke's mdl_puma560; inertial data of Armstrong, Khatib and Burdick
# 1986). Link 1's mass is a placeholder (its COM lies on axis 1, so it never acts); link
# 1's Ixx, Izz (inactive) and link 3's Izz are raised to satisfy the triangle inequality.
PUMA_A = (0, 0.4318, 0.0203, 0, 0, 0)
PUMA_D = (0, 0, 0.15005, 0.4318, 0, 0)
PUMA_ALPHA_HALF_PI = (1, 0, -1, 1, -1, 0)
PUMA_MASS = (1.0, 17.4, 4.8, 0.82, 0.34, 0.09)
PUMA_COM = ((0, 0, 0), (-0.3638, 0.006, 0.2275), (-0.0203, -0.0141, 0.070), (0, 0.019, 0),
            (0, 0, 0), (0, 0, 0.032))
PUMA_INERTIA = ((0.2, 0.35, 0.2), (0.13, 0.524, 0.539), (0.066, 0.086, 0.0215),
                (1.8e-3, 1.3e-3, 1.8e-3), (0.3e-3, 0.4e-3, 0.3e-3), (0.15e-3, 0.15e-3, 0.04e-3))


def puma560_links() -> list[DHLink]:
    """Return the Puma 560 DH rows with inertial data (numbers only)."""
    return [DHLink("R", sp.Float(PUMA_A[i]), PUMA_ALPHA_HALF_PI[i] * sp.pi / 2,
                   sp.Float(PUMA_D[i]), 0, sp.Float(PUMA_MASS[i]),
                   tuple(sp.Float(c) for c in PUMA_COM[i]),
                   sp.diag(*[sp.Float(x) for x in PUMA_INERTIA[i]])) for i in range(6)]


def puma560():
    """Build the Puma 560 as an armkit robot (gravity -9.81 z)."""
    return dh_chain(puma560_links(), gravity=(0, 0, -9.81), name="Puma 560")


def planar_arm(n: int):
    """Build a planar nR arm with symbolic lengths, COM distances, masses and inertias."""
    links = [PlanarLink("R", *sp.symbols(f"l{i} d{i} m{i} I{i}", positive=True))
             for i in range(1, n + 1)]
    return planar_chain(links, gravity=(0, -sp.Symbol("g0")), name=f"planar {n}R")


def puma560_pinocchio():
    """Build the same Puma 560 in Pinocchio (one RZ joint per DH row)."""
    import pinocchio as pin

    def rx(angle):
        c, s = np.cos(angle), np.sin(angle)
        return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])

    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -9.81])
    parent, placement = 0, pin.SE3.Identity()
    for i in range(6):
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        fixed = pin.SE3(rx(PUMA_ALPHA_HALF_PI[i] * np.pi / 2),
                        np.array([PUMA_A[i], 0.0, PUMA_D[i]]))
        model.appendBodyToJoint(parent, pin.Inertia(PUMA_MASS[i], np.array(PUMA_COM[i]),
                                                    np.diag(PUMA_INERTIA[i])), fixed)
        placement = fixed
    return model


# ------------------------------------------------------------------------------------------
# timing helpers
# ------------------------------------------------------------------------------------------
def best_of(function, repeats: int = 3) -> float:
    """Return the smallest wall time [s] of ``repeats`` calls."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return float(best)


def row(name, anchor, ours_s, anchor_s, detail, *, lower_bound=False) -> dict:
    """Make a result record; ``speedup = anchor_s / ours_s`` (None without an anchor)."""
    speedup = None if anchor_s is None or not ours_s else anchor_s / ours_s
    if lower_bound:
        detail = f"{detail}; anchor stopped at its time limit: speedup is a lower bound"
    return {"name": name, "anchor": anchor, "ours_s": ours_s, "anchor_s": anchor_s,
            "speedup": speedup, "detail": detail}


def _has(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def fresh_sympy() -> None:
    """Clear SymPy's cache and armkit's factoring caches (a derivation timed from cold)."""
    from sympy.core.cache import clear_cache

    from armkit.symbolic.factor import clear_factor_caches
    clear_cache()
    clear_factor_caches()


# ------------------------------------------------------------------------------------------
# symbolic derivation
# ------------------------------------------------------------------------------------------
def mechanics_anchor(n: int, method: str) -> tuple[float, int]:
    """``sympy.physics.mechanics`` on the planar nR, then ``trigsimp``: (seconds, ops of M)."""
    import sympy.physics.mechanics as me

    fresh_sympy()
    start = time.perf_counter()
    q, u = me.dynamicsymbols(f"q1:{n + 1}"), me.dynamicsymbols(f"u1:{n + 1}")
    N, origin = me.ReferenceFrame("N"), me.Point("O")
    origin.set_vel(N, 0)
    frame, bodies, loads = N, [], []
    for i in range(n):
        length, d, m, inertia = sp.symbols(f"l{i + 1} d{i + 1} m{i + 1} I{i + 1}",
                                           positive=True)
        A = me.ReferenceFrame(f"A{i + 1}")
        A.orient_axis(frame, frame.z, q[i])
        rate = u[i] if method == "Kane" else q[i].diff()
        A.set_ang_vel(frame, rate * frame.z)
        com = origin.locatenew(f"P{i + 1}", d * A.x)
        com.v2pt_theory(origin, N, A)
        end = origin.locatenew(f"E{i + 1}", length * A.x)
        end.v2pt_theory(origin, N, A)
        bodies.append(me.RigidBody(f"B{i + 1}", com, A, m, (me.inertia(A, 0, 0, inertia), com)))
        loads.append((com, -m * sp.Symbol("g0") * N.y))
        frame, origin = A, end
    if method == "Kane":
        kane = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=[q[i].diff() - u[i] for i in range(n)])
        kane.kanes_equations(bodies, loads)
        M, forcing = kane.mass_matrix, kane.forcing
    else:
        lagrange = me.LagrangesMethod(me.Lagrangian(N, *bodies), q, forcelist=loads, frame=N)
        lagrange.form_lagranges_equations()
        M, forcing = lagrange.mass_matrix, lagrange.forcing
    M, forcing = M.applyfunc(sp.trigsimp), forcing.applyfunc(sp.trigsimp)
    seconds = time.perf_counter() - start
    return seconds, int(sp.count_ops(as_plain_symbols(M)))


def as_plain_symbols(expr):
    """Replace every dynamic symbol ``q1(t)`` in ``expr`` by a plain symbol ``q1``.

    Then ``count_ops`` counts ``cos(q1(t))`` as one operation, as it does armkit's
    ``cos(q1)`` (counted as is, each ``q1(t)`` would add one operation to the anchor).
    """
    applied = expr.atoms(sp.core.function.AppliedUndef)
    return expr.xreplace({f: sp.Symbol(f.func.__name__, real=True) for f in applied})


def run_limited(function, args, limit: float):
    """``function(*args)`` in a child process (spawn); None when it exceeds ``limit`` seconds.

    An exception in the child is raised here.
    """
    context = multiprocessing.get_context("spawn")
    with context.Pool(1) as pool:
        job = pool.apply_async(function, args)
        try:
            return job.get(timeout=limit)
        except multiprocessing.TimeoutError:
            pool.terminate()
            return None


def symbolic_planar(quick: bool) -> list[dict]:
    """Planar nR derivation vs sympy.physics.mechanics + trigsimp."""
    rows = []
    sizes = (2, 3) if quick else (2, 3, 4, 5, 6)
    limit = 60.0 if quick else 300.0
    from armkit.model.dynamics import derive_dynamics

    for n in sizes:
        robot = planar_arm(n)

        def ours(robot=robot):
            fresh_sympy()
            return derive_dynamics.__wrapped__(robot)

        ours_s = best_of(ours, 3 if n <= 4 else 1)
        ops = int(sp.count_ops(ours().M))
        for method in ("Kane", "Lagrange"):
            name = f"symbolic M, c, g: planar {n}R"
            anchor = f"sympy.physics.mechanics {method} + trigsimp"
            result = run_limited(mechanics_anchor, (n, method), limit)
            if result is None:
                rows.append(row(name, anchor, ours_s, limit, f"ops(M): ours {ops}",
                                lower_bound=True))
            else:
                seconds, their_ops = result
                rows.append(row(name, anchor, ours_s, seconds,
                                f"ops(M): ours {ops}, anchor {their_ops}"))
    return rows


def rne_expansion(links, gravity) -> sp.Matrix:
    """Expand the joint torques by a plain symbolic recursive Newton–Euler pass.

    Siciliano et al., Sec. 7.5, quantities in frame i; no simplification.
    """
    from armkit.model.robot import dh_transform
    from armkit.model.symbols import joint_symbols

    n = len(links)
    q, dq, ddq = joint_symbols(n)
    z = sp.Matrix([0, 0, 1])
    w, dw, a = sp.zeros(3, 1), sp.zeros(3, 1), -sp.Matrix(gravity)
    rotations, offsets, ws, dws, acs = [], [], [], [], []
    for i, link in enumerate(links):
        A = dh_transform(link.a, link.alpha, link.d, q[i])
        R = A[:3, :3]
        p = R.T * A[:3, 3]
        w_new = R.T * (w + dq[i] * z)
        dw_new = R.T * (dw + ddq[i] * z + dq[i] * w.cross(z))
        a = R.T * a + dw_new.cross(p) + w_new.cross(w_new.cross(p))
        com = sp.Matrix(link.com)
        acs.append(a + dw_new.cross(com) + w_new.cross(w_new.cross(com)))
        rotations.append(R)
        offsets.append(p)
        ws.append(w_new)
        dws.append(dw_new)
        w, dw = w_new, dw_new
    f, mu, tau = sp.zeros(3, 1), sp.zeros(3, 1), [0] * n
    for i in reversed(range(n)):
        link, com, inertia = links[i], sp.Matrix(links[i].com), sp.Matrix(links[i].inertia)
        f_next = rotations[i + 1] * f if i + 1 < n else sp.zeros(3, 1)
        mu_next = rotations[i + 1] * mu if i + 1 < n else sp.zeros(3, 1)
        f = f_next + link.mass * acs[i]
        mu = (-f.cross(offsets[i] + com) + mu_next + f_next.cross(com) + inertia * dws[i]
              + ws[i].cross(inertia * ws[i]))
        tau[i] = (mu.T * (rotations[i].T * z))[0, 0]
    return sp.Matrix(tau)


def symbolic_puma(quick: bool) -> list[dict]:
    """Puma 560 with numeric parameters vs a plain RNE expansion."""
    from armkit.model.dynamics import derive_dynamics

    robot = puma560()

    def ours():
        fresh_sympy()
        return derive_dynamics.__wrapped__(robot)

    ours_s = best_of(ours, 1)
    eom = ours()
    ops_M, ops_u = int(sp.count_ops(eom.M)), int(sp.count_ops(eom.u))
    start = time.perf_counter()
    tau = rne_expansion(puma560_links(), (0, 0, -9.81))
    rne_s = time.perf_counter() - start
    ops_rne = int(sp.count_ops(tau))
    return [row("symbolic M, c, g: Puma 560 (numeric parameters)", "plain RNE expansion",
                ours_s, rne_s, f"ops: ours M {ops_M}, u = M ddq + c + g {ops_u}; RNE tau "
                f"{ops_rne} (ours/RNE = {ops_u / ops_rne:.3f})")]


# ------------------------------------------------------------------------------------------
# compiled numerics vs Pinocchio
# ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _OurTimes:
    """Best-of times of armkit's compiled M and u [s]: per batch, or per call (``single_*``)."""

    M: float
    u: float
    M_reused: float  # M into a reused output (out=)
    single_M: float
    single_u: float
    raw_M: float  # the raw kernel, one state


@dataclass(frozen=True)
class _PinocchioTimes:
    """Best-of times of Pinocchio [s]: per batch, or per call (``single_*``)."""

    crba: float  # a Python loop over crba
    rnea: float  # a Python loop over rnea
    rnea_parallel: float  # rneaInParallel on ``threads`` threads
    threads: int
    single_crba: float
    single_rnea: float


def numeric_puma(quick: bool) -> list[dict]:
    """Batched and single-call M(q) and inverse dynamics vs Pinocchio."""
    from armkit.numeric.evaluate import compile_dynamics

    batch = 20_000 if quick else 100_000
    rng = np.random.default_rng(0)
    Q, V, A = (rng.uniform(-np.pi, np.pi, (batch, 6)) for _ in range(3))
    start = time.perf_counter()
    fast = compile_dynamics(puma560())
    M_fn, u_fn = fast.functions["M"], fast.u
    M_fn(Q[:8]), u_fn(Q[:8], V[:8], A[:8])  # compile (or load numba's disk cache)
    setup_s = time.perf_counter() - start
    calls = 2_000 if quick else 20_000
    ours = _time_ours(M_fn, u_fn, Q, V, A, calls)
    if not _has("pinocchio"):
        skipped = "pinocchio is not installed"
        return [row(f"batched M(q), Puma 560, {batch} states", "pin.crba loop", ours.M, None,
                    skipped),
                row(f"batched inverse dynamics, {batch} states", "pin.rneaInParallel", ours.u,
                    None, skipped)]
    theirs = _time_pinocchio(M_fn, u_fn, Q, V, A, calls)
    return _pinocchio_rows(fast, ours, theirs, batch, setup_s)


def _time_ours(M_fn, u_fn, Q: np.ndarray, V: np.ndarray, A: np.ndarray,
               calls: int) -> _OurTimes:
    """Time armkit's compiled M and u on the batch ``Q, V, A`` (batch, 6) and on its first state."""
    batch = len(Q)
    M_fn(Q), u_fn(Q, V, A)  # one untimed call each, as for the anchors below
    ours_M = best_of(lambda: M_fn(Q))
    ours_u = best_of(lambda: u_fn(Q, V, A))
    reused = np.empty((batch, 6, 6))
    M_fn(Q, out=reused)
    ours_M_reused = best_of(lambda: M_fn(Q, out=reused))
    q0, v0, a0 = Q[0].copy(), V[0].copy(), A[0].copy()
    single_M = best_of(lambda: [M_fn(q0) for _ in range(calls)]) / calls
    single_u = best_of(lambda: [u_fn(q0, v0, a0) for _ in range(calls)]) / calls
    raw, a1, out = M_fn.kernel, q0.reshape(1, 6), np.empty((1, 36))
    raw_M = best_of(lambda: [raw(a1, out) for _ in range(calls)]) / calls
    return _OurTimes(ours_M, ours_u, ours_M_reused, single_M, single_u, raw_M)


def _time_pinocchio(M_fn, u_fn, Q: np.ndarray, V: np.ndarray, A: np.ndarray,
                    calls: int) -> _PinocchioTimes:
    """Time Pinocchio's crba, rnea and rneaInParallel, after checking they agree with ours."""
    import os

    import pinocchio as pin

    batch = len(Q)
    q0, v0, a0 = Q[0].copy(), V[0].copy(), A[0].copy()
    model = puma560_pinocchio()
    data = model.createData()
    np.testing.assert_allclose(M_fn(q0), _symmetric(pin.crba(model, data, q0)), atol=1e-9)
    np.testing.assert_allclose(u_fn(q0, v0, a0), pin.rnea(model, data, q0, v0, a0), atol=1e-9)

    def crba_loop():
        for q in Q:
            pin.crba(model, data, q)

    def rnea_loop():
        for q, v, a in zip(Q, V, A, strict=True):
            pin.rnea(model, data, q, v, a)

    threads = os.cpu_count() or 1
    pool = pin.ModelPool(model, threads)
    QT, VT, AT = (np.asfortranarray(x.T) for x in (Q, V, A))
    tau = np.zeros((6, batch), order="F")
    crba_loop(), rnea_loop()  # untimed, as for ours above
    their_M = best_of(crba_loop, 2)
    their_rnea = best_of(rnea_loop, 2)
    their_parallel = best_of(lambda: pin.rneaInParallel(threads, pool, QT, VT, AT, tau))
    np.testing.assert_allclose(tau.T[:100], u_fn(Q[:100], V[:100], A[:100]), atol=1e-9)
    their_single_M = best_of(lambda: [pin.crba(model, data, q0) for _ in range(calls)]) / calls
    their_single_u = best_of(lambda: [pin.rnea(model, data, q0, v0, a0)
                                      for _ in range(calls)]) / calls
    return _PinocchioTimes(their_M, their_rnea, their_parallel, threads, their_single_M,
                           their_single_u)


def _pinocchio_rows(fast, ours: _OurTimes, theirs: _PinocchioTimes, batch: int,
                    setup_s: float) -> list[dict]:
    """Return the benchmark rows of ours beside Pinocchio (batched, then per call)."""
    M_fn = fast.functions["M"]
    backend = f"{M_fn.compiler or M_fn.backend}, {M_fn.operations} ops after CSE"
    rate = f"{batch / ours.M / 1e6:.2f} M states/s vs {batch / theirs.crba / 1e6:.2f} M/s"
    return [
        row(f"batched M(q), Puma 560, {batch} states", "Python loop over pin.crba",
            ours.M, theirs.crba, f"{rate}; {backend}; compile/load {setup_s:.1f} s"),
        row(f"batched M(q) into a reused output (out=), Puma 560, {batch} states",
            "Python loop over pin.crba (writes into data.M)", ours.M_reused, theirs.crba,
            f"{batch / ours.M_reused / 1e6:.2f} M states/s vs "
            f"{batch / theirs.crba / 1e6:.2f} M/s; both sides write into memory they "
            "reuse, ours keeps all 36 entries of every state"),
        row(f"batched inverse dynamics, Puma 560, {batch} states",
            f"pin.rneaInParallel ({theirs.threads} threads)", ours.u, theirs.rnea_parallel,
            f"{batch / ours.u / 1e6:.2f} M states/s vs "
            f"{batch / theirs.rnea_parallel / 1e6:.2f} M/s; "
            f"{fast.functions['u'].operations} ops after CSE"),
        row(f"batched inverse dynamics, Puma 560, {batch} states",
            "Python loop over pin.rnea", ours.u, theirs.rnea,
            f"{batch / theirs.rnea / 1e6:.2f} M states/s (anchor)"),
        row("per-call latency M(q), Puma 560", "pin.crba per call", ours.single_M,
            theirs.single_crba, f"ours {ours.single_M * 1e6:.2f} us (raw kernel "
            f"{ours.raw_M * 1e6:.2f} us) vs {theirs.single_crba * 1e6:.2f} us"),
        row("per-call latency inverse dynamics, Puma 560", "pin.rnea per call",
            ours.single_u, theirs.single_rnea,
            f"ours {ours.single_u * 1e6:.2f} us vs {theirs.single_rnea * 1e6:.2f} us"),
    ]


def _symmetric(M: np.ndarray) -> np.ndarray:
    return np.triu(M) + np.triu(M, 1).T


def benchmarks(quick: bool) -> list[dict]:
    """Every dynamics benchmark (see the module docstring)."""
    return [*symbolic_planar(quick), *symbolic_puma(quick), *numeric_puma(quick)]
