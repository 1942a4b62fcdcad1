"""Build a :class:`~armkit.model.robot.Robot` from a spec's ``[robot]`` section.

docs/spec-format.md: exactly one of ``[[robot.planar]]``, ``[[robot.dh]]``, ``[[robot.bodies]]``
or ``urdf = "FILE.urdf"`` (docs/urdf.md).
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Literal

import sympy as sp

from armkit.errors import ModelError, SpecError
from armkit.model.effort import SYMBOLIC_DYNAMICS_WORK, chain_work, dh_factors, symbolic_joints
from armkit.model.robot import (
    DHLink,
    PlanarBody,
    PlanarLink,
    Robot,
    check_inertia,
    check_mass,
    check_nonnegative,
    dh_chain,
    planar_bodies,
    planar_chain,
)
from armkit.model.symbols import joint_symbols
from armkit.spec.document import Spec, Table, robot_form
from armkit.spec.drive import DRIVE_KEYS, urdf_drive_rows, with_drive_rows

ROBOT_KEYS = {"name", "gravity", "tool", "q", "tip", "planar", "dh", "bodies"}
PLANAR_KEYS = {"joint", "length", "com", "mass", "inertia", "angle", "name", *DRIVE_KEYS}
DH_KEYS = {"joint", "a", "alpha", "d", "theta", "mass", "com", "inertia", "name", *DRIVE_KEYS}
BODY_KEYS = {"name", "mass", "inertia", "com", "angle"}
URDF_KEYS = {"name", "gravity", "urdf", "base", "tip", "joints", "urdf_dynamics"}
MAX_JOINTS = 12


def _check_dynamics_effort(robot: Table, links: list[DHLink], gravity, tool) -> None:
    """Refuse DH rows whose symbolic dynamics are over the work limit, before building them.

    The estimate is :func:`armkit.model.effort.chain_work` (term counts, no algebra).

    Raises
    ------
    SpecError
        Located at ``[robot]``, with the estimate and what to change.
    """
    factors = dh_factors(links)
    work = chain_work(factors, gravity, tool)
    if work <= SYMBOLIC_DYNAMICS_WORK:
        return
    raise robot.error(None, (
        f"the symbolic dynamics of this {len(links)}-joint chain, {symbolic_joints(factors)} "
        f"of whose rows hold symbols, would take about {work:.2g} term operations (at most "
        f"{SYMBOLIC_DYNAMICS_WORK:.0e}; each symbolic joint multiplies the work, a symbolic "
        "alpha most): write numbers in the rows instead of names (a name with a value in "
        "[params] is still derived symbolically), or make fewer joints symbolic"))


def _check_row(row: Table, params, form: str, index: int) -> None:
    """Physical checks of one row, each located at the line of its key."""
    where = f"[[robot.{form}]] row {index + 1}"
    checks = [("mass", lambda v: check_mass(v, params, where))]
    if form == "dh":
        checks.append(("inertia", lambda v: check_inertia(v, params, where)))
    else:
        checks.append(("inertia", lambda v: check_nonnegative(v, params, f"{where}: inertia")))
    if form == "planar":
        checks.append(("length", lambda v: check_nonnegative(v, params, f"{where}: length")))
    for key, check in checks:
        if key not in row:
            continue
        value = _inertia_tensor(row, row.spec.names()) if (form, key) == ("dh", "inertia") \
            else row.expr(key, row.spec.names())
        try:
            check(value)
        except SpecError as exc:
            raise exc.at(row.spec.source, row.spec.line_of(row.keys + (key,))) from None


def _wrap(table: Table, key, build):
    """Run a model builder; its unlocated errors are located at ``key`` of ``table``."""
    try:
        return build()
    except SpecError as exc:
        if exc.source:
            raise
        raise exc.at(table.spec.source, _line(table, key)) from None
    except ModelError as exc:
        raise SpecError(str(exc), table.spec.source, _line(table, key)) from None


def _joint(row: Table) -> Literal["R", "P"]:
    """Return the row's joint type (``R`` or ``P``: anything else is refused located)."""
    return "P" if row.string("joint", choices=["R", "P"]) == "P" else "R"


def _line(table: Table, key) -> int | None:
    return table.spec.line_of(table.keys + ((key,) if key else ()))


def _inertia_tensor(row: Table, names) -> sp.Matrix:
    value = row.raw("inertia", None)
    if value is None:
        return sp.zeros(3, 3)
    if isinstance(value, list) and value and isinstance(value[0], list):
        return row.expr_matrix("inertia", names, shape=(3, 3))
    if isinstance(value, list) and len(value) == 3:
        return sp.diag(*row.expr_vector("inertia", names))
    if isinstance(value, list) and len(value) == 6:
        xx, yy, zz, xy, xz, yz = row.expr_vector("inertia", names)
        return sp.Matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    raise row.error("inertia", "[[robot.dh]] inertia must be [Ixx, Iyy, Izz], "
                    "[Ixx, Iyy, Izz, Ixy, Ixz, Iyz] or a 3x3 matrix")


def robot_from_spec(spec: Spec, dynamics: bool = False) -> Robot:
    """Build the robot of ``spec``, with its ``[params]`` as numeric values.

    ``dynamics``: the kind derives the robot's dynamics, so DH rows whose symbolic
    dynamics are over :data:`armkit.model.effort.SYMBOLIC_DYNAMICS_WORK` are refused
    (estimated from the rows, before the chain is built).

    Raises
    ------
    SpecError
        Located at the offending line, for malformed or non-physical robots.
    """
    form = robot_form(spec)
    robot = spec.table("robot")
    if form == "urdf":
        return _urdf_robot(spec, robot)
    robot.check_keys(ROBOT_KEYS)
    names = spec.names()
    name = robot.string("name", spec.title or "robot")
    params = dict(spec.params)
    rows = robot.tables(form)
    if not rows:
        raise robot.error(form, f"[[robot.{form}]] needs at least one row")
    if len(rows) > MAX_JOINTS and form != "bodies":
        raise robot.error(form, f"at most {MAX_JOINTS} joints are supported, got {len(rows)}")
    if form == "planar":
        built, inertial = _planar_robot(robot, rows, names, params, name)
    elif form == "dh":
        built, inertial = _dh_robot(robot, rows, names, params, name, dynamics)
    else:
        built, inertial = _bodies_robot(spec, robot, rows, names, params, name)
    if not inertial:
        built = replace(built, inertial=False)
    return built


def _planar_robot(robot: Table, rows: list[Table], names, params,
                  name: str) -> tuple[Robot, bool]:
    """Build a ``[[robot.planar]]`` chain; also say whether every row states its mass."""
    form = "planar"
    gravity = robot.expr_vector("gravity", names, [0, 0], length=2)
    links: list[PlanarLink] = []
    inertial = True
    for index, row in enumerate(rows):
        row.check_keys(PLANAR_KEYS)
        _check_row(row, params, form, index)
        inertial &= "mass" in row
        joint = _joint(row)
        length = row.expr("length", names, 0)
        links.append(PlanarLink(joint, length, row.expr("com", names, 0),
                                row.expr("mass", names, 1), row.expr("inertia", names, 0),
                                row.expr("angle", names, 0)))
    built = _wrap(robot, form, lambda: planar_chain(links, gravity=gravity, params=params,
                                                    name=name))
    return with_drive_rows(built, rows, names, form), inertial


def _dh_robot(robot: Table, rows: list[Table], names, params, name: str,
              dynamics: bool = False) -> tuple[Robot, bool]:
    """Build a ``[[robot.dh]]`` chain; also say whether every row states its mass."""
    form = "dh"
    gravity = robot.expr_vector("gravity", names, [0, 0, 0], length=3)
    tool = robot.expr_vector("tool", names, [0, 0, 0], length=3)
    dh_links: list[DHLink] = []
    inertial = True
    for index, row in enumerate(rows):
        row.check_keys(DH_KEYS)
        _check_row(row, params, form, index)
        inertial &= "mass" in row
        dh_links.append(DHLink(_joint(row), row.expr("a", names, 0),
                               row.expr("alpha", names, 0), row.expr("d", names, 0),
                               row.expr("theta", names, 0), row.expr("mass", names, 1),
                               tuple(row.expr_vector("com", names, [0, 0, 0], length=3)),
                               _inertia_tensor(row, names)))
    if dynamics:
        _check_dynamics_effort(robot, dh_links, gravity, tool)
    built = _wrap(robot, form, lambda: dh_chain(dh_links, tool=tool, gravity=gravity,
                                                params=params, name=name))
    return with_drive_rows(built, rows, names, form), inertial


def _coordinate_count(robot: Table) -> int:
    """Return the number of coordinates that ``[robot] q`` states (a count or the names)."""
    raw_q = robot.raw("q")
    if isinstance(raw_q, int) and not isinstance(raw_q, bool):
        return robot.integer("q", minimum=1, maximum=MAX_JOINTS)
    if isinstance(raw_q, list):
        n = len(raw_q)
        if n > MAX_JOINTS:  # the same limit as every other robot form
            raise robot.error("q", f"at most {MAX_JOINTS} joints are supported, got {n} "
                              "coordinates in [robot] q")
        expected = [f"q{i}" for i in range(1, n + 1)]
        if raw_q != expected:
            raise robot.error("q", f"[robot] q must name the coordinates in order "
                              f"{expected}, got {raw_q}")
        return n
    raise robot.error("q", "[robot] q must be a list of names ['q1', ...] or a count")


def _bodies_robot(spec: Spec, robot: Table, rows: list[Table], names, params,
                  name: str) -> tuple[Robot, bool]:
    """Build a ``[[robot.bodies]]`` robot; also say whether every row states its mass."""
    form = "bodies"
    q, dq, _ = joint_symbols(_coordinate_count(robot))
    qnames = spec.names(**{s.name: s for s in q})
    gravity = robot.expr_vector("gravity", names, [0, 0], length=2)
    tip = robot.expr_vector("tip", qnames, length=2)
    bodies, inertial = [], True
    for i, row in enumerate(rows):
        row.check_keys(BODY_KEYS)
        _check_row(row, params, form, i)
        inertial &= "mass" in row
        com = row.expr_vector("com", qnames, length=2)
        bodies.append(PlanarBody(row.expr("mass", names, 1), row.expr("inertia", names, 0),
                                 (com[0], com[1]), row.expr("angle", qnames, 0),
                                 row.string("name", f"body{i + 1}")))
    built = _wrap(robot, form, lambda: planar_bodies(q, bodies, tip, gravity=gravity,
                                                     params=params, name=name))
    return built, inertial


def _urdf_robot(spec: Spec, robot: Table) -> Robot:
    """Build the robot of ``[robot] urdf = "FILE.urdf"`` (path relative to the spec file).

    ``base`` and ``tip`` name links (defaults in docs/urdf.md); ``gravity`` defaults to
    ``(0, 0, -9.81)`` [m/s^2]. ``urdf_dynamics = true`` takes the joints' ``<dynamics>``
    as their friction. Optional ``[[robot.joints]]`` rows give the drive train of named
    joints (docs/drive-train.md); a key a row gives replaces the URDF's value. A URDF
    error is located at the key it concerns.
    """
    from armkit.model.urdf import read_urdf, urdf_robot

    robot.check_keys(URDF_KEYS)
    names = spec.names()
    file_name = robot.string("urdf")
    folder = spec.path.parent if spec.path is not None else Path.cwd()
    path = Path(file_name) if Path(file_name).is_absolute() else folder / file_name
    base = robot.string("base") if "base" in robot else None
    tip = robot.string("tip") if "tip" in robot else None
    gravity = robot.expr_vector("gravity", names, [0, 0, sp.Rational(-981, 100)], length=3)
    if not path.is_file():
        raise robot.error("urdf", f"URDF file not found: {path} (a path relative to the "
                          "spec file)")
    try:
        chain = read_urdf(path, base, tip)
    except ModelError as exc:
        message = str(exc)
        key = next((k for k in ("base", "tip") if message.startswith(k) and k in robot),
                   "urdf")
        raise robot.error(key, message) from None
    name = robot.string("name", "") or chain.name
    dynamics = robot.boolean("urdf_dynamics", False)
    try:
        built = urdf_robot(chain, gravity=gravity, name=name, dynamics=dynamics)
    except ModelError as exc:  # a <dynamics> value that is not physical
        raise robot.error("urdf_dynamics", str(exc)) from None
    built = replace(built, params=dict(spec.params))
    return urdf_drive_rows(built, robot.tables("joints"), chain.joint_names, names)
