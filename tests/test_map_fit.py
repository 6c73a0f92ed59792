"""optocell map fit (issue 18, item 3) and model → maps (item 4): behaviour, files, records,
bad input, stacks, motor modes, and the model's own maps fitted back."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from optocell import Model, build_system, disc, rectangle, solve_static
from optocell import gridmaps as gm
from optocell.cli import main
from optocell.io.maps import read_maps, write_maps
from optocell.maps.fit import MapData, MapFitSettings, fit_maps, summary
from optocell.maps.modelmaps import model_maps, tfm_like
from optocell.maps.stack import map_grid
from optocell.tractionmaps import TractionMaps

E_S, NU_S, H_S = 10.0, 0.49, 50.0
KEYS = ("strain_energy_pJ", "contractility_nN", "sigma_back_kPa", "lp_um", "lp_um_err", "r_squared",
        "r_squared_x", "r_squared_y", "aic", "rms_residual_kPa", "mean_normal_tension_mN_per_m", "total_force_nN",
        "lp_unresolved", "correlation", "parameters")


def _synthetic(tmp_path, sigmas=(3.0,), lp=5.0, seed=1):
    """Noisy FTTC maps (8-µm PIV window) of a 600 µm² disc → maps.npz and mask.npy."""
    fine = build_system(disc(600.0), Model(lp=lp), "isotropic", mesh_size_um=1.0)
    u1 = solve_static(fine, 1.0).u
    rng = np.random.default_rng(seed)
    frames = []
    for s in sigmas:
        m = model_maps(fine, s * u1, 0.5, margin_um=16.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
        frames.append(tfm_like(m, 4, 8.0, 0.02, rng, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S))
    st = lambda k: np.stack([f[k] for f in frames])  # noqa: E731
    tm = TractionMaps(st("tx"), st("ty"), frames[0]["pixel_um"], ux_um=st("ux"), uy_um=st("uy"),
                      origin_um=frames[0]["origin_um"], times_s=30.0 * np.arange(len(sigmas)))
    path = tmp_path / "maps.npz"
    write_maps(tm, path, "npz")
    # the cell mask drawn on the bead images (0.25 µm pixels) over the map's field of view
    ny, nx = tm.shape
    q = 0.25
    k = int(round(tm.pixel_um / q))
    x = tm.origin_um[0] - 0.5 * tm.pixel_um + q * (np.arange(nx * k) + 0.5)
    y = tm.origin_um[1] + 0.5 * tm.pixel_um - q * (np.arange(ny * k) + 0.5)
    X, Y = np.meshgrid(x, y)
    inside = fine.pattern.in_cell(np.vstack([X.ravel(), Y.ravel()])).reshape(X.shape)
    np.save(tmp_path / "mask.npy", inside.astype(np.uint8))
    return path, tmp_path / "mask.npy"


BASE = ["--E-s", str(E_S), "--nu-s", str(NU_S), "--h-s", str(H_S), "--mesh-size", "1.5"]


def test_map_fit_cli_writes_the_json_keys_the_files_and_the_record(tmp_path, capsys):
    maps, mask = _synthetic(tmp_path)
    out = tmp_path / "fit"
    argv = ["map", "fit", str(maps), "--mask", str(mask), *BASE, "--out", str(out), "--json"]
    assert main(argv) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(KEYS) <= set(doc)
    assert abs(doc["sigma_back_kPa"] - 3.0) < 3 * doc["sigma_back_kPa_err"] + 0.1
    assert abs(doc["lp_um"] - 5.0) < 1.0 and not doc["lp_unresolved"] and 0.8 < doc["r_squared"] <= 1
    assert doc["mean_normal_tension_mN_per_m"] > 0 and doc["contractility_nN"] > 0
    assert doc["measured"]["strain_energy_pJ"] > 0 and doc["pattern_source"] == "mask"
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["map_fit.json", "map_fit.png", "maps.npz"]
    saved = json.loads((out / "map_fit.json").read_text())
    assert saved["sigma_back_kPa"] == doc["sigma_back_kPa"]
    rec = saved["record"]
    assert rec["argv"] == ["optocell", *argv]
    assert rec["inputs"]["E_s_kPa"] == E_S and rec["inputs"]["compare"] == "traction"
    assert hashlib.sha256(maps.read_bytes()).hexdigest() in json.dumps(rec["files"])
    assert hashlib.sha256(mask.read_bytes()).hexdigest() in json.dumps(rec["files"])
    # the keys of every result file (issue 19): the command line and its folder; the record reruns
    assert saved["command_line"] == ["optocell", *argv] and saved["working_directory"]
    assert main(["rerun", str(out / "map_fit.json"), "--out", str(tmp_path / "again")]) == 0
    again = json.loads((tmp_path / "again" / "map_fit.json").read_text())
    for k in ("sigma_back_kPa", "lp_um", "lp_um_err", "r_squared", "strain_energy_pJ"):
        assert again[k] == saved[k], k
    z = np.load(out / "maps.npz")
    assert z["measured"].shape == z["model"].shape == z["residual"].shape == (1, 2) + z["mask"].shape
    names = doc["correlation"]["names"]
    C = np.asarray(doc["correlation"]["matrix"])
    assert C.shape == (len(names), len(names)) and np.allclose(np.diag(C), 1.0)


@pytest.mark.parametrize("extra, message", [
    ([], "--E-s (E_s): map fit needs the substrate's Young's modulus"),
    (["--E-s", "10", "--rotation", "abc"], "--rotation: expects degrees or 'fit', got 'abc'"),
    (["--E-s", "10", "--lp-range", "5,2"], "--lp-range (lp_range): needs 0 < LO < HI µm"),
    (["--E-s", "10", "--compare", "pixels"], "--compare: must be one of traction, displacement"),
    (["--E-s", "10", "--map-kernel", "sinc"], "--map-kernel (map_kernel): must be one of gaussian, box"),
    (["--E-s", "10", "--offset", "1,2"], "--offset: --offset X,Y and --rotation place a given --pattern"),
])
def test_map_fit_bad_input_is_one_line_exit_1_and_nothing_written(tmp_path, capsys, extra, message):
    maps, mask = _synthetic(tmp_path)
    out = tmp_path / "fit"
    assert main(["map", "fit", str(maps), "--mask", str(mask), "--out", str(out), *extra]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_map_fit_refuses_a_displacement_comparison_without_displacement(tmp_path, capsys):
    tm = read_maps(_synthetic(tmp_path)[0])
    only_t = TractionMaps(tm.tx_kPa, tm.ty_kPa, tm.pixel_um, origin_um=tm.origin_um)
    write_maps(only_t, tmp_path / "t.npz", "npz")
    assert main(["map", "fit", str(tmp_path / "t.npz"), "--mask", str(tmp_path / "mask.npy"), *BASE,
                 "--compare", "displacement"]) == 1
    assert "--compare: displacement needs maps with a displacement" in capsys.readouterr().err


def test_a_stack_shares_lp_and_gives_sigma_of_t(tmp_path, capsys):
    maps, mask = _synthetic(tmp_path, sigmas=(2.0, 3.0, 4.0), seed=3)
    out = tmp_path / "fit"
    assert main(["map", "fit", str(maps), "--mask", str(mask), *BASE, "--map-kernel", "box", "--out", str(out), "--json",
                 "--no-plots"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["n_frames"] == 3 and abs(doc["lp_um"] - 5.0) < 1.0
    lines = (out / "sigma_t.csv").read_text().splitlines()
    assert lines[0].split(",") == ["time_s", "frame", "sigma_back_kPa", "sigma_back_kPa_err"]
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert np.allclose(rows[:, 0], [0.0, 30.0, 60.0])
    assert np.all(np.abs(rows[:, 2] - [2.0, 3.0, 4.0]) < 3 * rows[:, 3] + 0.08)
    assert np.all(rows[:, 3] > 0)


def test_static_map_grid_maps_fit_back_to_the_model(tmp_path, capsys):
    """Model → maps (static --map-grid) → map fit: the same model comes back (no noise, no blur)."""
    out = tmp_path / "st"
    assert main(["static", "--pattern", "disc", "--motor", "isotropic", "--area", "600", "--lp", "4", "--sigma-back", "3.5", "--mesh-size",
                 "1.5", "--E-s", str(E_S), "--nu-s", str(NU_S), "--h-s", str(H_S), "--map-grid", "1",
                 "--out", str(out), "--no-plots"]) == 0
    capsys.readouterr()
    assert {"maps.npz", "maps.json"} <= {p.name for p in out.iterdir()}
    meta = json.loads((out / "maps.json").read_text())
    assert meta["substrate"]["E_s_kPa"] == E_S and meta["grid_spacing_um"] == 1.0
    tm = read_maps(out / "maps.npz")
    again = read_maps(out / "maps_pytfm" / "00", map_pixel_um=1.0, bead_pixel_um=meta["pytfm_bead_pixel_um"])
    assert np.allclose(again.tx_kPa, tm.tx_kPa) and np.allclose(again.uy_um, tm.uy_um)
    for compare in ("traction", "displacement"):
        settings = MapFitSettings(compare=compare, resolution_um=0.0 if compare == "traction" else None,
                                  E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S, fit_offset=True)
        values = np.stack([tm.tx_kPa, tm.ty_kPa] if compare == "traction" else [tm.ux_um, tm.uy_um], axis=1)
        data = MapData(values, map_grid(tm), np.ones(tm.shape, bool), tm.mask)
        system = build_system(disc(600.0), Model(lp=4.0), "isotropic", mesh_size_um=1.5)
        r = summary(fit_maps(data, system, settings, gm.Registration((0.4, -0.3))))
        assert r["sigma_back_kPa"] == pytest.approx(3.5, rel=2e-3), compare
        # (displacement: the offset from the cross-correlation of smooth maps is good to ~0.02 px)
        assert r["lp_um"] == pytest.approx(4.0, rel=5e-3 if compare == "traction" else 1e-2), compare
        assert np.hypot(*r["offset_um"]) < 0.05 and r["r_squared"] > 0.999


def test_aic_free_and_tensor_free_recover_the_motor_anisotropy():
    pat = rectangle(600.0)
    truth = build_system(pat, Model(lp=4.0), "aic:0.4", mesh_size_um=1.5)
    m = model_maps(truth, solve_static(truth, 3.0).u, 1.0, margin_um=10.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    data = MapData(np.stack([m.tx_kPa, m.ty_kPa])[None], m.grid, np.ones(m.tx_kPa.shape, bool), m.mask)
    fit_sys = build_system(pat, Model(lp=4.0), "isotropic", mesh_size_um=1.5)
    s = dict(resolution_um=0.0, lp_um=4.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    a = summary(fit_maps(data, fit_sys, MapFitSettings(motor="aic:free", **s)))
    assert a["anisotropy_A"] == pytest.approx(0.4, abs=2e-3) and a["sigma_back_kPa"] == pytest.approx(3.0, rel=2e-3)
    t = summary(fit_maps(data, fit_sys, MapFitSettings(motor="tensor:free", **s)))
    assert t["stress_xx_kPa"] == pytest.approx(3.0, rel=2e-3)
    assert t["stress_yy_kPa"] == pytest.approx(3.0 * 0.6 / 1.4, rel=5e-3) and abs(t["stress_xy_kPa"]) < 1e-2
    iso = summary(fit_maps(data, fit_sys, MapFitSettings(**s)))
    assert iso["aic"] > a["aic"] + 100  # the isotropic motor does not describe an anisotropic map


def test_mean_normal_tension_is_the_first_moment_of_the_traction():
    """Force balance with a free edge: ∫ σ dA = -∫ x ⊗ T dA, so the mean normal tension over the
    cell is -(1/2A) ∫ x·T dA (T the traction on the substrate) — checked on a fine grid."""
    s = build_system(disc(600.0), Model(lp=3.0), "isotropic", mesh_size_um=1.0)
    m = model_maps(s, solve_static(s, 2.0).u, 0.25, margin_um=2.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)
    X, Y = np.meshgrid(*m.grid.axes())
    first_moment = -0.5 * np.sum(X * m.tx_kPa + Y * m.ty_kPa) * 0.25**2 / s.mesh.cell_area_um2  # kPa·µm = mN/m
    data = MapData(np.stack([m.tx_kPa, m.ty_kPa])[None], m.grid, m.mask, m.mask)
    r = summary(fit_maps(data, s, MapFitSettings(resolution_um=0.0, lp_um=3.0, E_s_kPa=E_S, nu_s=NU_S, h_s_um=H_S)))
    assert r["mean_normal_tension_mN_per_m"] == pytest.approx(first_moment, rel=1e-2)
    assert r["sigma_back_kPa"] == pytest.approx(2.0, rel=1e-3)


def test_dynamic_fit_of_a_simulated_stack_recovers_the_pa_profile(tmp_path, capsys):
    """simulate --map-grid (Kelvin-Voigt, double sigmoid) → map fit of the stack --dynamic: the
    PA parameters of the run come back (maps → σ(t) → the fit machinery of optocell fit)."""
    sim = tmp_path / "sim"
    run = ["--pattern", "disc", "--motor", "isotropic", "--area", "600", "--lp", "4", "--sigma-back", "3",
           "--mesh-size", "1.5", "--model", "kelvin-voigt", "--profile", "double-sigmoid", "--sigma0", "1.8",
           "--t-act", "79", "--t-rel", "300", "--tau-act", "33", "--tau-rel", "60", "--t-start", "-100",
           "--t-end", "600", "--dt", "1", "--fields-every", "25", "--map-grid", "2", "--E-s", str(E_S),
           "--nu-s", str(NU_S), "--h-s", str(H_S), "--no-plots"]
    assert main(["simulate", *run, "--out", str(sim)]) == 0
    capsys.readouterr()
    assert main(["map", "fit", str(sim / "maps.npz"), *BASE, "--pattern", "disc", "--area", "600", "--offset", "0,0",
                 "--map-resolution-um", "0", "--dynamic", "kelvin-voigt", "--profile", "double-sigmoid",
                 "--pa-time", "0", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["n_frames"] == 29 and doc["lp_um"] == pytest.approx(4.0, rel=1e-3)
    dyn = doc["dynamic"]
    assert dyn["model"] == "kelvin-voigt" and dyn["sigma_back_kPa"] == pytest.approx(3.0, rel=1e-3)
    for key, true in (("sigma0_kPa", 1.8), ("t_act_s", 79.0), ("t_rel_s", 300.0), ("tau_act_s", 33.0),
                      ("tau_rel_s", 60.0)):
        assert dyn[key] == pytest.approx(true, rel=0.03), key


@pytest.mark.slow
def test_rotation_and_offset_of_a_given_pattern_are_fitted():
    pat = rectangle(400.0)  # 28.3 x 14.1 µm: symmetric under a half turn
    truth = build_system(pat, Model(lp=3.0), "isotropic", mesh_size_um=1.5)
    reg = gm.Registration((2.5, -1.5), 30.0)
    m = model_maps(truth, solve_static(truth, 2.0).u, 1.0, margin_um=8.0, registration=reg, E_s_kPa=E_S, nu_s=NU_S,
                   h_s_um=H_S)
    data = MapData(np.stack([m.tx_kPa, m.ty_kPa])[None], m.grid, np.ones(m.tx_kPa.shape, bool), m.mask)
    settings = MapFitSettings(resolution_um=0.0, lp_um=3.0, fit_offset=True, fit_rotation=True, E_s_kPa=E_S,
                              nu_s=NU_S, h_s_um=H_S)
    r = fit_maps(data, truth, settings, gm.Registration((0.0, 0.0), 0.0))
    angle = (r.registration.rotation_deg - 30.0 + 90.0) % 180.0 - 90.0
    assert abs(angle) < 1.0, r.registration
    assert np.hypot(*np.subtract(r.registration.offset_um, reg.offset_um)) < 0.3
    assert summary(r)["sigma_back_kPa"] == pytest.approx(2.0, rel=0.02)
