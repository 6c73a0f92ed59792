"""Per-cell energy analysis (Fig. S1f-g): numbers, ANOVA and Tukey identical to scipy."""

import numpy as np
import pytest
from scipy import stats

from optocell.analysis import energy as E
from optocell.analysis.samples import energy_records
from optocell.errors import InputError


def _simple():
    recs = []
    # two conditions, known baselines and peaks
    data = {"A": [(1.0, 1.5), (2.0, 2.6), (1.0, 1.2)], "B": [(1.0, 1.1), (2.0, 2.1), (4.0, 4.2)]}
    for cond, cells in data.items():
        for k, (b, p) in enumerate(cells):
            for t, e in [(-20, b * 0.9), (-10, b * 1.1), (0, b), (10, p), (20, 0.5 * (b + p))]:
                recs.append({"cell_id": f"c{k}", "condition": cond, "time_s": t, "strain_energy_pJ": e})
    return E.table_from_records(recs), data


def test_per_cell_numbers():
    tab, data = _simple()
    res = E.analyze_energy(tab, pa_time_s=0.0)
    assert len(res.cells) == 6  # same cell_id in two conditions = two cells
    for c in res.cells:
        b, p = data[c.condition][int(c.cell_id[1:])]
        assert c.baseline_pJ == pytest.approx(b)
        assert c.peak_pJ == pytest.approx(p)
        assert c.increase_pJ == pytest.approx(p - b)
        assert c.relative_increase == pytest.approx((p - b) / b)
        assert c.time_of_peak_s == 10.0
    s = res.summary["A"]
    inc = [0.5, 0.6, 0.2]
    assert s["increase_mean_pJ"] == pytest.approx(np.mean(inc))
    assert s["increase_std_pJ"] == pytest.approx(np.std(inc, ddof=1))
    cv = res.curves["A"]
    np.testing.assert_allclose(cv.time_s, [-20, -10, 0, 10, 20])
    np.testing.assert_allclose(cv.mean[:3], [0.9, 1.1, 1.0])
    np.testing.assert_allclose(cv.mean[3], np.mean([1.5, 1.3, 1.2]))


def test_anova_and_tukey_match_scipy():
    res = E.analyze_energy(E.table_from_records(energy_records()), 0.0)
    groups = [np.array([c.increase_pJ for c in res.cells if c.condition == k]) for k in ("disc", "donut", "hazard")]
    F, p = stats.f_oneway(*groups)
    assert res.anova["F"] == F and res.anova["p"] == p
    th = stats.tukey_hsd(*groups)
    pairs = {(t["a"], t["b"]): t for t in res.tukey}
    assert set(pairs) == {("disc", "donut"), ("disc", "hazard"), ("donut", "hazard")}
    assert pairs[("disc", "hazard")]["p"] == th.pvalue[0, 2]
    assert pairs[("disc", "hazard")]["mean_difference_pJ"] == th.statistic[0, 2]
    assert pairs[("disc", "hazard")]["p"] < 0.01  # hazard responds less
    # relative metric: dimensionless keys
    rel = E.analyze_energy(E.table_from_records(energy_records()), 0.0, metric="relative_increase")
    assert "mean_difference" in rel.tukey[0]
    F2, _ = stats.f_oneway(*[np.array([c.relative_increase for c in rel.cells if c.condition == k]) for k in ("disc", "donut", "hazard")])
    assert rel.anova["F"] == F2


def test_single_condition_skips_anova():
    recs = [r for r in energy_records() if r["condition"] == "disc"]
    res = E.analyze_energy(E.table_from_records(recs), 0.0)
    assert res.anova is None and res.tukey == []


def test_bad_tables(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("cell_id,condition,time_s\n1,a,0\n")
    with pytest.raises(InputError, match="missing column"):
        E.read_energy_table(p)
    p.write_text("cell_id,condition,time_s,strain_energy_pJ\n1,a,zero,1\n")
    with pytest.raises(InputError, match="line 2"):
        E.read_energy_table(p)
    p.write_text("cell_id,condition,time_s,strain_energy_pJ\n1,a,5,1\n1,a,6,2\n")
    with pytest.raises(InputError, match="before the PA"):
        E.analyze_energy(E.read_energy_table(p), 0.0)
    with pytest.raises(InputError, match="metric"):
        E.analyze_energy(E.read_energy_table(p), 0.0, metric="nope")


def test_energy_plots():
    from optocell.plot.analysis import plot_energy_increase, plot_normalized_curves

    res = E.analyze_energy(E.table_from_records(energy_records()), 0.0)
    assert plot_energy_increase(res).get_ylabel().startswith("strain energy")
    assert len(plot_normalized_curves(res).get_lines()) >= 3
