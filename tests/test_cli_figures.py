"""The figure process of the command line (optocell.cli.figures): same PNGs, errors reach the
parent, nothing forked for scripted calls."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from optocell.cli import figures

SIM = ["simulate", "--pattern", "disc", "--area", "300", "--lp", "3.75", "--sigma-back", "3.9", "--motor", "isotropic",
       "--model", "kelvin-voigt", "--t-start", "-20", "--t-end", "200", "--dt", "2", "--mesh-size", "2"]


def _run(args, env_extra, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "OPTOCELL_CACHE_DIR": str(tmp_path / "cache"), **env_extra}
    return subprocess.run([sys.executable, "-m", "optocell", *args], env=env, capture_output=True, text=True,
                          timeout=120)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_forked_and_inline_figures_are_the_same_bytes(tmp_path):
    outs = {}
    for fp in ("1", "0"):
        out = tmp_path / f"out{fp}"
        # a cache per run: the second would otherwise write the first one's cached figure
        r = _run([*SIM, "--out", str(out), "--json"],
                 {"OPTOCELL_FIGURE_PROCESS": fp, "OPTOCELL_CACHE_DIR": str(tmp_path / f"cache{fp}")}, tmp_path)
        assert r.returncode == 0, r.stderr
        assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == ["energy.csv", "energy.png", "summary.json"]
        outs[fp] = (out / "energy.png").read_bytes()
    assert outs["1"][:8] == b"\x89PNG\r\n\x1a\n"
    assert outs["1"] == outs["0"]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_failing_figure_is_a_runtime_error_in_the_parent():
    with figures.FigureProcess() as fp:
        if fp.pid is None:
            pytest.skip("one CPU or fork disabled: no figure process")
        job = fp.submit("optocell.cli.figures:_no_such_builder")
        with pytest.raises(RuntimeError, match="drawing a figure failed: AttributeError"):
            job.result()
        # the process keeps serving after an error
        assert fp.submit("builtins:dict", **{"x.png": b"PNG"}).result() == {"x.png": b"PNG"}
    pid = fp.pid
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)  # reaped by close()


def test_render_of_axes_is_png_of_that_figure():
    from types import SimpleNamespace

    t = np.linspace(-10, 100, 56)
    tc = SimpleNamespace(time_s=t, strain_energy_pJ=1 + np.exp(-t ** 2 / 900), sigma_act_kPa=np.exp(-t ** 2 / 900),
                         protocol=SimpleNamespace(law="kelvin-voigt"))
    pngs = figures.render("optocell.plot.timecourse:energy_figure", tc, name="energy.png")
    assert list(pngs) == ["energy.png"] and pngs["energy.png"][:4] == b"\x89PNG"
    from optocell.plot.common import png_bytes
    from optocell.plot.timecourse import energy_figure

    assert pngs["energy.png"] == png_bytes(energy_figure(tc))


def test_scripted_main_calls_never_fork(monkeypatch, tmp_path):
    """main([...]) from a script or a test draws in-process: no fork, no prestart."""
    from optocell.cli import main

    def no_fork():
        raise AssertionError("forked")

    monkeypatch.setattr(os, "fork", no_fork)
    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    assert main([*SIM, "--out", str(tmp_path / "o"), "--json"]) == 0
    assert (tmp_path / "o" / "energy.png").stat().st_size > 1000


def test_the_guess_of_prestart(monkeypatch):
    started = []
    monkeypatch.setattr(figures, "FigureProcess", lambda *a, **k: started.append(1) or None)
    figures.allow_fork(True)
    try:
        for argv, cmd, expect in [(["simulate", "--out", "d"], "simulate", 1),
                                  (["fit", "x.csv", "--out=d"], "fit", 1),
                                  (["simulate", "--out", "d", "--no-plots"], "simulate", 0),
                                  (["simulate", "--out", "d", "--help"], "simulate", 0),
                                  (["simulate"], "simulate", 0),
                                  (["analytic", "--out", "d"], "analytic", 0)]:
            started.clear()
            figures.prestart(argv, cmd)
            assert len(started) == expect, argv
    finally:
        figures._state.update(fork=False, early=None)


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_two_large_jobs_in_flight_do_not_deadlock():
    """A second submit collects the first: 2 MB results and 2 MB jobs (beyond any pipe buffer)."""
    big = b"x" * 2_000_000
    with figures.FigureProcess() as fp:
        if fp.pid is None:
            pytest.skip("one CPU or fork disabled: no figure process")
        a = fp.submit("builtins:dict", **{"a.png": big})
        b = fp.submit("builtins:dict", **{"b.png": big + b"y"})
        assert b.result() == {"b.png": big + b"y"} and a.result() == {"a.png": big}


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs fork")
def test_a_dead_figure_process_draws_in_this_process(caplog):
    import signal

    with figures.FigureProcess() as fp:
        if fp.pid is None:
            pytest.skip("one CPU or fork disabled: no figure process")
        os.kill(fp.pid, signal.SIGKILL)
        os.waitpid(fp.pid, 0)
        with caplog.at_level("WARNING", logger="optocell.cli.figures"):
            job = fp.submit("builtins:dict", **{"x.png": b"PNG"})
            assert job.result() == {"x.png": b"PNG"}  # drawn here, not lost, not an exit 0 without it
        assert "drawing in this process" in caplog.text
        assert fp.submit("builtins:dict", **{"y.png": b""}).result() == {"y.png": b""}  # inline from now on


def test_meshing_leaves_sigpipe_ignored(tmp_path):
    """gmsh.initialize resets SIGPIPE to 'terminate'; after optocell meshes, a write to a closed
    pipe is still a BrokenPipeError (the CLI's `| head` handling and the figure process rely on it)."""
    code = ("import os\n"
            "from optocell import patterns\nfrom optocell.mesh import build_mesh\n"
            "build_mesh(patterns.disc(300), 2.0)\n"
            "r, w = os.pipe(); os.close(r)\n"
            "try:\n    os.write(w, b'x')\nexcept BrokenPipeError:\n    print('BrokenPipeError')\n")
    env = {**os.environ, "OPTOCELL_CACHE_DIR": "off"}
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "BrokenPipeError", (r.returncode, r.stderr[-300:])


@pytest.mark.parametrize("value, on", [("0", False), ("off", False), ("No", False), ("1", True), ("yes", True),
                                       ("", True), ("bogus", True)])
def test_figure_process_switch(monkeypatch, caplog, value, on):
    monkeypatch.setenv("OPTOCELL_FIGURE_PROCESS", value)
    monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    with caplog.at_level("WARNING", logger="optocell.cli.figures"):
        assert figures._enabled() is (on and hasattr(os, "fork"))
    assert ("neither of" in caplog.text) is (value == "bogus")  # a typo is said, not silently taken
