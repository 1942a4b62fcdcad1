"""Numeric functions of symbolic results: SymPy -> NumPy, batched over leading axes.

:func:`numeric_function` turns a matrix expression into a function of arrays; inputs
may carry leading batch axes and the output gets shape ``batch + matrix.shape``. It is
:func:`armkit.numeric.compile.compile_matrix` with the NumPy backend (shared common
subexpressions, angle-addition trigonometry, no compile step): the route for one-off and
moderate evaluations; :func:`compile_dynamics` and ``compile_matrix(backend="auto")`` give
numba kernels for hot loops.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.display import RichDisplay
from armkit.model.equations import EquationsOfMotion
from armkit.model.kinematics import geometric_jacobian, time_derivative
from armkit.numeric.cache import cached_dynamics, content_key
from armkit.numeric.compile import (
    Backend,
    CompiledFunction,
    compile_matrix,
    resolve_backend,
    store_function,
    stored_function,
    substitute,
)
from armkit.symbolic.printed import expression_digest


def numeric_function(matrix: sp.MatrixBase | sp.Expr, inputs: Sequence[Sequence[sp.Symbol]],
                     *, params: Mapping[sp.Symbol, float] | None = None,
                     what: str = "expression") -> Callable[..., np.ndarray]:
    """Compile ``matrix`` into ``f(x1, x2, ...)``.

    Each ``xk`` is an array whose last axis runs over the symbols ``inputs[k]``.

    Raises
    ------
    MissingValueError
        When a parameter is left without a numeric value.

    Examples
    --------
    >>> q1, q2 = sp.symbols("q1 q2")
    >>> f = numeric_function(sp.Matrix([[sp.cos(q1), q2], [0, 1]]), [(q1, q2)])
    >>> f(np.array([[0.0, 2.0], [np.pi, 3.0]])).shape
    (2, 2, 2)
    """
    return compile_matrix(matrix, inputs, params=params, backend="numpy", what=what)


@dataclass(frozen=True)
class NumericDynamics:
    """Numeric M(q), c(q, dq), g(q), S(q, dq) and u(q, dq, ddq), batched.

    Every function takes arrays with last axis n and returns shape ``batch + (n, n)``
    or ``batch + (n,)``.
    """

    M: Callable[[np.ndarray], np.ndarray]
    c: Callable[[np.ndarray, np.ndarray], np.ndarray]
    g: Callable[[np.ndarray], np.ndarray]
    S: Callable[[np.ndarray, np.ndarray], np.ndarray]
    n: int
    friction: Callable[[np.ndarray], np.ndarray] | None = None

    @staticmethod
    def from_equations(eom, params: Mapping[sp.Symbol, float] | None = None) -> "NumericDynamics":
        """Compile the functions of an :class:`~armkit.model.dynamics.EquationsOfMotion`."""
        robot = eom.robot
        params = dict(robot.params) if params is None else dict(params)
        q, dq = robot.q, robot.dq
        M = numeric_function(eom.M, [q], params=params, what="M(q)")
        c = numeric_function(eom.c, [q, dq], params=params, what="c(q, dq)")
        g = numeric_function(eom.g, [q], params=params, what="g(q)")
        S = numeric_function(eom.S, [q, dq], params=params, what="S(q, dq)")
        friction = None
        if eom.friction is not None:
            f = numeric_function(eom.friction, [dq], params=params, what="friction(dq)")
            friction = lambda a: f(a)[..., 0]  # noqa: E731
        return NumericDynamics(M=M, c=lambda a, b: c(a, b)[..., 0], g=lambda a: g(a)[..., 0],
                               S=S, n=robot.n, friction=friction)

    def friction_torque(self, dq: np.ndarray) -> np.ndarray:
        r"""Joint friction :math:`F_v \dot q + F_s\,\mathrm{sgn}(\dot q)` (zero without one)."""
        if self.friction is None:
            return np.zeros(np.shape(dq))
        return self.friction(dq)

    def u(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Inverse dynamics ``M ddq + c + g + friction``."""
        return (np.einsum("...ij,...j->...i", self.M(q), ddq) + self.c(q, dq) + self.g(q)
                + self.friction_torque(dq))

    def forward(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        r"""Forward dynamics ``ddq = M^-1 (u - c - g - friction)``.

        Coulomb friction enters exactly, :math:`\mathrm{sgn}(0) = 0` (no stiction): a
        fixed-step integrator then chatters around a velocity reversal within one step.
        """
        rhs = u - self.c(q, dq) - self.g(q) - self.friction_torque(dq)
        return np.linalg.solve(self.M(q), rhs[..., None])[..., 0]


@dataclass(frozen=True)
class CompiledDynamics(RichDisplay):
    """Compiled M(q), c(q, dq), g(q), S(q, dq), u(q, dq, ddq), tip J(q) and J̇(q, dq).

    Built by :func:`compile_dynamics`; every function is a
    :class:`~armkit.numeric.compile.CompiledFunction` (batched over leading axes). ``M`` has
    shape ``batch + (n, n)``, ``c``, ``g``, ``u`` ``batch + (n,)``, ``J``, ``Jdot``
    ``batch + (6, n)`` (linear over angular velocity, base frame).
    """

    n: int
    functions: Mapping[str, CompiledFunction]

    def M(self, q: np.ndarray) -> np.ndarray:
        """Inertia matrix."""
        return self.functions["M"](q)

    def c(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Coriolis and centrifugal terms."""
        return self.functions["c"](q, dq)[..., 0]

    def g(self, q: np.ndarray) -> np.ndarray:
        """Gravity terms."""
        return self.functions["g"](q)[..., 0]

    def S(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Christoffel factorization, ``c = S dq``."""
        return self.functions["S"](q, dq)

    def u(self, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray) -> np.ndarray:
        """Inverse dynamics ``M ddq + c + g + friction`` (one fused kernel)."""
        return self.functions["u"](q, dq, ddq)[..., 0]

    def friction(self, dq: np.ndarray) -> np.ndarray:
        r"""Joint friction :math:`F_v \dot q + F_s\,\mathrm{sgn}(\dot q)` (zero without one)."""
        if "friction" not in self.functions:
            return np.zeros(np.shape(dq))
        return self.functions["friction"](dq)[..., 0]

    def J(self, q: np.ndarray) -> np.ndarray:
        """Geometric Jacobian of the tip."""
        return self.functions["J"](q)

    def Jdot(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Time derivative of the tip Jacobian."""
        return self.functions["Jdot"](q, dq)

    def forward(self, q: np.ndarray, dq: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Forward dynamics ``ddq = M^-1 (u - c - g - friction)``."""
        rhs = np.asarray(u, dtype=float) - self.c(q, dq) - self.g(q) - self.friction(dq)
        return np.linalg.solve(self.M(q), rhs[..., None])[..., 0]


_COMPILED: dict = {}


def _dynamics_sources(eom: EquationsOfMotion) -> dict[str, Callable[[], tuple]]:
    """How to form each compiled function's matrix and its input groups (formed on demand)."""
    robot = eom.robot
    q, dq, ddq = robot.q, robot.dq, robot.ddq

    formed: list[sp.Matrix] = []

    def coriolis() -> sp.Matrix:
        # c = (dq^T C_k dq)_k and u = M ddq + c + g: CSE shares more in these forms than in
        # the collected ones (Puma 560: 1,585 instead of 2,188 operations for u); formed
        # once for both
        if not formed:
            formed.append(sp.Matrix([_quadratic_form(sp.Matrix(C), dq)
                                     for C in eom.christoffel]))
        return formed[0]

    def torque() -> sp.Matrix:
        u = sp.Matrix(eom.M) * sp.Matrix(ddq) + coriolis() + sp.Matrix(eom.g)
        return u + sp.Matrix(eom.friction) if eom.friction is not None else u

    sources: dict[str, Callable[[], tuple]] = {
        "M": lambda: (eom.M, [q]), "c": lambda: (coriolis(), [q, dq]),
        "g": lambda: (eom.g, [q]), "S": lambda: (eom.S, [q, dq]),
        "u": lambda: (torque(), [q, dq, ddq]),
        "J": lambda: (geometric_jacobian(robot), [q]),
        "Jdot": lambda: (time_derivative(geometric_jacobian(robot), robot), [q, dq])}
    if eom.friction is not None:  # the drive train's joint friction F_v dq + F_s sgn(dq)
        sources["friction"] = lambda: (eom.friction, [dq])
    return sources


def _quadratic_form(C: sp.Matrix, v: Sequence[sp.Symbol]) -> sp.Expr:
    """Return ``v^T C v`` as ``sp.Matrix`` forms it, ``sum_j (sum_i v_i C_ij) v_j``.

    Built with one ``Add`` per sum (the same expression as ``(v.T * C * v)[0, 0]``, which
    goes through SymPy's domain matrices: 0.6 s for the UR5's c against 0.02 s here).
    """
    n = len(v)
    row = [sp.Add(*[v[i] * C[i, j] for i in range(n)]) for j in range(n)]
    return sp.Add(*[row[j] * v[j] for j in range(n)])


class _LazyFunctions(Mapping[str, CompiledFunction]):
    """The compiled functions of a model, each generated and compiled on first use.

    So the first ``M``, ``c``, ``g``, ``u`` of a model never wait for ``S``, ``J`` and
    ``J̇``; a function once built is kept.
    """

    def __init__(self, sources: dict[str, Callable[[], tuple]], params: Mapping,
                 backend: Backend, model_key: str = ""):
        self._sources, self._params, self._backend = sources, dict(params), backend
        self._model_key = model_key
        self._built: dict[str, CompiledFunction] = {}

    def __getitem__(self, name: str) -> CompiledFunction:
        if name not in self._built:
            # the generated source of this model's function, kept on disk by the model's
            # content key: a later run neither forms the matrix nor generates code again
            backend = resolve_backend(self._backend)
            parts = (("dynamics-kernel", self._model_key, name, backend)
                     if self._model_key else None)
            found = stored_function(parts) if parts is not None else None
            if found is None:
                matrix, inputs = self._sources[name]()
                found = compile_matrix(matrix, inputs, params=self._params, backend=backend,
                                       what=name, remember=parts is None)
                if parts is not None:
                    store_function(parts, found)
            self._built[name] = found
        return self._built[name]

    def __iter__(self):
        return iter(self._sources)

    def __len__(self) -> int:
        return len(self._sources)


def compile_dynamics(model, params: Mapping[sp.Symbol, float] | None = None, *,
                     backend: Backend = "auto") -> CompiledDynamics:
    """Compile the dynamics of a robot (or of its equations of motion) once per model.

    Parameters
    ----------
    model : Robot or EquationsOfMotion
        A robot is derived through :func:`armkit.numeric.cache.cached_dynamics` (slow
        derivations are kept on disk, keyed by the model's content).
    params : mapping, optional
        Numeric parameter values (default: the robot's own ``params``).
    backend : {"auto", "numba", "numpy"}

    Returns
    -------
    CompiledDynamics
        Cached in memory per (model content, params, backend); each function is generated
        and compiled on its first use.

    Examples
    --------
    >>> from armkit.model import planar_chain, PlanarLink
    >>> arm = planar_chain([PlanarLink("R", 1, 0.5, 1, 0.1), PlanarLink("R", 1, 0.5, 1, 0.1)])
    >>> fast = compile_dynamics(arm, backend="numpy")
    >>> fast.M(np.zeros((4, 2))).shape
    (4, 2, 2)
    """
    eom = model if isinstance(model, EquationsOfMotion) else None
    robot = eom.robot if eom is not None else model
    params = dict(robot.params) if params is None else dict(params)
    key = (content_key(robot, *(f"{k}={v!r}" for k, v in sorted(
        params.items(), key=lambda kv: str(kv[0])))), backend)
    if key not in _COMPILED:
        eom = eom if eom is not None else cached_dynamics(robot)
        _COMPILED[key] = CompiledDynamics(robot.n, _LazyFunctions(
            _dynamics_sources(eom), params, backend, _model_key(key[0], model, eom)))
    return _COMPILED[key]


def _model_key(robot_key: str, model, eom: EquationsOfMotion) -> str:
    """Return the key of a model's stored kernels (``""``: not stored).

    A robot's equations come from :func:`cached_dynamics` and its content key names them;
    equations given directly are named by their own content as well.
    """
    if not isinstance(model, EquationsOfMotion):
        return robot_key
    found = expression_digest((eom.M, eom.g, eom.S, tuple(eom.christoffel),
                               eom.friction if eom.friction is not None else sp.S.Zero))
    return f"{robot_key}:{found[0]}" if found is not None else ""


def numeric_dynamics(eom: EquationsOfMotion,
                     params: Mapping[sp.Symbol, float] | None = None) -> NumericDynamics:
    """Return the numeric M, c, g, S (and u, forward dynamics) of ``eom``.

    The same as :meth:`NumericDynamics.from_equations`; ``params`` default to the robot's.
    """
    return NumericDynamics.from_equations(eom, params)


__all__ = ["CompiledDynamics", "NumericDynamics", "compile_dynamics", "numeric_dynamics",
           "numeric_function", "substitute"]
