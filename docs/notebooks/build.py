"""Write the tutorial notebooks of docs/notebooks/ (no outputs: `make notebooks` runs them).

Run ``python docs/notebooks/build.py`` after editing the cells below.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

NOTEBOOKS: dict[str, list[tuple[str, str]]] = {
    "dynamics": [
        ("md", "# Dynamics of a planar 2R arm\n\nThe robot of Exercise 5 of the built-in exam, "
               "its equations of motion in textbook form, the dynamic coefficients armkit finds, "
               "and a compiled, batched model. Then one link gets heavier."),
        ("code", "import numpy as np\nimport armkit\n\n"
                 "spec = armkit.load_spec(\"exam-2020-09-11/ex5\")\n"
                 "robot = armkit.robot_from_spec(spec)\nrobot"),
        ("md", "The equations of motion $M(q)\\ddot q + c(q,\\dot q) + g(q) = u$, derived "
               "symbolically (each entry is exact):"),
        ("code", "eom = armkit.derive_dynamics(robot)\neom"),
        ("md", "The dynamic coefficients $a_i$ that make the model linear in them, "
               "$u = Y(q, \\dot q, \\ddot q)\\,a$:"),
        ("code", "coefficients = armkit.dynamic_coefficients(eom)\ncoefficients"),
        ("md", "The spec leaves the parameters symbolic; numbers for them [m, kg, kg m², "
               "m/s²] compile a model that evaluates M, c, g and u over a whole batch of "
               "states at once:"),
        ("code", "names = dict(l1=1.0, l2=0.8, d1=0.5, d2=0.4, m1=5.0, m2=3.0, I1=0.4, I2=0.2, g0=9.81)\n"
                 "values = {spec.symbols[k]: v for k, v in names.items()}\n"
                 "fast = armkit.compile_dynamics(robot, params=values)\n"
                 "q = np.random.default_rng(0).uniform(-np.pi, np.pi, (1000, 2))\n"
                 "print(fast.M(q).shape)\nfast"),
        ("md", "## Changing a parameter\n\nWith a heavier second link ($m_2$ = 20 kg) the "
               "coefficients that contain $m_2$ change; the others stay:"),
        ("code", "heavier = {**values, spec.symbols[\"m2\"]: 20.0}\n"
                 "before, after = coefficients.values(values), coefficients.values(heavier)\n"
                 "{str(a): (round(before[a], 4), round(after[a], 4)) for a in before}"),
        ("code", "armkit.notebook.draw(robot, q=[0.6, 0.9], params=values)"),
    ],
    "cartesian_inertia": [
        ("md", "# Cartesian inertia of the RP robot (Exercise 3)\n\nThe built-in problem solved "
               "and shown as its report section; then the tip's inertia at another "
               "configuration through the Python API."),
        ("code", "import armkit\nresult = armkit.solve(\"exam-2020-09-11/ex3\")\nresult"),
        ("code", "spec = armkit.load_spec(\"exam-2020-09-11/ex3\")\n"
                 "robot = armkit.robot_from_spec(spec)\n"
                 "inertia = armkit.cartesian_inertia(robot)\ninertia"),
        ("md", "## A heavier second link\n\nThe numeric $M_p(q^*)$ of the exam with "
               "$m_2 = 2$ kg instead of 0.5 kg:"),
        ("code", "heavier = armkit.solve(spec.with_values({\"params.m2\": 2.0}))\n"
                 "result.results[\"Mp_value\"], heavier.results[\"Mp_value\"]"),
    ],
    "constrained_dynamics": [
        ("md", "# Constrained dynamics (Exercise 4)\n\nA robot whose tip is held on a line: "
               "the reduced dynamics, the constraint force, and the two simulations (reduced "
               "model and Lagrange multipliers) animated together."),
        ("code", "import armkit\nresult = armkit.solve(\"exam-2020-09-11/ex4\", quick=True)\nresult"),
        ("code", "[a.title for a in result.animations]"),
        ("code", "result.animations[0] if result.animations else 'no simulation in this spec'"),
    ],
    "tracking": [
        ("md", "# Trajectory tracking (Exercise 5)\n\nFeedback linearization, the "
               "Gravity-and-Lyapunov-based law, Slotine–Li and PD + gravity on a 2R arm, with "
               "the exact model and with every coefficient 20 % off."),
        ("code", "import armkit\nresult = armkit.solve(\"exam-2020-09-11/ex5\", quick=True)\n"
                 "result"),
        ("md", "The arm under each law with the exact model, beside the desired motion "
               "(drag the slider):"),
        ("code", "result.animations[0]"),
        ("md", "Front ends that run no JavaScript show the first frame; "
               "`armkit.notebook.gif(result.animations[0])` shows the same frames as a GIF "
               "and `armkit.notebook.save_gif(animation, path)` writes one."),
        ("md", "## Softer gains\n\nThe proportional gain down from 100 to 25 (a change "
               "through the Python API): the RMS tracking error [rad] of every run, before "
               "and after."),
        ("code", "spec = armkit.load_spec(\"exam-2020-09-11/ex5\")\n"
                 "soft = armkit.solve(spec.with_values({\"gains.Kp\": 25}), quick=True)\n"
                 "{law: (round(result.results[\"simulation\"][law][\"error_rms\"], 5),\n"
                 "       round(soft.results[\"simulation\"][law][\"error_rms\"], 5))\n"
                 " for law in result.results[\"simulation\"]}"),
    ],
    "visual_servoing": [
        ("md", "# Visual servoing (Exercise 2)\n\nThe interaction matrix of the exam's "
               "features, its null space, and an IBVS simulation in the image plane."),
        ("code", "import armkit\nresult = armkit.solve(\"exam-2020-09-11/ex2\", quick=True)\nresult"),
        ("code", "result.animations[0] if result.animations else 'no servo simulation in this spec'"),
    ],
    "obstacle_avoidance": [
        ("md", "# Sensor-based obstacle avoidance (Exercise 1)\n\nThe exam's switching law and "
               "armkit's alternatives on a Monte Carlo sweep (`quick`: a short one), and the "
               "representative episode of each controller animated with the sensed points."),
        ("code", "import armkit\nresult = armkit.solve(\"exam-2020-09-11/ex1\", quick=True)\n"
                 "result.summary"),
        ("code", "result.animations[0]"),
        ("md", "The sweep's figures per controller (rates are fractions of the episodes, "
               "lengths in m, velocity jumps in rad/s):"),
        ("code", "result.results[\"controllers\"]"),
    ],
    "redundancy": [
        ("md", "# Redundancy resolution of a planar 4R arm\n\nPseudoinverse, damped least "
               "squares, task priority and SNS on the built-in `redundancy/planar-4r`; then "
               "a tighter joint-velocity bound."),
        ("code", "import armkit\nresult = armkit.solve(\"redundancy/planar-4r\")\nresult"),
        ("code", "result.animations[0]"),
        ("code", "spec = armkit.load_spec(\"redundancy/planar-4r\")\n"
                 "tight = armkit.solve(spec.with_values({\"limits.dq_max\": [0.08, 0.06, 0.06, 0.08]}))\n"
                 "result.results[\"scaling.sns\"], tight.results[\"scaling.sns\"]"),
    ],
    "regulation": [
        ("md", "# Regulation with PD control of a 2R arm\n\nA PD law without gravity "
               "compensation: every equilibrium in the joint range (certified), their "
               "stability, the gain condition, and simulations from near each one. Then "
               "stiffer gains."),
        ("code", "import armkit\nresult = armkit.solve(\"model-based/regulation-2r\")\nresult"),
        ("code", "result.animations[0]"),
        ("md", "## Stiffer gains\n\nWith $K_P$ above the bound $\\alpha$ on "
               "$\\|\\partial g/\\partial q\\|$ the equilibrium is unique:"),
        ("code", "spec = armkit.load_spec(\"model-based/regulation-2r\")\n"
                 "stiff = armkit.solve(spec.with_values({\"control.Kp\": [60, 40]}))\n"
                 "len(result.results[\"equilibria\"]), len(stiff.results[\"equilibria\"])"),
    ],
    "collision_detection": [
        ("md", "# Collision detection with the momentum residual\n\nA 2R arm tracks a "
               "motion; a 10 N force pushes its tip for half a second. The residual "
               "detects it, isolates the link and estimates the force. Then a slower "
               "observer."),
        ("code", "import armkit\nresult = armkit.solve(\"model-based/collision-2r\")\nresult"),
        ("code", "result.animations[0]"),
        ("md", "## A slower observer\n\nWith $K_O$ = 10 1/s instead of 50 the residual "
               "lags the external torque more, and the detection comes later [s]:"),
        ("code", "spec = armkit.load_spec(\"model-based/collision-2r\")\n"
                 "slow = armkit.solve(spec.with_values({\"observer.gain\": 10}))\n"
                 "result.results[\"detected_at\"], slow.results[\"detected_at\"]"),
    ],
    "identification": [
        ("md", "# Identifying the dynamic coefficients of a 2R arm\n\nWhich combinations of "
               "the link parameters the torques can reveal (base parameters, found "
               "symbolically), an excitation that makes them well conditioned, the "
               "least-squares estimate with 95 % intervals, and a validation motion. Then "
               "noisier torque sensors."),
        ("code", "import armkit\nresult = armkit.solve(\"model-based/identification-2r\")\n"
                 "result"),
        ("md", "## Noisier sensors\n\nWith the torque noise five times larger (1 N m "
               "instead of 0.2 N m) the estimate's relative error grows five times too (the same "
               "seeded draw, scaled: least squares is linear in the torques):"),
        ("code", "spec = armkit.load_spec(\"model-based/identification-2r\")\n"
                 "noisy = armkit.solve(spec.with_values({\"noise.torque_std\": 1.0}))\n"
                 "result.results[\"relative_error_norm\"], "
                 "noisy.results[\"relative_error_norm\"]"),
    ],
    "urdf_tracking": [
        ("md", "# From a URDF to a tracking simulation\n\nThe UR5 shipped with armkit "
               "(`robots/ur5`, from example-robot-data): its dynamics read from the URDF, "
               "compiled once, then a computed-torque law tracking a joint trajectory, "
               "simulated with RK4 and animated."),
        ("code", "import numpy as np\nimport armkit\n\n"
                 "spec = armkit.load_spec(\"robots/ur5\")\n"
                 "robot = armkit.robot_from_spec(spec)\nrobot"),
        ("md", "The model is compiled once (batched M, c, g and u; the derivation is cached on "
               "disk, so a second run skips it):"),
        ("code", "fast = armkit.compile_dynamics(robot)\nfast"),
        ("md", "## Computed torque\n\n$u = M(q)(\\ddot q_d + K_D \\dot e + K_P e) + "
               "c(q, \\dot q) + g(q)$ with $e = q_d - q$, from an initial error of 0.1 rad "
               "on every joint; gains in 1/s² and 1/s:"),
        ("code", "Kp, Kd, dt, T = 100.0, 20.0, 0.002, 2.0\n"
                 "t = np.arange(0.0, T + dt / 2, dt)\n"
                 "q0 = np.array([0.3, -1.2, 1.5, -0.8, 1.1, 0.4])\n"
                 "w = np.array([1.0, 0.8, 1.2, 1.5, 0.9, 1.1])  # [rad/s]\n"
                 "def desired(time):\n"
                 "    return (q0 + 0.4 * np.sin(w * time), 0.4 * w * np.cos(w * time),\n"
                 "            -0.4 * w**2 * np.sin(w * time))\n\n"
                 "def f(time, x):\n"
                 "    q, dq = x[:6], x[6:]\n"
                 "    qd, dqd, ddqd = desired(time)\n"
                 "    u = fast.u(q, dq, ddqd + Kd * (dqd - dq) + Kp * (qd - q))\n"
                 "    return np.concatenate([dq, fast.forward(q, dq, u)])\n\n"
                 "x = np.concatenate([q0 - 0.1, np.zeros(6)])\n"
                 "states = [x]\n"
                 "for k in range(len(t) - 1):  # RK4\n"
                 "    h, tk = dt, t[k]\n"
                 "    k1 = f(tk, x); k2 = f(tk + h / 2, x + h / 2 * k1)\n"
                 "    k3 = f(tk + h / 2, x + h / 2 * k2); k4 = f(tk + h, x + h * k3)\n"
                 "    x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)\n"
                 "    states.append(x)\n"
                 "q = np.array(states)[:, :6]\n"
                 "error = np.array([desired(tk)[0] for tk in t]) - q\n"
                 "print(f\"max |e| at t = 0: {abs(error[0]).max():.3f} rad, at t = {T:g} s: "
                 "{abs(error[-1]).max():.2e} rad\")"),
        ("md", "With the exact model the error obeys $\\ddot e + K_D \\dot e + K_P e = 0$, "
               "a double pole at $-10$ 1/s: $e(t) = (e_0 + (\\dot e_0 + 10 e_0)\\,t)\\,"
               "e^{-10t}$ with $e_0 = 0.1$ rad and $\\dot e_0 = 0.4\\,w$ (the arm starts at "
               "rest). The simulation against that closed form [rad]:"),
        ("code", "e0, de0 = error[0], 0.4 * w\n"
                 "closed = (e0 + (de0 + 10 * e0) * T) * np.exp(-10 * T)\n"
                 "np.abs(error[-1]).max(), np.abs(closed).max()"),
        ("md", "The arm, seen from the side (x–z):"),
        ("code", "from armkit.kinds.animations import arm_animation\n"
                 "desired_q = np.array([desired(tk)[0] for tk in t])\n"
                 "arm_animation(robot, \"UR5, computed torque\", t, "
                 "{\"desired\": desired_q, \"arm\": q})"),
    ],
}


def build() -> list[Path]:
    """Write every notebook; return their paths."""
    written = []
    for name, cells in NOTEBOOKS.items():
        notebook = new_notebook(cells=[new_markdown_cell(text) if kind == "md"
                                       else new_code_cell(text) for kind, text in cells])
        for k, cell in enumerate(notebook.cells):
            cell.id = f"{name.replace('_', '-')}-{k}"  # stable ids: rebuilding changes nothing
        notebook.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                           "language": "python"}
        path = HERE / f"{name}.ipynb"
        nbformat.write(notebook, path)
        written.append(path)
    return written


if __name__ == "__main__":
    for path in build():
        print(path.name)
