"""The computations of a ``collision-detection`` problem: the run and what the residual says."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.control.model_error import mismatched_robot
from armkit.control.residual import Detection, detect, force_estimate
from armkit.kinds.collision_detection.inputs import CollisionInputs
from armkit.model import derive_dynamics
from armkit.model.kinematics import point_jacobian
from armkit.numeric.evaluate import compile_dynamics, numeric_function
from armkit.sim.collision import CollisionRun, Contact, Observer, Tracking, simulate_collision

SETTLE_TIME_CONSTANTS = 6.0
"""After the contact ends, alarms within this many 1/K_O are the residual decaying, not
false alarms."""


@dataclass(frozen=True)
class Outcome:
    """The run, the detection, the force estimate and the accuracy checks."""

    run: CollisionRun
    detection: Detection
    settle: float
    force_estimate: np.ndarray | None
    force_observable: np.ndarray | None
    force_rank: int
    force_at: float
    residual_before_contact: float
    residual_outside: np.ndarray
    residual_vs_lag: float
    residual_vs_joint_space: float
    lag_bound: float


def contact_jacobian(inputs: CollisionInputs):
    """Return the contact point's position Jacobian, compiled, ``(dims, n)``."""
    robot = inputs.robot
    dims = len(inputs.contact.force)
    J = sp.Matrix(point_jacobian(robot, inputs.contact.position))[:dims, :]
    f = numeric_function(robot.numeric(J), [robot.q], what="contact Jacobian")
    return lambda q: np.asarray(f(q), dtype=float)


def substeps(inputs: CollisionInputs) -> int:
    """RK4 steps per ``dt`` for the fastest of the gains and the observer."""
    rates = [float(np.abs(np.linalg.eigvals(K)).max()) for K in (inputs.Kd, inputs.gain)]
    rates.append(float(np.sqrt(np.abs(np.linalg.eigvals(inputs.Kp)).max())))
    return max(1, int(np.ceil(inputs.dt * max(rates) / 0.5)))


def run(inputs: CollisionInputs, quick: bool = False) -> Outcome:
    """Simulate the tracked motion with the contact and evaluate the residual."""
    robot = inputs.robot
    eom = derive_dynamics(robot)
    plant = compile_dynamics(eom, dict(robot.params), backend="numpy")
    model_robot = mismatched_robot(robot, inputs.scale.links, inputs.scale.parameters)
    model = plant if model_robot is robot else compile_dynamics(
        derive_dynamics(model_robot), dict(model_robot.params), backend="numpy")
    jacobian = contact_jacobian(inputs)
    c = inputs.contact
    contact = Contact(c.t_start, c.t_end, np.array(c.force), jacobian)
    tracking = Tracking(inputs.trajectory, inputs.law, np.array(inputs.Kp),  # type: ignore[arg-type]
                        np.array(inputs.Kd))
    result = simulate_collision(
        plant, tracking, contact, Observer(np.array(inputs.gain), model), T=inputs.T,
        dt=inputs.dt, substeps=substeps(inputs), record_every=1,
        q_noise=inputs.q_std, dq_noise=inputs.dq_std,
        rng=np.random.default_rng(inputs.seed))
    return evaluate(inputs, result, jacobian)


def evaluate(inputs: CollisionInputs, result: CollisionRun, jacobian) -> Outcome:
    """Return the detection, isolation, false alarms, the force estimate and the accuracy checks."""
    c = inputs.contact
    k_min = float(np.linalg.eigvalsh(np.array(inputs.gain)).min())
    settle = SETTLE_TIME_CONSTANTS / k_min
    t, r = result.t, result.residual
    detection = detect(t, r, np.array(inputs.threshold), c.t_start, c.t_end, settle)
    inside = np.flatnonzero((t >= c.t_start) & (t < c.t_end))
    last = inside[-1] if len(inside) else None
    estimate, observable, rank, at = None, None, 0, float("nan")
    if last is not None:
        Jc = jacobian(result.q[last])
        estimate, rank = force_estimate(Jc, r[last])
        observable = np.linalg.pinv(Jc.T) @ (Jc.T @ np.array(c.force))  # F on range(J_c)
        at = float(t[last])
    before = t < c.t_start
    outside = ~((t >= c.t_start) & (t <= c.t_end + settle))
    tau_rate = np.abs(np.diff(result.tau_ext[inside], axis=0)).max(initial=0.0) / max(
        float(np.median(np.diff(t))), 1e-12)
    return Outcome(
        run=result, detection=detection, settle=settle, force_estimate=estimate,
        force_observable=observable,
        force_rank=rank, force_at=at,
        residual_before_contact=float(np.abs(r[before]).max(initial=0.0)),
        residual_outside=np.abs(r[outside]).max(axis=0, initial=0.0),
        residual_vs_lag=float(np.abs(r - result.lag).max()),
        residual_vs_joint_space=float(np.abs(r - result.residual_joint_space).max()),
        lag_bound=float(tau_rate / k_min))


__all__ = ["Outcome", "contact_jacobian", "evaluate", "run", "substeps"]
