"""Issue 19 item 5: figures for people. Every figure the commands write is rendered and no
text artist's drawn extent leaves the canvas; fit.png names the file, pattern, l_p and law;
the contact sheet has ≥ 8-pt labels, 24 cells a page and the model in its title; sweep.png
has readable axis names with units; --time-axis s|min|pa; the ±2σ band of the noise
estimate when the data carry no std."""

from __future__ import annotations

import numpy as np
import pytest

import optocell.plot.common as common
from optocell.cli import main

T = np.arange(-60.0, 400.0, 10.0)


@pytest.fixture
def drawn(monkeypatch):
    """Every figure the commands render: ``[(figure, texts outside the canvas)]``."""
    monkeypatch.setenv("OPTOCELL_FIGURE_PROCESS", "0")
    seen = []
    original = common._render  # the one renderer of png_bytes and save

    def render(fig_or_axes, target, **kw):
        original(fig_or_axes, target, **kw)
        fig = common.figure_of(fig_or_axes)
        seen.append((fig, [t.get_text() for t, _ in common.texts_outside(fig)]))

    monkeypatch.setattr(common, "_render", render)
    return seen


def _texts(fig):
    from matplotlib.text import Text

    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


def _curve(path, n_cells=0):
    u = 0.3 + 0.2 * np.exp(-((T - 120) / 90) ** 2) * (T > 0)
    if not n_cells:
        path.write_text("time_s,strain_energy_pJ\n" + "\n".join(f"{t:g},{e:.10g}" for t, e in zip(T, u)))
    else:
        path.write_text("cell_id,condition,time_s,strain_energy_pJ\n" + "\n".join(
            f"c{k:02d},{'ab'[k % 2]},{t:g},{e * (1 + 0.01 * k):.10g}" for k in range(n_cells) for t, e in zip(T, u)))
    return path


def test_no_text_leaves_the_canvas_of_any_figure(tmp_path, capsys, drawn):
    geo = tmp_path / "h.geojson"
    assert main(["pattern", "export", "h", "--size", "45", "--out", str(geo)]) == 0
    data = _curve(tmp_path / "a_rather_long_file_name_of_a_lab_export_cell_07.csv")
    fit = ["--lp", "4", "--pa-time", "0", "--mesh-size", "3"]
    runs = [
        ["fit", str(data), *fit, "--pattern-file", str(geo), "--select", "--model", "elastic",
         "--profile", "rectangular", "--out", str(tmp_path / "fit")],
        ["simulate", "--pattern", "h", "--size", "45", "--mesh-size", "3", "--t-end", "200", "--dt", "2",
         "--out", str(tmp_path / "sim")],
        ["static", "--pattern", "hazard", "--mesh-size", "3", "--out", str(tmp_path / "static")],
        ["pattern", "show", "crossbow", "--size", "45", "--mesh-size", "3", "--out", str(tmp_path / "pat")],
        ["batch", str(_curve(tmp_path / "cells.csv", 2)), *fit, "--profile", "rectangular", "--workers", "1",
         "--no-progress", "--out", str(tmp_path / "batch")],
    ]
    cfg = tmp_path / "s.toml"
    cfg.write_text('[base]\npattern = "disc"\nmesh_size_um = 3\nprofile = "none"\n'
                   '[sweep]\nmode = "grid"\n[sweep.parameters]\narea_um2 = [500, 1000]\n')
    runs.append(["sweep", str(cfg), "--workers", "1", "--no-progress", "--out", str(tmp_path / "sweep")])
    for argv in runs:
        n = len(drawn)
        assert main(argv) == 0, argv
        assert len(drawn) > n, argv  # the command drew its figures
    names = []
    for fig, outside in drawn:
        assert outside == [], outside
        texts = [t.get_text() for t in _texts(fig)]
        names.append(" | ".join(texts))
        assert any("[" in t and "]" in t for t in texts), texts  # axes with units
    assert len(drawn) >= 10  # fit, selection, energy, static, pattern, parameters, contact sheet, 3 of sweep
    fit_png = next(fig for fig, _ in drawn if any("AIC winner" in t.get_text() for t in _texts(fig)))
    title = " ".join(t.get_text() for t in fit_png.texts)
    assert data.name in title and "pattern h from h.geojson (2025 µm²)" in title and "l_p 4 µm (given)" in title
    sweep_png = next(fig for fig, _ in drawn if any("cell area [µm²]" == t.get_text() for t in _texts(fig)))
    assert not [t for t in _texts(sweep_png) if t.get_text() in ("area_um2", "sigma_back_kPa")]


def test_contact_sheet_readable_and_paged(tmp_path, capsys, drawn):
    from optocell.plot.batch import CELLS_PER_PAGE, contact_sheet_pages, plot_contact_sheet

    rows = [{"cell_id": f"c{k:02d}", "condition": "x", "status": "ok", "model": "kelvin-voigt",
             "profile": "double-sigmoid", "reduced_chi2": 1.0, "pa_time_s": 0.0,
             "curve": {"time_s": list(T), "strain_energy_pJ": list(np.ones_like(T)),
                       "model_strain_energy_pJ": list(np.ones_like(T))}} for k in range(30)]
    pages = contact_sheet_pages(rows)
    assert [len(p) for p in pages] == [CELLS_PER_PAGE, 6] and CELLS_PER_PAGE == 24
    axes = plot_contact_sheet(pages[0], time_axis="min", page="page 1 of 2")
    fig = axes.ravel()[0].figure
    common.keep_text_inside(fig)
    sizes = [t.get_fontsize() for t in _texts(fig)]
    assert min(sizes) >= 8.0 and fig.get_size_inches()[0] >= 11
    assert "kelvin-voigt + double-sigmoid" in fig.texts[0].get_text() and "page 1 of 2" in fig.texts[0].get_text()
    assert axes.ravel()[0].get_xlabel() == "time [min]"
    from types import SimpleNamespace

    from optocell.batch.tables import write_cell_outputs

    cells = [SimpleNamespace(key=r["cell_id"]) for r in rows]
    written = write_cell_outputs(tmp_path, cells, {r["cell_id"]: r for r in rows})
    assert {p.name for p in written} >= {"contact_sheet.png", "contact_sheet_2.png"}
    assert not (tmp_path / "contact_sheet_3.png").exists()
    # the pages drawn on the batch's worker processes are the same bytes as drawn here
    from optocell.batch.engine import LocalEngine

    par, ticks = tmp_path / "par", []
    write_cell_outputs(par, cells, {r["cell_id"]: r for r in rows}, engine=LocalEngine(2),
                       page_progress=lambda done, total: ticks.append((done, total)))
    assert ticks == [(0, 2), (1, 2), (2, 2)]  # the page bar of `optocell batch`
    for name in ("contact_sheet.png", "contact_sheet_2.png"):
        assert (par / name).read_bytes() == (tmp_path / name).read_bytes(), name


def test_time_axis_and_noise_band(tmp_path, capsys, drawn):
    from optocell.plot.common import time_axis

    f, label = time_axis("min")
    assert f([120.0]) == pytest.approx([2.0]) and label == "time [min]"
    f, label = time_axis("pa", 1200.0)
    assert f([1260.0]) == pytest.approx([60.0]) and label == "time since PA onset [s]"
    data = _curve(tmp_path / "c.csv")
    assert main(["fit", str(data), "--lp", "4", "--pa-time", "0", "--mesh-size", "3", "--profile", "rectangular",
                 "--time-axis", "min", "--out", str(tmp_path / "o")]) == 0
    fig = drawn[-1][0]
    e, r, s = fig.axes[:3]
    assert e.get_xlabel() == r.get_xlabel() == s.get_xlabel() == "time [min]"
    assert max(e.lines[0].get_xdata()) == pytest.approx(T[-1] / 60)
    legend = r.get_legend()
    assert legend is not None and "noise estimate" in legend.get_texts()[0].get_text()  # no std: the band anyway
    assert main(["simulate", "--mesh-size", "3", "--t-end", "100", "--dt", "2", "--time-axis", "s",
                 "--out", str(tmp_path / "s")]) == 0
    assert drawn[-1][0].axes[1].get_xlabel() == "time [s]"


def test_a_png_is_drawn_once_with_savefigs_bytes_and_the_text_check_still_applies(tmp_path):
    """plot.common._render draws a plain PNG once (the text check on that draw) and writes the
    bytes savefig writes; a title that leaves the canvas still goes through keep_text_inside."""
    import io

    from optocell.plot.common import DPI, new_figure, png_bytes, save, texts_outside

    fig, ax = new_figure()
    ax.plot([0, 1], [0, 2])
    ax.set_title("U_s [pJ]")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    assert png_bytes(fig) == buf.getvalue()
    assert save(fig, tmp_path / "a.png").read_bytes() == buf.getvalue()
    wide, ax = new_figure(figsize=(2.0, 1.5))
    ax.set_title("a title far wider than this small figure can hold on one line [s]", fontsize=12)
    assert texts_outside(wide)
    png_bytes(wide)  # kept inside: wrapped / shrunk / enlarged
    assert not texts_outside(wide)
