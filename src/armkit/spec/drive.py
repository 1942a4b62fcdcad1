r"""Read the drive-train and friction keys of a robot's joint rows (docs/drive-train.md).

Every joint row (``[[robot.planar]]``, ``[[robot.dh]]``, and the ``[[robot.joints]]`` rows of
URDF robots) may give ``motor_inertia`` (:math:`I_m`), ``gear_ratio`` (:math:`k_r`),
``viscous`` (:math:`F_v`) and ``coulomb`` (:math:`F_s`, or ``[F_s+, F_s-]`` for friction that
differs with the direction of motion, as the Robotics Toolbox's ``Tc``); the model is in
:mod:`armkit.model.drive`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Mapping, Sequence

import sympy as sp

from armkit.errors import SpecError
from armkit.model.drive import JointDrive, check_drive, drive_or_none
from armkit.model.robot import Robot
from armkit.spec.messages import suggest
from armkit.spec.table import Table

DRIVE_KEYS = frozenset({"motor_inertia", "gear_ratio", "viscous", "coulomb"})
"""The drive-train keys a joint row may carry."""


def joint_drive(row: Table, names: Mapping[str, sp.Basic], params: Mapping,
                where: str, default: JointDrive | None = None) -> JointDrive:
    """Read the drive of one joint row; a key it does not give keeps ``default``'s value.

    ``default``: no rotor, ratio 1, no friction unless given (for a URDF joint, its
    ``<dynamics>`` friction when read).

    Raises
    ------
    SpecError
        Located at the key: a value that is not an expression, a ``coulomb`` list that is
        not ``[F_s+, F_s-]``, or a negative inertia or friction coefficient.
    """
    default = default if default is not None else JointDrive()
    coulomb, negative = default.coulomb, default.coulomb_negative
    raw = row.raw("coulomb", None)
    if isinstance(raw, list):
        if len(raw) != 2:
            raise row.error("coulomb", "coulomb must be F_s or [F_s+, F_s-] (the torque for "
                            f"dq > 0 and for dq < 0), got a list of {len(raw)}")
        coulomb, negative = row.expr_vector("coulomb", names, length=2)
    elif raw is not None:
        coulomb = row.expr("coulomb", names)
    drive = JointDrive(row.expr("motor_inertia", names, default.motor_inertia),
                       row.expr("gear_ratio", names, default.gear_ratio),
                       row.expr("viscous", names, default.viscous), coulomb, negative)
    try:
        check_drive(drive, params, where)
    except SpecError as exc:
        key = next((k for k in ("motor_inertia", "viscous", "coulomb")
                    if exc.message.startswith(f"{where}: {k}")), "coulomb")
        raise exc.at(row.spec.source, row.spec.line_of(row.keys + (key,))) from None
    return drive


def with_drive_rows(robot: Robot, rows: Sequence[Table], names: Mapping[str, sp.Basic],
                    form: str) -> Robot:
    """Return ``robot`` with the drive train its joint rows give (unchanged when none)."""
    if not any(key in row for row in rows for key in DRIVE_KEYS):
        return robot
    drives = [joint_drive(row, names, robot.params, f"[[robot.{form}]] row {i + 1}")
              for i, row in enumerate(rows)]
    return replace(robot, drive=drive_or_none(drives))


def urdf_drive_rows(robot: Robot, rows: Sequence[Table], joint_names: Sequence[str],
                    names: Mapping[str, sp.Basic]) -> Robot:
    """Return the URDF ``robot`` with the drive train of its ``[[robot.joints]]`` rows.

    Each row names a moving joint of the chain (``name = "<urdf joint name>"``) and gives
    some of :data:`DRIVE_KEYS`; a key it gives replaces that joint's value in
    ``robot.drive`` (the URDF's ``<dynamics>`` friction when read), the others keep it;
    joints without a row keep theirs. The drives are put in chain order (``joint_names``,
    the order of q1..qn).

    Raises
    ------
    SpecError
        Located at the row: an unknown key, a missing ``name``, a name that is not a
        joint of the chain (the message lists the chain's joints), a joint given twice,
        or a bad drive value.
    """
    drives = (list(robot.drive.joints) if robot.drive is not None
              else [JointDrive()] * len(joint_names))
    given: dict[str, int] = {}
    for index, row in enumerate(rows):
        row.check_keys(DRIVE_KEYS | {"name"})
        joint = row.string("name")
        if joint not in joint_names:
            raise row.error("name", f"{row.name}: {joint!r} is not a moving joint of the "
                            f"chain{suggest(joint, joint_names)}; its joints are "
                            f"{', '.join(joint_names)}")
        if joint in given:
            raise row.error("name", f"{row.name}: joint {joint!r} is given twice (also in "
                            f"row {given[joint] + 1})")
        given[joint] = index
        at = joint_names.index(joint)
        drives[at] = joint_drive(row, names, robot.params, row.name, drives[at])
    if not rows:
        return robot
    return replace(robot, drive=drive_or_none(drives))


__all__ = ["DRIVE_KEYS", "joint_drive", "urdf_drive_rows", "with_drive_rows"]
