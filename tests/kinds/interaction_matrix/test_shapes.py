"""Line, moment and ellipse features through the spec: read, solve, results in row order."""

import numpy as np
import pytest

from armkit.errors import SpecError
from armkit.kinds import SolveContext
from armkit.kinds.interaction_matrix import read, solve
from armkit.spec.document import parse_spec
from armkit.vision.camera import project
from armkit.vision.lines import line_from_points, line_interaction_matrix
from armkit.vision.moments import polygon_moments

HEAD = """armkit = 1
kind = "interaction-matrix"
[params]
lambda = 0.8
[camera]
focal = "lambda"
"""
LINE = HEAD + """[features]
feature = "line"
[evaluate]
line = [[-0.3, 0.2, 1.5], [0.4, -0.1, 2.5]]
"""
POLYGON = [[-0.2, -0.1, 1.14], [0.25, -0.15, 1.2475], [0.3, 0.2, 1.295], [-0.1, 0.25, 1.2]]
MOMENTS = HEAD + f"""[features]
feature = "moments"
moments = ["area", "xg", "yg"]
[evaluate]
polygon = {POLYGON}
"""
ELLIPSE = HEAD + """[features]
feature = "ellipse"
[evaluate]
sphere = {center = [0.1, -0.05, 1.3], radius = 0.2}
"""


def _solve(text, tmp_path):
    return solve(read(parse_spec(text, "s.toml")), SolveContext("s", tmp_path)).results


def test_line_spec_gives_rho_theta_rows(tmp_path):
    """A line feature: names, values and J_value in the order (rho, theta)."""
    results = _solve(LINE, tmp_path)
    line = line_from_points([[-0.3, 0.2, 1.5], [0.4, -0.1, 2.5]], 0.8)
    assert results["feature_names"] == ["rho", "theta"]
    np.testing.assert_allclose(results["feature_value"], [line.rho, line.theta])
    np.testing.assert_allclose(results["J_value"], line_interaction_matrix(line))
    assert results["rank"] == 2


def test_moments_spec_in_the_order_asked(tmp_path):
    """A moments feature: area and centroid of the projected polygon, in the order asked."""
    results = _solve(MOMENTS, tmp_path)
    m = polygon_moments(project(np.array(POLYGON), 0.8), 1)
    assert results["feature_names"] == ["area", "xg", "yg"]
    np.testing.assert_allclose(results["feature_value"],
                               [m[0, 0], m[1, 0] / m[0, 0], m[0, 1] / m[0, 0]])
    assert np.asarray(results["J_value"]).shape == (3, 6)


@pytest.mark.slow
def test_ellipse_spec_of_a_sphere(tmp_path):
    """An ellipse feature: five normalized moments of the sphere's image, rank 3.

    A sphere's image does not change under rotations about its centre's line of sight
    nor under the translations that keep its distance (3 motions), so J has rank 3.
    """
    results = _solve(ELLIPSE, tmp_path)
    assert results["feature_names"] == ["xg", "yg", "n20", "n11", "n02"]
    assert results["rank"] == 3


@pytest.mark.parametrize("text, match", [
    (LINE.replace("[0.4, -0.1, 2.5]", "[-0.6, 0.4, 3.0]"), "camera centre"),
    (MOMENTS.replace("1.2475", "1.6"), "not coplanar"),
    (MOMENTS.replace('"yg"]', '"beta"]'), "unknown moment"),
    (ELLIPSE.replace("sphere", "torus"), "torus"),
])
def test_bad_shapes_are_located_errors(text, match):
    """A bad object or feature name is one located error at read time."""
    with pytest.raises(SpecError, match=match):
        read(parse_spec(text, "bad.toml"))


LINE_SERVO = LINE.replace("lambda = 0.8", "lambda = 1.0") + """[servo]
line = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]]
gain = 1.5
T = 2.0
dt = 0.02
follow = [0.2, 0, 0, 0, 0, 0]
[servo.initial]
position = [0.3, 0.25, 1.2]
look_at = [0.5, 0.0, 0.0]
roll = 0.4
[servo.desired]
position = [0.0, 0.0, 1.0]
look_at = [0.0, 0.0, 0.0]
"""


def test_line_following_decays_and_travels_along_the_line(tmp_path):
    """The line error decays at the sampled commanded rate; the camera moves along x."""
    servo = _solve(LINE_SERVO, tmp_path)["servo"]
    assert servo["decay_rate"] == pytest.approx(-np.log(1 - 1.5 * 0.02) / 0.02, rel=0.01)
    assert servo["final_error"] < 0.06 * servo["initial_error"]
    dx, dy, _ = servo["camera_displacement"]
    assert abs(dx) > 0.25 and abs(dx) > 3 * abs(dy)   # along the line (world x)


@pytest.mark.parametrize("bounds, left", [("[-0.5, 0.5, -0.5, 0.5]", False),
                                          ("[-0.1, 0.1, -0.1, 0.1]", True)])
def test_shape_servo_reports_the_object_leaving_the_image(tmp_path, bounds, left):
    """[camera] image with a moment servo: the polygon's exit from the image is reported."""
    from armkit.spec import resolve_builtin

    text = resolve_builtin("vision/moments-servo")[0].read_text(encoding="utf-8")
    text = text.replace("image = [-0.5, 0.5, -0.5, 0.5]", f"image = {bounds}")
    text = text.replace('moments = ["xn", "yn", "an", "px", "py", "alpha"]',
                        'moments = ["area", "xg", "yg"]').replace("T = 6.0", "T = 0.4")
    fov = _solve(text, tmp_path)["servo"]["fov"]
    assert fov["left_image"] is left
    assert (fov["first_exit_time"] == 0.0) is left
