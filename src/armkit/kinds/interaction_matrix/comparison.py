"""IBVS, PBVS and 2½-D from the same start, and the field of view, for ``[servo]``.

``[servo] compare = ["ibvs", "pbvs", "2.5d"]`` runs each law of :mod:`armkit.vision.laws`
on the ``[servo]`` points from ``[servo.initial]`` to ``[servo.desired]``;
``[camera] image = [u_min, u_max, v_min, v_max]`` records the points leaving the image (for
the main IBVS run as well) and ``[servo] fov = "qp"`` keeps them inside. Reading
(:func:`read_comparison`), running (:func:`run_comparison`), results, findings and figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armkit.errors import ModelError
from armkit.results import Figure
from armkit.spec.document import Table
from armkit.vision.laws import LAWS, LawRun, simulate_law

FOV_MODES = ("report", "qp")
COMPARISON_KEYS = ("compare", "fov", "barrier_gain")


@dataclass(frozen=True)
class ComparisonSettings:
    """The laws to compare and the image bounds (``bounds`` None: no image limit)."""

    laws: tuple[str, ...]
    bounds: tuple[float, float, float, float] | None
    fov: str
    barrier_gain: float


def read_bounds(camera: Table) -> tuple[float, float, float, float] | None:
    """Read ``[camera] image = [u_min, u_max, v_min, v_max]`` (image-plane units)."""
    if "image" not in camera:
        return None
    b = camera.vector("image", length=4)
    if not (b[0] < b[1] and b[2] < b[3]):
        raise camera.error("image", "[camera] image = [u_min, u_max, v_min, v_max] needs "
                           "u_min < u_max and v_min < v_max")
    return (float(b[0]), float(b[1]), float(b[2]), float(b[3]))


def read_comparison(servo: Table, bounds: tuple[float, float, float, float] | None
                    ) -> ComparisonSettings | None:
    """Read the comparison keys of ``[servo]`` (``None`` when there is nothing to do)."""
    laws: tuple[str, ...] = ()
    if "compare" in servo:
        raw = servo.raw("compare")
        if (not isinstance(raw, list) or not raw
                or not all(isinstance(x, str) and x in LAWS for x in raw)
                or len(set(raw)) != len(raw)):
            raise servo.error("compare", "[servo] compare must list distinct laws among "
                              + ", ".join(f'"{x}"' for x in LAWS))
        laws = tuple(raw)
    fov = servo.string("fov", "report", choices=FOV_MODES)
    if fov == "qp" and bounds is None:
        raise servo.error("fov", '[servo] fov = "qp" needs [camera] image = [u_min, u_max, '
                          "v_min, v_max]")
    gain = servo.number("barrier_gain", 5.0, positive=True)
    if not laws and bounds is None:
        return None
    return ComparisonSettings(laws, bounds, fov, gain)


def outside(image: np.ndarray, bounds: tuple[float, float, float, float] | None
            ) -> np.ndarray:
    """Return which points are outside the bounds, shape (K, N) (all False without bounds)."""
    if bounds is None:
        return np.zeros(image.shape[:2], bool)
    u, v = image[..., 0], image[..., 1]
    return (u < bounds[0]) | (u > bounds[1]) | (v < bounds[2]) | (v > bounds[3])


def fov_result(t: np.ndarray, image: np.ndarray,
               bounds: tuple[float, float, float, float] | None) -> dict[str, Any]:
    """Return ``left_image``, ``first_exit_time`` and ``points_left_image`` of a run."""
    out = outside(image, bounds)
    exits = np.flatnonzero(out.any(axis=1))
    return {"left_image": bool(exits.size),
            "first_exit_time": float(t[exits[0]]) if exits.size else None,
            "points_left_image": [int(i) + 1 for i in np.flatnonzero(out.any(axis=0))]}


@dataclass(frozen=True)
class ComparisonOutcome:
    """The runs of the compared laws (a law whose run failed maps to its reason)."""

    settings: ComparisonSettings
    runs: dict[str, LawRun]
    failures: dict[str, str]


def run_comparison(settings: ComparisonSettings, points: np.ndarray, initial: np.ndarray,
                   desired: np.ndarray, focal: float, gain: float, dt: float, duration: float
                   ) -> ComparisonOutcome:
    """Run every law of ``settings`` from the same start to the same goal."""
    runs: dict[str, LawRun] = {}
    failures: dict[str, str] = {}
    for law in settings.laws:
        try:
            runs[law] = simulate_law(law, points, initial, desired, focal,  # type: ignore
                                     gain, dt, duration, settings.bounds,
                                     settings.fov, settings.barrier_gain)  # type: ignore
        except ModelError as exc:
            failures[law] = str(exc)
    return ComparisonOutcome(settings, runs, failures)


def comparison_result(outcome: ComparisonOutcome) -> dict[str, Any]:
    """Return ``servo.comparison``: per law its summary (or its failure)."""
    result: dict[str, Any] = {law: run.summary() for law, run in outcome.runs.items()}
    result.update({law: {"failed": reason} for law, reason in outcome.failures.items()})
    return result


def comparison_findings(outcome: ComparisonOutcome) -> list[str]:
    """Return one finding per law: rate, camera path straightness, field of view."""
    findings = []
    for law, run in outcome.runs.items():
        s = run.summary()
        fov = (f"points {s['points_left_image']} left the image (first at "
               f"{s['first_exit_time']:.3g} s)" if s["left_image"] else "every point stayed "
               "in the image" if outcome.settings.bounds else "no image bounds given")
        findings.append(f"{law.upper()}: decay rate {s['decay_rate']:.4g} 1/s (commanded "
                        f"{run.gain:g}), camera path {s['camera_path_length']:.3g} m, "
                        f"straightness {s['camera_path_straightness']:.3f}; {fov}"
                        + (f"; the FOV QP acted on {s['qp_active_samples']} samples"
                           if outcome.settings.fov == "qp" else "") + ".")
    findings += [f"{law.upper()}: failed ({why})." for law, why in outcome.failures.items()]
    return findings


def comparison_figures(outcome: ComparisonOutcome, points_world: np.ndarray, directory: Path,
                       problem_id: str) -> list[Figure]:
    """Draw the comparison (image paths, camera paths, errors); Matplotlib imported here."""
    if not outcome.runs:
        return []
    from armkit.kinds.interaction_matrix import comparison_plots

    return comparison_plots.figures(outcome.runs, outcome.settings.bounds, points_world,
                                    directory, problem_id)


__all__ = ["COMPARISON_KEYS", "ComparisonOutcome", "ComparisonSettings", "FOV_MODES",
           "comparison_figures", "comparison_findings", "comparison_result", "fov_result",
           "outside", "read_bounds", "read_comparison", "run_comparison"]
