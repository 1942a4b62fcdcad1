"""The Panda rows of ``armkit bench``: the compiled route, checked against its anchors.

No timings are asserted: the rows must exist, name their anchors, and the bench itself
refuses to time routes that disagree (Pinocchio's M and u, and the NumPy routine's).
"""

from __future__ import annotations

import pytest

from armkit.bench import urdf


@pytest.mark.slow  # Pinocchio and the NumPy routine over 2000 states
def test_panda_rows_time_the_compiled_route_beside_its_anchors(monkeypatch):
    monkeypatch.setattr(urdf, "_states", lambda batch, n: _small(n))
    rows = urdf.panda(quick=True)
    anchors = [r["anchor"] for r in rows]
    assert "the NumPy recursive routine (before)" in anchors
    assert "compiled (RNEA; CRBA for M)" in rows[0]["detail"]
    if urdf._has_pin():
        assert "Python loop over pin.crba" in anchors and "pin.rnea per call" in anchors
    assert all(r["ours_s"] > 0 for r in rows)


def _small(n: int):
    import numpy as np

    rng = np.random.default_rng(2)
    return tuple(rng.uniform(-np.pi, np.pi, (64, n)) for _ in range(3))
