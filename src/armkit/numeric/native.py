"""Straight-line kernels compiled by LLVM directly (llvmlite), without numba.

A generated kernel whose body is plain float64 arithmetic
(:func:`armkit.numeric.straight.supported`) is written here as one LLVM IR function, the
whole batched loop included::

    void k<digest>(i64 n, double **a0, ..., double **out)

``*a{k}`` is the data of a C-contiguous ``(n, size_k)`` array and ``*out`` that of a
C-contiguous ``(n, width)`` one; the wrappers pass ``id(array) + DATA_OFFSET``, the
address of the data pointer inside the NumPy array object (found at import by comparing
with ``array.ctypes.data``), because reading ``array.ctypes.data`` costs microseconds a
call. The states run in blocks of 256: the sines and cosines of every joint angle the body
reads are computed a block at a time by one branch-free routine (the arithmetic of
:func:`armkit.numeric.trigkernel.trig_columns`: Cody-Waite reduction by pi/2 and fdlibm's
kernel polynomials, ``contract`` only; ``|x| > 1e5``, inf and nan fall back to libm), which
LLVM vectorizes; then the body runs once per state, every floating-point instruction with
the flags numba's ``fastmath={'contract', 'reassoc', 'nsz', 'arcp'}`` gives (no
``nnan``/``ninf``, so nan and inf propagate). The one-state entry ``k<digest>_one``
takes the array objects themselves, checks in machine code that each input is an exact
1-D float64 ndarray of its size with unit stride, and runs the same function with
``n = 1``.

The module is optimized at ``-O3`` with loop vectorization for the host CPU (as numba
does) and its machine code kept on disk beside the generated source
(``kernels/k<digest>-<machine>.o``: the host triple, CPU and features and LLVM's version
are in the name), behind a header with the SHA-256 of the code, written atomically; a
damaged or truncated file is compiled again. Calls go through :mod:`ctypes`, which
releases the GIL. Importing numba is not needed on this path (about 1 s), nor is numba's
typing of the kernel (its first compile of anything, about 2 s).
"""

from __future__ import annotations

import ast
import ctypes
import hashlib
import struct
from pathlib import Path
from typing import Callable, Sequence

from armkit.numeric.cache import write_atomic
from armkit.numeric.straight import BINARY, parse

BLOCK = 256
"""States per block whose joint-angle sines and cosines are computed in one vectorized pass."""

_BODY_FLAGS = "contract reassoc nsz arcp"
_TRIG_FLAGS = "contract"
_MAGIC = b"armkit-native-1\n"

# fdlibm's kernel polynomials and Cody-Waite constants (as in armkit.numeric.trigkernel)
_TWO_OVER_PI = 0.6366197723675814
_PIO2 = (1.57079632673412561417, 6.07710050630396597660e-11, 2.02226624871116645580e-21)
_SIN = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
        2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
_COS = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
        -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


def _double(x: float) -> str:
    """Return the exact LLVM literal of a double."""
    return "0x%016X" % struct.unpack("<Q", struct.pack("<d", float(x)))[0]


class _Lines:
    """An LLVM function body under construction (numbered temporaries)."""

    def __init__(self):
        self.lines: list[str] = []
        self._count = 0

    def new(self, text: str) -> str:
        self._count += 1
        name = f"%v{self._count}"
        self.lines.append(f"  {name} = {text}")
        return name

    def add(self, text: str) -> None:
        self.lines.append(text)


def _trig_function() -> str:
    """``trig(x, stride, count, s, c)``: ``s[i], c[i] = sin, cos of x[i * stride]``."""
    f = _Lines()
    fl = _TRIG_FLAGS

    def poly(z: str, coefficients: Sequence[float]) -> str:
        # c0 + z*(c1 + z*(... + z*c5)), innermost first, as written in trigkernel
        acc = _double(coefficients[-1])
        for c in reversed(coefficients[:-1]):
            acc = f.new(f"fmul {fl} double {z}, {acc}")
            acc = f.new(f"fadd {fl} double {_double(c)}, {acc}")
        return acc

    f.add("entry:")
    f.add("  %empty = icmp sle i64 %count, 0")
    f.add("  br i1 %empty, label %done, label %loop")
    f.add("loop:")
    f.add("  %i = phi i64 [0, %entry], [%next, %loop]")
    index = f.new("mul i64 %i, %stride")
    pointer = f.new(f"getelementptr inbounds double, ptr %x, i64 {index}")
    v = f.new(f"load double, ptr {pointer}")
    scaled = f.new(f"fmul {fl} double {v}, {_double(_TWO_OVER_PI)}")
    shifted = f.new(f"fadd {fl} double {scaled}, {_double(0.5)}")
    k = f.new(f"call {fl} double @llvm.floor.f64(double {shifted})")
    r = v
    for part in _PIO2:
        product = f.new(f"fmul {fl} double {k}, {_double(part)}")
        r = f.new(f"fsub {fl} double {r}, {product}")
    z = f.new(f"fmul {fl} double {r}, {r}")
    zr = f.new(f"fmul {fl} double {z}, {r}")
    sp = f.new(f"fmul {fl} double {zr}, {poly(z, _SIN)}")
    sn = f.new(f"fadd {fl} double {r}, {sp}")
    half = f.new(f"fmul {fl} double {_double(0.5)}, {z}")
    zz = f.new(f"fmul {fl} double {z}, {z}")
    cp = f.new(f"fmul {fl} double {zz}, {poly(z, _COS)}")
    inner = f.new(f"fsub {fl} double {half}, {cp}")
    cs = f.new(f"fsub {fl} double {_double(1.0)}, {inner}")
    n = f.new(f"fptosi double {k} to i64")
    odd = f.new(f"and i64 {n}, 1")
    is_odd = f.new(f"icmp ne i64 {odd}, 0")
    a = f.new(f"select i1 {is_odd}, double {cs}, double {sn}")
    b = f.new(f"select i1 {is_odd}, double {sn}, double {cs}")
    two = f.new(f"and i64 {n}, 2")
    flip_s = f.new(f"icmp ne i64 {two}, 0")
    na = f.new(f"fneg {fl} double {a}")
    s_value = f.new(f"select i1 {flip_s}, double {na}, double {a}")
    n1 = f.new(f"add i64 {n}, 1")
    two1 = f.new(f"and i64 {n1}, 2")
    flip_c = f.new(f"icmp ne i64 {two1}, 0")
    nb = f.new(f"fneg {fl} double {b}")
    c_value = f.new(f"select i1 {flip_c}, double {nb}, double {b}")
    s_pointer = f.new("getelementptr inbounds double, ptr %s, i64 %i")
    f.add(f"  store double {s_value}, ptr {s_pointer}")
    c_pointer = f.new("getelementptr inbounds double, ptr %c, i64 %i")
    f.add(f"  store double {c_value}, ptr {c_pointer}")
    f.add("  %next = add nuw nsw i64 %i, 1")
    f.add("  %more = icmp slt i64 %next, %count")
    f.add("  br i1 %more, label %loop, label %check")
    # large, infinite and nan angles: libm (a separate loop, so the first one vectorizes)
    f.add("check:")
    f.add("  %j = phi i64 [0, %loop], [%jnext, %checknext]")
    index = f.new("mul i64 %j, %stride")
    pointer = f.new(f"getelementptr inbounds double, ptr %x, i64 {index}")
    v = f.new(f"load double, ptr {pointer}")
    magnitude = f.new(f"call double @llvm.fabs.f64(double {v})")
    large = f.new(f"fcmp ugt double {magnitude}, {_double(1e5)}")
    f.add(f"  br i1 {large}, label %libm, label %checknext")
    f.add("libm:")
    s_value = f.new(f"call double @sin(double {v})")
    c_value = f.new(f"call double @cos(double {v})")
    s_pointer = f.new("getelementptr inbounds double, ptr %s, i64 %j")
    f.add(f"  store double {s_value}, ptr {s_pointer}")
    c_pointer = f.new("getelementptr inbounds double, ptr %c, i64 %j")
    f.add(f"  store double {c_value}, ptr {c_pointer}")
    f.add("  br label %checknext")
    f.add("checknext:")
    f.add("  %jnext = add nuw nsw i64 %j, 1")
    f.add("  %jmore = icmp slt i64 %jnext, %count")
    f.add("  br i1 %jmore, label %check, label %done")
    f.add("done:")
    f.add("  ret void")
    return ("define internal void @trig(ptr nocapture readonly %x, i64 %stride, i64 %count, "
            "ptr noalias nocapture %s, ptr noalias nocapture %c) nounwind noinline {\n"
            + "\n".join(f.lines) + "\n}\n")


def _emit(f: _Lines, node: ast.AST, names: dict[str, str]) -> str:
    """Emit ``node`` (arithmetic of :func:`armkit.numeric.straight.supported`) in Python's order."""
    if isinstance(node, ast.Name):
        return names[node.id]
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
        return _double(node.value)
    if isinstance(node, ast.UnaryOp):
        value = _emit(f, node.operand, names)
        return f.new(f"fneg {_BODY_FLAGS} double {value}") if isinstance(
            node.op, ast.USub) else value
    if not isinstance(node, ast.BinOp):  # straight.supported admits nothing else
        raise ValueError(f"not a native body: {ast.dump(node)}")
    if isinstance(node.op, ast.Pow):
        return _power(f, _emit(f, node.left, names), node.right)
    left = _emit(f, node.left, names)
    right = _emit(f, node.right, names)
    return f.new(f"{BINARY[type(node.op)]} {_BODY_FLAGS} double {left}, {right}")


def _power(f: _Lines, base: str, exponent_node: ast.AST) -> str:
    """Emit ``base ** n`` for an integer literal ``n``, by repeated squaring (as numba does)."""
    negative = isinstance(exponent_node, ast.UnaryOp)
    node = exponent_node.operand if isinstance(exponent_node, ast.UnaryOp) else exponent_node
    exponent = node.value if isinstance(node, ast.Constant) and type(node.value) is int else 0
    result = None
    square = base
    while exponent:
        if exponent & 1:
            result = square if result is None else f.new(
                f"fmul {_BODY_FLAGS} double {result}, {square}")
        exponent >>= 1
        if exponent:
            square = f.new(f"fmul {_BODY_FLAGS} double {square}, {square}")
    if result is None:
        result = _double(1.0)
    return f.new(f"fdiv {_BODY_FLAGS} double {_double(1.0)}, {result}") if negative else result


def module_ir(name: str, sizes: Sequence[int], trig: Sequence[tuple[int, int]],
              statements: Sequence[tuple[str, str]], outputs: Sequence[str]) -> str:
    """Return the LLVM IR of the batched kernel ``name(n, a0, ..., out)``.

    Each array argument is the address of a pointer to the array's data (for a NumPy
    array, ``id(array) + DATA_OFFSET``: the ``data`` field of the array object), so a
    call needs no ctypes view of the arrays.

    ``statements`` and ``outputs`` are the scalar code (Python arithmetic source) reading
    ``_a{k}_{i}`` (input ``k``, column ``i``) and ``_s{k}_{i}``/``_c{k}_{i}`` (sine and
    cosine of that input, for the ``(k, i)`` in ``trig``).
    """
    trees = parse(tuple(v for _, v in statements) + tuple(outputs))
    if trees is None:
        raise ValueError("the kernel body is not Python arithmetic")
    parsed = list(zip([target for target, _ in statements], trees[:len(statements)],
                      strict=True))
    results = list(trees[len(statements):])
    width = len(outputs)
    f = _Lines()
    f.add("entry:")
    for k in range(len(sizes)):  # each argument holds the address of the array's data
        f.add(f"  %a{k} = load ptr, ptr %a{k}.at")
    f.add("  %out = load ptr, ptr %out.at")
    if trig:
        f.add(f"  %t = alloca [{2 * len(trig) * BLOCK} x double], align 64")
    f.add("  %none = icmp sle i64 %n, 0")
    f.add("  br i1 %none, label %exit, label %block")
    f.add("block:")
    f.add("  %b0 = phi i64 [0, %entry], [%b0next, %states.done]")
    f.add("  %rest = sub i64 %n, %b0")
    f.add(f"  %short = icmp slt i64 %rest, {BLOCK}")
    f.add(f"  %m = select i1 %short, i64 %rest, i64 {BLOCK}")
    for j, (k, i) in enumerate(trig):
        row = f.new(f"mul i64 %b0, {sizes[k]}")
        start = f.new(f"add i64 {row}, {i}")
        x = f.new(f"getelementptr inbounds double, ptr %a{k}, i64 {start}")
        s = f.new(f"getelementptr inbounds double, ptr %t, i64 {2 * j * BLOCK}")
        c = f.new(f"getelementptr inbounds double, ptr %t, i64 {(2 * j + 1) * BLOCK}")
        f.add(f"  call void @trig(ptr {x}, i64 {sizes[k]}, i64 %m, ptr {s}, ptr {c})")
    f.add("  br label %state")
    f.add("state:")
    f.add("  %j = phi i64 [0, %block], [%jnext, %state]")
    f.add("  %b = add i64 %b0, %j")
    names: dict[str, str] = {}
    for k, size in enumerate(sizes):
        row = f.new(f"mul i64 %b, {size}")
        for i in range(size):
            index = f.new(f"add i64 {row}, {i}")
            pointer = f.new(f"getelementptr inbounds double, ptr %a{k}, i64 {index}")
            names[f"_a{k}_{i}"] = f.new(f"load double, ptr {pointer}")
    for j, (k, i) in enumerate(trig):
        for line, kind in ((2 * j, "s"), (2 * j + 1, "c")):
            index = f.new(f"add i64 %j, {line * BLOCK}")
            pointer = f.new(f"getelementptr inbounds double, ptr %t, i64 {index}")
            names[f"_{kind}{k}_{i}"] = f.new(f"load double, ptr {pointer}")
    for target, tree in parsed:
        names[target] = _emit(f, tree, names)
    row = f.new(f"mul i64 %b, {width}")
    for i, tree in enumerate(results):
        value = _emit(f, tree, names)
        index = f.new(f"add i64 {row}, {i}")
        pointer = f.new(f"getelementptr inbounds double, ptr %out, i64 {index}")
        f.add(f"  store double {value}, ptr {pointer}")
    f.add("  %jnext = add nuw nsw i64 %j, 1")
    f.add("  %jmore = icmp slt i64 %jnext, %m")
    f.add("  br i1 %jmore, label %state, label %states.done, !llvm.loop !0")
    f.add("states.done:")
    f.add(f"  %b0next = add nuw nsw i64 %b0, {BLOCK}")
    f.add("  %bmore = icmp slt i64 %b0next, %n")
    f.add("  br i1 %bmore, label %block, label %exit")
    f.add("exit:")
    f.add("  ret void")
    arguments = ", ".join([f"ptr nocapture readonly %a{k}.at" for k in range(len(sizes))]
                          + ["ptr nocapture readonly %out.at"])
    return ("declare double @llvm.floor.f64(double)\n"
            "declare double @llvm.fabs.f64(double)\n"
            "declare double @sin(double) nounwind\n"
            "declare double @cos(double) nounwind\n\n"
            + (_trig_function() if trig else "")
            + f"\ndefine void @{name}(i64 %n, {arguments}) nounwind noinline {{\n"
            + "\n".join(f.lines) + "\n}\n\n"
            + _one_state_function(name, sizes)
            # the loop over states runs the body once per state, as numba's kernels did:
            # LLVM's loop vectorizer would spend most of the compile time on it
            + '!0 = distinct !{!0, !1}\n!1 = !{!"llvm.loop.vectorize.enable", i1 false}\n')


def _one_state_function(name: str, sizes: Sequence[int]) -> str:
    """``{name}_one(a0, ..., out, ndarray, float64) -> i32``: one state, inputs checked.

    The arguments are NumPy array objects (``id(array)``) and the addresses of the types
    ``numpy.ndarray`` and ``numpy.dtype(float64)``; each input must be exactly an ndarray,
    1-D, of its input size, unit stride and float64 (read from the array object's fields,
    at the offsets :func:`_layout` checked), else the result is 0 and nothing is written;
    ``out`` (made by the caller with ``numpy.empty``) gets the result, and 1 is returned.
    """
    f = _Lines()
    f.add("entry:")
    f.add("  br label %check0")
    o = _OFFSETS
    for k, size in enumerate(sizes):
        f.add(f"check{k}:")
        kind = f.new(f"getelementptr i8, ptr %a{k}, i64 {o['type']}")
        kind = f.new(f"load ptr, ptr {kind}")
        exact = f.new(f"icmp eq ptr {kind}, %ndarray")
        f.add(f"  br i1 {exact}, label %fields{k}, label %refuse")
        f.add(f"fields{k}:")
        nd = f.new(f"getelementptr i8, ptr %a{k}, i64 {o['nd']}")
        nd = f.new(f"load i32, ptr {nd}")
        one_d = f.new(f"icmp eq i32 {nd}, 1")
        dims = f.new(f"getelementptr i8, ptr %a{k}, i64 {o['dimensions']}")
        dims = f.new(f"load ptr, ptr {dims}")
        length = f.new(f"load i64, ptr {dims}")
        sized = f.new(f"icmp eq i64 {length}, {size}")
        strides = f.new(f"getelementptr i8, ptr %a{k}, i64 {o['strides']}")
        strides = f.new(f"load ptr, ptr {strides}")
        stride = f.new(f"load i64, ptr {strides}")
        unit = f.new(f"icmp eq i64 {stride}, 8")
        descr = f.new(f"getelementptr i8, ptr %a{k}, i64 {o['descr']}")
        descr = f.new(f"load ptr, ptr {descr}")
        double = f.new(f"icmp eq ptr {descr}, %float64")
        both = f.new(f"and i1 {one_d}, {sized}")
        both = f.new(f"and i1 {both}, {unit}")
        both = f.new(f"and i1 {both}, {double}")
        f.add(f"  br i1 {both}, label %check{k + 1}, label %refuse")
    f.add(f"check{len(sizes)}:")
    slots = [f.new(f"getelementptr i8, ptr %a{k}, i64 {o['data']}") for k in range(len(sizes))]
    slots.append(f.new(f"getelementptr i8, ptr %out, i64 {o['data']}"))
    f.add(f"  call void @{name}(i64 1, {', '.join(f'ptr {x}' for x in slots)})")
    f.add("  ret i32 1")
    f.add("refuse:")
    f.add("  ret i32 0")
    arguments = ", ".join([f"ptr readonly %a{k}" for k in range(len(sizes))]
                          + ["ptr readonly %out", "ptr %ndarray", "ptr %float64"])
    return (f"define i32 @{name}_one({arguments}) nounwind {{\n" + "\n".join(f.lines)
            + "\n}\n\n")


# ------------------------------------------------------------------------------------------
# compiling and loading
# ------------------------------------------------------------------------------------------
_STATE: dict = {}


def _llvm():
    """``{"llvm": llvmlite.binding, "machine": (...) -> target machine, "tag": machine tag}``."""
    if not _STATE:
        import llvmlite
        import llvmlite.binding as llvm

        llvm.initialize_native_target()
        llvm.initialize_native_asmprinter()
        triple = llvm.get_process_triple()
        cpu = llvm.get_host_cpu_name()
        try:
            features = llvm.get_host_cpu_features().flatten()
        except RuntimeError:
            features = ""
        target = llvm.Target.from_triple(triple)

        def machine():
            # the host CPU and its features, code for JIT loading (numba's settings)
            return target.create_target_machine(cpu=cpu, features=features, opt=3,
                                                reloc="static", codemodel="jitdefault",
                                                jit=True)

        tag = hashlib.sha256(repr((triple, cpu, features, llvm.llvm_version_info,
                                   llvmlite.__version__)).encode()).hexdigest()[:12]
        _STATE.update(llvm=llvm, machine=machine, compiler=machine(), tag=tag)
    return _STATE


def _object_code(ir: str) -> bytes:
    """Optimize ``ir`` (-O3, loop vectorization, as numba) and return its machine code."""
    state = _llvm()
    llvm, machine = state["llvm"], state["compiler"]
    module = llvm.parse_assembly(ir)
    module.triple = llvm.get_process_triple()
    module.data_layout = str(machine.target_data)
    module.verify()
    tuning = llvm.create_pipeline_tuning_options(speed_level=3)
    tuning.loop_vectorization = True
    tuning.slp_vectorization = False
    builder = llvm.create_pass_builder(machine, tuning)
    builder.getModulePassManager().run(module, builder)
    return machine.emit_object(module)


def _read_object(path: Path) -> bytes | None:
    """Return the machine code stored at ``path`` (None when missing or damaged)."""
    try:
        data = path.read_bytes()
    except OSError:
        return None
    head = len(_MAGIC) + 32
    if len(data) <= head or not data.startswith(_MAGIC):
        return None
    code = data[head:]
    return code if hashlib.sha256(code).digest() == data[len(_MAGIC):head] else None


def machine_path(folder: Path, digest: str) -> Path:
    """Where the machine code of kernel ``digest`` is kept for this machine."""
    return folder / f"k{digest}-{_llvm()['tag']}.o"


def native_kernel(folder: Path, digest: str, sizes: Sequence[int],
                  trig: Sequence[tuple[int, int]], statements: Sequence[tuple[str, str]],
                  outputs: Sequence[str]) -> tuple[Callable[..., None], Callable[..., None]]:
    """Return ``(kernel(n, a0_at, ..., out_at), one(a0, ..., out, ndarray, float64))``.

    ctypes functions: the batch kernel, ``x_at`` being ``id(x) + DATA_OFFSET`` (see the
    module docstring), releases the GIL (batches on threads); the one-state entry point
    (:func:`_one_state_function`, arguments ``id(...)``) holds it (less overhead).

    Loaded from ``folder`` when its machine code is there and intact, else compiled and
    stored (see the module docstring).
    """
    loaded = _LOADED.get(digest)
    if loaded is not None:
        return loaded
    if DATA_OFFSET is None:  # pragma: no cover - see _data_offset
        raise RuntimeError("the data pointer of a NumPy array is not where expected")
    state = _llvm()
    llvm = state["llvm"]
    name = f"k{digest}"
    path = machine_path(folder, digest)
    code = _read_object(path)
    if code is None:
        code = _object_code(module_ir(name, sizes, trig, statements, outputs))
        try:
            write_atomic(path, _MAGIC + hashlib.sha256(code).digest() + code)
        except OSError:  # a cache folder we cannot write: compiled again next time
            pass
    # one engine per kernel (it owns the code; the kernel keeps it alive), so loading a
    # kernel again never defines its symbol twice in one engine
    engine = llvm.create_mcjit_compiler(llvm.parse_assembly(""), state["machine"]())
    engine.add_object_file(llvm.ObjectFileRef.from_data(code))
    engine.finalize_object()
    address = engine.get_function_address(name)
    single = engine.get_function_address(f"{name}_one")
    if not (address and single):
        raise RuntimeError(f"the compiled kernel {name} has no entry point")
    arguments = (ctypes.c_int64, *([ctypes.c_void_p] * (len(sizes) + 1)))
    kernels = (ctypes.CFUNCTYPE(None, *arguments)(address),
               ctypes.PYFUNCTYPE(ctypes.c_int, *([ctypes.c_void_p] * (len(sizes) + 3)))(
                   single))
    for kernel in kernels:
        kernel.engine = engine  # type: ignore[attr-defined]
    _LOADED[digest] = kernels
    return kernels


_LOADED: dict[str, tuple[Callable[..., None], Callable[..., None]]] = {}


_OFFSETS = {"type": 8, "data": 16, "nd": 24, "dimensions": 32, "strides": 40, "descr": 56}
"""Where CPython's object header and NumPy's ``PyArrayObject_fields`` keep an array's type,
data, number of dimensions, dimensions, strides and dtype (NumPy's C API, 64-bit)."""


def _layout() -> bool:
    """Whether the fields are at :data:`_OFFSETS` in this process (checked on probes)."""
    import numpy

    def word(a, field: str, kind=ctypes.c_void_p):
        return kind.from_address(id(a) + _OFFSETS[field]).value

    probes = [numpy.empty(n) for n in (1, 7, 1000)] + [numpy.empty((3, 5), numpy.float32).T]
    return ctypes.sizeof(ctypes.c_void_p) == 8 and all(
        word(a, "type") == id(type(a)) and word(a, "data") == a.ctypes.data
        and word(a, "nd", ctypes.c_int32) == a.ndim and word(a, "descr") == id(a.dtype)
        and [ctypes.c_int64.from_address(word(a, "dimensions") + 8 * i).value
             for i in range(a.ndim)] == list(a.shape)
        and [ctypes.c_int64.from_address(word(a, "strides") + 8 * i).value
             for i in range(a.ndim)] == list(a.strides) for a in probes)


DATA_OFFSET = _OFFSETS["data"] if _layout() else None
"""``id(array) + DATA_OFFSET`` is the address of ``array``'s data pointer (None: the
array object's fields are not where :data:`_OFFSETS` says, and native kernels are off)."""


__all__ = ["BLOCK", "DATA_OFFSET", "machine_path", "module_ir", "native_kernel"]
