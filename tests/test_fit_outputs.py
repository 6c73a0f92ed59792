"""What a fit writes (issue 12): fit.png with data, model and a residual panel; the headline
of a selection is the AIC winner and says so; batch per-condition ranking; contact sheet."""

from __future__ import annotations

import numpy as np
import pytest

from optocell.activation import DoubleSigmoid
from optocell.fit.outputs import fit_columns, fit_document, fit_figures, headline, write_fit_outputs
from optocell.fit.photoactivation import fit_curve
from optocell.fit.selection import rank_per_condition, select_models
from optocell.plot.fit import plot_cell_panel, plot_fit_summary

from test_fit_helpers import synthetic_curve, toy_trace

TRUTH = DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0)


@pytest.fixture(scope="module")
def fitted():
    curve, _ = synthetic_curve(toy_trace, "kelvin-voigt", TRUTH, 2.23, seed=0, dt=1.0)
    fit = fit_curve(curve, toy_trace, "elastic", "rectangular", lp_um=2.65, drift="linear")
    return curve, fit


def test_fit_png_has_data_model_residual_panels(fitted):
    curve, fit = fitted
    axes = plot_fit_summary(fit, curve, headline="test")
    energy, resid, stress = axes
    assert "residual" in resid.get_ylabel() and "[pJ]" in resid.get_ylabel()
    assert "runs" in resid.get_title(loc="left")
    ys = [np.asarray(ln.get_ydata(), float) for ln in resid.lines]
    assert any(y.shape == fit.residual_pJ.shape and np.allclose(y, fit.residual_pJ) for y in ys)
    labels = [t.get_text() for t in energy.get_legend().get_texts()]
    assert any("drift" in lbl and "pJ/min" in lbl for lbl in labels), labels
    assert "[kPa]" in stress.get_ylabel() and energy.get_title()
    assert fit_figures(fit, curve)["fit.png"][:8] == b"\x89PNG\r\n\x1a\n"


def test_selection_headline_is_the_aic_winner(fitted, tmp_path):
    curve, fit = fitted
    sel = select_models(curve, toy_trace, laws=("elastic", "kelvin-voigt"), profiles=("rectangular", "double-sigmoid"),
                        lp_um=2.65, precomputed=[fit], drift="linear")
    best, desc = headline(fit, sel)
    assert best is sel.best and (best.law, best.profile_name) == ("kelvin-voigt", "double-sigmoid")
    assert desc["source"] == "aic-winner" and "AIC winner" in desc["text"] and "requested elastic" in desc["text"]
    doc = fit_document(fit, curve, {"lp_um": 2.65}, selection=sel)
    assert doc["model"] == "kelvin-voigt" and doc["sigma_max_kPa"] == pytest.approx(best.sigma_max_kPa)
    assert doc["requested_fit"]["model"] == "elastic" and doc["headline"]["requested"]["profile"] == "rectangular"
    assert doc["fit"]["baseline_drift"]["model"] == "linear" and "residual_diagnostics" in doc["fit"]
    written = write_fit_outputs(tmp_path, doc, fit_columns(curve, best), fit_figures(fit, curve, sel), sel)
    assert {p.name for p in written} == {"fit.json", "fit.csv", "selection.csv", "fit.png", "selection.png"}
    header = (tmp_path / "fit.csv").read_text().splitlines()[0]
    assert header.split(",")[-2:] == ["sigma_act_kPa", "baseline_model_pJ"]


def test_rank_per_condition():
    def cell(cond, aics):
        return {"condition": cond, "ranking": [{"model": m, "profile": "ds", "aic": a} for m, a in aics.items()]}

    res = rank_per_condition([cell("a", {"kv": -10, "el": -8}), cell("a", {"kv": -5, "el": -9}),
                              cell("b", {"kv": -1, "el": -3}), {"condition": "b", "ranking": None}])
    a, b = res["a"], res["b"]
    assert [r["model"] for r in a] == ["el", "kv"] and a[0]["sum_aic"] == -17 and a[0]["n_cells"] == 2
    assert a[0]["n_best"] == 1 and a[1]["delta_sum_aic"] == pytest.approx(2.0)
    assert sum(r["akaike_weight"] for r in a) == pytest.approx(1.0)
    assert b[0]["model"] == "el" and b[0]["n_cells"] == 1


def test_cell_panel():
    from matplotlib.colors import to_rgba

    t, data, model = np.arange(5.0), np.array([1.0, 1.2, 1.1, 1.5, 1.4]), np.array([1.0, 1.1, 1.2, 1.4, 1.4])
    ax = plot_cell_panel(t, data, model, title="c1", bad=True)
    assert ax.get_title() == "c1" and len(ax.lines) == 2
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("time [s]", "U_s [pJ]")  # units on every panel
    (d, m) = ax.lines  # the data as markers, the model as a line, on the same times
    np.testing.assert_array_equal(d.get_xdata(), t)
    np.testing.assert_array_equal(d.get_ydata(), data)
    np.testing.assert_array_equal(m.get_ydata(), model)
    assert d.get_linestyle() == "None" and m.get_linestyle() == "-"
    assert ax.title.get_color() == "tab:red"  # a failed or flagged cell stands out on the sheet
    ok = plot_cell_panel(t, data, None, title="c2", pa_time_s=2.0)  # no model: data only; PA marked
    assert to_rgba(ok.title.get_color()) == to_rgba("black")
    assert len(ok.lines) == 2 and list(ok.lines[1].get_xdata()) == [2.0, 2.0]
    np.testing.assert_array_equal(ok.lines[0].get_ydata(), data)
