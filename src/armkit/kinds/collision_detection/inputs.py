"""Reading a ``collision-detection`` spec into a frozen record (``docs/collision-detection.md``).

``[trajectory] qd``; ``[gains] Kp, Kd, law`` (``"computed-torque"`` or ``"pd-gravity"``);
``[contact] t_start, t_end, force, point`` (``"tip"``, a named point, or ``[link, distance]``
on a planar chain); ``[observer] gain, threshold``; optional ``[model] scale`` (the
observer's and controller's link parameters), ``[noise] q_std, dq_std, seed``,
``[simulate] T, dt``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from armkit.control.trajectory import JointTrajectory
from armkit.errors import ModelError
from armkit.kinds.collision_detection.references import Stated, read_stated
from armkit.kinds.regulation.inputs import ModelScale, check_sections, model_scale, positive_gains
from armkit.model import Robot
from armkit.model import t as TIME
from armkit.numeric.arrays import frozen
from armkit.spec import robot_from_spec
from armkit.spec.document import Spec
from armkit.spec.table import Table
from armkit.symbolic.types import IM

NAME = "collision-detection"
GAIN_KEYS = ("Kp", "Kd", "law")
CONTACT_KEYS = ("t_start", "t_end", "force", "point")
OBSERVER_KEYS = ("gain", "threshold")
NOISE_KEYS = ("q_std", "dq_std", "seed")
SIMULATE_KEYS = ("T", "dt")
MAX_STEPS = 20_000
"""Most sampling steps of one run (``T / dt``)."""


@dataclass(frozen=True)
class ContactSpec:
    """The contact: window [s], force [N] (2 planar / 3 spatial), the point and its link."""

    t_start: float
    t_end: float
    force: np.ndarray
    label: str
    position: IM
    link: int


@dataclass(frozen=True)
class CollisionInputs:
    """What :func:`read` found in a ``collision-detection`` spec."""

    spec: Spec
    robot: Robot
    trajectory: JointTrajectory
    law: str
    Kp: np.ndarray
    Kd: np.ndarray
    contact: ContactSpec
    gain: np.ndarray
    threshold: np.ndarray
    scale: ModelScale
    q_std: float
    dq_std: float
    seed: int
    T: float
    dt: float
    stated: tuple[Stated, ...] = ()


def read(spec: Spec) -> CollisionInputs:
    """Check every section of a ``collision-detection`` spec.

    Raises
    ------
    SpecError
        At ``FILE:LINE`` of the first bad value.
    """
    check_sections(spec, NAME, ("trajectory", "gains", "contact", "observer", "model",
                                "noise", "simulate"))
    robot = robot_from_spec(spec, dynamics=True)
    if not robot.inertial:
        raise spec.error(("robot",), f"kind {NAME!r} needs mass (and com, inertia) for every "
                         "link")
    missing = robot.parameters - set(spec.params)
    if missing:
        raise spec.error(("robot",), f"kind {NAME!r} needs numeric values for "
                         + ", ".join(sorted(map(str, missing))) + " (give them in [params])")
    n = robot.n
    trajectory = _trajectory(spec, n)
    gains = spec.table("gains", required=True)
    gains.check_keys(GAIN_KEYS)
    law = gains.string("law", "computed-torque", choices=["computed-torque", "pd-gravity"])
    Kp, Kd = (positive_gains(gains, key, n) for key in ("Kp", "Kd"))
    simulate = spec.table("simulate")
    simulate.check_keys(SIMULATE_KEYS)
    T = simulate.number("T", 2.0, positive=True, maximum=60.0)
    dt = simulate.number("dt", 1e-3, positive=True, maximum=T)
    if T / dt > MAX_STEPS:
        raise simulate.error("dt", f"[simulate] T/dt = {T / dt:.0f} steps is too many (at most "
                             f"{MAX_STEPS})")
    contact = _contact(spec.table("contact", required=True), robot, T, dt)
    observer = spec.table("observer", required=True)
    observer.check_keys(OBSERVER_KEYS)
    gain = positive_gains(observer, "gain", n)
    threshold = _threshold(observer, n)
    noise = spec.table("noise")
    noise.check_keys(NOISE_KEYS)
    return CollisionInputs(
        spec=spec, robot=robot, trajectory=trajectory, law=law, Kp=Kp, Kd=Kd, contact=contact,
        gain=gain, threshold=threshold, scale=model_scale(spec, robot),
        q_std=noise.number("q_std", 0.0, minimum=0.0, maximum=0.1),
        dq_std=noise.number("dq_std", 0.0, minimum=0.0, maximum=1.0),
        seed=noise.integer("seed", 0, minimum=0), T=T, dt=dt,
        stated=read_stated(spec, len(contact.force)))


def _trajectory(spec: Spec, n: int) -> JointTrajectory:
    table = spec.table("trajectory", required=True)
    table.check_keys({"qd"})
    expressions = table.expr_vector("qd", spec.names(t=TIME), length=n)
    try:
        return JointTrajectory.from_expressions(expressions, TIME, spec.params)
    except ModelError as exc:
        raise spec.error(("trajectory", "qd"), str(exc)) from None


def _threshold(table: Table, n: int) -> np.ndarray:
    raw = table.raw("threshold")
    values = (table.vector("threshold", length=n) if isinstance(raw, list)
              else np.full(n, table.number("threshold", positive=True)))
    if np.any(values <= 0):
        raise table.error("threshold", f"[observer] threshold must be > 0, got {values.tolist()}")
    return frozen(values)


def _on_grid(table: Table, key: str, value: float, dt: float) -> float:
    steps = value / dt
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise table.error(key, f"[contact] {key} = {value:g} s must be a multiple of "
                          f"[simulate] dt = {dt:g} s (the force switches between steps)")
    return float(round(steps) * dt)


def _contact(table: Table, robot: Robot, T: float, dt: float) -> ContactSpec:
    table.check_keys(CONTACT_KEYS)
    t_start = _on_grid(table, "t_start", table.number("t_start", minimum=0.0), dt)
    t_end = _on_grid(table, "t_end", table.number("t_end", minimum=0.0), dt)
    if not t_start < t_end <= T:
        raise table.error("t_end", f"[contact] needs t_start < t_end <= T = {T:g} s, got "
                          f"{t_start:g} and {t_end:g}")
    dims = 2 if robot.planar else 3
    force = table.vector("force", length=dims)
    label, position, link = _point(table, robot)
    return ContactSpec(t_start, t_end, frozen(force), label, position, link)


def _point(table: Table, robot: Robot) -> tuple[str, IM, int]:
    """Return the contact point's label, its position (3, 1) in q and its 1-based link."""
    raw = table.raw("point", "tip")
    if isinstance(raw, str):
        if raw not in robot.points:
            raise table.error("point", f"[contact] no point {raw!r} on this robot (expected "
                              f"one of: {', '.join(robot.points)}, or [link, distance])")
        if raw == "tip" or not raw.startswith("joint"):
            return raw, IM(robot.points[raw]), robot.n
        return raw, IM(robot.points[raw]), max(int(raw.removeprefix("joint")) - 1, 1)
    if not (isinstance(raw, list) and len(raw) == 2):
        raise table.error("point", "[contact] point must be \"tip\", a point name or "
                          f"[link, distance], got {type(raw).__name__}")
    if robot.form != "planar":
        raise table.error("point", "[contact] point = [link, distance] is for planar chains; "
                          "name a point of this robot instead")
    link = raw[0]
    if isinstance(link, bool) or not isinstance(link, int) or not 1 <= link <= robot.n:
        raise table.error(("point", 0), f"[contact] point[0] must be a link number 1.."
                          f"{robot.n}, got {link!r}")
    distance = table.value_expr(("point", 1), raw[1], {}, "[contact] point[1]")
    frame = robot.frames[link]
    start = sp.Matrix(robot.frames[link - 1][:3, 3])
    if robot.joint_types[link - 1] == "P":
        start = start + robot.q[link - 1] * sp.Matrix(frame[:3, 0])
    position = start + distance * sp.Matrix(frame[:3, 0])
    return f"link {link} at {sp.sstr(distance)} m", IM(position), link
