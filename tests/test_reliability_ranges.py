"""Results outside their trusted range are refined, warned or refused (issue 20 items 8-10).

Small cells at the default mesh (a disc of 10 µm² was -2.4 % off `optocell analytic`), a fit
step coarser than the data (``--dt 5000``), motor tensors beyond the stress range and a fit
that needs stresses beyond it (``--lp 1e4``).
"""

from __future__ import annotations

import json
import logging
import math

import pytest

from optocell import InputError
from optocell.cli import main
from optocell.motor import aic, check_tensor, motor_field
from optocell.patterns import disc


def _json(capsys, argv):
    capsys.readouterr()
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("area", [10.0, 30.0, 100.0])
def test_small_discs_at_the_default_mesh_match_the_closed_form(capsys, area):
    exact = _json(capsys, ["analytic", "--area", str(area), "--json"])["strain_energy_pJ"]
    got = _json(capsys, ["static", "--pattern", "disc", "--motor", "isotropic", "--area", str(area), "--json",
                         "--no-plots"])
    assert abs(got["strain_energy_pJ"] / exact - 1) < 5e-4, (area, got["strain_energy_pJ"], exact)
    assert got["n_dofs"] < 20000  # refining costs ~1e4 DOFs, not more


def test_the_standard_cell_keeps_its_default_mesh():
    from optocell.mesh import plan_mesh

    assert plan_mesh(disc(1000.0), lp_um=4.0)[0] == 0.7
    assert plan_mesh(disc(10.0), lp_um=4.0)[0] == pytest.approx(0.03 * math.sqrt(10.0 / math.pi))


def _curve(path):
    t = [10.0 * i - 100 for i in range(40)]
    path.write_text("time_s,strain_energy_pJ\n" + "".join(
        f"{a},{0.3 + (0.2 * math.exp(-a / 100) if a > 0 else 0)!r}\n" for a in t))
    return path


FIT = ["--area", "500", "--mesh-size", "4", "--model", "elastic", "--profile", "rectangular", "--no-plots"]


def test_fit_dt_far_coarser_than_the_data_is_refused_naming_dt(tmp_path, capsys):
    c = _curve(tmp_path / "c.csv")
    assert main(["fit", str(c), "--lp", "3", *FIT, "--dt", "5000"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("optocell fit: error: --dt: must be at most 10 × the data interval "
                                               "(100 s for 10-s data")


def test_fit_dt_coarser_than_the_data_warns_naming_dt(tmp_path, caplog):
    from optocell.fit import forward as pa

    pa._DT_WARNED.clear()
    with caplog.at_level(logging.WARNING, logger="optocell.fit.forward"):
        pa.check_dt(20.0, [10.0 * i for i in range(40)])
        pa.check_dt(20.0, [10.0 * i for i in range(40)])
    assert caplog.text.count("dt: 20 s is coarser than the data interval 10 s") == 1
    pa.check_dt(1.0, [0.1 * i for i in range(40)])  # the default step is never refused


def test_fit_needing_stresses_beyond_the_range_is_refused_naming_lp(tmp_path, capsys):
    c = _curve(tmp_path / "c.csv")
    assert main(["fit", str(c), "--lp", "1e4", *FIT]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--lp: the fit needs stresses of" in err[0] and "[-1e+06, 1e+06] kPa" in err[0]


@pytest.mark.parametrize("spec, match", [
    ("tensor:0,0,1e-300", r"largest \|N\| must lie in \[1e-06, 1000\]"),
    ("tensor:1e150,1e150,0", r"largest \|N\| must lie in \[1e-06, 1000\].*got 1e\+150"),
    ("aic:-0.999999999", r"aic:A needs A in \(-0.998002, 1\)"),
    ("tensor:1e-3,1e-3,2e-3", r"positive semi-definite"),
])
def test_tensors_beyond_the_stress_range_are_refused(spec, match):
    with pytest.raises(InputError, match=r"^motor: (tensor entries: the |tensor must be |)" + match):
        motor_field(spec, disc(1000.0))


def test_indefinite_tensor_is_found_without_underflow():
    with pytest.raises(InputError, match="positive semi-definite"):
        check_tensor([[0.0, 1.0], [1.0, 0.0]])
    assert aic(-0.998).tolist()[1][1] == pytest.approx(999.0)
    check_tensor([[1e-6, 0.0], [0.0, 0.0]])  # the edges of the range are accepted
    check_tensor([[1e3, 0.0], [0.0, 1e3]])
