"""Fast, batched numeric functions of symbolic matrices (SymPy -> generated kernels).

:func:`compile_matrix` turns any matrix of expressions into ``f(x1, x2, ...)``: each
``xk`` is an array whose last axis runs over the symbols ``inputs[k]``, leading axes are
batch axes, and the result has shape ``batch + matrix.shape``. The generated code

1. evaluates ``cos``/``sin`` of each input angle once and every ``cos(k.q)``,
   ``sin(k.q)`` of an integer combination by angle-addition recurrences (products,
   no further transcendental calls); the numba kernel takes the inputs' ``cos``/``sin``
   a block of states at a time from a branch-free, vectorizable routine
   (:func:`armkit.numeric.trigkernel.trig_columns`, compiled once for all kernels),
2. shares common subexpressions (``sympy.cse``),
3. runs as a numba kernel (a loop over the batch that releases the GIL; large batches
   are split over one thread per core) or, without numba, as vectorized NumPy.

Backends were chosen by measurement (docs/performance.md). Kernels are written under the
cache directory (:func:`armkit.numeric.cache.cache_dir`) named by the hash of their source,
so numba's own on-disk cache makes a model compile once per machine; in memory,
:func:`compile_matrix` returns the function it built before for an equal matrix (after
substitution), and :func:`compile_dynamics` keeps one set of compiled functions per model.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.util
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Literal, Mapping, Protocol, Sequence

import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from armkit.display import RichDisplay
from armkit.errors import MissingValueError
from armkit.numeric import straight
from armkit.numeric.cache import cache_dir, write_atomic
from armkit.store import entry_key, read_entry, source_digest, write_entry
from armkit.symbolic.printed import expression_digest

Backend = Literal["auto", "numba", "numpy"]
_FLOAT = np.dtype(np.float64)
PARALLEL_MIN_BATCH = 4096
"""Batches at least this large are split over threads (the kernels release the GIL)."""

_POOL: list = []
_COMPILED_MATRICES: dict = {}
_COMPILED_MATRICES_MAX = 512
"""Compiled functions kept in memory, keyed by backend, shape, input sizes and the
entries after substitution and renaming (so equal matrices compile once per process)."""


def substitute(matrix: sp.MatrixBase | sp.Expr, params: Mapping[sp.Symbol, float] | None):
    """Substitute numeric parameter values: integers exactly, other values as their float64.

    A float is substituted at 17 significant digits, so the generated code holds the
    double exactly (SymPy's default Float prints 15 digits, which would round it).
    """
    if not params:
        return matrix
    return matrix.subs({k: sp.nsimplify(v, rational=True) if float(v).is_integer() else
                        sp.Float(float(v), 17) for k, v in params.items()})


def thread_pool():
    """``(executor, workers)``: one thread per core, created on first use."""
    if not _POOL:
        import os
        from concurrent.futures import ThreadPoolExecutor

        workers = max(1, os.cpu_count() or 1)
        _POOL.append((ThreadPoolExecutor(max_workers=workers), workers))
    return _POOL[0]


def numba_available() -> bool:
    """Whether numba can be imported."""
    return importlib.util.find_spec("numba") is not None


# ------------------------------------------------------------------------------------------
# code generation
# ------------------------------------------------------------------------------------------
def _angle_vector(arg: sp.Expr, angles: Sequence[sp.Symbol]) -> tuple[int, ...] | None:
    """Return the integer vector k with ``arg = k . angles``, or None."""
    coefficients = dict.fromkeys(angles, 0)
    for term in sp.Add.make_args(sp.expand(arg)):
        coeff, rest = term.as_coeff_Mul()
        if rest not in coefficients or not coeff.is_Integer:
            return None
        coefficients[rest] += int(coeff)
    return tuple(coefficients[a] for a in angles)


def _trig_prelude(atoms, angles: Sequence[sp.Symbol]):
    """Name ``cos``/``sin`` of integer angle combinations by recurrence symbols.

    ``atoms``: the ``cos``/``sin`` calls of the entries (in the ``angles``). The symbols are
    computed with angle-addition recurrences; returns ``(prelude, {atom: symbol})``.
    """
    prelude: list[tuple[sp.Symbol, sp.Expr]] = []
    pairs: dict[tuple, tuple[sp.Expr, sp.Expr]] = {}
    names = iter(sp.numbered_symbols("_w"))
    n = len(angles)

    def pair(k: tuple) -> tuple[sp.Expr, sp.Expr]:
        if k in pairs:
            return pairs[k]
        nonzero = [i for i, v in enumerate(k) if v]
        j = nonzero[-1]
        step = 1 if k[j] > 0 else -1
        base = tuple(v - step if i == j else v for i, v in enumerate(k))
        unit = tuple(1 if i == j else 0 for i in range(n))
        if any(base):
            c0, s0 = pair(base)
            cj, sj = pair(unit)
            cos_k, sin_k = c0 * cj - step * s0 * sj, s0 * cj + step * c0 * sj
        elif step > 0:
            cos_k, sin_k = sp.cos(angles[j]), sp.sin(angles[j])
        else:
            cj, sj = pair(unit)
            cos_k, sin_k = cj, -sj
        c, s = next(names), next(names)
        prelude.extend([(c, cos_k), (s, sin_k)])
        pairs[k] = (c, s)
        return c, s

    replacements = {}
    for atom in sorted(atoms, key=sp.default_sort_key):
        k = _angle_vector(atom.args[0], angles)
        if k is None or not any(k):
            continue
        c, s = pair(k)
        replacements[atom] = c if isinstance(atom, sp.cos) else s
    return prelude, replacements


@dataclass(frozen=True)
class _Code:
    statements: tuple[tuple[str, str], ...]
    outputs: tuple[str, ...]


def _generate(entries, printer) -> _Code:
    return _Code(tuple((_print(printer, s), _print(printer, e)) for s, e in entries[0]),
                 tuple(_print(printer, e) for e in entries[1]))


def _print(printer, expr) -> str:
    """Return ``printer.doprint(expr)``, without its rewriting pass where that changes nothing.

    ``doprint`` first rewrites ``re(...)`` of unevaluated expressions (a ``replace`` over the
    whole expression, most of the printing time of a large kernel) and notes what it cannot
    translate as comments; an expression without ``re`` whose printing noted nothing prints
    the same through ``_print`` alone.
    """
    if isinstance(expr, sp.Basic) and not expr.has(sp.re):
        printer._not_supported, printer._number_symbols = set(), set()
        text = printer._print(expr)
        if not (printer._not_supported or printer._number_symbols or "\n" in text):
            return text
    return printer.doprint(expr)


_TRIG_BLOCK = 256
"""States per block whose joint-angle sines and cosines are computed in one vectorized pass."""

def _kernel_source(code: _Code, numpy_code: _Code, sizes: Sequence[int],
                   trig: Sequence[tuple[int, int]] = (), shape: tuple[int, ...] = (1,),
                   emitted: bool = False) -> str:
    """Source of the generated module.

    ``trig``: the inputs ``(k, i)`` whose ``cos``/``sin`` the scalar code reads as
    ``_s{k}_{i}``/``_c{k}_{i}``, computed a block at a time by ``_trig_columns``. When the
    scalar code is plain arithmetic (``emitted``: :func:`armkit.numeric.straight.supported`),
    the module names it in ``NATIVE`` and the kernel is compiled by LLVM directly
    (:mod:`armkit.numeric.native`); ``numba_kernels()`` (numba's lowering of the same
    statements) is the route of any other body, and the fallback.
    """
    args = ", ".join(f"a{k}" for k in range(len(sizes))) + ", out"
    loads = [f"_a{k}_{i} = a{k}[_b, {i}]" for k, size in enumerate(sizes) for i in range(size)]
    body = [f"{name} = {value}" for name, value in code.statements]
    body += [f"out[_b, {i}] = {value}" for i, value in enumerate(code.outputs)]
    vloads = [f"_a{k}_{i} = a{k}[:, {i}]" for k, size in enumerate(sizes) for i in range(size)]
    vbody = [f"{name} = {value}" for name, value in numpy_code.statements]
    vbody += [f"out[:, {i}] = {value}" for i, value in enumerate(numpy_code.outputs)]
    vinner = "\n".join("    " + line for line in vloads + vbody)
    single = _single_body(code, sizes, trig, shape)
    if trig:
        head = ["_n = out.shape[0]",
                f"_t = numpy.empty(({2 * len(trig)}, min(_n, {_TRIG_BLOCK})))",
                f"for _b0 in range(0, _n, {_TRIG_BLOCK}):",
                f"    _m = min({_TRIG_BLOCK}, _n - _b0)"]
        head += [f"    _trig_columns(a{k}, {i}, _b0, _m, _t, {2 * j})"
                 for j, (k, i) in enumerate(trig)]
        head += ["    for _j in range(_m):", "        _b = _b0 + _j"]
        tloads = [f"_s{k}_{i}, _c{k}_{i} = _t[{2 * j}, _j], _t[{2 * j + 1}, _j]"
                  for j, (k, i) in enumerate(trig)]
        inner = "\n".join(["    " + line for line in head]
                          + ["            " + line for line in loads + tloads + body])
        loop = f"def loop({args}):\n{inner}\n\n\n"
        jit_trig = ("    global _trig_columns, _trig1\n"
                    "    from armkit.numeric.trigkernel import trig_columns as _trig_columns\n"
                    "    from armkit.numeric.trigkernel import trig_one as _trig1\n")
    else:
        inner = "\n".join("        " + line for line in loads + body)
        loop = f"def loop({args}):\n    for _b in range(out.shape[0]):\n{inner}\n\n\n"
        jit_trig = ""
    native = (f"({tuple(sizes)!r}, {tuple(trig)!r},\n          {tuple(code.statements)!r},\n"
              f"          {tuple(code.outputs)!r})" if emitted else "None")
    return (f'"""Generated by armkit.numeric.compile; do not edit."""\n'
            f"# emitter and trigonometry: {_EMITTER_DIGEST}\n"
            f"import math\nimport numpy\n\n"
            f"NATIVE = {native}\n\n\n"
            f"def vectorized({args}):\n{vinner}\n\n\n"
            + loop
            + f"def single({args}):\n{single}\n\n\n"
            + "def numba_kernels():\n"
            '    """numba\'s kernels (batch, one state); ImportError without numba."""\n'
            "    import numba\n"
            + jit_trig
            + "    serial = numba.njit(cache=True, nogil=True,\n"
            "                        fastmath={'contract', 'reassoc', 'nsz', 'arcp'})(loop)\n"
            "    one = numba.njit(cache=True, nogil=True,\n"
            "                     fastmath={'contract', 'reassoc', 'nsz', 'arcp'})(single)\n"
            "    return serial, one\n")


_EMITTER_DIGEST = source_digest(straight.__file__,
                                Path(straight.__file__).with_name("trigkernel.py"),
                                Path(straight.__file__).with_name("native.py"))[:16]
"""Part of every kernel's source (so of its file name): the machine code kept for a kernel
(numba's disk cache, or :mod:`armkit.numeric.native`'s), which holds the trigonometry it
calls, is never reused after the emitter or the trigonometry changed."""


def _single_body(code: _Code, sizes: Sequence[int], trig: Sequence[tuple[int, int]],
                 shape: tuple[int, ...]) -> str:
    """Body of the generated one-state function ``single`` (indented, without its header).

    One state: 1-D inputs, the output in the matrix's own shape, scalar sin/cos from the
    same polynomials as the block routine.
    """
    sloads = [f"_a{k}_{i} = a{k}[{i}]" for k, size in enumerate(sizes) for i in range(size)]
    sloads += [f"_s{k}_{i}, _c{k}_{i} = _trig1(_a{k}_{i})" for k, i in trig]
    cells = [", ".join(map(str, np.unravel_index(i, shape))) for i in range(len(code.outputs))]
    sbody = [f"{name} = {value}" for name, value in code.statements]
    sbody += [f"out[{cell}] = {value}" for cell, value in zip(cells, code.outputs, strict=True)]
    check = " or ".join(f"a{k}.shape[0] != {size}" for k, size in enumerate(sizes))
    sloads = [f"if {check} or out.shape != {tuple(shape)}:",
              "    raise ValueError('wrong input length or output shape')"] + sloads
    return "\n".join("    " + line for line in sloads + sbody)


def _source_digest(source: str) -> str:
    return hashlib.sha256(source.encode()).hexdigest()[:24]


class _MemoryLoader(importlib.abc.SourceLoader):
    """Loads a generated module from a string (NumPy kernels need no file)."""

    def __init__(self, source: str, path: str):
        self._source, self._path = source, path

    def get_filename(self, fullname: str) -> str:
        return self._path

    def get_data(self, path: str) -> bytes:
        return self._source.encode()


def _load(source: str, *, on_disk: bool):
    """Import the generated module.

    From a file under the cache directory when numba's disk cache needs one (``on_disk``),
    else from memory.
    """
    digest = _source_digest(source)
    name = f"armkit_kernel_{digest}{'' if on_disk else '_memory'}"
    if name in sys.modules:
        return sys.modules[name]
    if on_disk:
        path = cache_dir() / "kernels" / f"k{digest}.py"
        if not path.exists():
            write_atomic(path, source.encode())
        spec = importlib.util.spec_from_file_location(name, path)
    else:
        spec = importlib.util.spec_from_loader(name, _MemoryLoader(source, f"<{name}>"))
    if spec is None or spec.loader is None:  # pragma: no cover - both loaders give one
        raise ImportError(f"cannot load the generated kernel module {name}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's disk cache re-imports the module by name
    spec.loader.exec_module(module)
    return module


# ------------------------------------------------------------------------------------------
# compiled functions
# ------------------------------------------------------------------------------------------
class _OneStateKernel(Protocol):
    """The numba dispatcher of the one-state kernel (``one(*arrays, out)``)."""

    def __call__(self, *arrays: np.ndarray) -> None: ...

    def disable_compile(self) -> None:
        """Stop compiling new signatures: other argument types then raise ``TypeError``."""


def _machine_kernels(module, source: str, sizes: tuple[int, ...], shape: tuple[int, ...]):
    """``(batch kernel, numba's one-state kernel, it is ready, compiler, native one-state)``.

    A straight-line body is compiled by LLVM directly (:mod:`armkit.numeric.native`), any
    other by numba; None when neither is available (the NumPy backend then).
    """
    if module.NATIVE is not None:
        try:
            from armkit.numeric import native

            kernels = native.native_kernel(cache_dir() / "kernels", _source_digest(source),
                                           *module.NATIVE)
        except (ImportError, OSError, RuntimeError):  # no llvmlite, or it cannot JIT here
            pass
        else:
            batch, single = _native_wrappers(kernels, sizes, shape)
            return batch, None, True, "llvm", single
    try:
        serial, one = module.numba_kernels()
    except (ImportError, RuntimeError):  # no numba, or no file to cache in
        return None
    return serial, one, False, "numba", None


def _native_wrappers(kernels, sizes: tuple[int, ...], shape: tuple[int, ...]):
    """Return the batch and one-state entry points around a native kernel.

    Both check what they pass on (the native code reads raw memory): the batch kernel
    reads float64 arrays of shape (batch, size) and writes a C-contiguous (batch, width);
    the one-state kernel ``one(a0, ...)`` 1-D inputs of the input sizes, returning the
    result in the matrix's shape. Anything else raises TypeError or ValueError (batch
    inputs of another layout or type are copied first).
    """
    from armkit.numeric.native import DATA_OFFSET

    released, held = kernels
    width = int(np.prod(shape, dtype=np.int64))
    count = len(sizes)
    at = DATA_OFFSET if DATA_OFFSET is not None else 0  # (native_kernel refuses None)

    def batch(*arrays: np.ndarray) -> None:
        if len(arrays) != count + 1:
            raise TypeError(f"expected {count} input arrays and out")
        out = arrays[-1]
        if not (type(out) is np.ndarray and out.dtype == _FLOAT and out.flags.c_contiguous
                and out.flags.writeable and out.ndim == 2 and out.shape[1] == width):
            raise TypeError(f"out must be a writable C-contiguous float64 array (batch, {width})")
        n = out.shape[0]
        inputs = [np.ascontiguousarray(a, dtype=_FLOAT) for a in arrays[:-1]]
        for a, size in zip(inputs, sizes, strict=True):
            if a.shape != (n, size):
                raise ValueError(f"expected an input of shape {(n, size)}, got {a.shape}")
        released(n, *[id(a) + at for a in inputs], id(out) + at)

    # the one-state entry point, one closure per input count (no loop, no unpacking for
    # the dynamics' one to three inputs: this is the low-latency path); the native code
    # checks that each input is an exact 1-D float64 ndarray of its size with unit stride
    # (else TypeError) and fills a fresh result of the matrix's shape
    T, D, empty = id(np.ndarray), id(_FLOAT), np.empty
    wrong = "expected 1-D float64 arrays of the input sizes"

    def one1(a0):
        out = empty(shape)
        if held(id(a0), id(out), T, D):
            return out
        raise TypeError(wrong)

    def one2(a0, a1):
        out = empty(shape)
        if held(id(a0), id(a1), id(out), T, D):
            return out
        raise TypeError(wrong)

    def one3(a0, a1, a2):
        out = empty(shape)
        if held(id(a0), id(a1), id(a2), id(out), T, D):
            return out
        raise TypeError(wrong)

    def one_of_many(*arrays):
        if len(arrays) != count:
            raise TypeError(f"expected {count} input arrays")
        out = empty(shape)
        if held(*[id(a) for a in arrays], id(out), T, D):
            return out
        raise TypeError(wrong)

    one = {1: one1, 2: one2, 3: one3}.get(count, one_of_many)
    return batch, one


@dataclass(frozen=True, eq=False)
class CompiledFunction(RichDisplay):
    """A compiled, batched matrix function (build with :func:`compile_matrix`).

    Call ``f(x1, x2, ...)``; each ``xk`` has shape ``batch + (len(inputs[k]),)`` and the
    result has shape ``batch + shape``.

    Attributes
    ----------
    shape : tuple of int
    sizes : tuple of int
        Length of each input group.
    backend : {"numba", "numpy"}
        ``"numba"``: compiled to machine code (see ``compiler``).
    compiler : {"llvm", "numba", ""}
        Who compiled the kernel: ``"llvm"`` for a straight-line body compiled by LLVM
        directly (:mod:`armkit.numeric.native`, numba not imported), ``"numba"`` for any
        other body, ``""`` for the NumPy backend.
    source : str
        The generated Python source.
    operations : int
        Operation count of the generated code after CSE.
    """

    shape: tuple[int, ...]
    sizes: tuple[int, ...]
    backend: str
    source: str
    operations: int
    _module: object = field(repr=False)
    _entry: Callable = field(init=False, repr=False)
    _one: _OneStateKernel | None = field(init=False, repr=False)
    _width: int = field(init=False, repr=False)
    compiler: str = field(init=False, default="")
    _one_ready: bool = field(init=False, repr=False, default=False)
    _single: Callable | None = field(init=False, repr=False, default=None)

    def __post_init__(self):
        kernels = _machine_kernels(self._module, self.source, self.sizes, self.shape) \
            if self.backend == "numba" else None
        if kernels is None:
            object.__setattr__(self, "backend", "numpy")
            kernels = (self._module.vectorized, None, False, "", None)
        object.__setattr__(self, "_entry", kernels[0])
        object.__setattr__(self, "_one", kernels[1])
        object.__setattr__(self, "_one_ready", kernels[2])
        object.__setattr__(self, "compiler", kernels[3])
        object.__setattr__(self, "_single", kernels[4])
        object.__setattr__(self, "_width", int(np.prod(self.shape, dtype=np.int64)))

    def __call__(self, *arrays, out: np.ndarray | None = None) -> np.ndarray:
        """Evaluate at a state or a batch of states.

        Parameters
        ----------
        *arrays : array_like
            One array per input group, shape ``batch + (size,)``; batches broadcast.
        out : ndarray, optional
            A C-contiguous float64 array of shape ``batch + shape`` to fill and return
            (reusing one buffer across calls saves allocating, and first touching, the
            result each time).
        """
        # one state: the low-latency kernel; batches never reach it (numba takes ~90 us to
        # refuse a call it has no signature for)
        single = self._single
        if single is not None:  # a native kernel: its own checks, its own result
            if out is None:
                try:
                    return single(*arrays)
                except TypeError:  # not one state of exact float64 arrays: see below
                    pass
        elif self._one is not None and out is None and arrays and type(
                arrays[0]) is np.ndarray and arrays[0].ndim == 1:
            if not self._one_ready:
                result = self._first_state(arrays)
                if result is not None:
                    return result
            else:
                result = np.empty(self.shape)
                try:
                    self._one(*arrays, result)
                    return result
                except (TypeError, ValueError):  # other types or a wrong length: see below
                    pass
        if len(arrays) != len(self.sizes):
            raise ValueError(f"expected {len(self.sizes)} input arrays, got {len(arrays)}")
        values = [np.asarray(a, dtype=float) for a in arrays]
        if out is None and all(a.ndim == 1 and a.flags.writeable for a in values) and tuple(
                len(a) for a in values) == self.sizes:
            out = np.empty((1, self._width))  # one state: the low-latency path
            self._entry(*[a.reshape(1, -1) for a in values], out)
            return out.reshape(self.shape)
        return self._call_batch(values, out)

    def _call_batch(self, values: list[np.ndarray], out: np.ndarray | None) -> np.ndarray:
        """Evaluate at a broadcast batch of states (the general path of ``__call__``)."""
        batch: tuple = ()
        for a, size in zip(values, self.sizes, strict=True):
            if a.shape[-1:] != (size,):
                raise ValueError(f"expected an array with last axis {size}, got shape {a.shape}")
            batch = np.broadcast_shapes(batch, a.shape[:-1])
        count = int(np.prod(batch, dtype=np.int64))
        flat = []
        for a in values:
            if a.shape[:-1] != batch:  # broadcast_to gives a read-only view: copied below
                a = np.broadcast_to(a, batch + a.shape[-1:])
            a = a.reshape(count, a.shape[-1])
            if not (a.flags.c_contiguous and a.flags.writeable):
                a = np.array(a, order="C")  # one kernel signature: writable C arrays
            flat.append(a)
        if out is None:
            result = np.empty(batch + self.shape)
        else:
            result = out
            if not (isinstance(out, np.ndarray) and out.dtype == _FLOAT
                    and out.shape == batch + self.shape and out.flags.c_contiguous
                    and out.flags.writeable):
                raise ValueError(f"out must be a writable C-contiguous float64 array of "
                                 f"shape {batch + self.shape}")
        out = result.reshape(count, self._width)
        if self.backend == "numba" and count >= PARALLEL_MIN_BATCH:
            pool, workers = thread_pool()
            edges = np.linspace(0, count, workers + 1).astype(int)
            jobs = [pool.submit(self._entry, *(a[i:j] for a in flat), out[i:j])
                    for i, j in zip(edges[:-1], edges[1:], strict=True)]
            for job in jobs:
                job.result()
        else:
            self._entry(*flat, out)
        return result

    def _first_state(self, arrays) -> np.ndarray | None:
        """Make the first call of the one-state kernel (None if it cannot take ``arrays``).

        It takes 1-D, C-contiguous, writable float64 arrays of the input sizes. The call
        compiles (or loads) the kernel for these types and stops it compiling, so that
        afterwards any other types raise TypeError at once and go the general way.
        """
        one = self._one
        if one is None or len(arrays) != len(self.sizes):
            return None
        for a, size in zip(arrays, self.sizes, strict=True):
            if not (type(a) is np.ndarray and a.shape == (size,) and a.dtype == _FLOAT
                    and a.flags.c_contiguous and a.flags.writeable):
                return None
        result = np.empty(self.shape)
        one(*arrays, result)
        one.disable_compile()
        object.__setattr__(self, "_one_ready", True)
        return result

    @property
    def kernel(self) -> Callable:
        """Return the raw kernel ``k(a0, a1, ..., out)``, filled in place.

        Inputs are C-contiguous, writable float64 arrays of shape (batch, size), the output
        has shape (batch, prod(shape)).
        """
        return self._entry


def _prepare(matrix, inputs, params, what):
    """Return the shape, the entries (inputs renamed, trigonometry named) and the prelude."""
    m = sp.Matrix(matrix) if isinstance(matrix, sp.MatrixBase) else sp.Matrix([[matrix]])
    m = substitute(m, params)
    flat = [s for group in inputs for s in group]
    entries = [sp.S(e) for e in m]
    free, trig = _symbols_and_trig(entries)
    if free is None:  # something other than arithmetic and functions: SymPy's own walk
        free = m.free_symbols
    leftover = free - set(flat)
    if leftover:
        names = ", ".join(sorted(map(str, leftover)))
        raise MissingValueError(f"{what} needs numeric values for {names} "
                                "(give them in [params])")
    rename = {s: sp.Symbol(f"_a{k}_{i}", real=True) for k, group in enumerate(inputs)
              for i, s in enumerate(group)}
    # renaming and the trigonometric recurrences in one rebuild of the entries (each
    # rebuild of a large matrix costs SymPy's evaluation of every product and sum again)
    atoms = {a: a.xreplace(rename) for a in trig}
    symbols = [rename[s] for s in flat]
    prelude, named = _trig_prelude(set(atoms.values()), symbols)
    mapping = dict(rename)
    mapping.update((a, named[r]) for a, r in atoms.items() if r in named)
    done: dict = {}
    return m.shape, [_xreplace(e, mapping, done) for e in entries], prelude


_PLAIN = (sp.Add, sp.Mul, sp.Pow, sp.Atom, sp.Function)
"""Nodes whose free symbols are those of their arguments (no bound variables)."""


def _symbols_and_trig(entries):
    """Return the free symbols (None: not only plain nodes) and the cos/sin calls.

    One walk over the entries' graph, each shared subexpression visited once (SymPy's
    ``free_symbols`` and ``atoms`` walk the tree, a shared subexpression once per use).
    """
    seen: set = set()
    symbols: set = set()
    trig: set = set()
    plain = True
    stack = list(entries)
    while stack:
        node = stack.pop()
        if node in seen:
            continue
        seen.add(node)
        if node.is_Symbol:
            symbols.add(node)
            continue
        if isinstance(node, (sp.cos, sp.sin)):
            trig.add(node)
        elif not isinstance(node, _PLAIN):
            plain = False
        stack.extend(a for a in node.args if isinstance(a, sp.Basic))
    return (symbols if plain else None), trig


def _xreplace(node, rule, done: dict):
    """Return ``node.xreplace(rule)``, each shared subexpression rebuilt once (``done``)."""
    if node in rule:
        return rule[node]
    found = done.get(node)
    if found is not None:
        return found
    args = node.args
    new = [_xreplace(a, rule, done) if isinstance(a, sp.Basic) else a for a in args]
    result = node.func(*new) if any(n is not a for n, a in zip(new, args, strict=True)) \
        else node
    done[node] = result
    return result


def compile_matrix(matrix: sp.MatrixBase | sp.Expr, inputs: Sequence[Sequence[sp.Symbol]],
                   *, params: Mapping[sp.Symbol, float] | None = None,
                   backend: Backend = "auto", what: str = "expression",
                   remember: bool = True) -> CompiledFunction:
    """Compile ``matrix`` into a fast batched function of the input groups.

    Parameters
    ----------
    matrix : sympy Matrix or Expr
    inputs : sequence of sequences of Symbol
        One group per positional argument, e.g. ``[robot.q, robot.dq]``.
    params : mapping, optional
        Numeric values substituted before compiling.
    backend : {"auto", "numba", "numpy"}
        ``"auto"``: numba when installed, else NumPy.
    what : str
        Name used in error messages.
    remember : bool
        Keep the generated source on disk under the matrix's content (:func:`source_key`),
        so another process skips the code generation; a caller with a key of its own
        (:func:`armkit.numeric.evaluate.compile_dynamics`) passes ``False``.

    Raises
    ------
    MissingValueError
        When a parameter is left without a numeric value.

    Examples
    --------
    >>> q1, q2 = sp.symbols("q1 q2")
    >>> f = compile_matrix(sp.Matrix([[sp.cos(q1 + q2), q2]]), [(q1, q2)], backend="numpy")
    >>> f(np.array([[0.0, 0.0], [np.pi / 3, 2.0]])).round(6).tolist()
    [[[1.0, 0.0]], [[-0.995548, 2.0]]]
    """
    chosen = resolve_backend(backend)
    parts = source_key(matrix, inputs, params, chosen) if remember else None
    if parts is not None:
        stored = stored_function(parts)
        if stored is not None:
            return stored
    compiled = _compile(matrix, inputs, params, chosen, what)
    if parts is not None:
        store_function(parts, compiled)
    return compiled


def resolve_backend(backend: Backend) -> Literal["numba", "numpy"]:
    """Return ``"numba"`` or ``"numpy"`` for ``backend`` (``"auto"``: numba if installed)."""
    if backend == "auto":
        return "numba" if numba_available() else "numpy"
    if backend not in ("numba", "numpy"):
        raise ValueError(f"backend must be 'auto', 'numba' or 'numpy', got {backend!r}")
    return backend


def source_key(matrix, inputs, params, backend: str) -> tuple[str, ...] | None:
    """Return the key parts of a generated source on disk (``None``: not stored).

    The structural digest of the matrix and of the input symbols, the parameter values
    (full precision), the backend and the source of this module: anything that changes
    the generated code changes the key.
    """
    value = sp.ImmutableMatrix(matrix) if isinstance(matrix, sp.MatrixBase) else matrix
    found = expression_digest((value, tuple(tuple(g) for g in inputs)))
    if found is None or found[1] < STORED_NODES:
        return None
    values = sorted((f"{_symbol_digest(k)}={float(v)!r}" for k, v in (params or {}).items()))
    return ("kernel-source", found[0], repr(values), backend, _code_digest(), sp.__version__)


STORED_NODES = 200
"""Matrices of at least this many nodes keep their generated source on disk (smaller ones
generate faster than a file is read)."""


def _symbol_digest(symbol) -> str:
    found = expression_digest(symbol)
    return found[0] if found is not None else repr(symbol)


def _code_digest() -> str:
    if not _CODE:
        _CODE.append(source_digest(__file__, straight.__file__))
    return _CODE[0]


_CODE: list[str] = []


def stored_function(parts: Sequence[str]) -> CompiledFunction | None:
    """Return the function whose generated source is stored under ``parts`` (else ``None``).

    The key holds this module's and the emitter's source and SymPy's release besides
    ``parts``: a source generated by another armkit is never loaded (its module may lack
    what this one reads).
    """
    key = stored_key(parts)
    found = _STORED.get(key)
    if found is not None:
        return found
    entry = read_entry("kernel-sources", key)
    if not (isinstance(entry, dict) and entry.get("format") == _SOURCE_FORMAT):
        return None
    backend = entry["backend"]
    module = _load(entry["source"], on_disk=backend == "numba")
    compiled = CompiledFunction(tuple(entry["shape"]), tuple(entry["sizes"]), backend,
                                entry["source"], entry["operations"], module)
    _STORED[key] = compiled
    return compiled


def store_function(parts: Sequence[str], compiled: CompiledFunction) -> None:
    """Keep the generated source of ``compiled`` on disk (see :func:`stored_function`)."""
    key = stored_key(parts)
    _STORED[key] = compiled
    write_entry("kernel-sources", key, {
        "format": _SOURCE_FORMAT, "backend": compiled.backend, "shape": compiled.shape,
        "sizes": compiled.sizes, "source": compiled.source, "operations": compiled.operations})


_STORED: dict[str, CompiledFunction] = {}
_SOURCE_FORMAT = 2  # 2: the module names its native body (NATIVE)


def stored_key(parts: Sequence[str]) -> str:
    """Return the ``kernel-sources`` entry key of ``parts`` (with the generator's code)."""
    return entry_key((*parts, _code_digest(), sp.__version__, str(_SOURCE_FORMAT)))


def _compile(matrix, inputs, params, backend: str, what: str) -> CompiledFunction:
    """Generate, load and wrap the kernel of ``matrix`` (the work of :func:`compile_matrix`)."""
    shape, entries, prelude = _prepare(matrix, inputs, params, what)
    symbols = [sp.Symbol(f"_a{k}_{i}", real=True) for k, group in enumerate(inputs)
               for i in range(len(group))]
    key = (backend, tuple(shape), tuple(len(g) for g in inputs), tuple(entries),
           tuple(prelude))
    found = _COMPILED_MATRICES.get(key)
    if found is not None:  # the same matrix (after substitution) compiled before
        return found
    statements, outputs = _reduce(prelude, entries)
    operations = sum(sp.count_ops(e) for _, e in statements) + sum(map(sp.count_ops, outputs))
    sizes = tuple(len(g) for g in inputs)
    used, trig_names = _trig_inputs(statements, outputs, symbols, sizes)
    scalar = _generate(([(s, e.xreplace(trig_names)) for s, e in statements],
                        [e.xreplace(trig_names) for e in outputs]),
                       PythonCodePrinter({"fully_qualified_modules": True}))
    emitted = straight.supported(scalar.statements, scalar.outputs)
    if emitted:
        # plain arithmetic runs on arrays as written: NumPy only computes the trig inputs
        vector = _Code(tuple((str(trig_names[f(symbols[sum(sizes[:k]) + i])]),
                              f"numpy.{f.__name__}(_a{k}_{i})")
                             for k, i in used for f in (sp.sin, sp.cos)) + scalar.statements,
                       scalar.outputs)
    else:
        vector = _generate((statements, outputs),
                           NumPyPrinter({"fully_qualified_modules": True}))
    source = _kernel_source(scalar, vector, sizes, used, tuple(shape), emitted)
    module = _load(source, on_disk=backend == "numba")
    compiled = CompiledFunction(tuple(shape), sizes, backend, source, operations, module)
    if len(_COMPILED_MATRICES) >= _COMPILED_MATRICES_MAX:
        _COMPILED_MATRICES.clear()
    _COMPILED_MATRICES[key] = compiled
    return compiled


def _reduce(prelude, replaced):
    """Return the ordered assignments and the output expressions after CSE.

    The trig recurrences of :func:`_trig_prelude` join the common subexpressions, and
    :func:`_order` sorts them all so that each is assigned before it is read.
    """
    replacements, reduced = sp.cse([e for _, e in prelude] + replaced,
                                   symbols=sp.numbered_symbols("_t"))
    head = [(s, e) for s, e in replacements]
    named = dict(zip([s for s, _ in prelude], reduced[:len(prelude)], strict=True))
    statements = head + [(s, named[s]) for s, _ in prelude]
    statements = _order(statements)
    outputs = reduced[len(prelude):]
    return statements, outputs


def _trig_inputs(statements, outputs, symbols, sizes):
    """Return the inputs ``(k, i)`` whose cos/sin the code reads, and their scalar names.

    The scalar (numba) code reads cos/sin of each such input, as ``_c{k}_{i}`` and
    ``_s{k}_{i}``, from a vectorized block pass.
    """
    position = {symbols[sum(sizes[:k]) + i]: (k, i)
                for k, size in enumerate(sizes) for i in range(size)}
    calls = set().union(*(e.atoms(sp.cos, sp.sin) for e in [e for _, e in statements] + outputs))
    used = sorted({position[a.args[0]] for a in calls if a.args[0] in position})
    trig_names = {}
    for symbol, (k, i) in position.items():
        if (k, i) in used:
            trig_names[sp.cos(symbol)] = sp.Symbol(f"_c{k}_{i}", real=True)
            trig_names[sp.sin(symbol)] = sp.Symbol(f"_s{k}_{i}", real=True)
    return used, trig_names


def _order(statements):
    """Topologically order assignments (CSE temporaries and trig recurrences interleave)."""
    values = dict(statements)
    deps = {s: e.free_symbols & values.keys() for s, e in statements}
    out, state = [], {}
    for root, _ in statements:
        stack = [(root, False)]
        while stack:
            symbol, expanded = stack.pop()
            if state.get(symbol) == "done":
                continue
            if expanded:
                state[symbol] = "done"
                out.append((symbol, values[symbol]))
                continue
            stack.append((symbol, True))
            stack.extend((d, False) for d in sorted(deps[symbol], key=str, reverse=True)
                         if state.get(d) != "done")
    return out
