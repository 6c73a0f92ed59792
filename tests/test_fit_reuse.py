"""A selection after a fit reuses the fit's forward model and baseline, with the same numbers,
and every fit reports its own forward-model evaluations (not those of earlier fits)."""

from __future__ import annotations

import numpy as np

from optocell.activation import DoubleSigmoid
from optocell.fit import photoactivation as pa
from optocell.fit.forward import Forward
from optocell.fit.selection import select_models

from test_fit_helpers import synthetic_curve, toy_trace


def _counting(monkeypatch):
    made = []
    init = Forward.__init__

    def counted(self, *a, **k):
        made.append(a[1] if len(a) > 1 else k.get("law"))
        init(self, *a, **k)

    monkeypatch.setattr(Forward, "__init__", counted)
    return made


def test_selection_reuses_the_fits_forward_model(monkeypatch):
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", DoubleSigmoid(1.0, 60.0, 300.0, 20.0, 40.0), 2.23,
                               seed=0, dt=0.25, every=5.0)
    laws, profiles = ("kelvin-voigt", "elastic"), ("double-sigmoid", "rectangular")
    made = _counting(monkeypatch)
    forwards: dict = {}
    f = pa.fit_curve(curve, toy_trace, "kelvin-voigt", "double-sigmoid", lp_um=2.65, forwards=forwards)
    assert set(forwards) == {"kelvin-voigt"}
    sel = select_models(curve, toy_trace, laws=laws, profiles=profiles, lp_um=2.65, precomputed=[f],
                        forwards=forwards)
    assert made == ["kelvin-voigt", "elastic"]  # the fitted law's Forward is not built again
    ref = select_models(curve, toy_trace, laws=laws, profiles=profiles, lp_um=2.65, precomputed=[f])
    assert len(made) == 4
    for a, b in zip(sel.fits, ref.fits):
        assert (a.law, a.profile_name) == (b.law, b.profile_name)
        assert a.statistics["aic"] == b.statistics["aic"]
        assert np.array_equal(a.model_pJ, b.model_pJ)
        assert a.n_model_evaluations == b.n_model_evaluations


def test_model_evaluations_are_counted_per_fit():
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", DoubleSigmoid(1.0, 60.0, 300.0, 20.0, 40.0), 2.23,
                               seed=0, dt=0.25, every=5.0)
    fwd = Forward(toy_trace, "kelvin-voigt", curve.time_s)
    first = pa.fit_photoactivation(curve, fwd, "rectangular", quiet=True)
    assert first.n_model_evaluations == fwd.n_evals  # the unit run + this fit's runs
    before = fwd.n_evals
    second = pa.fit_photoactivation(curve, fwd, "rectangular", quiet=True)
    assert second.n_model_evaluations == 1 + fwd.n_evals - before
    assert second.n_model_evaluations == first.n_model_evaluations  # same fit, same count
