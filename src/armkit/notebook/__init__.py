"""armkit in Jupyter: rich display of results, models and simulations.

The first rich display registers the renderers below, so in a notebook the objects a user
holds show themselves: a solved problem as its report section (with its animations
behind a slider over time), equations of motion and coefficients in textbook form,
compiled functions with their shapes and sizes, a robot as a drawing, a sweep as a table.

>>> import armkit
>>> armkit.solve("exam-2020-09-11/ex3")        # doctest: +SKIP
>>> armkit.notebook.draw(robot, q=[0.3, 0.5])  # doctest: +SKIP

``%load_ext armkit.notebook`` does the same registration explicitly.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import sympy as sp

from armkit.analysis.cartesian.inertia import CartesianInertia
from armkit.display import RichDisplay, register
from armkit.model import EquationsOfMotion, Robot
from armkit.model.coefficients import DynamicCoefficients
from armkit.notebook import render
from armkit.notebook.animation import Player, animation_html, gif_html, write_gif
from armkit.numeric.compile import CompiledFunction
from armkit.numeric.evaluate import CompiledDynamics
from armkit.results import Animation, ProblemResult


class Drawing(RichDisplay):
    """A robot drawn at one configuration (displays itself in a notebook)."""

    def __init__(self, robot: Robot, q: Sequence[float] | None = None,
                 params: Mapping[sp.Symbol, float] | None = None) -> None:
        self.robot = robot
        self.q = q
        self.params = params

    def __repr__(self) -> str:
        return f"Drawing({self.robot.name!r}, q={self.q!r})"


class Gif(RichDisplay):
    """An animation as a GIF (for front ends that run no JavaScript)."""

    def __init__(self, animation: Animation) -> None:
        self.animation = animation

    def __repr__(self) -> str:
        return f"Gif({self.animation.title!r}, {self.animation.frames} frames)"


def draw(robot: Robot, q: Sequence[float] | None = None,
         params: Mapping[sp.Symbol, float] | None = None) -> Drawing:
    """Return a drawing of ``robot`` at ``q`` (default: every joint at zero).

    ``params`` give lengths the robot leaves symbolic their numbers [m].
    """
    return Drawing(robot, q, params)


def gif(animation: Animation) -> Gif:
    """Return ``animation`` shown as a GIF instead of the JavaScript slider."""
    return Gif(animation)


def save_gif(animation: Animation, path: str | Path) -> Path:
    """Write ``animation`` to a GIF file and return its path."""
    return write_gif(animation, Path(path))


def register_all() -> None:
    """Register every renderer (idempotent)."""
    html = "text/html"
    register(ProblemResult, html, render.problem_result_html)
    register(EquationsOfMotion, html, render.equations_html)
    register(EquationsOfMotion, "text/latex", render.equations_latex)
    register(DynamicCoefficients, html, render.coefficients_html)
    register(DynamicCoefficients, "text/latex", render.coefficients_latex)
    register(CompiledDynamics, html, render.compiled_dynamics_html)
    register(CompiledFunction, html, render.compiled_function_html)
    register(Robot, html, render.robot_html)
    register(CartesianInertia, html, render.cartesian_inertia_html)
    # by name: the sweep machinery (numba kernels, SciPy) loads only when a sweep is run
    register("armkit.sim.avoidance.sweep.SweepReport", html, render.sweep_html)
    register(Animation, html, animation_html)
    register(Drawing, html, lambda d: render.robot_html(d.robot, d.q, d.params))
    register(Gif, html, lambda g: gif_html(g.animation))


def load_ipython_extension(ipython: object) -> None:
    """``%load_ext armkit.notebook``: register the renderers."""
    register_all()


register_all()

__all__ = ["Drawing", "Gif", "Player", "draw", "gif", "load_ipython_extension",
           "register_all", "save_gif"]
