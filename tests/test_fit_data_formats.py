"""Data files as labs export them (issue 12): delimiters, decimal commas, units in column names,
header-less files, encodings, and one clear message for every kind of bad file."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from optocell.errors import InputError
from optocell.fit.baseline import fit_lp_from_decay, read_decay_profile
from optocell.fit.columns import ReadOptions, split_name
from optocell.fit.data import read_curve
from optocell.fit.photoactivation import fit_curve

from test_fit_helpers import toy_trace

PA = 1200.0  # PA at 20 min, one frame per minute
T = np.arange(0, 61) * 60.0
U = 0.5 + 0.25 * np.exp(-((T - 1700.0) / 240.0) ** 2) * (T >= PA)


def r(x) -> str:
    return repr(float(x))


def _write(tmp_path, name, text, encoding="utf-8"):
    p = tmp_path / name
    p.write_bytes(text.encode(encoding))
    return p


@pytest.fixture
def three_files(tmp_path):
    """One curve (model + 2 % noise, 9 significant digits as a lab export) in three exports."""
    from decimal import Decimal

    from optocell.activation import DoubleSigmoid

    tg = np.arange(0.0, 3601.0)
    Ug = toy_trace("kelvin-voigt", tg, 2.0, DoubleSigmoid(1.5, 200.0, 700.0, 60.0, 150.0, t0_s=PA).sample(tg, 1.0))
    u = np.interp(T, tg, Ug) * (1 + 0.02 * np.random.default_rng(3).standard_normal(T.size))
    pj = [Decimal(f"{e:.9g}") for e in u]
    a = _write(tmp_path, "a.csv", "time_s,strain_energy_pJ\n" + "\n".join(f"{int(t)},{e}" for t, e in zip(T, pj)))
    b = _write(tmp_path, "b.csv", "time_min,strain_energy_J\n" + "\n".join(f"{int(t) // 60},{e.scaleb(-12)}" for t, e in zip(T, pj)))
    c = _write(tmp_path, "c.csv", "frame;strain_energy_fJ\n"
               + "\n".join(f"{int(t) // 60};{str(e.scaleb(3)).replace('.', ',')}" for t, e in zip(T, pj)))
    return a, b, c


def test_same_curve_three_exports_identical_fits(three_files):
    """time_s/pJ, time_min/J and semicolon + decimal-comma frame/fJ (60 s frames): one fit."""
    a, b, c = three_files
    ca = read_curve(a, pa_time_s=PA)
    cb = read_curve(b, pa_time_s=PA)
    cc = read_curve(c, pa_time_s=PA, options=ReadOptions(frame_interval_s=60))
    for cu in (cb, cc):  # the decimal texts are scaled exactly: the same floats
        np.testing.assert_array_equal(cu.time_s, ca.time_s)
        np.testing.assert_array_equal(cu.strain_energy_pJ, ca.strain_energy_pJ)
    assert [x["unit"] for x in cb.conversions] == ["min", "J"]
    assert [x["unit"] for x in cc.conversions] == ["frame (interval 60 s)", "fJ"]
    assert "decimal commas read as decimal points" in cc.notes
    assert cc.read_info["delimiter"] == "semicolon" and cc.read_info["file_name"] == "c.csv"
    assert len(cc.read_info["sha256"]) == 64 and cc.read_info["sha256"] != ca.read_info["sha256"]
    fits = [fit_curve(cu, toy_trace, "kelvin-voigt", "double-sigmoid", dt_max_s=10.0, lp_um=2.65) for cu in (ca, cb, cc)]
    ref = fits[0].contract()
    for f in fits[1:]:
        c = f.contract()
        for k in ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s"):
            assert c[k] == pytest.approx(ref[k], rel=1e-9, abs=0), k
        assert f.statistics["rss"] == pytest.approx(fits[0].statistics["rss"], rel=1e-9)


def test_natural_headers_tab_quoted_and_explicit_columns(tmp_path):
    text = '"Time (min)"\t"Energy (J)"\t"SD (J)"\tnotes\n' + "\n".join(
        f"{r(t / 60)}\t{r(e * 1e-12)}\t{r(0.01 * e * 1e-12)}\tok" for t, e in zip(T, U))
    p = _write(tmp_path, "cells.csv", text)
    c = read_curve(p, pa_time_s=PA, options=ReadOptions(time_col="Time (min)", energy_col="Energy (J)"))
    np.testing.assert_allclose(c.time_s, T)
    np.testing.assert_allclose(c.strain_energy_pJ, U, rtol=1e-14)
    np.testing.assert_allclose(c.std_pJ, 0.01 * U, rtol=1e-14)
    assert c.read_info["columns_used"] == {"time_s": "Time (min)", "strain_energy_pJ": "Energy (J)", "std_pJ": "SD (J)"}
    # found without the options too (one candidate each)
    assert np.array_equal(read_curve(p, pa_time_s=PA).time_s, c.time_s)


def test_unit_options_header_less_and_whitespace(tmp_path):
    p = _write(tmp_path, "plain.txt", "t energy\n" + "\n".join(f"{r(t / 3600)}   {r(e * 1e3)}" for t, e in zip(T, U)))
    with pytest.raises(InputError) as exc:
        read_curve(p, pa_time_s=PA)
    msg = str(exc.value)
    assert "`time_unit`" in msg and "`energy_unit`" in msg and "\n" not in msg  # both problems in one line
    c = read_curve(p, pa_time_s=PA, options=ReadOptions(time_unit="h", energy_unit="fJ"))
    np.testing.assert_allclose(c.time_s, T, rtol=1e-12)
    np.testing.assert_allclose(c.strain_energy_pJ, U, rtol=1e-14)
    q = _write(tmp_path, "nohead.csv", "\n".join(f"{r(t / 60)},{r(e)}" for t, e in zip(T, U)))
    with pytest.raises(InputError, match=r"\(no header row\); give the names with `columns`"):
        read_curve(q, pa_time_s=PA)
    c2 = read_curve(q, pa_time_s=PA, options=ReadOptions(columns="time_min,strain_energy_pJ"))
    np.testing.assert_allclose(c2.time_s, T)
    with pytest.raises(InputError, match="^columns: gives 3 name"):
        read_curve(q, options=ReadOptions(columns="a,b,c"))


def test_sem_units_trailing_delimiter_and_real_time_beats_frame(tmp_path):
    text = "frame;time_s;strain_energy_nJ;sem_nJ;\n" + "\n".join(
        f"{k};{int(t)};{r(e / 1e3).replace('.', ',')};{r(e / 1e5).replace('.', ',')};" for k, (t, e) in enumerate(zip(T, U)))
    c = read_curve(_write(tmp_path, "x.csv", text), pa_time_s=PA)
    np.testing.assert_allclose(c.strain_energy_pJ, U, rtol=1e-14)
    np.testing.assert_allclose(c.sem_pJ, U / 100, rtol=1e-14)
    assert c.read_info["columns_used"]["time_s"] == "time_s"


def test_unsorted_sorted_with_note_duplicates_refused(tmp_path, caplog):
    order = np.random.default_rng(1).permutation(T.size)
    p = _write(tmp_path, "shuffled.csv", "time_s,strain_energy_pJ\n" + "\n".join(f"{r(T[i])},{r(U[i])}" for i in order))
    with caplog.at_level(logging.INFO):
        c = read_curve(p, pa_time_s=PA)
    np.testing.assert_array_equal(c.time_s, T)
    np.testing.assert_array_equal(c.strain_energy_pJ, U)
    assert any("sorted by time" in n for n in c.notes)
    rows = [f"{r(t)},{r(e)}" for t, e in zip(T, U)]
    rows.insert(30, rows[10])
    q = _write(tmp_path, "dup.csv", "time_s,strain_energy_pJ\n" + "\n".join(rows))
    with pytest.raises(InputError, match=r"^time_s: time 600 s appears twice in dup.csv \(lines 12 and 32\)"):
        read_curve(q, pa_time_s=PA)


def test_encodings(tmp_path):
    text = "time_s,strain_energy_pJ\n" + "\n".join(f"{r(t)},{r(e)}" for t, e in zip(T, U))
    ref = read_curve(_write(tmp_path, "u8.csv", text), pa_time_s=PA)
    for enc in ("utf-8-sig", "utf-16", "utf-16-le", "utf-32"):
        c = read_curve(_write(tmp_path, f"{enc}.csv", text, enc), pa_time_s=PA)
        np.testing.assert_array_equal(c.strain_energy_pJ, ref.strain_energy_pJ)
    # Excel on Windows: cp1252 with a µ in the header
    w = "Time (s);Energy (µJ)\n" + "\n".join(f"{int(t)};{r(e / 1e6).replace('.', ',')}" for t, e in zip(T, U))
    c = read_curve(_write(tmp_path, "win.csv", w, "cp1252"), pa_time_s=PA)
    np.testing.assert_allclose(c.strain_energy_pJ, U, rtol=1e-14)
    assert any("cp1252" in n for n in c.read_info["notes"])
    x = tmp_path / "book.xlsx"
    x.write_bytes(b"PK\x03\x04" + b"\x00" * 100)
    with pytest.raises(InputError, match="Excel workbook"):
        read_curve(x)


def _bad(tmp_path, name, text):
    p = _write(tmp_path, name, text)
    with pytest.raises(InputError) as exc:
        read_curve(p, pa_time_s=PA)
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_bad_files_one_clear_line(tmp_path):
    good = [f"{r(t)},{r(e)}" for t, e in zip(T, U)]
    m = _bad(tmp_path, "inf.csv", "time_s,strain_energy_pJ\n" + "\n".join(good[:5] + ["300,inf"] + good[6:]))
    assert m.startswith("strain_energy_pJ: line 7 of inf.csv is infinite")
    m = _bad(tmp_path, "twice.csv", "time_s,strain_energy_pJ,time_s\n" + "\n".join(g + ",1" for g in good))
    assert "column name 'time_s' appears twice (columns 1 and 3)" in m and m.startswith(str(tmp_path / "twice.csv"))
    m = _bad(tmp_path, "none.csv", "Zeit,Energie,Fehler\n1,2,3\n")
    assert "time: no column found" in m and "energy: no column found" in m
    assert "columns found: 'Zeit', 'Energie', 'Fehler'" in m and m.startswith(str(tmp_path / "none.csv"))
    m = _bad(tmp_path, "amb.csv", "time_s,energy_pJ,strain_energy_fJ\n1,2,3\n")
    assert "energy: ambiguous, 2 candidates ('energy_pJ', 'strain_energy_fJ'); choose one with `energy_col`" in m
    m = _bad(tmp_path, "frames.csv", "frame,strain_energy_pJ\n1,2\n")
    assert "give `frame_interval` SECONDS" in m
    m = _bad(tmp_path, "unit.csv", "time_s,strain_energy_kWh\n1,2\n")
    assert "energy: no column found" in m
    m = _bad(tmp_path, "text.csv", "time_s;strain_energy_pJ\n0;1\n60;abc\n")
    assert m.startswith("strain_energy_pJ: line 3 of text.csv (column 'strain_energy_pJ') is not a number: 'abc'")
    m = _bad(tmp_path, "ragged.csv", "time_s;strain_energy_pJ\n0;1\n60;1;2\n")
    assert m.endswith("line 3 has 3 fields, the first line has 2 (delimiter: semicolon)")
    m = _bad(tmp_path, "one.csv", "time_s\n0\n60\n")
    assert "single column" in m
    m = _bad(tmp_path, "explicit.csv", "a,b\n1,2\n")
    assert m.startswith(str(tmp_path / "explicit.csv")) and "columns found: 'a', 'b'" in m
    assert "choose one with `time_col`" in m and "choose one with `energy_col`" in m  # the way out
    with pytest.raises(InputError, match="`time_col` 'Time' is not a column"):
        read_curve(tmp_path / "explicit.csv", options=ReadOptions(time_col="Time", energy_col="b", energy_unit="pJ"))
    with pytest.raises(InputError, match="^frame_interval:"):
        ReadOptions(frame_interval_s=-1)
    with pytest.raises(InputError, match="^energy_unit:"):
        ReadOptions(energy_unit="kcal")


def test_missing_values_dropped_naming_lines(tmp_path, caplog):
    rows = [f"{r(t)},{r(e)}" for t, e in zip(T, U)]
    rows[4] = f"{r(T[4])},"
    rows[9] = f"{r(T[9])},NA"
    with caplog.at_level(logging.WARNING):
        c = read_curve(_write(tmp_path, "gaps.csv", "time_s,strain_energy_pJ\n" + "\n".join(rows)), pa_time_s=PA)
    assert len(c) == T.size - 2 and c.dropped_rows == 2
    assert any("line 6, 11" in rec.message for rec in caplog.records)


@pytest.mark.parametrize("name, unit", [("time_s", "s"), ("Time (min)", "min"), ("time [h]", "h"), ("Time/s", "s"),
                                        ("frame", "frame"), ("Frame #", "frame"), ("strain_energy_fJ", "fJ"),
                                        ("Energy (J)", "J"), ("U_s (pJ)", "pJ"), ("std_pJ", "pJ"), ("u_s", None)])
def test_split_name(name, unit):
    assert split_name(name)[1] == unit


def test_long_table_semicolon_minutes(tmp_path):
    rows = ["Cell ID;Condition;Time (min);Strain energy (fJ)"]
    for k in range(3):
        rows += [f"c{k};ctrl;{int(t // 60)};{r((1 + 0.1 * k) * e * 1e3).replace('.', ',')}" for t, e in zip(T, U)]
    c = read_curve(_write(tmp_path, "long.csv", "\n".join(rows)), pa_time_s=PA)
    assert c.n_cells == 3 and c.condition == "ctrl"
    np.testing.assert_allclose(c.strain_energy_pJ, 1.1 * U, rtol=1e-13)


def test_decay_from_analyze_decay_accepted(tmp_path):
    """`analyze decay` writes signed distances (< 0 outside the cell) and extra columns."""
    d = np.arange(-5.0, 10.5, 0.5)
    u = 0.2 * np.exp(-np.abs(d) / 3.0)
    p = _write(tmp_path, "decay_profile.csv", "distance_um,displacement_um,displacement_std_um,n_points\n"
               + "\n".join(f"{a},{b},0.01,12" for a, b in zip(d, u)))
    dd, uu = read_decay_profile(p)
    fit = fit_lp_from_decay(dd, uu, pattern="hazard")
    assert fit.lp_um == pytest.approx(3.0, rel=1e-6)
    assert any("outside the cell" in w for w in fit.warnings)
