"""The dynamic coefficients of a robot, kept on disk between runs (slow for spatial arms).

Grouping the coefficients of a spatial 3R takes a minute; the result is stored in the
derivation cache (:func:`armkit.numeric.cache.cache_dir`) under a key made of the robot's
content and the source of the grouping code, so an edited model or an edited algorithm
never reads a stale entry. The model itself comes through
:func:`armkit.numeric.cache.cached_dynamics`.
"""

from __future__ import annotations

import hashlib
import pickle
import time
from pathlib import Path

from armkit.model import Robot
from armkit.model import coefficients as grouping
from armkit.model.coefficients import DynamicCoefficients, dynamic_coefficients
from armkit.model.equations import EquationsOfMotion
from armkit.numeric.cache import cache_dir, cached_dynamics, content_key, write_atomic

SLOW_GROUPING_S = 1.0
"""Groupings at least this slow [s] are stored on disk."""
FIELDS = ("symbols", "definitions", "M", "c", "g", "regressor")


def _key(robot: Robot) -> str:
    source = Path(grouping.__file__).read_bytes()
    return content_key(robot, "coefficients", hashlib.sha256(source).hexdigest())


def model_and_coefficients(robot: Robot) -> tuple[EquationsOfMotion, DynamicCoefficients]:
    """Return the model of ``robot`` and its dynamic coefficients, from disk when stored.

    Raises
    ------
    CoefficientsUnavailable
        When the model cannot be grouped (no symbolic parameters, too large).
    """
    eom = cached_dynamics(robot)
    path = cache_dir() / "coefficients" / f"{_key(robot)}.pickle"
    if path.exists():
        try:
            fields = pickle.loads(path.read_bytes())
            return eom, DynamicCoefficients(**fields)
        except (OSError, pickle.UnpicklingError, EOFError, TypeError, AttributeError):
            path.unlink(missing_ok=True)  # unreadable entry: group again
    start = time.perf_counter()
    coefficients = dynamic_coefficients(eom)
    if time.perf_counter() - start >= SLOW_GROUPING_S:
        fields = {name: getattr(coefficients, name) for name in FIELDS}
        try:
            write_atomic(path, pickle.dumps(fields, protocol=pickle.HIGHEST_PROTOCOL))
        except OSError:
            pass  # a read-only cache only costs time
    return eom, coefficients
