"""Figures cached by content (issue 22.3, optocell.cli.figures): the second identical command
writes the stored PNG bytes (equal to a new drawing) without drawing; wall times in the inputs
do not change the key, data do; a bad entry is drawn again; a figure child that never got a
job is ended at once instead of waited for."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import time
from types import SimpleNamespace

import numpy as np
import pytest

from optocell.cli import figures

TARGET = "optocell.plot.timecourse:energy_figure"
SIM = ["simulate", "--pattern", "disc", "--area", "300", "--lp", "3.75", "--sigma-back", "3.9", "--motor", "isotropic",
       "--model", "kelvin-voigt", "--t-start", "-20", "--t-end", "200", "--dt", "2", "--mesh-size", "2"]


def _light(scale=1.0):
    t = np.linspace(-10, 100, 56)
    return SimpleNamespace(time_s=t, strain_energy_pJ=scale * (1 + np.exp(-t ** 2 / 900)),
                           sigma_act_kPa=np.exp(-t ** 2 / 900), protocol=SimpleNamespace(law="kelvin-voigt"))


@pytest.fixture()
def counted(monkeypatch, tmp_path):
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    calls = []
    real = figures.render

    def render(*a, **k):
        calls.append(a[0])
        return real(*a, **k)

    monkeypatch.setattr(figures, "render", render)
    return calls


def test_second_submit_is_the_cached_bytes_without_drawing(counted, tmp_path):
    a = figures.FigureProcess(inline=True).submit(TARGET, _light(), name="energy.png").result()
    b = figures.FigureProcess(inline=True).submit(TARGET, _light(), name="energy.png").result()
    assert counted == [TARGET] and a == b and a["energy.png"][:4] == b"\x89PNG"
    assert len(list((tmp_path / "cache" / "figure").glob("*.npz"))) == 1
    # other data: a new key, drawn
    c = figures.FigureProcess(inline=True).submit(TARGET, _light(2.0), name="energy.png").result()
    assert counted == [TARGET, TARGET] and c != a


def test_cache_off_or_foreign_target_is_never_cached(monkeypatch):
    assert figures.figure_key(("builtins:dict", (), {})) is None
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", "off")
    assert figures.figure_key((TARGET, (_light(),), {})) is None


@dataclasses.dataclass
class _Fit:
    values: dict
    model_pJ: np.ndarray
    timing_s: float


def test_wall_times_do_not_change_the_key_data_do(monkeypatch, tmp_path):
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    key = lambda fit: figures.figure_key(("optocell.fit.outputs:fit_figures", (fit,), {}))  # noqa: E731
    f1 = _Fit({"sigma0_kPa": 1.8}, np.arange(5.0), 0.123)
    assert key(f1) == key(dataclasses.replace(f1, timing_s=9.9))
    assert key(f1) != key(dataclasses.replace(f1, model_pJ=np.arange(5.0) + 1e-12))
    assert key(f1) != key(dataclasses.replace(f1, values={"sigma0_kPa": 1.8000001}))


def test_a_bad_entry_is_drawn_again(counted, tmp_path, caplog):
    a = figures.FigureProcess(inline=True).submit(TARGET, _light(), name="energy.png").result()
    (entry,) = (tmp_path / "cache" / "figure").glob("*.npz")
    entry.write_bytes(entry.read_bytes()[:100])
    b = figures.FigureProcess(inline=True).submit(TARGET, _light(), name="energy.png").result()
    assert a == b and counted == [TARGET, TARGET]
    assert any("cache problem" in r.getMessage() for r in caplog.records)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_child_without_a_job_is_ended_not_waited_for(monkeypatch, tmp_path):
    (tmp_path / "slow_warm_module.py").write_text("import time\ntime.sleep(60)\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(figures, "_WARM", ("slow_warm_module",))
    fp = figures.FigureProcess()
    if fp.pid is None:
        pytest.skip("one CPU or fork disabled: no figure process")
    t = time.perf_counter()
    fp.close()
    assert time.perf_counter() - t < 10.0
    assert os.WIFSIGNALED(fp.exit_status) and os.WTERMSIG(fp.exit_status) == 9


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_cli_second_run_writes_the_same_png_from_the_cache(tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    pngs = []
    for i in range(2):
        out = tmp_path / f"o{i}"
        r = subprocess.run([sys.executable, "-m", "optocell", "-vv", *SIM, "--out", str(out), "--json"], env=env,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        pngs.append((out / "energy.png").read_bytes())
        assert ("figure cache hit" in r.stderr) == (i == 1)
    assert pngs[0] == pngs[1]


def test_hint_key_follows_the_command_line_and_the_files_it_names(monkeypatch, tmp_path):
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    data = tmp_path / "curve.csv"
    data.write_text("time_s,strain_energy_pJ\n0,1\n")
    k1 = figures._hint_key(["fit", str(data), "--out", "o"])
    assert k1 == figures._hint_key(["fit", str(data), "--out", "o"])
    assert k1 != figures._hint_key(["fit", str(data), "--out", "o", "--lp", "4"])
    data.write_text("time_s,strain_energy_pJ\n0,1.5\n")  # new size: another key
    assert k1 != figures._hint_key(["fit", str(data), "--out", "o"])
    k2 = figures._hint_key(["fit", str(data), "--out", "o"])
    assert k2 == figures._hint_key(["fit", str(data), "--out=other", "--overwrite", "-vv"])  # not the output folder
    monkeypatch.setenv("OPTOCELL_SOLVER", "scipy")  # the OPTOCELL_* environment is part of it
    assert figures._hint_key(["fit", str(data), "--out", "o"]) != k2
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", "off")
    assert figures._hint_key(["fit", str(data)]) is None and figures.predicted_warm(["fit", str(data)]) is False


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_cli_third_run_starts_no_figure_process_and_a_lost_figure_is_drawn_here(tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "OPTOCELL_CACHE_DIR": str(tmp_path / "cache")}
    if len(os.sched_getaffinity(0)) < 2:
        pytest.skip("one CPU: no figure process anyway")
    runs = []
    for i in range(3):
        out = tmp_path / f"o{i}"
        r = subprocess.run([sys.executable, "-m", "optocell", "-vv", *SIM, "--out", str(out), "--json"], env=env,
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        runs.append(((out / "energy.png").read_bytes(), "figure process" in r.stderr))
    # the first run draws in the child and leaves the hint; the next ones (other --out) start no child
    assert [forked for _, forked in runs] == [True, False, False]
    assert len(list((tmp_path / "cache" / figures.HINT_KIND).glob("*.npz"))) == 1
    # the hint is only a guess: with the figure gone the fourth run draws it in-process, same bytes
    for f in (tmp_path / "cache" / "figure").glob("*.npz"):
        f.unlink()
    out = tmp_path / "o3"
    r = subprocess.run([sys.executable, "-m", "optocell", "-vv", *SIM, "--out", str(out), "--json"], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "figure process" not in r.stderr and "figure cache hit" not in r.stderr
    assert (out / "energy.png").read_bytes() == runs[0][0] == runs[1][0] == runs[2][0]
