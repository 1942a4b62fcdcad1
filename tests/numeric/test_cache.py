"""The derivation cache gives back exactly what the cold run derived."""

from __future__ import annotations

import pytest
import sympy as sp

from armkit.model.urdf import load_urdf
from armkit.numeric.cache import cached_dynamics, content_key

URDF = ('<?xml version="1.0"?><robot name="tilted">'
        + "".join(f'<link name="{name}"><inertial><origin xyz="{xyz}" rpy="0 0 0"/>'
                  f'<mass value="{m}"/><inertia ixx="{i[0]}" iyy="{i[1]}" izz="{i[2]}" '
                  'ixy="0" ixz="0" iyz="0"/></inertial></link>'
                  for name, xyz, m, i in (("base", "0 0 0", 1, (1, 1, 1)),
                                          ("a", "0.1 0.02 0", 1.2, (0.1, 0.2, 0.3)),
                                          ("b", "0 0.1 0.05", 0.8, (0.05, 0.04, 0.03)),
                                          ("c", "0.05 0 0.1", 0.5, (0.01, 0.02, 0.015))))
        + "".join(f'<joint name="{name}" type="revolute"><parent link="{parent}"/>'
                  f'<child link="{child}"/><origin xyz="{xyz}" rpy="{rpy}"/>'
                  f'<axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/>'
                  '</joint>'
                  for name, parent, child, xyz, rpy, axis in (
                      ("j1", "base", "a", "0 0 0.3", "0 0 0", "0 0 1"),
                      ("j2", "a", "b", "0.4 0 0", "1.5707963 0 0", "0 0 1"),
                      ("j3", "b", "c", "0.3 0.1 0", "0 0.3 0", "0 1 0")))
        + "</robot>")


@pytest.mark.slow  # a 3-DOF spatial derivation
def test_a_warm_derivation_is_the_cold_one_node_for_node(tmp_path, monkeypatch):
    # this chain's c and S are built in an unevaluated form that SymPy's ordinary
    # unpickling would flatten and re-order; the cache must give back the same trees
    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    path = tmp_path / "tilted.urdf"
    path.write_text(URDF)
    robot = load_urdf(path)
    cold = cached_dynamics(robot, min_seconds=0.0)  # derives (derive_dynamics) and stores
    assert len(list((tmp_path / "dynamics").glob("*.pickle"))) == 1
    warm = cached_dynamics(robot, min_seconds=0.0)  # reads the entry
    assert warm is not cold
    for name in ("M", "c", "g", "S", "torque", "kinetic", "potential"):
        assert sp.srepr(getattr(warm, name)) == sp.srepr(getattr(cold, name)), name
    assert [sp.srepr(C) for C in warm.christoffel] == [sp.srepr(C) for C in cold.christoffel]
    # and nothing built while reading leaks into later evaluated arithmetic
    q1 = robot.q[0]
    assert sp.srepr(2 * (q1 + 1)) == sp.srepr(2 * q1 + 2)


def test_the_key_follows_the_model(tmp_path):
    path = tmp_path / "tilted.urdf"
    path.write_text(URDF)
    other = tmp_path / "heavier.urdf"
    other.write_text(URDF.replace('<mass value="0.5"/>', '<mass value="0.6"/>'))
    assert content_key(load_urdf(path)) == content_key(load_urdf(path))
    assert content_key(load_urdf(path)) != content_key(load_urdf(other))


def test_a_kernel_source_stored_by_another_armkit_is_not_loaded(tmp_path, monkeypatch):
    """A generated source is keyed by the generator's own code, not only by the model.

    An older armkit's module (without what this one reads, e.g. ``NATIVE``) under the
    same model key was loaded and failed after an upgrade; now the key differs.
    """
    from armkit.numeric import compile as compiled
    from armkit.numeric.compile import compile_matrix, store_function, stored_function

    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    x = sp.Symbol("x")
    f = compile_matrix(sp.Matrix([sum(sp.cos(k * x) for k in range(1, 9))]), [[x]],
                       backend="numpy")
    parts = ("dynamics-kernel", "a model", "M", "numpy")
    store_function(parts, f)
    monkeypatch.setattr(compiled, "_STORED", {})
    found = stored_function(parts)
    assert found is not None and found.source == f.source
    monkeypatch.setattr(compiled, "_STORED", {})
    monkeypatch.setattr(compiled, "_CODE", ["another armkit's compile.py"])
    assert stored_function(parts) is None


def test_a_closed_form_over_its_budget_is_remembered_and_not_attempted_again(tmp_path,
                                                                               monkeypatch):
    import armkit.model.series as series
    import armkit.numeric.cache as cache

    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(series, "CLOSED_FORM_TERMS", 5)
    path = tmp_path / "tilted.urdf"
    path.write_text(URDF)
    robot = load_urdf(path)
    with pytest.raises(series.ClosedFormTooLarge) as cold:
        cached_dynamics(robot, min_seconds=0.0)
    assert [p.suffix for p in (tmp_path / "dynamics").iterdir()] == [".too-large"]

    def derive(_robot):
        raise AssertionError("derived again")

    monkeypatch.setattr(cache, "derive_dynamics", derive)
    with pytest.raises(series.ClosedFormTooLarge) as warm:
        cached_dynamics(robot, min_seconds=0.0)
    assert warm.value.terms == cold.value.terms > 5
    # another robot is not affected by the marker
    other = tmp_path / "heavier.urdf"
    other.write_text(URDF.replace('<mass value="0.5"/>', '<mass value="0.6"/>'))
    with pytest.raises(AssertionError, match="derived again"):
        cached_dynamics(load_urdf(other), min_seconds=0.0)
