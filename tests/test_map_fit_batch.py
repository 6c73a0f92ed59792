"""Many cells' maps on the batch engines (issue 18, item 8): serial and local processes agree."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import Model, build_system, disc, solve_static
from optocell.batch.engine import LocalEngine, SerialEngine
from optocell.batch.maps import ROW_KEYS, fit_map_cells
from optocell.maps.fit import MapFitSettings
from optocell.maps.modelmaps import model_maps, tfm_like
from optocell.tractionmaps import TractionMaps

E_S, NU_S, H_S = 10.0, 0.49, 50.0


def _cell(sigma: float, seed: int, mask: bool = True) -> TractionMaps:
    s = build_system(disc(400.0), Model(lp=4.0), "isotropic", mesh_size_um=1.5)
    m = model_maps(s, solve_static(s, sigma).u, 0.5, margin_um=12.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    meas = tfm_like(m, 4, 6.0, 0.02, np.random.default_rng(seed), E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    return TractionMaps(meas["tx"], meas["ty"], meas["pixel_um"], ux_um=meas["ux"], uy_um=meas["uy"],
                        origin_um=meas["origin_um"], mask=meas["mask"] if mask else None)


@pytest.mark.slow
def test_map_cells_give_the_same_rows_on_every_engine_and_a_bad_cell_does_not_stop_the_others():
    cells = {"a": _cell(2.0, 1), "b": _cell(4.0, 2), "bad": _cell(3.0, 3, mask=False)}
    settings = MapFitSettings(lp_um=4.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    serial = fit_map_cells(cells, settings, SerialEngine(), mesh_size_um=2.0)
    local = fit_map_cells(cells, settings, LocalEngine(2), mesh_size_um=2.0)
    assert [r["cell_id"] for r in serial] == ["a", "b", "bad"]
    assert "mask" in serial[2]["error"] and "mask" in local[2]["error"]
    for r, q in zip(serial[:2], local[:2]):
        assert {k: r[k] for k in ROW_KEYS} == {k: q[k] for k in ROW_KEYS}  # bit for bit
    assert serial[0]["sigma_back_kPa"] == pytest.approx(2.0, rel=0.1)
    assert serial[1]["sigma_back_kPa"] == pytest.approx(4.0, rel=0.1)
