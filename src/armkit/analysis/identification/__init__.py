r"""Dynamic identification: excitation trajectories, stacked regressors, least squares.

The symbolic side (the regressor :math:`u = Y a` and the base parameters) lives in
:mod:`armkit.model.regressor`; this package holds the numbers: sampled and optimized
excitation (:mod:`.excitation`), the stacked regressor :math:`W`, the estimate
:math:`\hat\beta = W^+\tau` and its confidence intervals (:mod:`.estimation`).
See ``docs/identification.md``.
"""

from armkit.analysis.identification.estimation import (
    Estimate,
    coverage,
    least_squares,
    stack,
)
from armkit.analysis.identification.excitation import (
    FourierSeries,
    JointLimits,
    Samples,
    optimize_fourier,
)

__all__ = ["Estimate", "FourierSeries", "JointLimits", "Samples", "coverage", "least_squares",
           "optimize_fourier", "stack"]
