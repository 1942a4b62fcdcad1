"""HTML and LaTeX forms of the objects a notebook user holds.

Formulas are MathML (as in the report), never Python syntax; tables say what each
column holds, with units. Every function returns a fragment wrapped in the scoped
report style (:func:`armkit.notebook.style.wrap`).
"""

from __future__ import annotations

import html
import io
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import sympy as sp

from armkit.analysis.cartesian.inertia import CartesianInertia
from armkit.errors import MissingValueError
from armkit.model import EquationsOfMotion, Robot
from armkit.model.coefficients import DynamicCoefficients
from armkit.notebook.animation import animation_html
from armkit.notebook.style import wrap
from armkit.numeric.compile import CompiledFunction
from armkit.numeric.evaluate import CompiledDynamics, numeric_function
from armkit.numeric.points import chain_points
from armkit.report.figures import pyplot
from armkit.report.html import problem_html
from armkit.report.mathml import to_mathml
from armkit.report.values import value_html
from armkit.results import Animation, ProblemResult
from armkit.symbolic.budgets import LATEX_EXPORT
from armkit.symbolic.latex import latex

_esc = html.escape


def _display(tex: str) -> str:
    return f'<div class="math-display">{to_mathml(tex, display=True)}</div>'


def _too_long(value: sp.Basic | sp.MatrixBase) -> bool:
    if not isinstance(value, (sp.Basic, sp.MatrixBase)):
        return False
    return not LATEX_EXPORT.allows(int(sp.count_ops(value, visual=False)))


def _equation(lhs: str, value: Any) -> str:
    """``lhs = value`` as display math, or a line saying the value is too long to print."""
    if _too_long(value):
        ops = sp.count_ops(value, visual=False)
        return (f"<p>{to_mathml(lhs)}: {ops} operations, too long to print "
                "(it is in the object and in results.json).</p>")
    return _display(f"{lhs} = {latex(value)}")


def problem_result_html(result: ProblemResult) -> str:
    """Return the problem's report section and its animations (each with a slider)."""
    directory = Path(result.output_dir) if result.output_dir else Path.cwd()
    body = problem_html(result, directory)
    movies = "".join(f'<section class="part part-animation"><h3>Animation: '
                     f'{_esc(a.title)}</h3>{animation_html(a)}</section>'
                     for a in result.animations)
    return wrap(body + movies)


def equations_latex(eom: EquationsOfMotion) -> str:
    """``M(q)``, ``c(q, q̇)`` and ``g(q)`` as one LaTeX display."""
    parts = [f"M(q) = {latex(eom.M)}", rf"c(q, \dot q) = {latex(eom.c)}",
             f"g(q) = {latex(eom.g)}"]
    return "$$\\begin{aligned}" + r" \\ ".join(
        p.replace(" = ", " &= ", 1) for p in parts) + r"\end{aligned}$$"


def equations_html(eom: EquationsOfMotion) -> str:
    """Return the equations of motion in textbook form, with the Christoffel matrix S."""
    robot = eom.robot
    model = to_mathml(r"M(q)\ddot q + c(q, \dot q) + g(q) = u")
    factor = to_mathml(r"c = S(q, \dot q)\,\dot q")
    head = (f"<h3>Equations of motion of {_esc(robot.name or 'the robot')}</h3>"
            f"<p>{robot.n} joints ({_esc(''.join(robot.joint_types))}), {model}, "
            f"{factor}.</p>")
    body = "".join([_equation("M(q)", eom.M), _equation(r"c(q, \dot q)", eom.c),
                    _equation("g(q)", eom.g), _equation(r"S(q, \dot q)", eom.S)])
    return wrap(head + body)


def coefficients_html(coefficients: DynamicCoefficients) -> str:
    """Return the coefficients ``a_i``, their definitions and the model written in them."""
    rows = "".join(f"<tr><td>{to_mathml(latex(s))}</td><td>{to_mathml(latex(d))}</td></tr>"
                   for s, d in zip(coefficients.symbols, coefficients.definitions, strict=True))
    table = ('<table><thead><tr><th>coefficient</th><th>in the link parameters</th></tr>'
             f"</thead><tbody>{rows}</tbody></table>")
    model = "".join([_equation("M(q)", coefficients.M), _equation("g(q)", coefficients.g),
                     _equation("Y(q, \\dot q, \\ddot q)", coefficients.regressor)])
    return wrap(f"<h3>{len(coefficients.symbols)} dynamic coefficients</h3>"
                f'<div class="table-wrap">{table}</div>'
                f"<p>The model in the coefficients, and the regressor with "
                f"{to_mathml(r'u = Y a')}:</p>{model}")


def coefficients_latex(coefficients: DynamicCoefficients) -> str:
    """Return the definitions ``a_i = ...`` as LaTeX."""
    rows = r" \\ ".join(f"{latex(s)} &= {latex(d)}" for s, d in
                        zip(coefficients.symbols, coefficients.definitions, strict=True))
    return "$$\\begin{aligned}" + rows + r"\end{aligned}$$"


def _function_row(name: str, f: CompiledFunction, inputs: Sequence[str]) -> str:
    shape = "×".join(str(s) for s in f.shape) or "scalar"
    args = ", ".join(f"{a} ({n})" for a, n in zip(inputs, f.sizes, strict=False))
    return (f"<tr><td><code>{_esc(name)}</code></td><td>{_esc(args)}</td>"
            f'<td>batch × {shape}</td><td class="num">{f.operations}</td>'
            f"<td>{_esc(f.backend)}</td></tr>")


_INPUTS = {"M": ("q",), "g": ("q",), "J": ("q",), "c": ("q", "dq"), "S": ("q", "dq"),
           "Jdot": ("q", "dq"), "u": ("q", "dq", "ddq")}


def compiled_dynamics_html(dynamics: CompiledDynamics) -> str:
    """Return each compiled function's inputs, output shape, operation count and backend."""
    rows = "".join(_function_row(name, f, _INPUTS.get(name, ()))
                   for name, f in dynamics.functions.items())
    return wrap(f"<h3>Compiled dynamics of a {dynamics.n}-joint robot</h3>"
                "<p>Each function is batched over leading axes of its inputs.</p>"
                '<div class="table-wrap"><table><thead><tr><th>function</th><th>inputs '
                "(length)</th><th>output shape</th><th>operations after CSE</th>"
                f"<th>backend</th></tr></thead><tbody>{rows}</tbody></table></div>")


def compiled_function_html(f: CompiledFunction) -> str:
    """One compiled function: its inputs, shape and size."""
    names = [f"x{k + 1}" for k in range(len(f.sizes))]
    return wrap('<div class="table-wrap"><table><thead><tr><th>function</th><th>inputs '
                "(length)</th><th>output shape</th><th>operations after CSE</th><th>backend"
                f"</th></tr></thead><tbody>{_function_row('f', f, names)}</tbody>"
                "</table></div>")


def _robot_svg(robot: Robot, q: np.ndarray, params: Mapping[sp.Symbol, float] | None) -> str:
    plt = pyplot()
    points = chain_points(robot, params)(q)
    fig = plt.figure(figsize=(4.6, 3.8))
    try:
        if robot.planar:
            ax = fig.add_subplot()
            ax.plot(points[:, 0], points[:, 1], "-o", lw=3, color="tab:blue", ms=5)
            ax.set_aspect("equal", adjustable="datalim")
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.grid(True, alpha=0.3)
        else:
            ax = fig.add_subplot(projection="3d")
            ax.plot(points[:, 0], points[:, 1], points[:, 2], "-o", lw=3, color="tab:blue")
            _draw_frames(ax, robot, q, params, points)
            ax.set_xlabel("x [m]")
            ax.set_ylabel("y [m]")
            ax.set_zlabel("z [m]")
        ax.set_title("q = (" + ", ".join(f"{v:.3g}" for v in q) + ")", fontsize=9)
        fig.tight_layout()
        buffer = io.StringIO()
        fig.savefig(buffer, format="svg")
    finally:
        plt.close(fig)
    svg = buffer.getvalue()
    return svg[svg.index("<svg"):]


def _draw_frames(ax: Any, robot: Robot, q: np.ndarray,
                 params: Mapping[sp.Symbol, float] | None, points: np.ndarray) -> None:
    """Draw each joint frame's x, y, z axes (red, green, blue) on a 3-D axes."""
    if not robot.frames:
        return
    frames = sp.Matrix.vstack(*(sp.Matrix(T) for T in robot.frames))
    values = {**robot.params, **(params or {})}
    stacked = numeric_function(frames, [robot.q], params=values, what="the joint frames")(q)
    reach = float(np.ptp(points, axis=0).max()) or 1.0
    for k in range(len(robot.frames)):
        T = np.asarray(stacked[4 * k: 4 * k + 4], dtype=float)
        origin = T[:3, 3]
        for axis, color in zip(range(3), ("tab:red", "tab:green", "tab:blue"), strict=True):
            tip = origin + 0.12 * reach * T[:3, axis]
            ax.plot(*zip(origin, tip, strict=True), color=color, lw=1)


def robot_html(robot: Robot, q: Sequence[float] | None = None,
               params: Mapping[sp.Symbol, float] | None = None) -> str:
    """Return the robot's joints and bodies and a drawing of the arm at ``q`` (default 0).

    Spatial arms are drawn in 3-D with each joint frame's x, y, z axes (red, green, blue).
    """
    config = np.zeros(robot.n) if q is None else np.asarray(q, dtype=float)
    names = {"R": "revolute", "P": "prismatic"}
    rows = "".join(
        f"<tr><td>{i + 1}</td><td>{names.get(kind, 'coordinate')}"
        f"</td><td>{to_mathml(latex(body.mass))}</td></tr>"
        for i, (kind, body) in enumerate(zip(robot.joint_types, robot.bodies, strict=False)))
    table = ('<table><thead><tr><th>joint</th><th>type</th><th>body mass [kg]</th></tr>'
             f"</thead><tbody>{rows}</tbody></table>")
    try:
        drawing = _robot_svg(robot, config, params)
    except MissingValueError as exc:  # a symbolic length: no drawing, say why
        drawing = f"<p>No drawing: {_esc(str(exc))}.</p>"
    form = {"planar": "planar chain", "dh": "DH chain", "bodies": "planar bodies"}.get(
        robot.form, robot.form)
    return wrap(f"<h3>{_esc(robot.name or 'Robot')}: {robot.n}-joint {_esc(form)}</h3>"
                f'<div style="display:flex;gap:1rem;flex-wrap:wrap">'
                f'<div class="table-wrap">{table}</div><div>{drawing}</div></div>')


def cartesian_inertia_html(inertia: CartesianInertia) -> str:
    """Return the task kinematics and the Cartesian inertia in textbook form."""
    parts = [_equation("p(q)", inertia.p), _equation("J(q)", inertia.J),
             _equation(r"\det J" if inertia.square else r"\det(J J^T)", inertia.detJ)]
    if inertia.Mp is not None:
        parts.append(_equation("M_p(q)", inertia.Mp))
    elif inertia.mobility is not None:
        parts.append(_equation("M_p^{-1}(q)", inertia.mobility))
    return wrap(f"<h3>Cartesian inertia of a {inertia.m}-dimensional task</h3>"
                + "".join(parts))


def sweep_html(report: Any) -> str:
    """Return a sweep's summary: one row per controller.

    ``report`` is a :class:`~armkit.sim.avoidance.sweep.SweepReport` (registered by name).
    """
    names = sorted({key for row in report.summary.values() for key in row})
    head = "".join(f"<th>{_esc(n.replace('_', ' '))}</th>" for n in names)
    rows = "".join(
        f"<tr><td>{_esc(controller)}</td>"
        + "".join(f'<td class="num">{value_html(row.get(n, "—"))}</td>' for n in names)
        + "</tr>" for controller, row in report.summary.items())
    return wrap(f"<h3>Sweep {_esc(report.sweep)}</h3><p>{report.episodes} episodes, "
                f"{report.computed_runs} runs computed in {report.seconds:.1f} s, "
                f"{report.store_rows} rows in the store; peak memory: coordinator "
                f"{getattr(report, 'peak_rss_coordinator_mb', 0.0):,.0f} MB, largest worker "
                f"{max(getattr(report, 'peak_rss_workers_mb', {}).values(), default=0.0):,.0f}"
                " MB.</p>"
                f'<div class="table-wrap"><table><thead><tr><th>controller</th>{head}</tr>'
                f"</thead><tbody>{rows}</tbody></table></div>")


def animation_cell_html(animation: Animation) -> str:
    """Return an animation with a slider over time."""
    return animation_html(animation)
