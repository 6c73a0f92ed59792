"""Image masks with every output (issue 11): static --out for the sample masks and for
non-disc masks (H, ring with its hole kept)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from optocell.cli import main

pytest.importorskip("skimage")

FILES = ["fields.xdmf", "mesh.msh", "radial.csv", "static.png", "summary.json"]


def _static_out(tmp_path, mask, px, name):
    out = tmp_path / f"out_{name}"
    code = main(["static", "--pattern-image", str(mask), "--pixel-size", str(px), "--mesh-size", "1.5",
                 "--lp", "4", "--sigma-back", "4", "--out", str(out), "--json"])
    assert code == 0
    assert sorted(p.name for p in out.iterdir() if p.name != ".optocell-manifest.json") == FILES
    return out, json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def samples(tmp_path_factory):
    """The three masks of ``optocell analyze samples`` (made as write_samples makes them,
    without its slow fibre images)."""
    from optocell.analysis import samples as S
    from optocell.imagefiles import write_image
    from optocell.pixelgrid import PixelGrid

    d = tmp_path_factory.mktemp("samples")
    write_image(d / "actin_mask.png", S.disc_mask((256, 256), 110.0))
    write_image(d / "cell_mask.png", S.vinculin_image()[1])
    X, Y = PixelGrid((161, 161), 0.5).pixel_centres()
    write_image(d / "disc_mask.png", X**2 + Y**2 <= 1000.0 / math.pi)
    return d


@pytest.mark.parametrize("mask, px", [("disc_mask.png", 0.5), ("cell_mask.png", 0.5), ("actin_mask.png", 0.25)])
def test_sample_masks_write_every_file(tmp_path, samples, capsys, mask, px):
    out, d = _static_out(tmp_path, samples / mask, px, mask)
    capsys.readouterr()
    from optocell import analytic
    from optocell.imagefiles import read_image

    # the adhesive area is the mask's pixel count (the outline follows the pixel edges)
    n_px = np.count_nonzero(read_image(samples / mask) > 0)
    assert d["adhesive_area_um2"] == pytest.approx(n_px * px * px, rel=5e-3)
    # the three masks are (pixelated) discs and the motor of a mask is isotropic: U_s is the
    # closed form of the disc (Eq. 11) of that area, to the staircase of the outline (half a pixel)
    assert d["motor"] == "isotropic"
    exact = analytic.strain_energy_pJ(math.sqrt(d["cell_area_um2"] / math.pi), 4.0, 4.0)
    assert d["strain_energy_pJ"] == pytest.approx(exact, rel=1e-2)
    head = (out / "radial.csv").read_text().splitlines()[0].split(",")
    assert head[:1] == ["r_um"] and "ux_um" in head


def _write(tmp_path, name, mask):
    from optocell.imagefiles import write_image

    p = tmp_path / name
    write_image(p, (mask * 255).astype(np.uint8))
    return p


def test_h_mask_writes_every_file_and_profiles_along_rays(tmp_path, capsys):
    px, n = 0.25, 200
    yy, xx = np.mgrid[0:n, 0:n]
    x, y = (xx - (n - 1) / 2) * px, ((n - 1) / 2 - yy) * px
    inside = (np.abs(x) <= 22.5) & (np.abs(y) <= 22.5)
    h = inside & ((np.abs(x) >= 17.5) | (np.abs(y) <= 2.5))
    out, d = _static_out(tmp_path, _write(tmp_path, "h.png", h), px, "h")
    capsys.readouterr()
    assert d["adhesive_area_um2"] == pytest.approx(625.0, rel=0.03)
    rows = np.loadtxt(out / "radial.csv", delimiter=",", skiprows=1)
    assert rows[-1, 0] == pytest.approx(22.5, abs=0.5)  # the +x ray ends at the outline


def test_ring_mask_keeps_its_hole(tmp_path, capsys):
    from optocell.maskgeometry import mask_pattern

    px, n = 0.25, 200
    yy, xx = np.mgrid[0:n, 0:n]
    r = np.hypot(xx - (n - 1) / 2, yy - (n - 1) / 2) * px
    ring = (r <= 20.0) & (r >= 14.0)
    p = mask_pattern(ring, px)
    exact = math.pi * (20.0**2 - 14.0**2)
    assert p.param("adhesive_area_um2") == pytest.approx(exact, rel=0.02)
    assert p.cell_area_um2 == pytest.approx(math.pi * 400.0, rel=0.02)
    assert not p.is_adhesive(np.zeros((2, 1)))[0] and p.in_cell(np.zeros((2, 1)))[0]
    out, d = _static_out(tmp_path, _write(tmp_path, "ring.png", ring), px, "ring")
    capsys.readouterr()
    assert d["adhesive_area_um2"] == pytest.approx(exact, rel=0.02)


def test_bad_pattern_file_exit_1_nothing_written(tmp_path, capsys):
    bad = tmp_path / "bow.geojson"
    bad.write_text(json.dumps({"type": "FeatureCollection", "features": [{"type": "Feature", "properties": {"role": "adhesive"},
        "geometry": {"type": "Polygon", "coordinates": [[[0, 0], [10, 10], [10, 0], [0, 10], [0, 0]]]}}]}))
    out = tmp_path / "out"
    from optocell.errors import InputError
    from optocell.specs.build import build_pattern

    with pytest.raises(InputError) as e:
        build_pattern({"pattern_file": str(bad)})
    assert str(e.value).startswith("pattern_file: ")  # the library names the field; the CLI adds the flag
    code = main(["static", "--pattern-file", str(bad), "--mesh-size", "1.5", "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1, err
    assert err[0].startswith("optocell static: error: --pattern-file") and "invalid" in err[0], err
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["bow.geojson"]
