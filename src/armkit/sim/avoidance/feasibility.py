r"""Episodes that no law can complete, decided from the geometry before any simulation.

An episode succeeds when the end effector comes within the tolerance :math:`\delta` of B
without a collision. If an obstacle covers the whole disc of radius :math:`\delta`
around B,

.. math:: \lVert B - o \rVert + \delta \le R,

every point that counts as arriving is inside the obstacle, so the episode cannot end in
success for any law: it ends stuck, or in a collision for a law that pushes into the
obstacle. (This is a sufficient condition; an obstacle that comes close to B without
covering that disc leaves a free point within the tolerance, however small the room.)
"""

from __future__ import annotations

import numpy as np


def goal_covered(B: np.ndarray, tolerance: float, center: np.ndarray,
                 radius: np.ndarray) -> np.ndarray:
    r"""Return where an obstacle covers the tolerance disc around B (infeasible episodes).

    Parameters
    ----------
    B : ndarray, shape (2,)
        Goal [m].
    tolerance : float
        Arrival tolerance :math:`\delta` [m].
    center : ndarray, shape (E, 2) or (E, k, 2)
        Obstacle centres [m] (one or k per episode).
    radius : ndarray, shape (E,) or (E, k)
        Obstacle radii [m].

    Returns
    -------
    ndarray of bool, shape (E,)
        True where some obstacle satisfies :math:`\lVert B - o \rVert + \delta \le R`.

    Examples
    --------
    >>> goal_covered(np.zeros(2), 0.02, np.array([[0.05, 0.0], [0.5, 0.0]]),
    ...              np.array([0.1, 0.1])).tolist()
    [True, False]
    """
    center = np.asarray(center, dtype=float)
    radius = np.asarray(radius, dtype=float)
    distance = np.hypot(center[..., 0] - B[0], center[..., 1] - B[1])
    covered = distance + tolerance <= radius
    return covered.any(axis=-1) if covered.ndim > 1 else covered
