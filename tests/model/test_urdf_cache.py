"""The URDF chain cache: read back without parsing, read again after any byte changes."""

from __future__ import annotations

import numpy as np
import pytest

from armkit.model.urdf import read_urdf

URDF = ('<?xml version="1.0"?><robot name="cached">'
        '<link name="base"/>'
        '<link name="arm"><inertial><origin xyz="0.2 0 0" rpy="0 0 0"/><mass value="1.0"/>'
        '<inertia ixx="0.1" iyy="0.2" izz="0.3" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/>'
        '<origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>'
        '<limit lower="-3" upper="3" effort="1" velocity="1"/></joint></robot>')


@pytest.fixture
def parses(monkeypatch, tmp_path):
    """Count yourdfpy's parses; the cache in a folder of its own."""
    import yourdfpy

    monkeypatch.setenv("ARMKIT_CACHE_DIR", str(tmp_path / "cache"))
    calls = []
    load = yourdfpy.URDF.load

    def counted(*args, **kwargs):
        calls.append(args[0])
        return load(*args, **kwargs)

    monkeypatch.setattr(yourdfpy.URDF, "load", counted)
    return calls


def same_chain(a, b) -> bool:
    return (a.joint_names == b.joint_names and a.folded == b.folded
            and all(ka == kb and np.array_equal(oa, ob) and np.array_equal(xa, xb)
                    for (ka, oa, xa), (kb, ob, xb) in zip(a.joints, b.joints, strict=True))
            and all(ma == mb and np.array_equal(ca, cb) and np.array_equal(ia, ib)
                    for (ma, ca, ia), (mb, cb, ib) in zip(a.bodies, b.bodies, strict=True)))


def test_a_cached_chain_is_read_without_parsing_and_equals_the_parsed_one(tmp_path, parses):
    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    cold = read_urdf(path)
    warm = read_urdf(path)
    assert len(parses) == 1  # the second read came from the cache
    assert same_chain(cold, warm)
    assert len(list((tmp_path / "cache" / "urdf").glob("*.pickle"))) == 1
    read_urdf(path, tip="arm")  # other arguments: another entry
    assert len(parses) == 2


def test_one_changed_byte_reads_the_file_again(tmp_path, parses):
    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    first = read_urdf(path)
    path.write_text(URDF.replace('<mass value="1.0"/>', '<mass value="1.5"/>'))  # one byte
    second = read_urdf(path)
    assert len(parses) == 2
    assert first.bodies[0][0] == 1.0 and second.bodies[0][0] == 1.5


def test_a_damaged_entry_is_parsed_again(tmp_path, parses):
    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    first = read_urdf(path)
    for entry in (tmp_path / "cache" / "urdf").glob("*.pickle"):
        entry.write_bytes(b"not a pickle")
    assert same_chain(read_urdf(path), first)
    assert len(parses) == 2
