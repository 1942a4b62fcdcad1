"""A URDF's joint ``<dynamics>`` as friction, against Pinocchio reading the same file.

Pinocchio's URDF reader keeps each joint's ``damping`` and ``friction`` in
``model.damping`` and ``model.friction``; its ``rnea`` is the rigid body alone, so the
reference torque is ``rnea + k_r² I_m q̈ + F_v q̇ + F_s sgn(q̇)`` with Pinocchio's values.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import armkit
from armkit.kinds import SolveContext

pytestmark = pytest.mark.slow  # another library as the oracle

pin = pytest.importorskip("pinocchio")

Q = [0.1, -0.6, 0.2, -2.1, 0.1, 1.6, 0.8]
DQ = [0.3, -0.2, 0.4, -0.1, -0.5, 0.2, 0.6]
DDQ = [0.5, 0.3, -0.4, 0.8, 0.2, -0.6, 0.1]


def _panda(tmp_path: Path) -> Path:
    """Write the Panda of example-robot-data with a different damping and friction per joint."""
    from importlib import metadata

    try:
        found = metadata.distribution("example-robot-data").locate_file(
            "cmeel.prefix/share/example-robot-data/robots/panda_description/urdf/panda.urdf")
    except metadata.PackageNotFoundError:
        pytest.skip("example-robot-data is not installed")
    text = Path(str(found)).read_text(encoding="utf-8")
    count = iter(range(1, 100))

    def joint_dynamics(match: re.Match) -> str:
        k = next(count)
        return f'<dynamics damping="{0.01 * k:.2f}" friction="{0.05 * k:.2f}"/>'

    text = re.sub(r"<dynamics [^>]*/>", joint_dynamics, text)
    path = tmp_path / "panda.urdf"
    path.write_text(text, encoding="utf-8")
    return path


def _spec(path: Path, extra: str = "") -> str:
    return (f'armkit = 1\nkind = "dynamics"\ntitle = "Panda with friction"\n[robot]\n'
            f'urdf = "{path.name}"\ntip = "panda_hand"\n{extra}\n'
            f"[evaluate]\nq = {Q}\ndq = {DQ}\nddq = {DDQ}\n")


def _solve(tmp_path: Path, text: str):
    spec_path = tmp_path / "panda.toml"
    spec_path.write_text(text, encoding="utf-8")
    context = SolveContext(problem_id="p", output_dir=tmp_path / "out", quick=True)
    (tmp_path / "out").mkdir(exist_ok=True)
    return armkit.solve(armkit.load_spec(str(spec_path)), context)


def _pinocchio(path: Path, armature: np.ndarray | None = None,
               viscous: np.ndarray | None = None):
    model = pin.buildModelFromUrdf(str(path))
    fingers = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    full_damping = dict(zip(model.names[1:], model.damping, strict=True))
    full_friction = dict(zip(model.names[1:], model.friction, strict=True))
    model = pin.buildReducedModel(model, fingers, pin.neutral(model))
    names = list(model.names[1:])
    damping = np.array([full_damping[n] for n in names])
    friction = np.array([full_friction[n] for n in names])
    if viscous is not None:
        damping = viscous
    q, dq, ddq = (np.array(x) for x in (Q, DQ, DDQ))
    tau = pin.rnea(model, model.createData(), q, dq, ddq) + damping * dq \
        + friction * np.sign(dq)
    if armature is not None:
        tau = tau + armature * ddq
    return names, damping, friction, tau


def test_urdf_dynamics_become_viscous_and_coulomb_friction_as_pinocchio_reads_them(tmp_path):
    path = _panda(tmp_path)
    result = _solve(tmp_path, _spec(path, "urdf_dynamics = true"))
    assert not result.error
    names, damping, friction, tau = _pinocchio(path)
    assert len(set(damping)) == 7 and len(set(friction)) == 7  # each joint its own values
    u = np.asarray(result.results["u_value"], dtype=float).reshape(-1)
    assert np.allclose(u, tau, rtol=1e-12, atol=1e-12 * np.abs(tau).max())
    expected = damping * np.array(DQ) + friction * np.sign(DQ)
    assert np.allclose(np.asarray(result.results["friction_value"], dtype=float), expected,
                       rtol=1e-13, atol=0)
    note = next(f for f in result.findings if "<dynamics>" in f)
    assert note.startswith("Joint friction from the URDF's `<dynamics>`")
    assert all(name in note for name in names)


def test_a_joint_row_replaces_only_the_keys_it_gives(tmp_path):
    path = _panda(tmp_path)
    rows = ('[[robot.joints]]\nname = "panda_joint2"\nviscous = 0.5\nmotor_inertia = 2e-4\n'
            "gear_ratio = 10\n")
    result = _solve(tmp_path, _spec(path, "urdf_dynamics = true\n" + rows))
    assert not result.error
    _, damping, _, _ = _pinocchio(path)
    viscous = damping.copy()
    viscous[1] = 0.5
    armature = np.zeros(7)
    armature[1] = 10**2 * 2e-4
    _, _, _, tau = _pinocchio(path, armature=armature, viscous=viscous)
    u = np.asarray(result.results["u_value"], dtype=float).reshape(-1)
    assert np.allclose(u, tau, rtol=1e-12, atol=1e-12 * np.abs(tau).max())


def test_without_the_key_the_dynamics_are_left_out_and_the_report_says_so(tmp_path):
    path = _panda(tmp_path)
    result = _solve(tmp_path, _spec(path))
    assert not result.error and "friction_value" not in result.results
    _, _, _, rigid = _pinocchio(path, viscous=np.zeros(7))
    names, damping, friction, _ = _pinocchio(path)
    rigid = rigid - friction * np.sign(DQ)
    u = np.asarray(result.results["u_value"], dtype=float).reshape(-1)
    assert np.allclose(u, rigid, rtol=1e-12, atol=1e-12 * np.abs(rigid).max())
    note = next(f for f in result.findings if "<dynamics>" in f)
    assert "are not in the model" in note and "urdf_dynamics = true" in note


def test_a_negative_damping_is_one_located_error_line(tmp_path):
    path = _panda(tmp_path)
    path.write_text(path.read_text(encoding="utf-8").replace('damping="0.03"',
                                                             'damping="-0.03"'))
    spec = tmp_path / "panda.toml"
    spec.write_text(_spec(path, "urdf_dynamics = true"), encoding="utf-8")
    for command in ("check", "solve"):
        output = ["-o", str(tmp_path / "out")] if command == "solve" else []
        done = subprocess.run([sys.executable, "-m", "armkit", command, str(spec), *output],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 2, done.stderr
        lines = [line for line in done.stderr.splitlines() if line.strip()]
        assert len(lines) == 1 and "Traceback" not in done.stderr
        assert "panda_joint3" in lines[0] and "damping must be a number >= 0" in lines[0]
        line = spec.read_text().splitlines().index("urdf_dynamics = true") + 1
        assert f"panda.toml:{line}: " in lines[0]  # located at the key that reads them
