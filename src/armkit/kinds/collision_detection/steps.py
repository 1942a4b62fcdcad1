r"""The derivation of the momentum-based residual as a solution sheet writes it.

De Luca & Mattone (ICRA 2005); De Luca's Robotics 2 slides, "Collision detection and
reaction"; Haddadin, De Luca & Albu-Schäffer, IEEE T-RO 2017.
"""

from __future__ import annotations

import numpy as np

from armkit.kinds.collision_detection.analysis import Outcome
from armkit.kinds.collision_detection.inputs import CollisionInputs
from armkit.results import Step


def _vector(values, digits: int = 5) -> str:
    return r"\begin{pmatrix}" + r"\\".join(f"{v:.{digits}g}" for v in values) + r"\end{pmatrix}"


def derivation_steps(inputs: CollisionInputs) -> list[Step]:
    """Return the momentum, its rate, the residual and its dynamics."""
    law = (r"u = \hat M(q)\left(\ddot q_d + K_D \dot e + K_P e\right) + \hat n(q,\dot q)"
           if inputs.law == "computed-torque" else
           r"u = K_P e + K_D \dot e + \hat g(q)")
    return [
        Step("The motion and the contact",
             f"The robot tracks q_d(t) ({inputs.law}); over [{inputs.contact.t_start:g}, "
             f"{inputs.contact.t_end:g}) s a constant force acts at {inputs.contact.label} "
             "and enters the joints through the transpose of the contact Jacobian.",
             (law, r"M(q)\ddot q + c(q,\dot q) + g(q) = u + \tau_{ext}, \quad "
                   r"\tau_{ext} = J_c^T(q)\,F")),
        Step("The generalized momentum",
             "With the Christoffel factorization c = S q̇ and Ṁ = S + Sᵀ, the rate of the "
             "momentum holds no acceleration:",
             (r"p = M(q)\dot q",
              r"\dot p = M\ddot q + \dot M \dot q = u + S^T(q,\dot q)\dot q - g(q) "
              r"+ \tau_{ext}")),
        Step("The residual",
             "An integral of measured quantities only (no acceleration, no inversion of M); "
             "it obeys a decoupled first-order filter of the external torque.",
             (r"r(t) = K_O\left(p(t) - \int_0^t \left(u + S^T\dot q - g + r\right) ds - "
              r"p(0)\right)",
              r"\dot r = K_O\left(\tau_{ext} - r\right) \;\Rightarrow\; "
              r"r_i(s) = \frac{K_{O,i}}{s + K_{O,i}}\,\tau_{ext,i}(s)",
              r"\tau_{ext} = \text{const from } t_0: \quad r(t) = \left(I - "
              r"e^{-K_O (t - t_0)}\right)\tau_{ext}")),
        Step("Isolation and the force",
             "For a contact on link k the columns k+1..n of J_c are zero, so r_{k+1..n} stay "
             "at zero: the last joint with a significant residual is the link in contact. "
             "With the contact point known, the force follows from the residual in steady "
             "state (only its components in the range of J_c are observable).",
             (r"r_j = 0 \ \ (j > k), \qquad \hat F = \left(J_c^T(q)\right)^{\#} r",)),
    ]


def outcome_step(inputs: CollisionInputs, outcome: Outcome) -> Step:
    """Return what the run showed, in numbers."""
    d = outcome.detection
    found = [rf"t_{{detect}} = {d.detected_at:.4g}\ \mathrm{{s}}" if d.detected_at is not None
             else r"\text{not detected}"]
    if outcome.force_estimate is not None:
        found.append(rf"\hat F({outcome.force_at:.4g}\,\mathrm{{s}}) = "
                     f"{_vector(outcome.force_estimate)}" + r"\ \mathrm{N}, \quad F = "
                     + _vector(np.array(inputs.contact.force)) + r"\ \mathrm{N}")
    found.append(rf"\max_{{t < t_0}} |r| = {outcome.residual_before_contact:.3g}"
                 r"\ \mathrm{N\,m}, \quad \max_t |r - r_{lag}| = "
                 rf"{outcome.residual_vs_lag:.3g}\ \mathrm{{N\,m}}, \quad \max_t |r - r_J| = "
                 rf"{outcome.residual_vs_joint_space:.3g}\ \mathrm{{N\,m}}")
    text = (f"Threshold {np.round(inputs.threshold, 6).tolist()} N m, K_O = "
            f"{np.round(np.diag(inputs.gain), 6).tolist()} 1/s. Isolated link: "
            f"{d.isolated_link} (the contact is on link {inputs.contact.link}); false alarms: "
            f"{d.false_alarms}. r_lag is the exact first-order lag of the true J_cᵀF, r_J the "
            "joint-space residual from the simulator's accelerations (M̂ q̈ + n̂ − u, filtered "
            "by the same K_O).")
    return Step("The residual in the run", text, tuple(found))


__all__ = ["derivation_steps", "outcome_step"]
