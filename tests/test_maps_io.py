"""Map readers and writers (issue 18): every format round trips, units and axes are converted
and recorded, bad files are one line naming the file or the field."""

from __future__ import annotations

import numpy as np
import pytest

from optocell import InputError
from optocell.io.maps import detect_format, read_maps, write_maps
from optocell.maps.masks import apply_mask, mask_on_grid
from optocell.tractionmaps import TractionMaps


def _maps(frames=3, shape=(5, 7), displacement=True, times=True, seed=1):
    rng = np.random.default_rng(seed)
    a = [rng.standard_normal((frames,) + shape) for _ in range(4)]
    a[0][0, 1, 2] = a[1][0, 1, 2] = np.nan  # a hole
    if displacement:
        a[2][0, 1, 2] = a[3][0, 1, 2] = np.nan
    return TractionMaps(tx_kPa=a[0], ty_kPa=a[1], ux_um=a[2] if displacement else None,
                        uy_um=a[3] if displacement else None, pixel_um=0.8, origin_um=(-2.4, 1.6),
                        times_s=np.arange(frames) * 5.0 if times else None)


def _same(a, b):
    for k in ("tx_kPa", "ty_kPa", "ux_um", "uy_um"):
        x, y = getattr(a, k), getattr(b, k)
        assert (x is None) == (y is None), k
        if x is not None:
            np.testing.assert_allclose(y, x, rtol=1e-12, atol=1e-15, equal_nan=True)
    assert b.pixel_um == pytest.approx(a.pixel_um, rel=1e-12)
    np.testing.assert_allclose(b.xy_um(), a.xy_um(), atol=1e-12)


@pytest.mark.parametrize("fmt, name, kw", [
    ("npz", "m.npz", {}), ("npy", "s_", {}), ("tiff", "t_", {}), ("csv", "m.csv", {}), ("mat", "m.mat", {}),
    ("pytfm", "py", {"map_pixel_um": 0.8, "bead_pixel_um": 0.8})])
def test_every_format_round_trips(tmp_path, fmt, name, kw):
    m = _maps()
    written = write_maps(m, tmp_path / name, fmt)
    assert all(p.exists() for p in written)
    back = read_maps(tmp_path / name, **kw)
    _same(m, back)
    assert back.record["format"] == fmt and len(back.record["files"]) >= 1
    assert all(len(f["sha256"]) == 64 for f in back.record["files"])
    if fmt in ("npz", "npy", "tiff", "csv"):  # formats that keep the times
        np.testing.assert_allclose(back.times_s, m.times_s)
    if fmt == "npz":  # the mask and the record travel with optocell's npz
        mask = np.zeros(m.shape, bool)
        mask[1:4, 2:6] = True
        write_maps(m.with_mask(mask, {"path": "cell.png"}), tmp_path / "k.npz", "npz")
        k = read_maps(tmp_path / "k.npz")
        assert np.array_equal(k.mask, mask) and k.record["source_record"]["mask"] == {"path": "cell.png"}
    only_t = _maps(frames=1, displacement=False, times=False)
    write_maps(only_t, tmp_path / f"b{name}", fmt)
    _same(only_t, read_maps(tmp_path / f"b{name}", map_pixel_um=0.8) if fmt == "pytfm" else
          read_maps(tmp_path / f"b{name}"))


def test_pytfm_units_and_image_axes(tmp_path):
    """pyTFM writes Pa and bead-image pixels, y along increasing row: kPa, µm, y up."""
    tx = np.array([[100.0, 0.0], [0.0, 0.0]])
    ty = np.array([[0.0, 50.0], [0.0, 0.0]])  # pointing down the image (to larger rows)
    np.save(tmp_path / "04tx.npy", tx)
    np.save(tmp_path / "04ty.npy", ty)
    np.save(tmp_path / "04u.npy", np.full((2, 2), 2.0))
    np.save(tmp_path / "04v.npy", np.full((2, 2), 3.0))
    m = read_maps(tmp_path / "04", map_pixel_um=5.0, bead_pixel_um=0.25)
    assert m.tx_kPa[0, 0, 0] == 0.1 and m.ty_kPa[0, 0, 1] == -0.05  # y up
    assert np.all(m.ux_um == 0.5) and np.all(m.uy_um == -0.75)
    X, Y = m.xy_um()
    assert (X[0, 0], Y[0, 0], X[1, 1], Y[1, 1]) == (-2.5, 2.5, 2.5, -2.5)  # centred, y up
    assert detect_format(tmp_path / "04") == "pytfm" and detect_format(tmp_path / "04tx.npy") == "pytfm"
    assert read_maps(tmp_path / "04tx.npy", map_pixel_um=5.0, bead_pixel_um=0.25).n_frames == 1
    assert read_maps(tmp_path, map_pixel_um=5.0, bead_pixel_um=0.25).frames.tolist() == [4]  # a folder: a stack
    conv = " | ".join(m.record["conversions"])
    assert "Pa -> kPa (x 0.001)" in conv and "px -> um (x 0.25)" in conv and "negated" in conv


def test_stacks_with_cells_and_multipage_tiff(tmp_path):
    import tifffile

    rng = np.random.default_rng(0)
    T = rng.standard_normal((4, 5, 3, 2))  # (y, x, t, cell)
    np.savez(tmp_path / "s.npz", Tx=T, Ty=-T, Dx=T * 2, Dy=T)
    with pytest.raises(InputError, match=r"^cell: .*s.npz holds 2 cells .* choose one with `cell` 0..1$"):
        read_maps(tmp_path / "s.npz", map_pixel_um=1, traction_unit="Pa", displacement_unit="um")
    m = read_maps(tmp_path / "s.npz", map_pixel_um=1, traction_unit="Pa", displacement_unit="m", cell=1,
                  frame_interval_s=10)
    assert m.n_frames == 3 and m.shape == (4, 5)
    np.testing.assert_allclose(m.tx_kPa[2], T[:, :, 2, 1] * 1e-3)
    np.testing.assert_allclose(m.ux_um[2], T[:, :, 2, 1] * 2e6)
    assert m.times_s.tolist() == [0.0, 10.0, 20.0]
    pages = rng.standard_normal((3, 4, 5)).astype(np.float32)  # a plain multi-page TIFF: pages are frames
    tifffile.imwrite(tmp_path / "Tx.tif", pages, metadata=None, photometric="minisblack")
    tifffile.imwrite(tmp_path / "Ty.tif", pages, metadata=None, photometric="minisblack")
    m = read_maps(tmp_path / "Tx.tif", map_pixel_um=2, traction_unit="kPa")
    assert m.n_frames == 3 and np.allclose(m.tx_kPa, pages) and np.allclose(m.ty_kPa, -pages)
    assert read_maps(tmp_path, map_pixel_um=2, traction_unit="kPa").n_frames == 3  # the folder


def test_long_csv_units_in_the_names(tmp_path):
    p = tmp_path / "m.csv"
    rows = ["x [um],y [um],Tx (Pa),Ty (Pa),ux_px,uy_px,time_min"]
    for t in (0, 1):
        for x in (0.0, 2.0, 4.0):
            for y in (0.0, 2.0):
                rows.append(f"{x},{y},{100 * (t + 1)},{x},1,2,{t}")
    p.write_text("\n".join(rows) + "\n")
    with pytest.raises(InputError, match=r"^bead_pixel_um: the displacement in .*m.csv is in bead-image pixels"):
        read_maps(p)
    m = read_maps(p, bead_pixel_um=0.5)
    assert m.shape == (2, 3) and m.n_frames == 2 and m.times_s.tolist() == [0.0, 60.0]
    assert np.allclose(m.tx_kPa[1], 0.2) and np.allclose(m.ux_um, 0.5) and np.allclose(m.uy_um, 1.0)
    X, Y = m.xy_um()
    assert Y[0, 0] == 2.0 and X[0, 2] == 4.0  # the largest y in row 0
    np.testing.assert_allclose(m.ty_kPa[0], X * 1e-3)  # the CSV's components as written
    bad = tmp_path / "b.csv"
    bad.write_text("x,y_um,tx_Pa,ty_N\n0,0,1,1\n")
    with pytest.raises(InputError) as exc:
        read_maps(bad)
    assert str(exc.value).startswith(f"{bad}: column 'x' carries no unit (e.g. x_um); column 'ty_N': unknown unit 'N'")
    frames = tmp_path / "f.csv"
    frames.write_text("x_um,y_um,tx_kPa,ty_kPa,frame\n0,0,1,1,3\n1,0,1,1,3\n0,0,2,2,7\n1,0,2,2,7\n")
    m = read_maps(frames, frame_interval_s=2.0)
    assert m.frames.tolist() == [3, 7] and m.times_s.tolist() == [6.0, 14.0] and m.pixel_um == 1.0


def _v73(path, frames):
    """A MATLAB v7.3 (HDF5) file laid out as MATLAB writes a 1 x n struct array TFM_results."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as f:
        refs = f.create_group("#refs#")
        g = f.create_group("TFM_results")
        for field in ("pos", "traction", "displacement"):
            ds = [refs.create_dataset(f"{field}{i}", data=fr[field].T) for i, fr in enumerate(frames)]
            g.create_dataset(field, data=np.array([[d.ref] for d in ds], dtype=h5py.ref_dtype))
        s = f.create_group("TFM_settings")
        s.create_dataset("micrometer_per_pix", data=np.array([[0.5]]))
        s.create_dataset("young", data=np.array([[10000.0]]))
    with open(path, "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, created by a test".ljust(116, b" "))


def test_easy_to_use_tfm_mat_v5_and_v73(tmp_path):
    m = _maps(frames=2, times=False)
    write_maps(m, tmp_path / "r.mat", "mat", bead_pixel_um=0.4)
    back = read_maps(tmp_path / "r.mat")
    _same(m, back)
    assert back.record["tfm_settings"]["micrometer_per_pix"] == 0.4 and back.frames.tolist() == [1, 2]
    import scipy.io

    raw = scipy.io.loadmat(tmp_path / "r.mat", squeeze_me=True, struct_as_record=False)["TFM_results"]
    frames = [{"pos": r.pos, "traction": r.traction, "displacement": r.displacement} for r in raw]
    _v73(tmp_path / "r73.mat", frames)
    b73 = read_maps(tmp_path / "r73.mat", bead_pixel_um=0.4)
    _same(m, b73)
    assert b73.record["format"] == "mat (v7.3, HDF5)"


@pytest.mark.parametrize("setup, expected", [
    (lambda d: (d / "x.txt2").write_text("1"), "unknown map format '.txt2'"),
    (lambda d: None, "no such file, and no pyTFM output"),
    (lambda d: np.savez(d / "x.npz", Tx=np.ones((2, 2))), "no array Ty (found: tx)"),
    (lambda d: np.savez(d / "x.npz", Tx=np.ones((2, 2)), Ty=np.ones((2, 3))), "the arrays differ in shape"),
    (lambda d: np.savez(d / "x.npz", Tx=np.ones((2, 2)), Ty=np.ones((2, 2)), Dx=np.ones((2, 2))),
     "Dx and Dy go together"),
    (lambda d: (d / "x.csv").write_text("x_um,y_um,tx_Pa,ty_Pa\n0,0,1,1\n1.5,0,1,1\n1,0,1,1\n"),
     "the points are not on a regular grid"),
])
def test_bad_files_are_one_line(tmp_path, setup, expected):
    setup(tmp_path)
    name = {0: "x.txt2", 1: "nothing", 5: "x.csv"}
    target = next((tmp_path / n for n in ("x.txt2", "x.npz", "x.csv") if (tmp_path / n).exists()), tmp_path / "nothing")
    with pytest.raises(InputError) as exc:
        read_maps(target, map_pixel_um=1, traction_unit="kPa", displacement_unit="um")
    assert expected in str(exc.value) and "\n" not in str(exc.value) and name


def test_masks_resampled_by_area_and_holes_filled(tmp_path):
    from optocell.imagefiles import write_image

    fine = np.zeros((40, 60), bool)  # 4 mask pixels per map pixel on a 10 x 15 grid
    fine[8:32, 12:48] = True
    fine[16:24, 28:36] = False  # a hole of 2 x 2 map pixels
    g, note = mask_on_grid(fine, (10, 15))
    assert g.sum() == 6 * 9 and g[2:8, 3:12].all() and note["holes_filled_px"] >= 1
    with pytest.raises(InputError, match=r"^mask: the mask is 40x60 pixels, the map grid 10x10; the aspect ratios"):
        mask_on_grid(fine, (10, 10))
    maps = _maps(frames=1, shape=(10, 15))
    write_image(tmp_path / "m.png", fine)
    masked = apply_mask(maps, tmp_path / "m.png")
    assert masked.record["mask"]["area_um2"] == pytest.approx(54 * 0.64) and masked.mask.sum() == 54
    np.save(tmp_path / "e.npy", np.zeros((10, 15)))
    with pytest.raises(InputError, match=r"^mask: mask '.*e.npy' is empty"):
        apply_mask(maps, tmp_path / "e.npy")


def test_fuzz_csv_and_npz_maps_are_read_or_refused_in_one_line(tmp_path):
    """Random tables and arrays: read_maps returns maps or raises one InputError line, nothing else."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    names = st.sampled_from(["x_um", "y_um", "tx_Pa", "ty_Pa", "ux_um", "uy_px", "frame", "time_s", "x", "Tx (kPa)",
                             "ty [N]", "foo", "y_m", "time_min"])
    cells = st.one_of(st.integers(-3, 3).map(str), st.sampled_from(["", "nan", "inf", "x", "1e309", "0.5"]))

    @settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
    @given(st.lists(names, min_size=1, max_size=7), st.integers(0, 12), st.data())
    def csv_case(header, n, data):
        rows = [",".join(data.draw(cells) for _ in header) for _ in range(n)]
        p = tmp_path / "f.csv"
        p.write_text(",".join(header) + "\n" + "\n".join(rows) + "\n")
        _read_or_refuse(p, bead_pixel_um=0.5)

    arrays = st.sampled_from([np.ones((3, 4)), np.full((3, 4), np.nan), np.ones((3, 4, 2)), np.ones((2, 2, 2, 2)),
                              np.array([[np.inf, 1.0], [1.0, 1.0]]), np.ones(5), np.zeros((0, 3))])

    @settings(max_examples=40, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
    @given(st.dictionaries(st.sampled_from(["Tx", "Ty", "Dx", "Dy", "tx", "mask"]), arrays, max_size=4))
    def npz_case(content):
        p = tmp_path / "f.npz"
        np.savez(p, **content)
        _read_or_refuse(p, map_pixel_um=1.0, traction_unit="Pa", displacement_unit="um")

    csv_case()
    npz_case()


def _read_or_refuse(path, **kw):
    try:
        m = read_maps(path, **kw)
    except InputError as exc:
        assert "\n" not in str(exc) and str(exc)
        return
    assert isinstance(m, TractionMaps) and m.valid.any()
