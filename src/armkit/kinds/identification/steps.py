r"""The derivation of an ``identification`` problem as a solution sheet shows it.

:math:`u = Y(q,\dot q,\ddot q)\,a`; the base parameters :math:`\beta = a_B + K a_D`
(:math:`Y_D = Y_B K`); the excitation; the stacked system :math:`W\beta = \tau`; the estimate
:math:`\hat\beta = W^+\tau` with its covariance; the validation. Entries larger than
:data:`~armkit.symbolic.budgets.DYNAMICS_STEP_PRINT` are left out of the sheet.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from armkit.kinds.dynamics.steps import printable
from armkit.kinds.identification.compute import Identification
from armkit.kinds.identification.inputs import IdentificationInputs
from armkit.results import Step
from armkit.symbolic.latex import latex


def _vector(symbols) -> str:
    return latex(sp.Matrix(list(symbols)))


def regressor_step(result: Identification) -> Step:
    """Return the dynamic coefficients and the regressor of :math:`u = Y a`."""
    columns = result.model.columns
    equations = [f"{latex(a)} = {latex(d)}" for a, d in
                 zip(columns.symbols, columns.definitions, strict=True)]
    equations.append(r"u = M(q)\ddot q + c(q, \dot q) + g(q) = Y(q, \dot q, \ddot q)\, a,"
                     rf"\quad a = {_vector(columns.symbols)}")
    if printable(columns.regressor):
        equations.append(f"Y = {latex(columns.regressor)}")
    return Step("Linear parametrization", "The model is linear in the dynamic coefficients "
                "(each a combination of the link parameters; friction coefficients, when the "
                "model has them, are extra columns):", tuple(equations))


def base_step(result: Identification) -> Step:
    """Return the base parameters: which columns of Y depend on which, and the regrouping."""
    base = result.model.base
    p, r = base.columns.count, base.rank
    if not base.dependent:
        return Step("Base parameters", f"The {p} columns of Y are linearly independent "
                    f"functions of (q, q̇, q̈) ({base.method} check: Y(x) a ≡ 0 only for "
                    "a = 0), so no coefficient regroups: β = a.",
                    (rf"\operatorname{{rank}} Y = {r}",))
    relations = [f"y_{{{d + 1}}} = {latex(combo)}" for d, combo in base.relations()]
    combos = [f"{latex(b)} = {latex(c)} = {latex(d)}" for b, c, d in
              zip(base.symbols, base.combinations, base.definitions, strict=True)]
    return Step("Base parameters", f"Written in s_i, c_i (with s_i² = 1 − c_i²), q̇ and q̈ "
                f"the columns y_j of Y satisfy {p - r} exact linear relations "
                f"({base.method}); the base parameters are β = a_B + K a_D, "
                f"with u = Y_B β and Y_B the {r} independent columns:",
                (*relations, *combos, rf"\operatorname{{rank}} Y = {r} < {p}"))


def known_kinematics_step(result: Identification) -> Step:
    """Return the base parameters that are kinematic multiples of others."""
    found = result.model.identified
    known = ", ".join(f"${latex(s)}$" for s in found.known) or "none"
    if not found.dropped:
        return Step("Identifiable parameters", f"With the kinematic parameters known "
                    f"({known}) the base parameters are independent functions of the "
                    f"dynamic parameters: all {found.rank} are identified.")
    relations = [f"{latex(b)} = {latex(e)}" for b, e in found.relations()]
    return Step("Identifiable parameters",
                f"With the kinematic parameters known ({known}), some base parameters are "
                f"fixed multiples of others as functions of the dynamic parameters "
                f"({found.method}); the {found.rank} parameters β_K = "
                f"({', '.join(str(s) for s in found.symbols)}) are estimated:",
                (*relations, r"u = Y_B\beta = (Y_{B,K} + Y_{B,D}\,G^T)\,\beta_K "
                 r"= Y_K(q, \dot q, \ddot q)\,\beta_K"))


def excitation_step(inputs: IdentificationInputs, result: Identification) -> Step:
    """Return the excitation motion and the conditioning it gives."""
    series = result.fourier
    cond = rf"\kappa(W) = {result.estimate.condition:.4g}"
    if series is None:
        trajectory = inputs.excitation.trajectory
        formula = f"q_d(t) = {latex(trajectory.qd)}" if trajectory is not None else ""
        return Step("Excitation", "The given motion, sampled every "
                    f"{inputs.excitation.dt:g} s over {inputs.excitation.T:g} s:",
                    (formula, cond))
    rows = []
    for i in range(series.sine.shape[0]):
        a = ", ".join(f"{v:.4g}" for v in series.sine[i])
        b = ", ".join(f"{v:.4g}" for v in series.cosine[i])
        rows.append(rf"q_{{0,{i + 1}}} = {series.offset[i]:.4g},\ a_{{{i + 1}l}} = ({a}),\ "
                    rf"b_{{{i + 1}l}} = ({b})")
    return Step("Excitation: optimized Fourier series",
                f"L = {series.harmonics} harmonics of f₀ = {series.base_frequency:g} Hz per "
                "joint, coefficients chosen to minimize the condition number of the stacked "
                "regressor within the joint position and velocity limits (a joint that would "
                "leave them is scaled down until it touches the tightest one):",
                (r"q_i(t) = q_{0,i} + \sum_{l=1}^{L} \frac{a_{il}}{\omega_f l}\sin(\omega_f l t)"
                 r" - \frac{b_{il}}{\omega_f l}\cos(\omega_f l t),\quad \omega_f = 2\pi f_0",
                 *rows, cond))


def estimate_step(inputs: IdentificationInputs, result: Identification) -> Step:
    """Return the stacked system, the least-squares estimate and its covariance."""
    n_samples = result.excitation.samples.t.size
    sigma = inputs.noise.torque_std
    return Step("Least-squares estimate",
                f"{n_samples} samples of the torques τ = M q̈ + c + g, simulated with the "
                f"true parameters, plus Gaussian noise of σ = {np.round(sigma, 6).tolist()} "
                "N m (seeded), stacked:",
                (r"W = \begin{pmatrix} Y_K(q(t_1), \dot q(t_1), \ddot q(t_1)) \\ \vdots \\ "
                 r"Y_K(q(t_N), \dot q(t_N), \ddot q(t_N)) \end{pmatrix},\quad "
                 r"W\beta = \tau + \varepsilon",
                 r"\hat\beta = W^{+}\tau = (W^T W)^{-1} W^T \tau,\qquad "
                 r"\operatorname{Cov}\hat\beta = \sigma^2 (W^T W)^{-1}",
                 rf"\beta = {_vector(result.model.identified.symbols)}",
                 rf"\hat\beta_k \pm z_{{{(1 + inputs.noise.level) / 2:g}}}\,"
                 rf"\sigma_{{\hat\beta_k}},\quad z = {_z(inputs.noise.level):.4f}",
                 rf"\hat\beta = {_numbers(result.estimate.values)},\quad "
                 rf"\beta = {_numbers(result.model.beta_true)}"))


def validation_step(result: Identification) -> Step:
    """Return the prediction of the validation motion with the estimate."""
    v = result.validation
    rms = np.sqrt(np.mean((result.predicted - v.tau) ** 2, axis=0))
    return Step("Validation", "A second motion, predicted with the estimate and compared "
                "with its (noisy) measured torques:",
                (r"\hat\tau = W_{\mathrm{val}}\,\hat\beta",
                 rf"\mathrm{{RMS}}(\hat\tau - \tau) = {_numbers(rms)}\ \mathrm{{N\,m}}"))


def _z(level: float) -> float:
    from armkit.analysis.identification.estimation import z_quantile

    return z_quantile(level)


def _numbers(values: np.ndarray) -> str:
    return r"\begin{pmatrix}" + r" \\ ".join(f"{v:.6g}" for v in values) + r"\end{pmatrix}"


def identification_steps(inputs: IdentificationInputs, result: Identification
                         ) -> tuple[Step, ...]:
    """Return every step, in the order of a hand solution."""
    return (regressor_step(result), base_step(result), known_kinematics_step(result),
            excitation_step(inputs, result),
            estimate_step(inputs, result), validation_step(result))
