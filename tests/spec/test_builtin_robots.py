"""The ``robots`` built-in set: every spec passes ``armkit check``, published data with findings."""

import pytest

from armkit.cli import main
from armkit.spec import builtin_sets, robot_from_spec
from armkit.spec.document import load_spec

ROBOTS = builtin_sets().get("robots", [])


@pytest.mark.parametrize("path", ROBOTS, ids=[p.stem for p in ROBOTS])
def test_robot_builtins_check(path):
    assert main(["check", f"robots/{path.stem}"]) == 0


def test_puma_loads_as_published_with_findings():
    robot = robot_from_spec(load_spec("robots/puma560-dynamics"))
    notes = " ".join(robot.notes)
    assert "row 1: the link is massless" in notes
    assert "row 1: the principal moments 0, 0, 0.35" in notes
    assert "row 3: the principal moments 0.0125, 0.066, 0.086" in notes
    assert robot.drive is not None and robot.drive.has_friction
