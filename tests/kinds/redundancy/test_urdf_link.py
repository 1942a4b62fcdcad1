"""``redundancy`` on a URDF robot: a link name as a task point (the UR5 built-in)."""

from pathlib import Path

import numpy as np
import pytest

from armkit.app import solve_spec
from armkit.errors import SpecError
from armkit.kinds import SolveContext
from armkit.kinds.redundancy.inputs import read
from armkit.kinds.redundancy.kinematics import task_models
from armkit.model.urdf import read_urdf
from armkit.spec.document import load_spec, parse_spec

SPEC = "redundancy/ur5-two-tasks"
Q = np.array([0.3, -1.2, 1.5, -0.8, 1.1, 0.4])


@pytest.fixture(scope="module")
def ur5():
    spec = load_spec(SPEC)
    return spec, read(spec)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    return T


def _link_origin(urdf: Path, q: np.ndarray, joints: int) -> np.ndarray:
    """Independent route: the URDF's joint origins and axes multiplied out in NumPy."""
    chain = read_urdf(urdf, "base_link", "tool0")
    T = np.eye(4)
    for (_, origin, axis), angle in zip(chain.joints[:joints], q[:joints], strict=True):
        T = T @ origin @ _rotation(axis, angle)
    return T[:3, 3]


def test_link_point_is_the_urdf_frame_origin_and_its_jacobian_the_derivative(ur5):
    spec, inputs = ur5
    tip, wrist = task_models(inputs)
    assert wrist.spec.point == "link wrist_1_link origin" and wrist.spec.body == 3
    urdf = Path(spec.path).parent / "../robots/ur5.urdf"
    for q in (Q, np.array([-0.7, 0.4, -1.9, 2.2, -0.3, 1.0])):
        assert wrist.value(q[None])[0, 0] == pytest.approx(_link_origin(urdf, q, 4)[2],
                                                           abs=1e-12)
        J = wrist.jacobian(q[None])[0]
        h, eye = 1e-6, np.eye(6)
        fd = np.stack([(wrist.value((q + h * eye[j])[None])[0] - wrist.value(
            (q - h * eye[j])[None])[0]) / (2 * h) for j in range(6)], axis=-1)
        np.testing.assert_allclose(J, fd, atol=1e-8)
        assert np.all(J[:, 3:] == 0) and np.abs(J[:, 1:3]).max() > 0.1  # joints 4-6 beyond it


def test_two_task_methods_meet_the_first_task(ur5, tmp_path):
    spec, inputs = ur5
    result = solve_spec(spec, SolveContext("ur5-two-tasks", tmp_path, quick=True))
    tip, wrist = task_models(inputs)
    J1, J2 = tip.jacobian(Q[None])[0], wrist.jacobian(Q[None])[0]
    x1, x2 = np.array([0.1, 0.0, -0.05]), np.array([0.05])
    for method, tol in (("pseudoinverse", 1e-10), ("task-priority", 1e-10),
                        ("reverse-priority", 1e-10), ("sns", 1e-10), ("hqp", 1e-8)):
        dq = np.asarray(result.results[f"dq.{method}"], dtype=float)
        np.testing.assert_allclose(J1 @ dq, x1, atol=tol, err_msg=method)
        np.testing.assert_allclose(J2 @ dq, x2, atol=tol, err_msg=method)
    # four task rows on six joints: the minimum-norm solution has no component in null(J)
    J = np.vstack([J1, J2])
    dq = np.asarray(result.results["dq.pseudoinverse"], dtype=float)
    np.testing.assert_allclose(dq, np.linalg.pinv(J) @ np.concatenate([x1, x2]), atol=1e-12)
    sns = np.asarray(result.results["dq.sns"], dtype=float)
    assert np.abs(sns).max() <= 1.0 + 1e-12 and np.abs(dq).max() > 1.0   # bound active


def test_an_unknown_link_name_lists_the_links(ur5):
    spec, _ = ur5
    text = Path(spec.path).read_text().replace('point = "wrist_1_link"', 'point = "wrist_9"')
    bad = parse_spec(text, "bad.toml", Path(spec.path))
    with pytest.raises(SpecError, match="wrist_1_link"):
        read(bad)
