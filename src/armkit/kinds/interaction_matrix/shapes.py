r"""Features of lines, planar objects and ellipses in the ``interaction-matrix`` kind.

``[features] feature = "line" | "moments" | "ellipse"`` (the keys in
``docs/spec-format.md``): the object is given in the camera frame in ``[evaluate]``
(``line`` or ``planes``; ``polygon``; ``circle`` or ``sphere``), the interaction matrix
is derived symbolically (:mod:`armkit.vision.lines`, :mod:`armkit.vision.moments`,
:mod:`armkit.vision.ellipses`) and evaluated there. :func:`read_shape` reads the spec
(cheap); :func:`solve_shape` computes, records and presents.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import sympy as sp

from armkit.errors import ModelError, SimulationDivergedError
from armkit.kinds.base import SolveContext
from armkit.kinds.compare import compare_claim, compare_numeric
from armkit.kinds.interaction_matrix.comparison import read_bounds
from armkit.kinds.interaction_matrix.shape_servo import (
    ShapeServo,
    image_exits,
    read_shape_servo,
    run_shape_servo,
    shape_servo_figures,
    shape_servo_result,
)
from armkit.results import Figure, ProblemResult, Reference, Step
from armkit.spec.document import Spec, Table
from armkit.symbolic.latex import latex
from armkit.vision.camera import project
from armkit.vision.ellipses import ELLIPSE_FEATURE_NAMES, circle_ellipse, sphere_ellipse
from armkit.vision.features import VELOCITY_NAMES
from armkit.vision.lines import (
    LINE_FEATURE_NAMES,
    line_from_planes,
    line_from_points,
    line_interaction_matrix,
    line_interaction_matrix_symbolic,
    line_symbols,
)
from armkit.vision.moments import (
    MomentFeatures,
    moment_feature,
    moment_features,
    moment_symbols,
    plane_of_points,
    polygon_moments,
)
from armkit.vision.nullspace import describe_motion, numeric_null_space

SHAPES = ("line", "moments", "ellipse")
EVALUATE_KEYS = ("line", "planes", "polygon", "moments", "circle", "sphere", "desired_depth",
                 "desired_area")
REFERENCE_KEYS = ("J_value", "feature_value", "rank", "nullity")
MAX_VERTICES = 64


@dataclass(frozen=True)
class ShapeProblem:
    """The validated content of a line, moments or ellipse spec (made by :func:`read_shape`).

    Attributes
    ----------
    shape : {"line", "moments", "ellipse"}
    focal : sympy.Expr
        The focal symbol (or number) of the symbolic J.
    focal_value : float
    names : tuple of str
        The feature names, in the order of the rows of J.
    obj : mapping
        The object in the camera frame: ``points`` (line), ``polygon``, or ``circle`` /
        ``sphere`` with ``centre``, ``normal``, ``radius``.
    desired_depth, desired_area : float or None
        Z* and a* of the Tahri–Chaumette features (None: the current depth and area).
    stated : mapping of str to Any
        ``[reference]`` values.
    """

    spec: Spec
    shape: str
    focal: sp.Expr
    focal_value: float
    names: tuple[str, ...]
    obj: Mapping[str, Any]
    desired_depth: float | None
    desired_area: float | None
    stated: Mapping[str, Any]
    servo: ShapeServo | None = None
    bounds: tuple[float, float, float, float] | None = None


def _object(shape: str, evaluate: Table) -> dict[str, Any]:
    """Read the object of ``[evaluate]`` and check it with the vision functions."""
    if shape == "line":
        if ("line" in evaluate) == ("planes" in evaluate):
            raise evaluate.error("line", "[evaluate]: give exactly one of line = [[X1, Y1, Z1], "
                                 "[X2, Y2, Z2]] or planes = [[a, b, c, d], [a, b, c, d]]")
        key = "line" if "line" in evaluate else "planes"
        try:
            points = (evaluate.matrix("line", shape=(2, 3)) if key == "line"
                      else line_from_planes(evaluate.matrix("planes", shape=(2, 4))))
            line_from_points(points, 1.0)
        except ModelError as exc:
            raise evaluate.error(key, f"[evaluate] {key}: {exc}") from None
        return {"points": points}
    if shape == "moments":
        polygon = evaluate.matrix("polygon")
        if polygon.shape[1] != 3 or not 3 <= len(polygon) <= MAX_VERTICES:
            raise evaluate.error("polygon", "[evaluate] polygon: 3 to 64 vertices [X, Y, Z] "
                                 f"(camera frame), got shape {polygon.shape}")
        if np.any(polygon[:, 2] <= 0):
            raise evaluate.error("polygon", "[evaluate] polygon: every vertex must be in front "
                                 "of the camera (Z > 0)")
        try:
            plane_of_points(polygon)
        except ModelError as exc:
            raise evaluate.error("polygon", f"[evaluate] polygon: {exc}") from None
        return {"polygon": polygon}
    if ("circle" in evaluate) == ("sphere" in evaluate):
        raise evaluate.error("circle", "[evaluate]: give exactly one of circle = {center, "
                             "normal, radius} or sphere = {center, radius}")
    key = "circle" if "circle" in evaluate else "sphere"
    table = evaluate.table(key)
    table.check_keys(("center", "normal", "radius") if key == "circle" else ("center", "radius"))
    obj = {"kind": key, "centre": table.vector("center", length=3),
           "radius": table.number("radius", positive=True)}
    if key == "circle":
        obj["normal"] = table.vector("normal", length=3)
    try:
        _ellipse(obj, 1.0)
    except ModelError as exc:
        raise evaluate.error(key, f"[evaluate] {key}: {exc}") from None
    return obj


def _ellipse(obj: Mapping[str, Any], focal: float):
    if obj["kind"] == "circle":
        return circle_ellipse(obj["centre"], obj["normal"], obj["radius"], focal)
    return sphere_ellipse(obj["centre"], obj["radius"], focal)


def _moment_names(features: Table, evaluate: Table) -> tuple[str, ...]:
    if "moments" in features and "moments" in evaluate:
        raise evaluate.error("moments", "give moments in [features] or [evaluate], not both")
    table = features if "moments" in features else evaluate
    raw = table.raw("moments", ["xn", "yn", "an", "px", "py", "alpha"])
    if not isinstance(raw, list) or not raw or not all(isinstance(x, str) for x in raw):
        raise table.error("moments", "moments must be a list of feature names, e.g. "
                          '["area", "xg", "yg", "alpha"]')
    try:
        for name in raw:
            moment_feature(name, moment_symbols(sp.Integer(1)))
    except ModelError as exc:
        raise table.error("moments", f"{table.where('moments')}: {exc}") from None
    return tuple(raw)


def read_shape(spec: Spec, shape: str, focal: sp.Expr, focal_value: float) -> ShapeProblem:
    """Read a line, moments or ellipse spec (``[camera]`` already read by the caller).

    Raises
    ------
    armkit.errors.SpecError
        Located at the offending line.
    """
    features = spec.table("features", required=True)
    features.check_keys(("feature", "moments"))
    evaluate = spec.table("evaluate", required=True)
    evaluate.check_keys(EVALUATE_KEYS)
    obj = _object(shape, evaluate)
    if shape == "line":
        names: tuple[str, ...] = LINE_FEATURE_NAMES
    elif shape == "ellipse":
        names = ELLIPSE_FEATURE_NAMES
    else:
        names = _moment_names(features, evaluate)
    reference = spec.table("reference")
    reference.check_keys(REFERENCE_KEYS)
    stated: dict[str, Any] = {}
    for key in ("J_value", "feature_value"):
        if key in reference:
            stated[key] = (reference.matrix(key, shape=(len(names), 6)) if key == "J_value"
                           else reference.vector(key, length=len(names)))
    for key in ("rank", "nullity"):
        if key in reference:
            stated[key] = reference.integer(key, minimum=0)
    return ShapeProblem(spec, shape, focal, focal_value, names, obj,
                        evaluate.number("desired_depth", None, positive=True),
                        evaluate.number("desired_area", None, positive=True), stated,
                        read_shape_servo(spec, shape), read_bounds(spec.table("camera")))


@dataclass(frozen=True)
class ShapeAnalysis:
    """The feature, its J symbolic and numeric, and the plane the matrix used."""

    expressions: sp.Matrix
    J: sp.Matrix
    value: np.ndarray
    J_value: np.ndarray
    plane: tuple[float, float, float]
    notes: tuple[str, ...]
    features: MomentFeatures | None = None


def _line_analysis(problem: ShapeProblem) -> ShapeAnalysis:
    sym = line_symbols(problem.focal)
    line = line_from_points(problem.obj["points"], problem.focal_value)
    return ShapeAnalysis(sp.Matrix([sym.rho, sym.theta]), line_interaction_matrix_symbolic(sym),
                         line.value, line_interaction_matrix(line), line.plane,
                         ("u cos θ + v sin θ = ρ; the plane 1/Z = A x + B y + C contains the "
                          "line and is normal to its interpretation plane",))


def _moment_analysis(problem: ShapeProblem) -> ShapeAnalysis:
    s = moment_symbols(problem.focal)
    F = moment_features(problem.names, s)
    constants: dict[sp.Symbol, float] = {}
    if isinstance(problem.focal, sp.Symbol):
        constants[problem.focal] = problem.focal_value
    notes: list[str] = []
    if problem.shape == "ellipse":
        e = _ellipse(problem.obj, problem.focal_value)
        moments, plane = e.moments(F.order + 1), e.plane
        notes.append(f"the image of a {problem.obj['kind']}: an ellipse of area {e.area:.4g}")
    else:
        polygon = problem.obj["polygon"]
        moments = polygon_moments(project(polygon, problem.focal_value), F.order + 1)
        plane = tuple(float(x) for x in plane_of_points(polygon))
        centroid_depth = float(polygon[:, 2].mean())
        constants[s.Z_d] = problem.desired_depth or centroid_depth
        constants[s.a_d] = problem.desired_area or moments[0, 0]
        notes.append(f"Z* = {constants[s.Z_d]:.4g} m, a* = {constants[s.a_d]:.4g}"
                     + ("" if problem.desired_area else " (the current area)"))
    value = F.value(moments, constants)
    J_value = F.interaction_matrix(moments, plane, constants)
    return ShapeAnalysis(F.expressions, F.J, value, J_value, plane,  # type: ignore[arg-type]
                         tuple(notes), F)


def _references(problem: ShapeProblem, analysis: ShapeAnalysis, rank: int, nullity: int
                ) -> list[Reference]:
    refs = []
    for key, computed in (("feature_value", analysis.value), ("J_value", analysis.J_value)):
        if key in problem.stated:
            refs.append(compare_numeric(key, problem.stated[key], computed))
    for key, computed_int in (("rank", rank), ("nullity", nullity)):
        if key in problem.stated:
            refs.append(compare_claim(key, problem.stated[key], computed_int))
    return refs


def _steps(problem: ShapeProblem, analysis: ShapeAnalysis, rank: int) -> list[Step]:
    rows = ", ".join(problem.names)
    what = {"line": "the image line (ρ, θ)", "moments": "image moments of a planar object",
            "ellipse": "the five normalized moments of an ellipse"}[problem.shape]
    derivation = {"line": "Espiau–Chaumette–Rives form with the plane 1/Z = A x + B y + C of "
                          "the line's points",
                  "moments": "dm_ij/dt integrated over the region with the point velocity "
                             "field and 1/Z = A x + B y + C, then the chain rule",
                  "ellipse": "the moments' matrix with the circle's (or the sphere's limb) "
                             "plane, then the chain rule"}[problem.shape]
    A, B, C = analysis.plane
    return [
        Step("Feature", f"{what}; rows {rows}. " + " ".join(analysis.notes),
             (r"\mathbf f = " + latex(analysis.expressions),)),
        Step("Interaction matrix", f"Derived symbolically ({derivation}); at the evaluation "
             f"point A = {A + 0.0:.4g}, B = {B + 0.0:.4g}, C = {C + 0.0:.4g} 1/m, "
             f"λ = {problem.focal_value:g}.",
             ("J = " + latex(analysis.J) if sp.count_ops(analysis.J) < 4000 else
              r"J = \frac{\partial \mathbf f}{\partial \mathbf m} L_{\mathbf m}",
              r"J\big|_{\text{eval}} = " + latex(sp.Matrix(analysis.J_value).evalf(4)))),
        Step("Rank", f"J has rank {rank} at the evaluation point."),
    ]


@dataclass(frozen=True)
class _ServoRecord:
    """What a shape servo run adds: its result, a finding, a step and figures."""

    result: dict[str, Any]
    finding: str
    steps: tuple[Step, ...] = ()
    figures: tuple[Figure, ...] = ()


def _servo_record(problem: ShapeProblem, servo: ShapeServo, analysis: ShapeAnalysis,
                  context: SolveContext) -> _ServoRecord:
    """Run the shape's ``[servo]``; a failed run is an outcome (a finding), not an error."""
    try:
        run = run_shape_servo(problem.shape, problem.names, servo, problem.focal_value,
                              analysis.features, problem.desired_depth)
    except (ModelError, SimulationDivergedError) as exc:   # J still stands
        return _ServoRecord({"converged": False, "reason": str(exc)},
                            f"Servo: the simulation failed ({exc}); no figures.")
    result = shape_servo_result(run)
    finding = (f"Servo on {', '.join(problem.names)}: {run.reason}; fitted decay rate "
               f"{result['decay_rate']:.4g} 1/s for the commanded {run.gain:g} 1/s; camera "
               f"path {result['camera_path_length']:.3g} m.")
    if problem.bounds is not None and problem.shape != "line":
        result["fov"] = image_exits(problem.shape, run, servo, problem.focal_value,
                                    problem.bounds)
        first = result["fov"]["first_exit_time"]
        finding += (f" The object left the image at {first:.3g} s." if first is not None
                    else " The object stayed in the image.")
    follow = f", ξ_f = {list(servo.follow)}" if servo.follow is not None else ""
    step = Step("Servo", f"Law ξ = −k J⁺ e + (I − J⁺J) ξ_f with k = {run.gain:g} 1/s, J at "
                f"the current features with the true plane, sampled every {servo.dt:g} s"
                f"{follow}: {run.reason}.")
    figures = shape_servo_figures(problem.shape, run, problem.names, servo,
                                  problem.focal_value, context.figures_dir, context.problem_id)
    return _ServoRecord(result, finding, (step,), tuple(figures))


def solve_shape(problem: ShapeProblem, context: SolveContext) -> ProblemResult:
    """Derive J of the line, moment or ellipse features, evaluate it, run ``[servo]``."""
    analysis = (_line_analysis(problem) if problem.shape == "line"
                else _moment_analysis(problem))
    null = numeric_null_space(analysis.J_value)
    references = _references(problem, analysis, null.rank, null.nullity)
    results: dict[str, Any] = {
        "feature_names": list(problem.names), "feature": analysis.expressions,
        "feature_value": analysis.value, "J": analysis.J, "J_value": analysis.J_value,
        "plane": list(analysis.plane), "rank": null.rank, "nullity": null.nullity,
        "null_basis": null.basis, "null_basis_orthonormal": null.orthonormal,
        "singular_values": null.singular_values, "velocity_order": list(VELOCITY_NAMES),
        "null_motions": [describe_motion(b) for b in null.basis],
    }
    findings = [f"{problem.shape} features ({', '.join(problem.names)}): J is "
                f"{len(problem.names)}x6 with rank {null.rank} and nullity {null.nullity} at "
                "the evaluation point."]
    findings += [f"reference {r.name}: {'agrees' if r.agrees else 'disagrees'} — {r.detail}"
                 for r in references]
    steps = _steps(problem, analysis, null.rank)
    figures: list[Figure] = []
    if problem.servo is not None:
        record = _servo_record(problem, problem.servo, analysis, context)
        results["servo"] = record.result
        findings.append(record.finding)
        steps += list(record.steps)
        figures += list(record.figures)
    spec = problem.spec
    return ProblemResult(id=context.problem_id, kind="interaction-matrix", title=spec.title,
                         spec=spec.source, results=results, findings=findings,
                         references=references, steps=steps, figures=figures,
                         statement=spec.statement,
                         summary=f"{problem.shape}: rank {null.rank}, nullity {null.nullity}")


__all__ = ["SHAPES", "ShapeProblem", "read_shape", "solve_shape"]
