"""Issue 19 item 3 and issue 20 items 7, 18: options that contradict a column name or that the
run would not use are refused in one line (exit 1, nothing written); implausible moduli are
warned with the likely unit slip; names are case-insensitive; typos get one suggestion."""

from __future__ import annotations

import numpy as np
import pytest

from optocell.cli import main

T = np.arange(-120.0, 600.0, 10.0)


def _curve(path, time_col="time_min", scale=1 / 60):
    u = 0.3 + 0.2 * np.exp(-((T - 150) / 120) ** 2) * (T > 0)
    path.write_text(f"{time_col},strain_energy_pJ\n" + "\n".join(f"{t * scale:.10g},{e:.10g}" for t, e in zip(T, u)))
    return path


def _err(capsys, argv):
    code = main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err


@pytest.mark.parametrize("extra, needle", [
    (["--time-unit", "s"], "time: --time-unit 's' contradicts the unit in the column name 'time_min' (min)"),
    (["--energy-unit", "fJ"], "energy: --energy-unit 'fJ' contradicts the unit in the column name "
                              "'strain_energy_pJ' (pJ)"),
    (["--columns", "time_s,strain_energy_pJ"], "--columns: 'time_s' contradicts the file's header 'time_min' "
                                               "(unit min, not s)"),
])
def test_unit_option_contradicting_column_name_is_refused(tmp_path, capsys, extra, needle):
    data = _curve(tmp_path / "c.csv")
    code, err = _err(capsys, ["fit", str(data), "--lp", "4", "--pa-time", "0", "--out", str(tmp_path / "o"), *extra])
    assert code == 1 and len(err) == 1, err
    assert needle in err[0] and "column units contradicted" in err[0]
    assert not (tmp_path / "o").exists()


def test_unit_option_agreeing_with_the_name_is_accepted(tmp_path):
    from optocell.fit.columns import ReadOptions
    from optocell.fit.data import read_curve

    data = _curve(tmp_path / "c.csv")
    c = read_curve(data, pa_time_s=0.0, options=ReadOptions(time_unit="min", energy_unit="pJ"))
    np.testing.assert_allclose(c.time_s, T, rtol=1e-9)


@pytest.mark.parametrize("argv, line", [
    (["static", "--pa-motor", "x"],
     "optocell static: error: --pa-motor (pa_motor): has no effect on static (no photoactivation); use it with "
     "simulate or fit"),
    (["static", "--pattern", "donut", "--arm-width", "3"],
     "optocell static: error: --arm-width (arm_width): has no effect on the donut pattern (it takes: inner_radius)"),
    (["static", "--pattern", "disc", "--size", "45"],
     "optocell static: error: --size: has no effect on the disc pattern (it takes: area only)"),
    (["static", "--pattern", "h", "--area", "2025", "--size", "30"],
     "optocell static: error: --area: give either --area or --size for the h pattern, not both (the size sets "
     "the area)"),
    (["simulate", "--model", "elastic", "--run-in", "100"],
     "optocell simulate: error: --run-in (run_in): has no effect on the elastic model (only fluids, maxwell and "
     "viscous, run in from rest)"),
])
def test_unused_geometry_and_protocol_options_are_refused(tmp_path, capsys, argv, line):
    code, err = _err(capsys, [*argv, "--mesh-size", "3", "--out", str(tmp_path / "o")])
    assert code == 1 and err == [line]
    assert not (tmp_path / "o").exists()


def test_unused_option_with_a_pattern_file(tmp_path, capsys):
    geo = tmp_path / "h.geojson"
    assert main(["pattern", "export", "h", "--size", "45", "--out", str(geo)]) == 0
    capsys.readouterr()
    code, err = _err(capsys, ["static", "--pattern-file", str(geo), "--arm-width", "3", "--mesh-size", "3"])
    assert code == 1 and err == ["optocell static: error: --arm-width (arm_width): has no effect with "
                                 "--pattern-file (the file gives the geometry)"]


def test_pattern_names_are_case_insensitive_and_typos_get_one_suggestion(tmp_path, capsys):
    import json

    assert main(["pattern", "export", "H", "--size", "45", "--out", str(tmp_path / "h.geojson")]) == 0
    capsys.readouterr()
    assert main(["static", "--pattern", "H", "--size", "45", "--mesh-size", "3", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["pattern"] == "h" and abs(d["cell_area_um2"] - 2025) < 1e-6
    code, err = _err(capsys, ["static", "--pattern", "hazrd"])
    assert code == 1 and err[0].endswith("got 'hazrd' (did you mean 'hazard'?)")


def test_unknown_flag_gets_did_you_mean(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fit", "x.csv", "--pa-tme", "3"])
    assert exc.value.code == 1
    assert capsys.readouterr().err.strip() == ("optocell: error: unrecognized arguments: --pa-tme 3 "
                                               "(did you mean --pa-time?)")


def test_toml_typo_gets_one_suggestion_not_every_key(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[simulate]\npatern = "h"\n')
    code, err = _err(capsys, ["simulate", str(cfg)])
    assert code == 1 and len(err) == 1
    assert err[0].endswith("patern: unknown key 'patern' (did you mean 'pattern'?)") and "area_um2" not in err[0]


@pytest.mark.parametrize("value, slip", [("20000", "a value in Pa? (20000 Pa = 20 kPa)"),
                                         ("0.005", "a value in MPa? (0.005 MPa = 5 kPa)")])
def test_implausible_substrate_modulus_is_warned_once(capsys, caplog, value, slip):
    assert main(["analytic", "--E-s", value, "--json"]) == 0
    lines = [r.getMessage() for r in caplog.records if "physiological range" in r.getMessage()]
    assert len(lines) == 1 and slip in lines[0] and "--E-s = " in lines[0], lines
    caplog.clear()
    assert main(["analytic", "--E-s", "20", "--json"]) == 0
    assert not [r for r in caplog.records if "physiological range" in r.getMessage()]
