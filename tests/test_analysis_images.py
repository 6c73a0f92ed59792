"""Batch image analyses over a manifest (Fig. S1d-e)."""

import json

import numpy as np
import pytest
from scipy import stats

pytest.importorskip("skimage")

from optocell.analysis.images import analyze_images, read_manifest
from optocell.analysis.samples import disc_mask, fibre_image, write_cell_set
from optocell.cli import main
from optocell.errors import InputError
from optocell.imagefiles import write_image


@pytest.fixture(scope="module")
def cellset(tmp_path_factory):
    d = tmp_path_factory.mktemp("cellset")
    truth = write_cell_set(d, n_cells=3, shape=(96, 96))
    return d, truth


def test_actin_set_anova_matches_scipy(cellset):
    d, truth = cellset
    res = analyze_images(read_manifest(d / "actin_manifest.csv"), "actin")
    assert res.conditions == ["disc", "donut", "hazard"]
    g = res.groups()
    F, p = stats.f_oneway(*g.values())
    assert res.anova["F"] == F and res.anova["p"] == p
    # hazard (κ = 1.5) is less ordered than disc/donut (κ = 6)
    assert g["hazard"].mean() < g["disc"].mean() - 0.1
    pairs = {(t["a"], t["b"]): t["p"] for t in res.tukey}
    assert pairs[("disc", "hazard")] < 0.01
    for r in res.rows:
        assert abs((r["mean_angle_deg"] - 90 + 90) % 180 - 90) < 8


def test_adhesion_set(cellset):
    d, _ = cellset
    res = analyze_images(read_manifest(d / "vinculin_manifest.csv"), "adhesion", pixel_size_um=0.2)
    assert res.metric == "area_um2"
    assert all(r["area_um2"] > 0 for r in res.rows)
    assert "area_mean_um2" in res.summary["disc"]
    assert len(res.tukey) == 3


def test_manifest_errors(tmp_path):
    write_image(tmp_path / "a.tif", (fibre_image((32, 32), 0.0, n_fibres=20) * 1000).astype(np.uint16))
    write_image(tmp_path / "m.png", disc_mask((40, 40), 10))
    (tmp_path / "m1.csv").write_text("cell_id,condition\n1,a\n")
    with pytest.raises(InputError, match="missing column"):
        read_manifest(tmp_path / "m1.csv")
    (tmp_path / "m2.csv").write_text("cell_id,condition,image,mask\n1,a,a.tif,m.png\n")
    with pytest.raises(InputError, match="sizes must match"):
        analyze_images(read_manifest(tmp_path / "m2.csv"), "actin")
    (tmp_path / "m3.csv").write_text("cell_id,condition,image\n1,a,a.tif\n")
    with pytest.raises(InputError, match="needs a mask"):
        analyze_images(read_manifest(tmp_path / "m3.csv"), "adhesion")
    with pytest.raises(InputError, match="metric"):
        analyze_images(read_manifest(tmp_path / "m3.csv"), "actin", metric="area_um2")
    (tmp_path / "m4.csv").write_text("cell_id,condition,image\n1,a,a.tif\n1,a,a.tif\n")
    with pytest.raises(InputError, match="twice"):
        read_manifest(tmp_path / "m4.csv")


def test_images_cli(cellset, tmp_path, capsys):
    d, _ = cellset
    capsys.readouterr()
    assert main(["analyze", "images", str(d / "actin_manifest.csv"), "--kind", "actin", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert {"cells", "anova", "tukey"} <= set(out) and {"F", "p"} <= set(out["anova"])
    assert {p.name for p in tmp_path.iterdir() if p.name != ".optocell-manifest.json"} == {"actin_cells.csv", "actin_stats.json", "actin_order_parameter.png"}
    bad = tmp_path / "bad"
    (d / "bad_manifest.csv").write_text("cell_id,condition,image\n1,a,cells/missing.tif\n")
    assert main(["analyze", "images", str(d / "bad_manifest.csv"), "--kind", "actin", "--out", str(bad)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "missing.tif" in err[0]
    assert not bad.exists()
