"""The symbolic UR5 benchmark's parts: evaluation, parameters, and agreement of the sides.

The sides run in this process here (the benchmark runs each in a child process); the arms
are small so the derivations take well under a second. No timing is asserted.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest
import sympy as sp

from armkit.bench import symbolic
from armkit.bench.symbolic import DHArm

TWO_LINK = DHArm(name="spatial 2R", a=(0.3, 0.25), d=(0.1, 0), alpha_half_pi=(1, 0),
                 mass=(2.0, 1.5), com=((-0.1, 0.02, 0.01), (-0.12, 0, 0.03)),
                 inertia=((0.01, 0.02, 0.015), (0.005, 0.006, 0.004)))

TWO_LINK_URDF = """<?xml version="1.0"?>
<robot name="two">
  <link name="base_link"/>
  <joint name="j1" type="revolute">
    <parent link="base_link"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial><mass value="2.0"/><origin xyz="0.02 0.01 0.15" rpy="0 0 0"/>
      <inertia ixx="0.03" ixy="0.001" ixz="0" iyy="0.025" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.1 0.3" rpy="0 1.5707963267949 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="l2">
    <inertial><mass value="1.5"/><origin xyz="0 0 0.12" rpy="0 0 0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="l2"/><child link="tool0"/><origin xyz="0 0 0.25" rpy="0 0 0"/>
  </joint>
  <link name="tool0"/>
  <link name="world"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/><child link="base_link"/><origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
</robot>
"""


def test_evaluate_counts_shared_nodes_once_and_matches_lambdify():
    x, y = sp.symbols("x y", real=True)
    inner = sp.sin(x) * y + sp.Rational(1, 3) * sp.pi
    exprs = [inner**2 + sp.cos(inner), inner * x - sp.sqrt(y**2 + 1), sp.Integer(2)]
    xs, ys = np.linspace(-2, 2, 7), np.linspace(0.5, 3, 7)
    found, nodes = symbolic.evaluate(exprs, {x: xs, y: ys})
    for value, expr in zip(found, exprs, strict=True):
        expected = np.broadcast_to(sp.lambdify((x, y), expr)(xs, ys), xs.shape)
        np.testing.assert_allclose(np.broadcast_to(value, xs.shape), expected, rtol=1e-14)
    tree = sum(1 for e in exprs for _ in sp.preorder_traversal(e))
    assert nodes < tree  # ``inner`` is counted once
    with pytest.raises(ValueError, match="no value for the symbol y"):
        symbolic.evaluate([x + y], {x: 1.0})
    with pytest.raises(TypeError, match="cannot evaluate a besselj"):
        symbolic.evaluate([sp.besselj(0, x)], {x: 1.0})


def test_parameters_keep_zeros_exact_and_name_the_symbols():
    rows, values = symbolic.parameters(symbolic.UR5_TOOLBOX, "all")
    a1, d1, m1, com1 = rows[0]
    assert a1 == 0 and d1 == sp.Symbol("d1", real=True) and m1.is_positive
    assert com1[0] == 0 and com1[1].name == "r1y"
    assert values["d1"] == 0.089459 and values["m6"] == 0.1897 and "a1" not in values
    rows, values = symbolic.parameters(symbolic.UR5_TOOLBOX, "masses")
    assert set(values) == {f"m{i}" for i in range(1, 7)} and rows[1][0] == sp.Float(-0.425)
    with pytest.raises(ValueError, match="kind must be one of"):
        symbolic.parameters(TWO_LINK, "inertias")


def test_root_first_declares_the_root_and_its_joints_first():
    moved = symbolic.root_first(TWO_LINK_URDF)
    tags = [(e.tag, e.get("name")) for e in ET.fromstring(moved)]
    assert tags[:3] == [("link", "world"), ("joint", "world_joint"), ("link", "base_link")]
    assert sorted(tags) == sorted((e.tag, e.get("name")) for e in ET.fromstring(TWO_LINK_URDF))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["numbers", "all"])
def test_armkit_and_the_toolbox_rne_agree(kind, monkeypatch, tmp_path):
    pytest.importorskip("roboticstoolbox")
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    states = symbolic.random_states(TWO_LINK.n)
    ours = symbolic.armkit_side(TWO_LINK, states, kind)
    theirs = symbolic.toolbox_side(TWO_LINK, states, kind)
    assert all(e <= 1e-12 for e in symbolic.agreement(ours, theirs).values())
    assert np.abs(ours["values"]["u"]).max() > 1 and np.abs(ours["values"]["M"]).max() > 0.1
    record = symbolic._row("2R", "rtb", ours, theirs, 60.0)
    assert "agree at 5 random states" in record["detail"] and record["anchor_s"] > 0
    wrong = dict(theirs, values=dict(theirs["values"], g=theirs["values"]["g"] * 1.001))
    with pytest.raises(AssertionError, match="not the same robot"):
        symbolic._row("2R", "rtb", ours, wrong, 60.0)


@pytest.mark.slow
def test_the_toolbox_ur5_is_the_published_one():
    pytest.importorskip("roboticstoolbox")
    robot, values = symbolic.toolbox_robot(symbolic.UR5_TOOLBOX)
    assert robot.n == 6 and values == {} and robot.symbolic


@pytest.mark.slow
def test_armkit_and_skidy_agree_on_a_urdf(monkeypatch, tmp_path):
    pytest.importorskip("skidy")
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    path = tmp_path / "two.urdf"
    path.write_text(TWO_LINK_URDF)
    states = symbolic.random_states(2)
    ours = symbolic.armkit_side(str(path), states)
    theirs = symbolic.skidy_side(str(path), states)
    assert all(e <= 1e-12 for e in symbolic.agreement(ours, theirs).values())
    assert np.abs(ours["values"]["g"]).max() > 1


def test_missing_anchor_or_failed_side_is_a_row_not_a_crash():
    ours = {"seconds": 0.5, "ops": {"M": 3}, "nodes": 4, "values": {}}
    record = symbolic._row("x", "anchor", ours, "not finished within 60 s", 60.0)
    assert record["anchor_s"] == 60.0 and "lower bound" in record["detail"]
    record = symbolic._row("x", "anchor", ours, "failed: TypeError: boom", 60.0)
    assert record["anchor_s"] is None and "failed: TypeError: boom" in record["detail"]
    record = symbolic._row("x", "anchor", "not finished within 60 s", "failed: x", 60.0)
    assert record["ours_s"] is None and "armkit not finished" in record["detail"]


def test_a_missing_anchor_package_gives_a_skipped_row(monkeypatch):
    ours = {"seconds": 0.25, "ops": {"M": 3}, "nodes": 4, "values": {}}
    monkeypatch.setattr(symbolic, "_run", lambda function, args, limit: ours)
    monkeypatch.setattr(symbolic, "_has", lambda module: False)
    rows = [*symbolic.toolbox_rows(quick=True), *symbolic.skidy_rows(quick=True)]
    assert len(rows) == 3 and all(r["anchor_s"] is None and r["ours_s"] == 0.25 for r in rows)
    assert "roboticstoolbox-python is not installed" in rows[0]["detail"]
    assert "skidy is not installed" in rows[-1]["detail"]
