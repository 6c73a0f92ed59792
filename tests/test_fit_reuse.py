"""Every fit reports its own forward-model evaluations (not those of earlier fits on the same Forward)."""

from __future__ import annotations

import numpy as np

from optocell.activation import DoubleSigmoid
from optocell.fit import photoactivation as pa

from test_fit_helpers import synthetic_curve, toy_trace


def test_model_evaluations_are_counted_per_fit():
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", DoubleSigmoid(1.0, 60.0, 300.0, 20.0, 40.0), 2.23,
                               seed=0, dt=0.25, every=5.0)
    fwd = pa.Forward(toy_trace, "kelvin-voigt", curve.time_s)
    first = pa.fit_photoactivation(curve, fwd, "rectangular", quiet=True)
    assert first.n_model_evaluations == fwd.n_evals  # the unit run + this fit's runs
    before = fwd.n_evals
    second = pa.fit_photoactivation(curve, fwd, "rectangular", quiet=True)
    assert second.n_model_evaluations == 1 + fwd.n_evals - before
    assert second.n_model_evaluations == first.n_model_evaluations  # same fit, same count
