"""Size and time estimates cover vertex count, slenderness and area (issue 20 item 12).

Before: 20 000 vertices meshed for > 6 min, `pattern show rectangle --aspect 1e6` ran 198 s and
`static --area 1e6` passed the memory estimate, then ran > 300 s at 11.8 GB, all silent.
"""

from __future__ import annotations

import logging
import math
import time

import pytest
from shapely.geometry import Polygon as ShPolygon

from optocell import InputError
from optocell.cli import main
from optocell.geometry import from_geometry
from optocell.mesh import estimate_mesh, n_vertices, plan_mesh
from optocell.patterns import make_pattern
from optocell.resources import allow_large


def _dense_disc(n):
    t = [2 * math.pi * k / n for k in range(n)]
    return from_geometry(ShPolygon([(17.84 * math.cos(a), 17.84 * math.sin(a)) for a in t]))


@pytest.fixture(autouse=True)
def _roomy(monkeypatch):
    monkeypatch.setenv("OPTOCELL_MEMORY_LIMIT_GB", "1e6")  # the time bound, not this machine's memory, decides


def test_many_vertices_are_refused_with_the_estimate_and_force():
    p = _dense_disc(20000)
    assert n_vertices(p) == 20000
    with pytest.raises(InputError, match=r"^mesh_size: .* with 20000 vertices would take ~\d.* s \(estimate\), "
                                         r"more than the 300 s bound; .*pass `force`"):
        plan_mesh(p, lp_um=3.75)
    with allow_large():
        plan_mesh(p, lp_um=3.75)  # forced: accepted (not meshed here)


def test_a_few_thousand_vertices_are_accepted_and_a_long_one_announced(caplog):
    plan_mesh(_dense_disc(2000), lp_um=3.75)
    with caplog.at_level(logging.WARNING, logger="optocell.resources"):
        plan_mesh(_dense_disc(5000), lp_um=3.75)
    assert "with 5000 vertices would take" in caplog.text


def test_slender_rectangle_estimate_counts_the_width():
    p = make_pattern("rectangle", 1000.0, aspect=1e6)
    est = estimate_mesh(p, 0.7, 3.0)
    assert est["n_triangles"] > 1e6  # a 0.03 µm wide strip 31.6 mm long: elements ~ its width
    with pytest.raises(InputError, match=r"\(estimate\).*`force`"):
        plan_mesh(p, lp_um=3.75)


def test_huge_area_is_refused_by_the_time_estimate():
    with pytest.raises(InputError, match=r"would take ~\d+ s \(estimate\), more than the 300 s bound"):
        plan_mesh(make_pattern("disc", 1e6), lp_um=3.75)
    plan_mesh(make_pattern("disc", 1e4), lp_um=3.75)  # an ordinary cell is not


def test_cli_pattern_show_of_a_slender_rectangle_is_one_line_fast(tmp_path, capsys):
    t0 = time.perf_counter()
    assert main(["pattern", "show", "rectangle", "--aspect", "1e6", "--out", str(tmp_path / "o")]) == 1
    assert time.perf_counter() - t0 < 20
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "(estimate)" in err[0] and "--force" in err[0]


def test_long_meshing_shows_progress_through_the_cli_hook(monkeypatch):
    import contextlib

    from optocell import resources
    from optocell.mesh import build_mesh

    seen = []

    @contextlib.contextmanager
    def recorder(what, estimate_s):
        seen.append((what, estimate_s))
        yield

    monkeypatch.setenv("OPTOCELL_CACHE_DIR", "off")
    monkeypatch.setattr(resources, "SECONDS_PER_DOF_STATIC", 1e-2)  # this small mesh now "takes" > 2 s
    resources.set_progress(recorder)
    try:
        with allow_large():
            build_mesh(make_pattern("square", 431.0), 3.0)
    finally:
        resources.set_progress(None)
    assert len(seen) == 1 and seen[0][0] == "meshing square" and seen[0][1] > 2.0


def test_elapsed_bar_ticks_and_closes(capsys):
    from optocell.cli.common import ElapsedBar

    with ElapsedBar("meshing h", 3.0) as bar:
        time.sleep(0.7)
    assert bar.bar.n > 0 and not bar.thread.is_alive()
