"""Visual servoing: camera, image features, interaction matrices and IBVS simulation.

Pinhole camera, point and composed image features, interaction matrices (symbolic and
numeric), their null spaces, and IBVS simulation.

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
]
