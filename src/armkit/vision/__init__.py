"""Visual servoing: camera, image features, interaction matrices and servo simulation.

Pinhole camera; point, composed, line, ellipse and image-moment features with their
interaction matrices (symbolic and numeric); null spaces; IBVS, PBVS and 2½-D servoing
with a field-of-view constraint; servoing on any feature; eye-in-hand on an arm.

Conventions in ``docs/vision.md``: image-plane coordinates ``u = λ X / Z``, camera velocity
``(V, Ω)`` in the camera frame, the point interaction matrix of the seed's Exercise 2.

Examples
--------
>>> from armkit.vision import image_symbols, barycenter_feature, numeric_null_space
>>> sym = image_symbols(3)
>>> J = barycenter_feature(sym).compile({sym.focal: 8.0}).interaction_matrix(
...     [2.0, -1.5, 0.5], [1.0, 1.2, -2.5], [1.0, 1.5, 2.0])
>>> numeric_null_space(J).nullity
4
"""

from armkit.vision.camera import (
    back_project,
    move_camera,
    points_in_camera,
    pose,
    project,
    rotation_from_rpy,
    rotation_look_at,
    se3_exp,
)
from armkit.vision.ellipses import (
    ELLIPSE_FEATURE_NAMES,
    ImageEllipse,
    circle_ellipse,
    sphere_ellipse,
)
from armkit.vision.eye_in_hand import (
    ArmKinematics,
    EyeInHandRun,
    EyeInHandSettings,
    arm_kinematics,
    simulate_eye_in_hand,
    twist_transform,
)
from armkit.vision.feature_servo import FeatureServoRun, simulate_feature_servo
from armkit.vision.features import (
    VELOCITY_NAMES,
    CompiledFeature,
    Feature,
    ImageSymbols,
    barycenter_feature,
    expression_feature,
    image_symbols,
    point_feature_of_3d_barycenter,
    point_interaction_matrices,
    point_interaction_matrix,
    points_feature,
    stacked_interaction_matrix,
    stacked_interaction_matrix_symbolic,
)
from armkit.vision.ibvs import (
    FeatureTask,
    ServoRun,
    ServoSettings,
    VelocityTask,
    simulate_ibvs,
    task_priority,
)
from armkit.vision.laws import LAWS, LawRun, simulate_law, theta_u
from armkit.vision.lines import (
    LINE_FEATURE_NAMES,
    ImageLine,
    line_from_planes,
    line_from_points,
    line_interaction_matrix,
    line_interaction_matrix_symbolic,
    line_symbols,
)
from armkit.vision.moments import (
    MOMENT_FEATURES,
    MomentFeatures,
    moment_features,
    moment_interaction_row,
    moment_symbols,
    plane_of_points,
    polygon_moments,
)
from armkit.vision.nullspace import (
    NullSpace,
    describe_motion,
    numeric_null_space,
    numeric_rank,
    select_pivots,
    symbolic_null_basis,
)

__all__ = [
    "back_project", "move_camera", "points_in_camera", "pose", "project", "rotation_from_rpy",
    "rotation_look_at", "se3_exp",
    "VELOCITY_NAMES", "CompiledFeature", "Feature", "ImageSymbols", "barycenter_feature",
    "expression_feature", "image_symbols", "point_feature_of_3d_barycenter",
    "point_interaction_matrices", "point_interaction_matrix", "points_feature",
    "stacked_interaction_matrix", "stacked_interaction_matrix_symbolic",
    "FeatureTask", "ServoRun", "ServoSettings", "VelocityTask", "simulate_ibvs",
    "task_priority",
    "NullSpace", "describe_motion", "numeric_null_space", "numeric_rank", "select_pivots",
    "symbolic_null_basis",
    "ELLIPSE_FEATURE_NAMES", "ImageEllipse", "circle_ellipse", "sphere_ellipse",
    "ArmKinematics", "EyeInHandRun", "EyeInHandSettings", "arm_kinematics",
    "simulate_eye_in_hand", "twist_transform", "FeatureServoRun", "simulate_feature_servo",
    "LAWS", "LawRun", "simulate_law", "theta_u",
    "LINE_FEATURE_NAMES", "ImageLine", "line_from_planes", "line_from_points",
    "line_interaction_matrix", "line_interaction_matrix_symbolic", "line_symbols",
    "MOMENT_FEATURES", "MomentFeatures", "moment_features", "moment_interaction_row",
    "moment_symbols", "plane_of_points", "polygon_moments",
]
