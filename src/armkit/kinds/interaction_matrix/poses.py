"""Reading a camera pose of ``[servo.initial]`` / ``[servo.desired]`` (located errors)."""

from __future__ import annotations

import numpy as np

from armkit.errors import ModelError
from armkit.spec.document import Table
from armkit.vision.camera import pose, rotation_from_rpy, rotation_look_at

POSE_KEYS = ("position", "rpy", "look_at", "roll", "up")


def read_pose(table: Table, what: str) -> np.ndarray:
    """Read a camera pose: ``position`` with ``rpy``, or with ``look_at`` (+ ``roll``, ``up``)."""
    table.check_keys(POSE_KEYS)
    position = table.vector("position", length=3)
    if "rpy" in table and "look_at" in table:
        raise table.error("look_at", f"{what}: give either rpy or look_at, not both")
    try:
        if "look_at" in table:
            R = rotation_look_at(position, table.vector("look_at", length=3),
                                 table.vector("up", np.array([0.0, -1.0, 0.0]), length=3),
                                 table.number("roll", 0.0))
        else:
            for key in ("roll", "up"):
                if key in table:
                    raise table.error(key, f"{table.where(key)} only goes with look_at")
            R = rotation_from_rpy(table.vector("rpy", np.zeros(3), length=3))
    except ModelError as exc:
        raise table.error("look_at", f"{what}: {exc}") from None
    return pose(position, R)


__all__ = ["POSE_KEYS", "read_pose"]
