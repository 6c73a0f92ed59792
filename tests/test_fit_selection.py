"""Model selection (Fig. 4): 3 laws × 3 profiles ranked by AIC, viscous excluded."""

from __future__ import annotations

import numpy as np
import pytest

from optocell.activation import DoubleSigmoid
from optocell.fit.selection import select_models

from test_fit_helpers import real_trace, synthetic_curve, toy_trace

TRUTH = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)  # Table 3, Disc 1000 µm²


@pytest.fixture(scope="module")
def traces():
    return real_trace(mesh_size_um=1.5, area_um2=500.0), real_trace(mesh_size_um=2.0, area_um2=500.0)


@pytest.mark.parametrize("seed", [0, 1])
def test_kelvin_voigt_double_sigmoid_ranks_first(traces, seed):
    fine, coarse = traces
    curve, _ = synthetic_curve(fine, "kelvin-voigt", TRUTH, 2.23, seed=seed, dt=0.25)
    sel = select_models(curve, coarse, lp_um=2.65)
    rows = sel.table()
    assert len(rows) == 9
    assert (rows[0]["model"], rows[0]["profile"]) == ("kelvin-voigt", "double-sigmoid")
    assert rows[1]["delta_aic"] > 4.0  # clearly better, not a tie
    assert sel.best.statistics["chi2_red"] < 1.5
    # every combination present once, AIC increasing
    assert {(r["model"], r["profile"]) for r in rows} == {(m, p) for m in ("elastic", "kelvin-voigt", "maxwell")
                                                          for p in ("rectangular", "exponential", "double-sigmoid")}
    aics = [r["aic"] for r in rows]
    assert aics == sorted(aics)
    assert sum(r["akaike_weight"] for r in rows) == pytest.approx(1.0)
    assert sel.excluded == [{"model": "viscous", "reason": sel.excluded[0]["reason"]}]
    assert "steady state" in sel.excluded[0]["reason"]
    rk = sel.ranking()
    assert list(rk[0]) == ["model", "profile", "aic"]


def test_elastic_rectangular_data_select_elastic_rectangular():
    """The ranking follows the data: an elastic layer with a rectangular PA prefers that pair."""
    from optocell.activation import Rectangular

    curve, _ = synthetic_curve(toy_trace, "elastic", Rectangular(1.0, 200.0), 2.23, seed=0, dt=0.25, every=5.0)
    sel = select_models(curve, toy_trace, lp_um=2.65)
    assert (sel.best.law, sel.best.profile_name) == ("elastic", "rectangular")


def test_precomputed_fit_is_reused(traces):
    from optocell.fit.photoactivation import fit_curve

    fine, coarse = traces
    curve, _ = synthetic_curve(fine, "kelvin-voigt", TRUTH, 2.23, seed=0, dt=0.25)
    f = fit_curve(curve, coarse, "kelvin-voigt", "double-sigmoid", lp_um=2.65)
    sel = select_models(curve, coarse, lp_um=2.65, laws=("kelvin-voigt",), precomputed=[f])
    assert sel.get("kelvin-voigt", "double-sigmoid") is f
    assert len(sel.fits) == 3
    cols = sel.columns()
    assert cols["model"] == ["kelvin-voigt"] * 3 and "aic" in cols
