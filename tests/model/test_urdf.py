"""URDF chains: joint types, fixed joints folded, off-chain joints locked, clear errors.

Small URDFs written for each test; the independent checks are hand formulas (the
parallel-axis theorem about a joint axis) and a second route (the recursive Newton–Euler
algorithm against the closed form).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from armkit.errors import ModelError
from armkit.model.dynamics import derive_dynamics
from armkit.model.urdf import fold_inertials, load_urdf, read_urdf, urdf_notes
from armkit.numeric.recursive import RecursiveDynamics


def link(name: str, mass: float = 1.0, xyz: str = "0 0 0", rpy: str = "0 0 0",
         inertia: tuple = (0.1, 0.2, 0.3)) -> str:
    ixx, iyy, izz = inertia
    return (f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="{rpy}"/>'
            f'<mass value="{mass}"/><inertia ixx="{ixx}" iyy="{iyy}" izz="{izz}" ixy="0" '
            f'ixz="0" iyz="0"/></inertial></link>')


def joint(name: str, kind: str, parent: str, child: str, xyz: str = "0 0 0",
          rpy: str = "0 0 0", axis: str = "0 0 1", extra: str = "") -> str:
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>'
            f'<limit lower="-3" upper="3" effort="1" velocity="1"/>{extra}</joint>')


def write(tmp_path: Path, *parts: str) -> Path:
    path = tmp_path / "robot.urdf"
    path.write_text('<?xml version="1.0"?><robot name="test">' + "".join(parts) + "</robot>")
    return path


def test_fixed_link_folds_with_the_parallel_axis_theorem(tmp_path):
    path = write(tmp_path, link("base"), link("arm", 1.0, inertia=(0.1, 0.2, 0.3)),
                 link("weight", 2.0, xyz="0.1 0 0", rpy="0 0 0.7", inertia=(1.0, 2.0, 3.0)),
                 joint("j1", "revolute", "base", "arm"),
                 joint("fix", "fixed", "arm", "weight", xyz="0.4 0 0"))
    robot = load_urdf(path, gravity=(0, 0, 0))
    M = float(derive_dynamics(robot).M[0, 0])
    # about the z axis: Izz of each part (a yaw rotation keeps it) plus m r^2
    assert M == pytest.approx(0.3 + 3.0 + 2.0 * 0.5 ** 2, rel=1e-14)


def test_fold_inertials_moves_and_rotates_tensors():
    R = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
    X = np.eye(4)
    X[:3, :3], X[:3, 3] = R, [1.0, 0, 0]
    mass, com, tensor = fold_inertials([(1.0, np.eye(4), np.diag([1.0, 2, 3])),
                                        (1.0, X, np.diag([1.0, 2, 3]))])
    assert mass == 2.0 and np.allclose(com, [0.5, 0, 0])
    expected = np.diag([1.0, 2, 3]) + np.diag([2.0, 1, 3]) + 2 * np.diag([0, 0.25, 0.25])
    np.testing.assert_allclose(tensor, expected, atol=1e-15)


def test_joint_types_axes_and_origins_give_one_route(tmp_path):
    """RPR with tilted axes and rotated origins: the closed form equals RNEA."""
    path = write(tmp_path, link("base"), link("a", 1.3, xyz="0.1 0.05 0.2"),
                 link("b", 0.8, xyz="0 0.1 0.3", rpy="0.2 0 0.1"), link("c", 0.5, xyz="0.1 0 0"),
                 joint("j1", "continuous", "base", "a", xyz="0 0 0.3", axis="0 0 1"),
                 joint("j2", "prismatic", "a", "b", xyz="0.2 0 0", rpy="1.5707963 0 0",
                       axis="0 1 1"),
                 joint("j3", "revolute", "b", "c", xyz="0 0.1 0.4", rpy="0 0.3 0",
                       axis="1 0 0"))
    robot = load_urdf(path)
    assert robot.joint_types == ("R", "P", "R") and robot.form == "urdf"
    eom = derive_dynamics(robot)
    rng = np.random.default_rng(3)
    Q, V, A = (rng.uniform(-2, 2, (20, 3)) for _ in range(3))
    M, c, g, u = eom.series.evaluate(Q, V, A)
    for backend in ("auto", "numpy"):  # the compiled kernels and the NumPy routine
        recursive = RecursiveDynamics.of(robot, backend=backend)
        assert recursive.compiled == (backend == "auto")
        for ours, theirs in ((M, recursive.M(Q)), (c, recursive.c(Q, V)), (g, recursive.g(Q)),
                             (u, recursive.u(Q, V, A))):
            np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12 * np.abs(theirs).max())
    assert eom.skew_check


def test_off_chain_joints_are_locked_and_the_tip_defaults(tmp_path):
    path = write(tmp_path, link("base"), link("a"), link("b"), link("finger"), link("tool", 0),
                 joint("j1", "revolute", "base", "a"),
                 joint("j2", "revolute", "a", "b", xyz="0.3 0 0"),
                 joint("grip", "prismatic", "b", "finger", axis="0 1 0"),
                 joint("tool_fix", "fixed", "b", "tool", xyz="0.1 0 0"))
    # two leaves: the end of the longest chain of moving joints is the default tip
    assert read_urdf(path).joint_names == ("j1", "j2", "grip")
    chain = read_urdf(path, tip="tool")
    assert chain.joint_names == ("j1", "j2") and chain.locked == ("grip",)
    assert chain.folded[1] == ("b", "finger", "tool")
    notes = urdf_notes(chain)
    assert "Joints off the chain locked at zero: grip." in notes
    assert "Rigidly attached links folded into their bodies: finger, tool into b." in notes
    np.testing.assert_allclose(chain.tool[:3, 3], [0.1, 0, 0])


def test_the_only_chain_of_moving_joints_gives_the_default_tip(tmp_path):
    path = write(tmp_path, link("base"), link("a"), link("t1", 0), link("t2", 0),
                 joint("j1", "revolute", "base", "a"),
                 joint("f1", "fixed", "a", "t1"), joint("f2", "fixed", "a", "t2"))
    assert read_urdf(path).tip == "a"
    branches = write(tmp_path, link("base"), link("a"), link("b"),
                     joint("j1", "revolute", "base", "a"), joint("j2", "revolute", "base", "b"))
    with pytest.raises(ModelError, match="several leaf links .a, b.: choose"):
        read_urdf(branches)


@pytest.mark.parametrize("kind, extra, message", [
    ("floating", "", "joint 'j2' is floating: only revolute"),
    ("planar", "", "joint 'j2' is planar"),
    ("revolute", '<mimic joint="j1"/>', "joint 'j2' mimics 'j1'"),
])
def test_unsupported_joints_are_refused_by_name(tmp_path, kind, extra, message):
    path = write(tmp_path, link("base"), link("a"), link("b"),
                 joint("j1", "revolute", "base", "a"), joint("j2", kind, "a", "b", extra=extra))
    with pytest.raises(ModelError, match=message):
        read_urdf(path)


def test_bad_files_and_links_are_one_clear_line(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ModelError, match="cannot read URDF file bad.urdf"):
        read_urdf(bad)
    path = write(tmp_path, link("base"), link("arm"), joint("j1", "revolute", "base", "arm"))
    with pytest.raises(ModelError, match="tip 'amr' is not a link of the URDF .did you mean "
                                         "'arm'"):
        read_urdf(path, tip="amr")
    with pytest.raises(ModelError, match="no revolute"):
        read_urdf(path, tip="base")
