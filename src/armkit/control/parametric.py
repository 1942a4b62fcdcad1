r"""A controller's model with its parameters as inputs: exact or deliberately wrong.

A tracking controller computes its torque from its own model of the robot. Here that model is
compiled with its parameters :math:`\theta` (the dynamic coefficients :math:`a_i` of
:mod:`armkit.model.coefficients`, else the link parameters) as inputs, so a batch of
controllers can use the true values or perturbed ones (e.g. every :math:`a_i` off by ±20 %)
while the plant keeps the true values (:func:`armkit.sim.tracking.simulate_tracking`).
See ``docs/tracking-control.md``.

Examples
--------
>>> import numpy as np
>>> from armkit.model import derive_dynamics
>>> from armkit.model.anthropometry import human_arm
>>> family = controller_family(derive_dynamics(human_arm().robot()))
>>> family.inputs, [str(a) for a in family.model.theta]
('dynamic coefficients', ['a1', 'a2', 'a3', 'a4', 'a5'])
>>> family.model.bind().M(np.zeros((3, 2))).shape
(3, 2, 2)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, NamedTuple, Sequence

import numpy as np
import sympy as sp

from armkit.errors import MissingValueError
from armkit.model.coefficients import CoefficientsUnavailable, dynamic_coefficients
from armkit.model.equations import EquationsOfMotion
from armkit.numeric.evaluate import numeric_function
from armkit.symbolic.types import IM


def christoffel_factor(M: sp.MatrixBase, q: Sequence[sp.Symbol], dq: Sequence[sp.Symbol]) -> IM:
    r"""Return the Christoffel factorization :math:`S_{kj} = \sum_i c_{kij}\dot q_i`.

    ``M(q)`` may be any inertia matrix (e.g. one written in dynamic coefficients).
    """
    n = len(q)
    M = sp.Matrix(M)
    S = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            S[k, j] = sp.expand(sum((sp.Rational(1, 2) * (M[k, j].diff(q[i]) + M[k, i].diff(q[j])
                                                          - M[i, j].diff(q[k])) * dq[i]
                                     for i in range(n)), sp.Integer(0)))
    return IM(S)


def _fused(matrices: Sequence[sp.MatrixBase], groups: Sequence[Sequence[sp.Symbol]],
           fixed: Mapping[sp.Symbol, float]) -> Callable[..., list[np.ndarray]]:
    """One compiled function for several matrices (the simulation's inner loop)."""
    ms = [sp.Matrix(m).subs(fixed) if fixed else sp.Matrix(m) for m in matrices]
    entries = [e for m in ms for e in m]
    sizes = [len(g) for g in groups]
    func = sp.lambdify([s for g in groups for s in g], entries, modules="numpy", cse=True)
    shapes = [m.shape for m in ms]

    def evaluate(*inputs: np.ndarray) -> list[np.ndarray]:
        arrays = [np.asarray(a, dtype=float) for a in inputs]
        batch = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
        columns = [a[..., i] for a, size in zip(arrays, sizes, strict=True) for i in range(size)]
        out = np.empty(batch + (len(entries),))
        for i, v in enumerate(func(*columns)):
            out[..., i] = v
        parts, k = [], 0
        for rows, cols in shapes:
            part = out[..., k:k + rows * cols].reshape(batch + (rows, cols))
            parts.append(part[..., 0] if cols == 1 else part)
            k += rows * cols
        return parts

    return evaluate


@dataclass(frozen=True, eq=False)
class ParametricModel:
    """A model ``M, c, g, S`` compiled with its parameters ``theta`` as inputs.

    Attributes
    ----------
    theta : tuple of sympy.Symbol
        The parameters (dynamic coefficients ``a1..ap``, or link parameters).
    nominal : numpy.ndarray, shape (p,)
        Their true values.
    """

    theta: tuple[sp.Symbol, ...]
    nominal: np.ndarray
    n: int
    _M: Callable
    _c: Callable
    _g: Callable
    _S: Callable
    _all: Callable  # (q, dq, theta) -> (M, c, g, S) in one call, common subexpressions shared

    @staticmethod
    def build(M: sp.MatrixBase, c: sp.MatrixBase, g: sp.MatrixBase, q: Sequence[sp.Symbol],
              dq: Sequence[sp.Symbol], theta: Sequence[sp.Symbol],
              nominal: Mapping[sp.Symbol, float], S: sp.MatrixBase | None = None
              ) -> "ParametricModel":
        """Compile the matrices; ``S`` defaults to the Christoffel factorization of ``M``.

        Parameters
        ----------
        M, S : sympy matrix, shape (n, n)
            Inertia matrix and Christoffel factor, in ``q, dq`` and ``theta``.
        c, g : sympy matrix, shape (n, 1)
            Coriolis/centrifugal and gravity terms [N m].
        q, dq : sequence of sympy.Symbol, length n
            Joint position and velocity symbols.
        theta : sequence of sympy.Symbol, length p
            The parameters that become inputs.
        nominal : mapping of sympy.Symbol to float
            Values of ``theta`` (the nominal ones) and of every other parameter (fixed).

        Raises
        ------
        MissingValueError
            When a parameter in ``theta`` has no value in ``nominal``.
        """
        theta = tuple(theta)
        fixed = {k: v for k, v in nominal.items() if k not in theta}
        S = christoffel_factor(M, q, dq) if S is None else S
        missing = [s for s in theta if s not in nominal]
        if missing:
            raise MissingValueError("the tracking simulation needs numeric values for "
                                    + ", ".join(map(str, missing)) + " (give them in [params])")
        f = {name: numeric_function(m, groups, params=fixed, what=f"{name}(q)")
             for name, m, groups in (("M", M, [q, theta]), ("c", c, [q, dq, theta]),
                                     ("g", g, [q, theta]), ("S", S, [q, dq, theta]))}
        return ParametricModel(theta, np.array([float(nominal[s]) for s in theta]), len(q),
                               f["M"], f["c"], f["g"], f["S"],
                               _fused([M, c, g, S], [q, dq, theta], fixed))

    @staticmethod
    def fixed(M: Callable, c: Callable, g: Callable, S: Callable, n: int) -> "ParametricModel":
        """Wrap numeric ``M(q), c(q, dq), g(q), S(q, dq)`` as a model with no parameter.

        For a numeric model (every link given by numbers): ``theta`` is empty and the
        functions (batched, ``c`` and ``g`` of shape ``batch + (n,)``) ignore the values.
        """
        def all_terms(q, dq, _theta) -> list[np.ndarray]:
            return [M(q), c(q, dq), g(q), S(q, dq)]

        return ParametricModel((), np.zeros(0), n, lambda q, _t: M(q),
                               lambda q, dq, _t: c(q, dq)[..., None],
                               lambda q, _t: g(q)[..., None], lambda q, dq, _t: S(q, dq),
                               all_terms)

    def bind(self, values: np.ndarray | None = None) -> "BoundModel":
        """Return the model at parameter values (shape ``(p,)`` or ``batch + (p,)``).

        By default the parameters are nominal.
        """
        values = self.nominal if values is None else np.asarray(values, dtype=float)
        return BoundModel(self, values)


@dataclass(frozen=True, eq=False)
class BoundModel:
    """A :class:`ParametricModel` at fixed parameter values: ``M(q), c(q, dq), g(q), S(q, dq)``."""

    model: ParametricModel
    values: np.ndarray

    def M(self, q):  # noqa: N802 - math symbol
        """Inertia matrix, ``batch + (n, n)``."""
        return self.model._M(q, self.values)

    def c(self, q, dq):
        """Coriolis and centrifugal terms, ``batch + (n,)``."""
        return self.model._c(q, dq, self.values)[..., 0]

    def g(self, q):
        """Gravity terms, ``batch + (n,)``."""
        return self.model._g(q, self.values)[..., 0]

    def S(self, q, dq):  # noqa: N802 - math symbol
        """Christoffel factorization, ``batch + (n, n)``."""
        return self.model._S(q, dq, self.values)

    def terms(self, q, dq) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(M, c, g, S)`` at once (one compiled call)."""
        return tuple(self.model._all(q, dq, self.values))

    def forward(self, q, dq, u):
        """Forward dynamics ``ddq = M^-1 (u - c - g)``."""
        M, c, g, _ = self.terms(q, dq)
        return np.linalg.solve(M, (u - c - g)[..., None])[..., 0]


class ControllerFamily(NamedTuple):
    """A controller's model with its parameters as inputs, and what those parameters are.

    Attributes
    ----------
    model : ParametricModel
        ``M, c, g, S`` compiled with ``theta`` as inputs, ``nominal`` the true values.
    inputs : str
        ``"dynamic coefficients"`` (``theta = a1..ap``) or ``"link parameters"`` (when the
        model has no dynamic coefficients, :mod:`armkit.model.coefficients`).
    """

    model: ParametricModel
    inputs: str


def controller_family(eom: EquationsOfMotion) -> ControllerFamily:
    """Return the model a tracking controller uses, with its parameters as inputs.

    The parameters are the dynamic coefficients when every one has a value (else the link
    parameters): perturbing ``model.nominal`` gives a controller whose model is off while
    the plant keeps the true values.

    Raises
    ------
    MissingValueError
        When a link parameter has no value in ``eom.robot.params``.

    Examples
    --------
    >>> from armkit.model import derive_dynamics
    >>> from armkit.model.anthropometry import human_arm
    >>> family = controller_family(derive_dynamics(human_arm().robot()))
    >>> family.inputs, [str(a) for a in family.model.theta]
    ('dynamic coefficients', ['a1', 'a2', 'a3', 'a4', 'a5'])
    """
    robot = eom.robot
    params = dict(robot.params)
    try:
        k = dynamic_coefficients(eom)
        values = k.values(params)
        if len(values) == len(k.symbols):
            return ControllerFamily(ParametricModel.build(k.M, k.c, k.g, robot.q, robot.dq,
                                                          k.symbols, values),
                                    "dynamic coefficients")
    except CoefficientsUnavailable:
        pass
    theta = sorted(params, key=lambda s: s.name)
    return ControllerFamily(ParametricModel.build(eom.M, eom.c, eom.g, robot.q, robot.dq,
                                                  theta, params, S=eom.S), "link parameters")
