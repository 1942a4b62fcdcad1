r"""The numbers of an ``identification`` problem: model, excitation, measurements, estimate.

:func:`identify` derives the model and its dynamic coefficients, finds the base
parameters (:func:`armkit.model.regressor.base_parameters`), builds the excitation (given
or optimized), simulates the measured torques :math:`\tau = M\ddot q + c + g\,(+\,\text{friction})`
from the exact model with seeded noise, estimates :math:`\hat\beta = W^+\tau`, predicts a
validation motion and checks the confidence intervals over ``[noise] runs`` noise draws.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp

from armkit.analysis.identification import (
    Estimate,
    FourierSeries,
    JointLimits,
    Samples,
    coverage,
    least_squares,
    optimize_fourier,
    stack,
)
from armkit.analysis.identification.estimation import numeric_rank
from armkit.control.trajectory import JointTrajectory
from armkit.kinds.identification.cache import model_and_coefficients
from armkit.kinds.identification.inputs import Excitation, IdentificationInputs
from armkit.model import Robot
from armkit.model import t as TIME
from armkit.model.coefficients import DynamicCoefficients
from armkit.model.equations import EquationsOfMotion
from armkit.model.identifiable import Identifiable, identifiable_parameters
from armkit.model.regressor import (
    BaseParameters,
    ParameterColumns,
    base_parameters,
    friction_parameters,
    from_coefficients,
    joined,
)
from armkit.model.symbols import as_expr
from armkit.numeric.arrays import frozen
from armkit.numeric.evaluate import numeric_function

Kernel = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Model:
    """The identification model: coefficients, the full and base parametrizations, kernels.

    ``base`` regroups dependent regressor columns; ``identified`` also drops the base
    parameters that are kinematic multiples of others (the set that is estimated, with
    ``beta_true`` and the kernel ``reduced``).
    """

    eom: EquationsOfMotion
    coefficients: DynamicCoefficients
    columns: ParameterColumns
    base: BaseParameters
    identified: Identifiable
    theta_true: np.ndarray
    beta_true: np.ndarray
    full: Kernel
    reduced: Kernel
    known: Kernel
    measured: Kernel


@dataclass(frozen=True)
class Run:
    """One motion with its torques, exact and measured (noisy), and its stacked regressor."""

    samples: Samples
    tau_true: np.ndarray
    tau: np.ndarray
    W: np.ndarray


@dataclass(frozen=True)
class Identification:
    """Everything :func:`identify` computed."""

    model: Model
    fourier: FourierSeries | None
    excitation: Run
    validation: Run
    predicted: np.ndarray
    full_rank: int
    estimate: Estimate
    covered: np.ndarray | None
    violations: tuple[str, ...]
    limits: JointLimits


def friction_of(eom: EquationsOfMotion) -> sp.MatrixBase | None:
    """Return the model's joint friction torque (the drive train's ``friction``), or ``None``."""
    friction = getattr(eom, "friction", None)
    return None if friction is None else sp.Matrix(friction)


def _values(expressions, robot: Robot) -> np.ndarray:
    values = dict(robot.params)
    return np.array([float(as_expr(e).subs(values)) for e in expressions], dtype=float)


def _kernel(matrix: sp.MatrixBase, args, robot: Robot, what: str) -> Kernel:
    """Compile ``matrix`` with the parameter values put in by ``xreplace`` (fast on big models)."""
    values = {s: sp.Float(v) for s, v in robot.params.items()}
    return numeric_function(sp.Matrix(matrix).xreplace(values), args, what=what)


def build_model(robot: Robot) -> Model:
    """Derive the model, its coefficients and base parameters, and compile the kernels."""
    eom, coefficients = model_and_coefficients(robot)
    columns = from_coefficients(coefficients)
    friction = friction_of(eom)
    if friction is not None and any(e != 0 for e in friction):
        columns = joined(columns, friction_parameters(friction, robot))
    base = base_parameters(columns, robot)
    identified = identifiable_parameters(base, robot)
    args = [robot.q, robot.dq, robot.ddq]
    zero = {a: 0 for a in coefficients.symbols}
    u = sp.Matrix(coefficients.M) * sp.Matrix(robot.ddq) + sp.Matrix(coefficients.c) \
        + sp.Matrix(coefficients.g)
    full = _kernel(columns.regressor, args, robot, "Y")
    reduced = _kernel(identified.regressor, args, robot, "Y_K")
    known = _kernel(u.xreplace(zero), args, robot, "u_0")
    # the measurements: M ddq + c + g of the derived model (not the regressor), + friction
    exact = sp.Matrix(eom.M) * sp.Matrix(robot.ddq) + sp.Matrix(eom.c) + sp.Matrix(eom.g)
    if friction is not None:
        exact += friction
    measured = _kernel(exact, args, robot, "u")

    return Model(eom, coefficients, columns, base, identified,
                 frozen(_values(columns.definitions, robot)),
                 frozen(_values(identified.definitions, robot)), full, reduced,
                 lambda q, dq, ddq: known(q, dq, ddq)[..., 0],
                 lambda q, dq, ddq: measured(q, dq, ddq)[..., 0])


def _times(T: float, dt: float) -> np.ndarray:
    return np.arange(int(np.floor(T / dt + 1e-9)) + 1) * dt


def _sampled(trajectory: JointTrajectory, t: np.ndarray) -> Samples:
    q, dq, ddq = trajectory.sample(t)
    return Samples(frozen(t), frozen(q), frozen(dq), frozen(ddq))


def condition_of(model: Model) -> Callable[[Samples], float]:
    """``cond(W_B)`` along a sampled motion."""
    def condition(samples: Samples) -> float:
        return float(np.linalg.cond(stack(model.reduced, samples.q, samples.dq, samples.ddq)))
    return condition


def excitation_samples(model: Model, excitation: Excitation
                       ) -> tuple[Samples, FourierSeries | None]:
    """Sample the given motion, or optimize the Fourier series and sample it."""
    t = _times(excitation.T, excitation.dt)
    if excitation.trajectory is not None:
        return _sampled(excitation.trajectory, t), None
    settings = excitation.fourier
    if settings is None:  # read() guarantees one of the two
        raise ValueError("no excitation")
    series, _ = optimize_fourier(
        condition_of(model), settings.offset, excitation.limits, harmonics=settings.harmonics,
        base_frequency=settings.base_frequency, samples=settings.samples,
        starts=settings.starts, iterations=settings.iterations,
        rng=np.random.default_rng(settings.seed))
    period = np.arange(settings.samples * 4) / (settings.samples * 4 * settings.base_frequency)
    series = series.within(excitation.limits, np.concatenate([period, t]))
    return series.sample(t), series


def default_validation(excitation: Excitation, n: int) -> JointTrajectory:
    r"""Return a motion unlike the excitation: :math:`q_i = \bar q_i + A_i \sin(2\pi f_i t + i)`.

    :math:`f_i = 0.23 + 0.11 i` Hz, :math:`A_i` 40 % of the half range, capped by
    ``dq_max`` (documented in ``docs/identification.md``).
    """
    limits = excitation.limits
    rows = []
    for i in range(n):
        mid = 0.5 * (limits.q_min[i] + limits.q_max[i])
        f = 0.23 + 0.11 * i
        amplitude = min(0.4 * 0.5 * (limits.q_max[i] - limits.q_min[i]),
                        0.8 * limits.dq_max[i] / (2 * np.pi * f))
        rows.append(sp.Float(mid) + sp.Float(amplitude) * sp.sin(2 * sp.pi * sp.Float(f) * TIME
                                                                 + i))
    return JointTrajectory.from_expressions(rows, TIME)


def _run(model: Model, samples: Samples, sigma: np.ndarray, rng: np.random.Generator) -> Run:
    tau_true = model.measured(samples.q, samples.dq, samples.ddq)
    tau = tau_true + rng.standard_normal(tau_true.shape) * sigma
    W = stack(model.reduced, samples.q, samples.dq, samples.ddq)
    return Run(samples, frozen(tau_true), frozen(tau), frozen(W))


def identify(inputs: IdentificationInputs) -> Identification:
    """Run the whole identification of ``inputs`` (see the module)."""
    robot, noise = inputs.robot, inputs.noise
    model = build_model(robot)
    samples, series = excitation_samples(model, inputs.excitation)
    rng = np.random.default_rng(noise.seed)
    run = _run(model, samples, noise.torque_std, rng)
    known = model.known(samples.q, samples.dq, samples.ddq)
    estimate = least_squares(run.W, run.tau - known, noise.torque_std, noise.level)
    full_rank = numeric_rank(stack(model.full, samples.q, samples.dq, samples.ddq))
    validation = inputs.validation
    trajectory = validation.trajectory or default_validation(inputs.excitation, robot.n)
    v = _run(model, _sampled(trajectory, _times(validation.T, validation.dt)),
             noise.torque_std, rng)
    vs = v.samples
    predicted = (v.W @ estimate.values).reshape(vs.q.shape) + model.known(vs.q, vs.dq, vs.ddq)
    covered = None
    if noise.runs and np.any(noise.torque_std > 0) and estimate.rank == model.identified.rank:
        covered = coverage(run.W, model.beta_true, noise.torque_std, noise.runs,
                           np.random.default_rng(noise.seed + 1), noise.level)
    violations = tuple(inputs.excitation.limits.violations(samples))
    return Identification(model, series, run, v, frozen(predicted), full_rank, estimate, covered,
                          violations, inputs.excitation.limits)
