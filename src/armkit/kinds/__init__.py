"""Problem kinds: one sub-package per ``kind`` of the spec format, behind :class:`Kind`.

Adding a kind means one folder ``armkit/kinds/<kind>/`` exposing ``KIND`` and one line in
:data:`KIND_PACKAGES` (its sections go in :data:`armkit.spec.KIND_SECTIONS`).
"""

from __future__ import annotations

import importlib

from armkit.kinds.base import Kind, ProgressTask, SolveContext

KIND_PACKAGES = {
    "dynamics": "armkit.kinds.dynamics",
    "cartesian-inertia": "armkit.kinds.cartesian_inertia",
    "constrained-dynamics": "armkit.kinds.constrained_dynamics",
    "tracking-comparison": "armkit.kinds.tracking_comparison",
    "interaction-matrix": "armkit.kinds.interaction_matrix",
    "obstacle-avoidance": "armkit.kinds.obstacle_avoidance",
    "redundancy": "armkit.kinds.redundancy",
    "regulation": "armkit.kinds.regulation",
    "collision-detection": "armkit.kinds.collision_detection",
}
"""``kind`` string -> the package whose ``KIND`` implements it (imported on first use)."""


def get_kind(name: str) -> Kind:
    """Import and return the :class:`Kind` implementing ``name``.

    Raises
    ------
    ImportError
        When the kind's package cannot be imported in this installation.
    KeyError
        When ``name`` is not a kind.
    """
    kind: Kind = importlib.import_module(KIND_PACKAGES[name]).KIND
    return kind


__all__ = ["KIND_PACKAGES", "Kind", "ProgressTask", "SolveContext", "get_kind"]
