"""Finite differences of an image feature under a small camera twist (shared by the tests).

The scene is fixed in the world; the camera starts at the world frame and moves by
``exp(±h ξ)``, so a point ``P`` is seen at ``R^T (P - t)``: to first order
``Ṗ = -V - Ω × P``, the motion every interaction matrix describes.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from armkit.vision.camera import se3_exp


def twist_jacobian(feature, h=1e-6):
    """Return the central-difference (m, 6) Jacobian of ``feature(T_world_camera)``."""
    columns = []
    for k in range(6):
        xi = np.zeros(6)
        xi[k] = h
        columns.append((np.asarray(feature(se3_exp(xi)))
                        - np.asarray(feature(se3_exp(-xi)))) / (2 * h))
    return np.column_stack(columns)


def in_camera(T, points):
    """Return world points seen from the camera pose ``T``."""
    return (np.asarray(points, float) - T[:3, 3]) @ T[:3, :3]


@pytest.fixture(scope="session")
def fd():
    """Return the finite-difference helpers: ``fd.twist_jacobian``, ``fd.in_camera``."""
    return SimpleNamespace(twist_jacobian=twist_jacobian, in_camera=in_camera)
