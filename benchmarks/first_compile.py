"""Time the first compile of the UR5's M, c, g, u (issue 15: "<= 5 s, then cached").

Run it with empty ``ARMKIT_CACHE_DIR`` and ``NUMBA_CACHE_DIR`` for the cold figure, and
again with the same folders for the warm one (a second process). The closed form is
derived first and untimed (``derive_dynamics``, as ``armkit.bench.urdf.ur5`` does); the
timed part is ``compile_dynamics`` and the first batched call (8 states) of M, c, g, u,
then the first one-state call of each: code generation, loading the compiler, compiling.
Prints wall and CPU time (user + system of the process) of each step and the load average.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np


def main() -> None:
    """Print the timings (see the module docstring)."""
    from armkit.model.dynamics import derive_dynamics
    from armkit.model.urdf import read_urdf, urdf_robot
    from armkit.numeric.evaluate import compile_dynamics
    from armkit.spec.builtin import BUILTIN_DIR

    chain = read_urdf(BUILTIN_DIR / "robots" / "ur5.urdf", tip="tool0")
    eom = derive_dynamics(urdf_robot(chain))
    rng = np.random.default_rng(0)
    q, dq, ddq = (rng.uniform(-np.pi, np.pi, (8, 6)) for _ in range(3))
    preloaded = sorted(m for m in ("numba", "llvmlite.binding") if m in sys.modules)
    print(f"load {open('/proc/loadavg').read().split()[0]}; already imported: {preloaded}")
    steps: list[tuple[str, float, float]] = []
    wall0, cpu0 = time.perf_counter(), time.process_time()

    def step(label: str, run) -> None:
        wall, cpu = time.perf_counter(), time.process_time()
        run()
        steps.append((label, time.perf_counter() - wall, time.process_time() - cpu))

    native_seconds = [0.0, 0.0]
    try:  # time the LLVM compile inside the first call apart from the code generation
        from armkit.numeric import native

        real = native._object_code

        def timed(ir):
            wall, cpu = time.perf_counter(), time.process_time()
            try:
                return real(ir)
            finally:
                native_seconds[0] += time.perf_counter() - wall
                native_seconds[1] += time.process_time() - cpu

        native._object_code = timed
    except ImportError:  # an armkit before the native kernels
        pass
    fast = compile_dynamics(eom)
    args = {"M": (q,), "c": (q, dq), "g": (q,), "u": (q, dq, ddq)}
    for name, batch in args.items():
        step(f"{name}: code generation", lambda name=name: fast.functions[name])
        step(f"{name}: batch kernel", lambda name=name, batch=batch: fast.functions[name](*batch))
    batch_wall, batch_cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    for name, batch in args.items():
        step(f"{name}: one-state kernel",
             lambda name=name, batch=batch: fast.functions[name](*(a[0].copy() for a in batch)))
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    for label, w, c in steps:
        print(f"  {label:28s} {w:6.2f} s wall {c:6.2f} s CPU")
    print(f"of which LLVM optimizing and emitting machine code (native kernels): "
          f"{native_seconds[0]:.2f} s wall, {native_seconds[1]:.2f} s CPU")
    print(f"batch kernels only: {batch_wall:.2f} s wall, {batch_cpu:.2f} s CPU")
    load = open("/proc/loadavg").read().split()[0]
    print(f"total: {wall:.2f} s wall, {cpu:.2f} s CPU; load {load}")
    print(f"numba imported: {'numba' in sys.modules}; compilers: "
          f"{[getattr(fast.functions[n], 'compiler', '?') for n in args]}")
    print(f"backends: {[fast.functions[n].backend for n in args]}; "
          f"ARMKIT_CACHE_DIR={os.environ.get('ARMKIT_CACHE_DIR')}")


if __name__ == "__main__":
    main()
