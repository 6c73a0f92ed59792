"""Reduced models in the disk cache: reused across processes, grown as needed, never trusted blindly."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from optocell import cache

SRC = str(Path(__file__).resolve().parents[1] / "src")

_RUN = r"""
import json, logging, sys
logging.basicConfig(level=logging.DEBUG, stream=sys.stderr, format="%(name)s: %(message)s")
import optocell as oc
s = oc.build_system(oc.disc(600), oc.Model(lp=3.0), motor="y", mesh_size_um=1.5)
pa = oc.DoubleSigmoid(1.8, 79, 416, 33, 60)
tc = oc.simulate(s, oc.Protocol(3.91, pa, LAW, -100, 600, DT))
print(json.dumps({"U": tc.strain_energy_pJ.tolist(), "F": tc.total_force_nN.tolist(), "modes": tc.info["modes"],
                  "factorized": sorted(k for k in s._cache if not k.startswith(("reduced", "Phi")))}))
"""


def _run(cdir, law="kelvin-voigt", dt=1.0):
    env = {**os.environ, "PYTHONPATH": SRC, "OPTOCELL_CACHE_DIR": str(cdir)}
    code = _RUN.replace("LAW", repr(law)).replace("DT", repr(dt))
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    return json.loads(p.stdout.strip().splitlines()[-1]), p.stderr


def _entry(cdir):
    files = sorted((cdir / "reduced").glob("*.npz"))
    assert len(files) == 1, files
    return files[0]


def test_second_process_reuses_the_reduced_model(tmp_path):
    cdir = tmp_path / "cache"
    r1, log1 = _run(cdir)
    assert "modes for (" in log1 and "factorize" not in log1
    assert r1["factorized"] == ["static"]
    r2, log2 = _run(cdir)
    assert "cache hit reduced/" in log2 and "modes for (" not in log2
    assert r2["factorized"] == [], "a warm run needs no factorization"
    np.testing.assert_allclose(r2["U"], r1["U"], rtol=1e-13)
    np.testing.assert_allclose(r2["F"], r1["F"], rtol=1e-12)


def test_a_new_protocol_grows_and_rewrites_the_entry(tmp_path):
    cdir = tmp_path / "cache"
    _run(cdir)
    m1 = cache.read_entry(_entry(cdir), "reduced")["V"].shape[1]
    r_m, log_m = _run(cdir, law="maxwell", dt=2.0)  # new law and step: verified and grown in this process
    assert "cache hit reduced/" in log_m and "modes for ('maxwell'" in log_m
    z = cache.read_entry(_entry(cdir), "reduced")
    from optocell.reduced_cache import arrays_to_state

    assert z["V"].shape[1] >= m1 and len(arrays_to_state(z)["trusted"]) == 2
    r_m2, log_m2 = _run(cdir, law="maxwell", dt=2.0)
    assert "modes for (" not in log_m2
    np.testing.assert_allclose(r_m2["U"], r_m["U"], rtol=1e-12)
    # the answer does not depend on what the cache held: a cold run of the same protocol, bit for bit
    r_cold, _ = _run(tmp_path / "other", law="maxwell", dt=2.0)
    np.testing.assert_array_equal(r_m2["U"], r_cold["U"])
    np.testing.assert_array_equal(r_m["U"], r_cold["U"])


@pytest.mark.parametrize("how", ["checksum kept", "checksum recomputed"])
def test_tampered_reduced_entry_is_rebuilt(tmp_path, how):
    cdir = tmp_path / "cache"
    r1, _ = _run(cdir)
    f = _entry(cdir)
    with np.load(f) as z:
        d = {n: z[n] for n in z.files}
    d["V"] = d["V"] * 1.05
    if how == "checksum kept":
        with open(f, "wb") as fh:
            np.savez(fh, **d)
    else:  # a well-formed entry with a valid checksum but wrong content: caught by the A-orthonormality check
        d.pop("__meta__")
        os.environ["OPTOCELL_CACHE_DIR"] = str(cdir)
        try:
            cache.write_entry(f, "reduced", f.stem, d)
        finally:
            os.environ.pop("OPTOCELL_CACHE_DIR")
    r2, log2 = _run(cdir)
    assert "cache problem: reduced entry" in log2 and "modes for (" in log2
    np.testing.assert_allclose(r2["U"], r1["U"], rtol=1e-13)


def test_restored_model_has_every_attribute_of_a_built_one(tmp_path, monkeypatch):
    """Guards the state format against new ReducedModel attributes."""
    import optocell as oc
    from optocell import reduced_cache
    from optocell.reduced import ReducedModel

    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    s = oc.build_system(oc.disc(600), oc.Model(lp=3.0), motor="y", mesh_size_um=1.5)
    loads = s.ops.f_motor[:, None]
    rm = ReducedModel(s, loads)
    rm.run("kelvin-voigt", s.model.cell.tau_c, 1.0, np.full((50, 1), 3.91))
    back = ReducedModel.from_state(s, loads, reduced_cache.arrays_to_state(reduced_cache.state_to_arrays(rm.to_state())))
    missing = set(vars(rm)) - set(vars(back))
    assert not missing, f"ReducedModel.from_state does not set {sorted(missing)}"
    assert back.trusted == rm.trusted and back.checked_shifts == rm.checked_shifts and back.m == rm.m
    T = np.full((80, 1), 4.2)
    tau = s.model.cell.tau_c
    u_back = back.displacement(back.run("kelvin-voigt", tau, 1.0, T))  # modal coordinates differ by rounding
    u_ref = rm.displacement(rm.run("kelvin-voigt", tau, 1.0, T))  # of the Ritz vectors; the field does not
    np.testing.assert_allclose(u_back, u_ref, rtol=0, atol=1e-12 * np.abs(u_ref).max())


def _small_model():
    import optocell as oc
    from optocell.reduced import ReducedModel

    s = oc.build_system(oc.disc(300), oc.Model(lp=3.0), motor="y", mesh_size_um=3.0)
    rm = ReducedModel(s, s.ops.f_motor[:, None])
    rm.run("kelvin-voigt", s.model.cell.tau_c, 1.0, np.full((20, 1), 3.91))
    return s, rm


def test_state_is_plain_versioned_and_round_trips_through_the_cache_arrays():
    from optocell import reduced, reduced_cache

    s, rm = _small_model()
    state = rm.to_state()
    assert state["version"] == reduced.STATE_VERSION
    assert {k for k, v in state.items() if isinstance(v, np.ndarray)} == {"V", "KV", "AV", "queue", "shifts"}
    assert isinstance(state["trusted"], list) and isinstance(state["breakdown"], bool)
    assert json.loads(json.dumps(state["trusted"])) == state["trusted"]  # plain lists of str/float/int
    back = reduced_cache.arrays_to_state(reduced_cache.state_to_arrays(state))
    assert set(back) == set(state)
    for k, v in state.items():
        if isinstance(v, np.ndarray):
            np.testing.assert_array_equal(back[k], v)
        else:
            assert back[k] == v, k
    again = type(rm).from_state(s, rm.loads, back)
    assert again.trusted == rm.trusted and again.m == rm.m
    np.testing.assert_array_equal(again.kappa, rm.kappa)  # K V, A V as built: the same Ritz values, bit for bit


def test_a_state_of_another_version_or_system_is_refused():
    import optocell as oc
    from optocell.reduced import ReducedModel

    s, rm = _small_model()
    old = dict(rm.to_state(), version=1)
    with pytest.raises(ValueError, match=r"^reduced model state version 1, this optocell reads 2$"):
        ReducedModel.from_state(s, rm.loads, old)
    other = oc.build_system(oc.disc(300), oc.Model(lp=2.0), motor="y", mesh_size_um=3.0)  # same mesh, other A
    with pytest.raises(ValueError, match="is not this system's"):
        ReducedModel.from_state(other, other.ops.f_motor[:, None], rm.to_state())


def test_old_cache_entries_are_rebuilt_never_misread(tmp_path, monkeypatch, caplog):
    """Entries written under another state version have another key (never found); an entry at
    today's key holding a state of another version is refused and rebuilt."""
    import logging

    import optocell as oc
    from optocell import reduced, reduced_cache

    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    s = oc.build_system(oc.disc(300), oc.Model(lp=3.0), motor="y", mesh_size_um=3.0)
    loads = reduced.load_fields(s, False)
    key = cache.make_key("reduced", reduced_cache._key_parts(s, loads))
    with monkeypatch.context() as m:
        m.setattr(reduced, "STATE_VERSION", 1)
        assert cache.make_key("reduced", reduced_cache._key_parts(s, loads)) != key
    built = reduced_cache.load_or_build(s, False)
    built.run("kelvin-voigt", s.model.cell.tau_c, 1.0, np.full((20, 1), 3.91))  # stored as it grows
    path = cache.entry_path("reduced", key)
    stale = reduced_cache.state_to_arrays(dict(built.to_state(), version=1))
    cache.write_entry(path, "reduced", key, stale)
    with caplog.at_level(logging.DEBUG):
        again = reduced_cache.load_or_build(s, False)
    assert "cache problem: reduced entry" in caplog.text and "state version 1" in caplog.text
    assert again.trusted == {} and again.m <= built.m  # rebuilt from scratch, not the stale state
    assert reduced_cache.arrays_to_state(cache.read_entry(path, "reduced"))["version"] == reduced.STATE_VERSION
