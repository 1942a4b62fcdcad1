"""Reading and checking an ``interaction-matrix`` spec into a frozen record: :func:`read`.

Every kind-specific key, ``[reference]`` included, is read here through the located
:class:`armkit.spec.document.Table` readers, so a bad value is one ``FILE:LINE: ...`` error
and :func:`armkit.kinds.interaction_matrix.solve.solve` never reads the spec again. The keys
are documented in ``docs/spec-format.md`` and ``docs/vision.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Mapping

import numpy as np
import sympy as sp

from armkit.errors import MissingValueError, PhysicalValueError
from armkit.kinds.interaction_matrix.arm import read_arm
from armkit.kinds.interaction_matrix.comparison import (
    COMPARISON_KEYS,
    ComparisonSettings,
    read_bounds,
    read_comparison,
)
from armkit.kinds.interaction_matrix.feature_inputs import need_values, read_feature, read_focal
from armkit.kinds.interaction_matrix.poses import read_pose
from armkit.kinds.interaction_matrix.shapes import SHAPES, ShapeProblem, read_shape
from armkit.kinds.interaction_matrix.symbolic_inputs import SymbolicProblem, read_symbolic
from armkit.spec.document import Spec, Table
from armkit.vision.camera import points_in_camera
from armkit.vision.eye_in_hand import EyeInHandSettings
from armkit.vision.features import (
    CompiledFeature,
    Feature,
    ImageSymbols,
    image_symbols,
)
from armkit.vision.ibvs import (
    DEPTH_SOURCES,
    INTERACTIONS,
    FeatureTask,
    ServoSettings,
    Task,
    VelocityTask,
)

TOP_KEYS = ("armkit", "kind", "title", "statement", "symbols", "positive", "params",
            "camera", "features", "evaluate", "servo", "reference", "robot", "limits")
SERVO_KEYS = ("points", "initial", "desired", "gain", "interaction", "depth", "depth_gain",
              "depth_initial", "excitation", "T", "dt", "tolerance", "stop_when_converged",
              "secondary", *COMPARISON_KEYS)
REFERENCE_KEYS = ("J", "J_value", "null_motions", "rank", "nullity", "nullity_at_least")
MAX_POINTS = 12
MAX_SERVO_STEPS = 200_000
QUICK_SERVO_SAMPLES = 400
"""Most samples of an IBVS run under ``armkit solve --quick``."""


@dataclass(frozen=True)
class Candidate:
    """A camera motion to check against the null space."""

    name: str
    motion: sp.Matrix  # 6x1, expressions in u_i, v_i, Z_i and the focal symbol


@dataclass(frozen=True)
class StatedAnswers:
    """What ``[reference]`` states; each is ``None`` when not given.

    Attributes
    ----------
    J : sympy.Matrix, shape (m, 6), optional
        The interaction matrix, in the image coordinates, depths and focal symbol.
    J_value : ndarray, shape (m, 6), optional
        J at the evaluation point (read-only).
    null_motions : sympy.Matrix, shape (k, 6), optional
        Camera motions ``(V, Ω)`` stated to be in the null space, one per row.
    rank, nullity, nullity_at_least : int, optional
        Rank and nullity at the evaluation point, or a lower bound of the nullity.
    """

    J: sp.Matrix | None = None
    J_value: np.ndarray | None = None
    null_motions: sp.Matrix | None = None
    rank: int | None = None
    nullity: int | None = None
    nullity_at_least: int | None = None


@dataclass(frozen=True)
class InteractionProblem:
    """The validated content of an ``interaction-matrix`` spec (made by :func:`read`)."""

    spec: Spec
    symbols: ImageSymbols
    feature: Feature
    compiled: CompiledFeature
    focal_value: float
    constants: Mapping[sp.Symbol, float]      # focal and [params] values
    u: np.ndarray
    v: np.ndarray
    Z: np.ndarray
    candidates: tuple[Candidate, ...]
    servo: ServoSettings | None
    names: Mapping[str, sp.Basic]              # every name an expression may use
    stated: StatedAnswers
    comparison: ComparisonSettings | None = None  # [servo] compare / [camera] image
    arm: EyeInHandSettings | None = None       # eye-in-hand run with a [robot]
    bounds: tuple[float, float, float, float] | None = None   # [camera] image

    def with_quick_servo(self) -> InteractionProblem:
        """Return a copy whose IBVS run has at most :data:`QUICK_SERVO_SAMPLES` samples.

        What ``armkit solve --quick`` solves: ``dt`` becomes ``max(dt, T / 400)``.
        """
        if self.arm is not None:
            dt = max(self.arm.dt, self.arm.duration / QUICK_SERVO_SAMPLES)
            return replace(self, arm=replace(self.arm, dt=dt))
        if self.servo is None:
            return self
        dt = max(self.servo.dt, self.servo.duration / QUICK_SERVO_SAMPLES)
        return replace(self, servo=replace(self.servo, dt=dt))

    @property
    def point_values(self) -> dict[sp.Symbol, float]:
        """Substitution of the evaluation point and the constants."""
        values = dict(self.constants)
        values.update(self.symbols.point_values(self.u, self.v, self.Z))
        return values


def _secondary(servo: Table, symbols: ImageSymbols, names: Mapping[str, sp.Basic],
               constants: Mapping[sp.Symbol, float], known: set) -> tuple[Task, ...]:
    tasks: list[Task] = []
    for i, row in enumerate(servo.tables("secondary")):
        row.check_keys(("feature", "gain", "velocity", "name"))
        name = row.string("name", f"secondary {i + 1}")
        if ("feature" in row) == ("velocity" in row):
            raise row.error(None, f"[[servo.secondary]] row {i + 1}: give exactly one of "
                            "'feature' (a feature task) or 'velocity' (a desired camera twist)")
        if "velocity" in row:
            if "gain" in row:
                raise row.error("gain", "a velocity task has no gain")
            tasks.append(VelocityTask(tuple(row.vector("velocity", length=6)), name))
            continue
        feature = read_feature(row, symbols, names, known)
        tasks.append(FeatureTask(feature.compile(constants), row.number("gain", 1.0,
                                                                        positive=True), name))
    return tuple(tasks)


def _servo(spec: Spec, symbols: ImageSymbols, compiled: CompiledFeature,
           names: Mapping[str, sp.Basic], constants: Mapping[sp.Symbol, float], known: set,
           focal: float) -> ServoSettings | None:
    if "servo" not in spec.data:
        return None
    servo = spec.table("servo")
    servo.check_keys(SERVO_KEYS)
    n = symbols.n
    points = servo.matrix("points", shape=(n, 3))
    initial = read_pose(servo.table("initial", required=True), "[servo.initial]")
    desired = read_pose(servo.table("desired", required=True), "[servo.desired]")
    for key, T in (("initial", initial), ("desired", desired)):
        Z = points_in_camera(T, points)[:, 2]
        if np.any(Z <= 0):
            raise spec.error(("servo", key), f"[servo.{key}]: point {int(np.argmin(Z)) + 1} of "
                             f"[servo] points is not in front of the camera (depth "
                             f"{Z.min():.3g} m)", PhysicalValueError)
    duration = servo.number("T", 5.0, positive=True)
    dt = servo.number("dt", 0.01, positive=True)
    if dt > duration:
        raise servo.error("dt", f"[servo] dt ({dt:g} s) must not exceed T ({duration:g} s)")
    if duration / dt > MAX_SERVO_STEPS:
        raise servo.error("dt", f"[servo] T/dt = {duration / dt:.0f} steps, at most "
                          f"{MAX_SERVO_STEPS}")
    depth_initial = None
    if "depth_initial" in servo:
        raw = servo.raw("depth_initial")
        depth_initial = (servo.vector("depth_initial", length=n) if isinstance(raw, list)
                         else np.full(n, servo.number("depth_initial")))
        if np.any(depth_initial <= 0):
            raise servo.error("depth_initial", "[servo] depth_initial must be > 0",
                              PhysicalValueError)
    return ServoSettings(
        points_world=points, initial_pose=initial, desired_pose=desired, focal=focal,
        primary=FeatureTask(compiled, servo.number("gain", 1.0, positive=True), "primary"),
        secondary=_secondary(servo, symbols, names, constants, known),
        interaction=servo.string("interaction", "current", choices=INTERACTIONS),  # type: ignore
        depth=servo.string("depth", "true", choices=DEPTH_SOURCES),  # type: ignore[arg-type]
        depth_gain=servo.number("depth_gain", 10.0, positive=True),
        depth_initial=depth_initial,
        excitation=servo.number("excitation", 1e-3, positive=True),
        duration=duration, dt=dt,
        tolerance=servo.number("tolerance", 1e-6, positive=True),
        stop_when_converged=servo.boolean("stop_when_converged", True),
    )


def _image_model(spec: Spec, camera: Table, n: int
                 ) -> tuple[ImageSymbols, float, dict[str, sp.Basic], dict[sp.Symbol, float]]:
    """Return the image symbols, the focal value, the expression names and the constants."""
    focal_expr, focal = read_focal(spec, camera)
    symbols = image_symbols(n, focal_expr)
    image_names = symbols.names()
    names = spec.names(**image_names)
    constants: dict[sp.Symbol, float] = {s: v for s, v in spec.params.items()
                                         if s.name not in image_names}
    if isinstance(focal_expr, sp.Symbol):
        constants[focal_expr] = focal
    return symbols, focal, names, constants


def _compile(features: Table, feature: Feature, constants: Mapping[sp.Symbol, float]
             ) -> CompiledFeature:
    try:
        return feature.compile(constants)
    except MissingValueError as exc:  # pragma: no cover - need_values catches this first
        raise features.error("feature", f"[features] feature: {exc}") from None


def _evaluation_point(evaluate: Table, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the read-only ``u, v, Z`` of ``[evaluate]``, shape (n,) each."""
    u = evaluate.vector("u", length=n)
    v = evaluate.vector("v", length=n)
    Z = evaluate.vector("Z", length=n)
    for array in (u, v, Z):
        array.setflags(write=False)
    if np.any(Z <= 0):
        raise evaluate.error("Z", f"[evaluate] Z: depths must be > 0, got {Z.min():g}",
                             PhysicalValueError)
    return u, v, Z


def _check_real(table: Table, key: str, motion: sp.Matrix, values: Mapping[sp.Symbol, float],
                what: str) -> None:
    """Raise unless ``motion`` is a real vector at the evaluation point."""
    try:
        np.array(motion.subs(values).evalf(), dtype=float)
    except TypeError:
        raise table.error(key, f"{table.where(key)}: {what} is not a real number at the "
                          "evaluation point") from None


def _candidates(evaluate: Table, names: Mapping[str, sp.Basic], known: set,
                values: Mapping[sp.Symbol, float]) -> tuple[Candidate, ...]:
    """Return the candidate motions of ``[evaluate] candidates`` (and their names)."""
    if "candidates" not in evaluate:
        return ()
    rows = evaluate.expr_matrix("candidates", names)
    if rows.shape[1] != 6:
        raise evaluate.error("candidates", "[evaluate] candidates: each motion has 6 entries "
                             f"[Vx, Vy, Vz, Wx, Wy, Wz], got {rows.shape[1]}")
    labels = evaluate.raw("candidate_names", [f"candidate {i + 1}"
                                              for i in range(rows.shape[0])])
    if (not isinstance(labels, list) or len(labels) != rows.shape[0]
            or not all(isinstance(x, str) for x in labels)):
        raise evaluate.error("candidate_names", "[evaluate] candidate_names must be "
                             f"{rows.shape[0]} strings, one per candidate")
    candidates = []
    for i in range(rows.shape[0]):
        motion = rows[i, :].T
        need_values(evaluate, "candidates", motion, known, f"candidate {i + 1}")
        _check_real(evaluate, "candidates", motion, values, f"candidate {i + 1}")
        candidates.append(Candidate(labels[i], motion))
    return tuple(candidates)


def _check_finite_at_point(evaluate: Table, compiled: CompiledFeature, u: np.ndarray,
                           v: np.ndarray, Z: np.ndarray) -> None:
    value = compiled.value(u, v)
    if not np.all(np.isfinite(value)):
        raise evaluate.error("u", "[features] feature is not finite at the evaluation point "
                             f"({value})")
    with np.errstate(all="ignore"):
        J = compiled.interaction_matrix(u, v, Z)
    if not np.all(np.isfinite(J)):
        raise evaluate.error("u", "[features] feature: its interaction matrix is not finite "
                             "at the evaluation point (the feature is not differentiable "
                             "there)")


def _stated(reference: Table, names: Mapping[str, sp.Basic], known: set,
            values: Mapping[sp.Symbol, float], m: int) -> StatedAnswers:
    """Read ``[reference]``; ``m`` is the number of feature components (rows of J)."""
    J = reference.expr_matrix("J", names, None, shape=(m, 6))
    J_value = reference.matrix("J_value", None, shape=(m, 6))
    if J_value is not None:
        J_value.setflags(write=False)
    null_motions = reference.expr_matrix("null_motions", names, None)
    if null_motions is not None:
        if null_motions.cols != 6:
            raise reference.error("null_motions", "[reference] null_motions: each motion has 6 "
                                  "entries")
        for k in range(null_motions.rows):
            motion = null_motions[k, :].T
            need_values(reference, "null_motions", motion, known, f"motion {k + 1}")
            _check_real(reference, "null_motions", motion, values, f"motion {k + 1}")
    return StatedAnswers(
        J=J, J_value=J_value, null_motions=null_motions,
        rank=reference.integer("rank", None, minimum=0),
        nullity=reference.integer("nullity", None, minimum=0),
        nullity_at_least=reference.integer("nullity_at_least", None, minimum=0))


def read(spec: Spec) -> InteractionProblem | ShapeProblem | SymbolicProblem:
    """Read and check every kind-specific key of ``spec``, ``[reference]`` included.

    Cheap: no derivation and no simulation (``armkit check`` stops here). Without
    ``[evaluate]`` the problem is symbolic only (:func:`.symbolic_inputs.read_symbolic`).

    Raises
    ------
    armkit.errors.SpecError
        Located at the offending line.
    """
    spec.table().check_keys(TOP_KEYS)
    camera = spec.table("camera", required=True)
    camera.check_keys(("focal", "image", "mount"))
    features = spec.table("features", required=True)
    shape = features.raw("feature", None)
    if isinstance(shape, str) and shape in SHAPES:
        if "evaluate" not in spec.data:
            raise features.error("feature", f"[features] feature = {shape!r}: lines, moments "
                                 "and ellipses are built at an object given in [evaluate] "
                                 "(their interaction matrix is evaluated there): add "
                                 "[evaluate]")
        focal_expr, focal_value = read_focal(spec, camera)
        return read_shape(spec, shape, focal_expr, focal_value)
    features.check_keys(("points", "feature"))
    n = features.integer("points", minimum=1, maximum=MAX_POINTS)
    if "evaluate" not in spec.data:
        return read_symbolic(spec, camera, features, n)
    symbols, focal, names, constants = _image_model(spec, camera, n)
    known = set(constants) | set(symbols.stacked) | set(symbols.Z)
    feature = read_feature(features, symbols, names, known)
    compiled = _compile(features, feature, constants)
    evaluate = spec.table("evaluate", required=True)
    evaluate.check_keys(("u", "v", "Z", "candidates", "candidate_names"))
    u, v, Z = _evaluation_point(evaluate, n)
    values = dict(constants)
    values.update(symbols.point_values(u, v, Z))
    candidates = _candidates(evaluate, names, known, values)
    _check_finite_at_point(evaluate, compiled, u, v, Z)
    reference = spec.table("reference")
    reference.check_keys(REFERENCE_KEYS)
    bounds = read_bounds(camera)
    if "mount" in camera and "robot" not in spec.data:
        raise camera.error("mount", "[camera.mount] places the camera on an arm's tip: it "
                           "needs a [robot]")
    arm = read_arm(spec, camera, focal) if "robot" in spec.data else None
    servo = None if arm else _servo(spec, symbols, compiled, names, constants, known, focal)
    comparison = (read_comparison(spec.table("servo"), bounds) if servo is not None
                  else None)
    stated = _stated(reference, names, known, values, feature.size)
    return InteractionProblem(spec, symbols, feature, compiled, focal, constants, u, v, Z,
                              candidates, servo, names, stated, comparison, arm, bounds)
