"""``optocell map info|energy|synth`` end to end (issue 18): the shipped pyTFM example, the
maps → energy.csv → ``optocell fit`` pipeline, bad input (one line, exit 1, nothing written) and
``map synth`` written and read back in every format."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from optocell import tfm
from optocell.cli import main
from optocell.io.maps import read_maps, write_maps
from optocell.tractionmaps import TractionMaps

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "data" / "pytfm_example"
PYTFM = [str(EXAMPLE / "01"), "--map-pixel-size", "2", "--bead-pixel-size", "0.5"]


def _run(capsys, argv):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _ring(n=24, pixel=2.0, R=12.0, w=3.0, t0=0.5, E=10.0, nu=0.49, h=None, frames=1):
    c = (np.arange(n) - (n - 1) / 2) * pixel
    X, Y = np.meshgrid(c, c[::-1])
    r = np.hypot(X, Y)
    mag = -t0 * np.exp(-((r - R) ** 2) / (2 * w * w))
    tx, ty = mag * X / r, mag * Y / r
    ux, uy = tfm.forward_displacement(tx, ty, pixel, E, nu, h, y_up=True)
    rep = lambda a: np.repeat(a[None], frames, axis=0)
    return TractionMaps(tx_kPa=rep(tx), ty_kPa=rep(ty), ux_um=rep(ux), uy_um=rep(uy), pixel_um=pixel)


def test_info_and_energy_of_the_shipped_pytfm_example(capsys):
    code, out, err = _run(capsys, ["map", "info", *PYTFM, "--mask", str(EXAMPLE / "mask.png"), "--json"])
    assert code == 0, err
    info = json.loads(out)
    assert info["format"] == "pytfm" and info["grid_shape"] == [48, 48] and info["pixel_um"] == 2.0
    assert info["has_displacement"] and info["nan_fraction"] == 0.0
    assert info["mask"]["file_shape"] == [192, 192] and "resampled" in info["mask"]
    assert abs(info["mask_area_um2"] - np.pi * 25**2) < 0.03 * np.pi * 25**2  # the 25-µm disc, on a 2-µm grid
    assert [f["path"].rsplit("/", 1)[1] for f in info["files"]] == ["01tx.npy", "01ty.npy", "01u.npy", "01v.npy"]
    assert any("Pa -> kPa" in c for c in info["conversions"]) and any("px -> um (x 0.5)" in c for c in info["conversions"])
    # the done-when command of issue 18 (--displacement-unit px is pyTFM's unit)
    code, out, err = _run(capsys, ["map", "energy", *PYTFM, "--displacement-unit", "px", "--mask",
                                   str(EXAMPLE / "mask.png"), "--json"])
    assert code == 0, err
    res = json.loads(out)
    maps = read_maps(EXAMPLE / "01", map_pixel_um=2, bead_pixel_um=0.5)
    from optocell.maps.masks import apply_mask

    mask = apply_mask(maps, EXAMPLE / "mask.png").mask
    hand = 0.5 * np.sum((maps.tx_kPa[0] * maps.ux_um[0] + maps.ty_kPa[0] * maps.uy_um[0])[mask]) * 4.0 * 1e-3
    assert res["strain_energy_pJ"] == pytest.approx(hand, rel=1e-12)
    closed = 2 * np.pi * 0.5 * 3.0 * np.sqrt(2 * np.pi) * 15.0  # the ring's ∫|T| dA [nN]
    assert res["contractility_nN"] == pytest.approx(closed, rel=0.01)
    assert res["energy_from"] == "measured displacement"


@pytest.fixture(scope="module")
def curve_and_trace():
    from test_fit_helpers import real_trace, synthetic_curve
    from optocell.activation import DoubleSigmoid

    trace = real_trace(mesh_size_um=3.0, area_um2=500.0)
    curve, _ = synthetic_curve(trace, "kelvin-voigt", DoubleSigmoid(1.8, 79.0, 416.0, 33.0, 60.0), 2.23, seed=4,
                               every=20.0, noise=0.01, with_std=False)
    return curve


def test_a_stack_goes_from_maps_to_a_pa_fit(capsys, tmp_path, curve_and_trace):
    """Maps whose energy follows a simulated PA curve → map energy --out → optocell fit reads
    energy.csv as it is and recovers σ_back."""
    curve = curve_and_trace
    base = _ring(n=16, frames=1)
    u0 = 0.5 * np.sum(base.tx_kPa * base.ux_um + base.ty_kPa * base.uy_um) * 4.0 * 1e-3
    scale = np.sqrt(np.asarray(curve.strain_energy_pJ) / u0)[:, None, None]
    stack = TractionMaps(tx_kPa=base.tx_kPa * scale, ty_kPa=base.ty_kPa * scale, ux_um=base.ux_um * scale,
                         uy_um=base.uy_um * scale, pixel_um=2.0, times_s=np.asarray(curve.time_s))
    write_maps(stack, tmp_path / "stack.npz", "npz")
    out = tmp_path / "energy"
    code, text, err = _run(capsys, ["map", "energy", str(tmp_path / "stack.npz"), "--out", str(out), "--json"])
    assert code == 0, err
    header = (out / "energy.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["time_s", "strain_energy_pJ"] and "contractility_nN" in header
    rec = json.loads((out / "energy.json").read_text())
    assert rec["command_line"][:3] == ["optocell", "map", "energy"] and rec["inputs"]["files"][0]["sha256"]
    np.testing.assert_allclose([f["strain_energy_pJ"] for f in rec["frames"]], curve.strain_energy_pJ, rtol=1e-9)
    code, text, err = _run(capsys, ["fit", str(out / "energy.csv"), "--pattern", "disc", "--area", "500", "--motor",
                                    "y", "--model", "kelvin-voigt", "--profile", "double-sigmoid", "--mesh-size", "3",
                                    "--lp", "2.65", "--pa-time", "0", "--json"])
    assert code == 0, err
    fit = json.loads(text)
    assert abs(fit["sigma_back_kPa"] - 2.23) < 0.05, fit["sigma_back_kPa"]


def _bad(tmp_path):
    """Files for the bad-input checks."""
    d = tmp_path / "bad"
    d.mkdir()
    np.save(d / "01tx.npy", np.zeros((4, 5)))
    np.save(d / "01ty.npy", np.zeros((4, 6)))  # mismatched
    np.save(d / "02tx.npy", np.full((4, 5), np.nan))
    np.save(d / "02ty.npy", np.full((4, 5), np.nan))  # NaN only
    np.save(d / "03tx.npy", np.ones((4, 5)))  # 03ty.npy missing
    np.save(d / "04tx.npy", np.ones((4, 5)))
    np.save(d / "04ty.npy", np.ones((4, 5)))
    np.save(d / "04u.npy", np.ones((4, 5)))
    np.save(d / "04v.npy", np.ones((4, 5)))
    np.savez(d / "stack.npz", Tx=np.ones((4, 5)), Ty=np.ones((4, 5)))
    mask = np.zeros((4, 5))
    np.save(d / "outside.npy", np.pad(np.ones((2, 2)), ((0, 0), (0, 18))))  # 2 x 20: not the map's field of view
    m = np.ones((4, 5))
    m[:, :] = np.nan
    m[0, 0] = 1.0
    np.save(d / "05tx.npy", m)
    np.save(d / "05ty.npy", m)
    corner = np.zeros((4, 5))
    corner[3, 4] = 1
    np.save(d / "corner.npy", corner)
    return d, mask


@pytest.mark.parametrize("case, expected", [
    (["01", "--map-pixel-size", "1"], "the arrays differ in shape: tx (1, 4, 5), ty (1, 4, 6)"),
    (["02", "--map-pixel-size", "1"], "the map holds no finite traction (NaN only)"),
    (["03", "--map-pixel-size", "1"], "03ty.npy: missing file of the pyTFM prefix"),
    (["04", "--map-pixel-size", "1"], "--bead-pixel-size (bead_pixel_size): the displacement in pyTFM prefix"),
    (["04"], "--map-pixel-size (map_pixel_size): pyTFM prefix"),
    (["stack.npz", "--map-pixel-size", "1"], "does not say the traction unit; give --traction-unit Pa or kPa"),
    (["stack.npz", "--map-pixel-size", "1", "--traction-unit", "N"],
     "--traction-unit (traction_unit): must be one of Pa, kPa, got 'N'"),
    (["04", "--map-pixel-size", "1", "--bead-pixel-size", "1", "--mask", "outside.npy"], "the aspect ratios differ"),
    (["05", "--map-pixel-size", "1", "--mask", "corner.npy"], "lies outside the map's data"),
])
def test_bad_input_is_one_line_exit_1_and_writes_nothing(capsys, tmp_path, case, expected):
    d, _ = _bad(tmp_path)
    path, *opts = case
    opts = [str(d / o) if o.endswith(".npy") else o for o in opts]
    out = tmp_path / "out"
    code, text, err = _run(capsys, ["map", "energy", str(d / path), *opts, "--out", str(out)])
    assert code == 1, (text, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("optocell map: error: ") and expected in lines[0], lines
    assert "Traceback" not in err and not out.exists()


def test_synth_bad_input_writes_nothing(capsys, tmp_path):
    write_maps(_ring(n=8), tmp_path / "model.npz", "npz")
    out = tmp_path / "syn.npz"
    code, text, err = _run(capsys, ["map", "synth", str(tmp_path / "model.npz"), "--out", str(out)])
    assert code == 1 and err.strip().splitlines() == [
        "optocell map: error: --E-s (E_s): map synth inverts the noisy displacement by FTTC; give the substrate's "
        "--E-s [kPa] (and --nu-s, --h-s)"]
    code, text, err = _run(capsys, ["map", "synth", str(tmp_path / "model.npz"), "--E-s", "5", "--noise", "-1",
                                    "--out", str(out)])
    assert code == 1 and "--noise: " in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.glob("syn*"))


def test_synth_never_replaces_an_existing_file_without_overwrite(capsys, tmp_path):
    """Issue 20 item 3: a user's file of the --out name is refused (one line, untouched, nothing
    else written); --overwrite replaces it."""
    write_maps(_ring(n=8), tmp_path / "model.npz", "npz")
    out = tmp_path / "mine.npz"
    out.write_text("user data")
    argv = ["map", "synth", str(tmp_path / "model.npz"), "--E-s", "5", "--out", str(out)]
    code, text, err = _run(capsys, argv)
    assert code == 1 and err.strip().splitlines() == [
        f"optocell map: error: --out: {out} exists; pass --overwrite to replace it, or choose another name"]
    assert out.read_text() == "user data" and sorted(p.name for p in tmp_path.iterdir()) == ["mine.npz", "model.npz"]
    code, text, err = _run(capsys, argv + ["--overwrite"])
    assert code == 0, err
    assert read_maps(out).n_frames == 1 and (tmp_path / "mine.npz.synth.json").is_file()


@pytest.mark.parametrize("fmt, name", [("npz", "s.npz"), ("csv", "s.csv"), ("mat", "s.mat"), ("tiff", "s.tif"),
                                       ("npy", "s.npy"), ("pytfm", "s01")])
def test_synth_writes_every_format_and_reads_back_the_same_numbers(capsys, tmp_path, fmt, name):
    model = _ring(n=20, frames=2)
    model = TractionMaps(tx_kPa=model.tx_kPa, ty_kPa=model.ty_kPa, pixel_um=2.0, times_s=np.array([0.0, 30.0]))
    write_maps(model, tmp_path / "model.npz", "npz")
    out = tmp_path / "syn" / name
    argv = ["map", "synth", str(tmp_path / "model.npz"), "--noise", "0.02", "--tikhonov", "0.5", "--E-s", "10",
            "--nu-s", "0.49", "--seed", "3", "--out", str(out), "--format", fmt, "--json"]
    code, text, err = _run(capsys, argv)
    assert code == 0, err
    res = json.loads(text)
    assert res["rms_traction_error_kPa"][0] < 0.1  # 2 % noise, λ = 0.5: a fifth of the 0.5-kPa peak
    written = [Path(p) for p in res["out"]]
    side = json.loads(written[-1].read_text())
    assert side["command_line"][:2] == ["optocell", "map"] and side["noise"] == 0.02
    # the reference: the same synthesis in the library, then read back what the CLI wrote
    from optocell.cli.map import synthesise

    ref, _ = synthesise(model, noise=0.02, tikhonov=0.5, E_kPa=10.0, nu=0.49, h_um=None, seed=3)
    path = {"tiff": tmp_path / "syn" / "s_Tx.tif", "npy": tmp_path / "syn" / "s_Tx.npy"}.get(fmt, out)
    kw = {"map_pixel_um": 2.0, "bead_pixel_um": 2.0} if fmt == "pytfm" else {}  # pyTFM files hold no sizes
    back = read_maps(path, **kw)
    for k in ("tx_kPa", "ty_kPa", "ux_um", "uy_um"):
        np.testing.assert_allclose(getattr(back, k), getattr(ref, k)[: back.n_frames], rtol=1e-12, atol=1e-15)
    assert back.pixel_um == pytest.approx(2.0) and np.allclose(back.xy_um(), ref.xy_um())
    sizes = ["--map-pixel-size", "2", "--bead-pixel-size", "2"] if kw else []
    code, text, err = _run(capsys, ["map", "info", str(path), "--json", *sizes])
    assert code == 0, err
    assert json.loads(text)["n_frames"] == back.n_frames == 2


def _doc_commands(path: Path) -> list:
    """The ``optocell ...`` lines of the bash blocks of a Markdown file (continuations joined)."""
    import re

    text = path.read_text(encoding="utf-8")
    cmds = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split("  #")[0].strip()
            if line.startswith("optocell "):
                cmds.append(line)
    return cmds


def test_the_commands_of_docs_maps_run_as_written(capsys, tmp_path, monkeypatch):
    import shlex

    root = Path(__file__).resolve().parents[1]
    (tmp_path / "examples").symlink_to(root / "examples")
    monkeypatch.chdir(tmp_path)
    cmds = _doc_commands(root / "docs" / "maps.md")
    readme = [c for c in _doc_commands(root / "README.md") if c.startswith("optocell map ") or "maps-energy/" in c]
    assert len(cmds) >= 6 and readme
    for cmd in cmds + readme:
        code, out, err = _run(capsys, shlex.split(cmd)[1:])
        assert code == 0, (cmd, err)
    assert (tmp_path / "energy" / "energy.csv").is_file() and (tmp_path / "energy-fit" / "fit.json").is_file()
    fit = json.loads((tmp_path / "energy-fit" / "fit.json").read_text())
    assert abs(fit["t_act_s"] - 60) < 6 and abs(fit["t_rel_s"] - 300) < 6  # the stack's PA rise and relaxation
