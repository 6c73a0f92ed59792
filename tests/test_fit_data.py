"""Reading and validating strain-energy curves (optocell.fit.data)."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from optocell.errors import InputError
from optocell.fit.data import curve_from_arrays, read_curve


def _write(tmp_path, text, name="data.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _simple(n_pre=5, n_post=20, dt=10.0, extra=""):
    t = np.arange(-n_pre, n_post) * dt
    U = 0.5 + 0.2 * np.exp(-((t - 100) / 60) ** 2)
    return t, U


def test_simple_curve_with_std_and_n(tmp_path):
    t, U = _simple()
    lines = ["# a comment", "time_s,strain_energy_pJ,std_pJ,n"]
    lines += [f"{a},{b},{0.05},{4}" for a, b in zip(t, U)]
    c = read_curve(_write(tmp_path, "\n".join(lines)), pa_time_s=0.0)
    assert len(c) == t.size and c.pre.sum() == 5
    np.testing.assert_allclose(c.sigma_pJ, 0.05 / 2)  # std/sqrt(n)
    assert c.uncertainty_kind == "std_pJ/sqrt(n)"
    assert len(c.sha256) == 64


def test_sem_and_default_pa_time(tmp_path):
    t, U = _simple()
    text = "time_s,strain_energy_pJ,sem_pJ\n" + "\n".join(f"{a},{b},0.01" for a, b in zip(t, U))
    c = read_curve(_write(tmp_path, text))
    assert c.pa_time_s == 0.0
    np.testing.assert_allclose(c.sigma_pJ, 0.01)


def test_pa_time_column_and_conflict(tmp_path):
    t, U = _simple()
    t = t + 300.0
    text = "time_s,strain_energy_pJ,pa_time_s\n" + "\n".join(f"{a},{b},300" for a, b in zip(t, U))
    p = _write(tmp_path, text)
    assert read_curve(p).pa_time_s == 300.0
    assert read_curve(p, pa_time_s=300.0).pa_time_s == 300.0
    with pytest.raises(InputError, match="^pa-time:"):
        read_curve(p, pa_time_s=0.0)


def test_nan_rows_dropped_with_warning(tmp_path, caplog):
    t, U = _simple()
    rows = [f"{a},{b}" for a, b in zip(t, U)]
    rows[7] = f"{t[7]},nan"
    rows[9] = f"{t[9]},"
    with caplog.at_level(logging.WARNING):
        c = read_curve(_write(tmp_path, "time_s,strain_energy_pJ\n" + "\n".join(rows)))
    assert len(c) == t.size - 2 and c.dropped_rows == 2
    assert any("NaN" in r.message for r in caplog.records)


def test_long_table_population_mean_std(tmp_path):
    rng = np.random.default_rng(0)
    t, U = _simple()
    rows = ["cell_id,condition,time_s,strain_energy_pJ"]
    cells = {}
    for cond in ("disc", "hazard"):
        for k in range(4):
            vals = U * (1 + 0.1 * rng.standard_normal()) + (0.1 if cond == "hazard" else 0.0)
            cells[(cond, k)] = vals
            rows += [f"{cond}-{k},{cond},{a},{b}" for a, b in zip(t, vals)]
    p = _write(tmp_path, "\n".join(rows))
    with pytest.raises(InputError, match="^condition: .*choose one"):
        read_curve(p)
    c = read_curve(p, condition="disc")
    stack = np.array([cells[("disc", k)] for k in range(4)])
    np.testing.assert_allclose(c.strain_energy_pJ, stack.mean(axis=0))
    np.testing.assert_allclose(c.std_pJ, stack.std(axis=0, ddof=1))
    np.testing.assert_array_equal(c.n, 4)
    assert c.n_cells == 4 and c.condition == "disc"
    with pytest.raises(InputError, match="^condition:"):
        read_curve(p, condition="donut")


def test_long_table_per_cell_onsets_are_aligned(tmp_path):
    t, U = _simple()
    rows = ["cell_id,time_s,strain_energy_pJ,pa_time_s"]
    for k, onset in enumerate((100.0, 250.0)):
        rows += [f"c{k},{a + onset},{b},{onset}" for a, b in zip(t, U)]
    c = read_curve(_write(tmp_path, "\n".join(rows)))
    assert c.pa_time_s == 0.0
    np.testing.assert_allclose(c.time_s, t)
    np.testing.assert_allclose(c.strain_energy_pJ, U)
    assert c.n_cells == 2


@pytest.mark.parametrize(
    "text, field",
    [
        ("", "FILE"),
        ("# only a comment\n", "FILE"),
        ("time_s,strain_energy_pJ\n", "FILE"),
        ("time_s,std_pJ\n0,1\n", "FILE"),
        ("time_min,strain_energy_pJ\n0,1\n", "pa-time"),
        ("time_s,strain_energy_pJ\n-20,1\n-20,1\n-10,1\n0,1\n10,1\n20,1\n30,1\n40,1\n50,1\n", "time_s"),
        ("time_s,strain_energy_pJ\n" + "\n".join(f"{t},1" for t in range(0, 200, 10)), "pa-time"),
        ("time_s,strain_energy_pJ\n" + "\n".join(f"{t},1" for t in range(-200, 30, 10)), "pa-time"),
        ("time_s,strain_energy_pJ\n" + "\n".join(f"{t},{-1 if t == 50 else 1}" for t in range(-50, 200, 10)), "strain_energy_pJ"),
        ("time_s,strain_energy_pJ\n" + "\n".join(f"{t},{5e5}" for t in range(-50, 200, 10)), "strain_energy_pJ"),
        ("time_s,strain_energy_pJ\n" + "\n".join(f"{t},{3e-13}" for t in range(-50, 200, 10)), "strain_energy_pJ"),
        ("time_s,strain_energy_pJ\n" + "\n".join(f"{t * 1000},1" for t in range(-50, 200, 10)), "time_s"),
        ("time_s,strain_energy_pJ\n-10,abc\n" + "\n".join(f"{t},1" for t in range(0, 200, 10)), "strain_energy_pJ"),
        ("time_s,strain_energy_pJ\n-10,1,3\n", "FILE"),
    ],
)
def test_bad_files(tmp_path, text, field):
    p = _write(tmp_path, text)
    with pytest.raises(InputError) as exc:
        read_curve(p)
    msg = str(exc.value)
    if field == "FILE":  # problems of the file as a whole name the file (issue 12: not "DATA")
        field = str(p)
    assert msg.startswith(field + ":"), msg
    assert "\n" not in msg


def test_missing_file_and_folder(tmp_path):
    import re

    with pytest.raises(InputError, match="^" + re.escape(f"{tmp_path / 'nope.csv'}: file not found") + "$"):
        read_curve(tmp_path / "nope.csv")
    with pytest.raises(InputError, match="^" + re.escape(f"{tmp_path}: is a folder, expected a CSV file") + "$"):
        read_curve(tmp_path)


def test_missing_column_lists_what_was_found(tmp_path):
    p = _write(tmp_path, "time_s,energie_fJ\n0,1\n")
    with pytest.raises(InputError, match="columns found: 'time_s', 'energie_fJ'"):
        read_curve(p)


def test_from_arrays_min_frames():
    t = np.arange(-20, 100, 10.0)  # two frames before PA
    with pytest.raises(InputError, match="^pa-time: only 2 frame"):
        curve_from_arrays(t, np.ones_like(t), pa_time_s=0.0)
    c = curve_from_arrays(t, np.ones_like(t), pa_time_s=0.0, min_pre=2)
    assert c.pre.sum() == 2 and c.post.sum() == 10
