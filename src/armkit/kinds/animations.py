"""Animations of the simulations the kinds run (records for notebooks, see armkit.notebook).

Each function turns a simulation's own samples into an :class:`~armkit.results.Animation`
(every k-th sample, at most :data:`armkit.results.MAX_FRAMES` frames; nothing interpolated).
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import sympy as sp

from armkit.model.robot import Robot
from armkit.numeric.points import chain_points
from armkit.results import Animation, Layer, frame_indices
from armkit.sim.avoidance.episodes import Trajectory
from armkit.sim.avoidance.scenario import Scenario

COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def _padded(sets: list[np.ndarray]) -> np.ndarray:
    """Stack point sets of different sizes into ``(F, max, 2)``, padded with NaN (not drawn)."""
    width = max((len(s) for s in sets), default=0) or 1
    out = np.full((len(sets), width, 2), np.nan)
    for k, pts in enumerate(sets):
        if len(pts):
            out[k, :len(pts)] = np.asarray(pts, dtype=float)[:, :2]
    return out


def avoidance_animation(scenario: Scenario, trajectory: Trajectory, name: str) -> Animation:
    """Return the arm, the true obstacle, the path A-B and the sensed points of an episode."""
    index = frame_indices(len(trajectory.t))
    task = scenario.task
    return Animation(
        title=f"{name}", t=trajectory.t[index],
        layers=(Layer("path A–B", np.array([task.A, task.B]), "line", "0.6"),
                Layer("obstacle", _obstacle_rows(trajectory, index), "circle", "0.5"),
                Layer("sensed points", _padded([trajectory.sensed[k] for k in index]),
                      "markers", "tab:red"),
                Layer("arm", trajectory.points[index], "line", "tab:blue")))


def _obstacle_rows(trajectory: Trajectory, index: np.ndarray) -> np.ndarray:
    """Rows (x, y, r) of every true obstacle: once if static, per frame if some move."""
    def rows(t: float) -> np.ndarray:
        centers, radii = trajectory.obstacles_at(t)
        return np.column_stack((centers, radii))
    if trajectory.velocity is None or not np.any(trajectory.velocity != 0):
        return rows(0.0)
    return np.stack([rows(float(trajectory.t[k])) for k in index])


def arm_animation(robot: Robot, title: str, t: np.ndarray, runs: Mapping[str, np.ndarray],
                  params: Mapping[sp.Symbol, float] | None = None) -> Animation:
    """Return arms following joint histories ``runs[label]`` (each ``(N, n)`` over ``t``).

    Planar arms are drawn in their x-y plane; spatial arms as their x-z projection.
    """
    index = frame_indices(len(t))
    points = chain_points(robot, params)
    axes = (0, 1) if robot.planar else (0, 2)
    layers = []
    for k, (label, q) in enumerate(runs.items()):
        xyz = points(np.asarray(q, dtype=float)[index])
        layers.append(Layer(label, xyz[..., axes], "line", COLORS[k % len(COLORS)]))
    return Animation(title=title, t=np.asarray(t)[index], layers=tuple(layers),
                     xlabel="x [m]", ylabel="y [m]" if robot.planar else "z [m]")


def image_animation(title: str, t: np.ndarray, features: np.ndarray, goal: np.ndarray,
                    unit: str = "m") -> Animation:
    """Return image-plane features ``(N, K, 2)`` moving towards ``goal`` ``(K, 2)``."""
    index = frame_indices(len(t))
    pts = np.asarray(features, dtype=float)[index]
    return Animation(title=title, t=np.asarray(t)[index],
                     layers=(Layer("goal", np.asarray(goal, dtype=float), "markers", "tab:green"),
                             Layer("features", pts, "markers", "tab:blue")),
                     xlabel=f"u [{unit}]", ylabel=f"v [{unit}]")
