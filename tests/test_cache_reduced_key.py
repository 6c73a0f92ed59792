"""The disk-cache key of a reduced model holds everything its stored state depends on."""

from __future__ import annotations

import optocell as oc
from optocell import cache, reduced, reduced_cache


def _key(system, local_pa=False):
    return cache.make_key("reduced", reduced_cache._key_parts(system, reduced.load_fields(system, local_pa)))


def test_reduced_key_changes_with_every_input(monkeypatch):
    pat = oc.disc(300.0)
    s = oc.build_system(pat, oc.Model(lp=3.0), "y", mesh_size_um=3.0)
    base = _key(s)
    assert _key(oc.build_system(pat, oc.Model(lp=3.0), "y", mesh_size_um=3.0)) == base  # content, not identity
    others = {
        "model": _key(oc.build_system(pat, oc.Model(cell=oc.Cell(E_c=20.0), lp=3.0), "y", mesh_size_um=3.0)),
        "motor": _key(oc.build_system(pat, oc.Model(lp=3.0), "x", mesh_size_um=3.0)),
        "mesh": _key(oc.build_system(pat, oc.Model(lp=3.0), "y", mesh_size_um=2.5)),
        "loads": _key(s, local_pa=True),
    }
    for name, rtol, cap, ladder in (("rtol", 1e-9, None, None), ("cap", None, 200, None), ("ladder", None, None, 16)):
        with monkeypatch.context() as m:
            if rtol:
                m.setattr(reduced, "DEFAULT_RTOL", rtol)
            if cap:
                m.setattr(reduced, "MAX_BASIS", cap)
            if ladder:
                m.setattr(reduced, "LADDER", ladder)
            others[name] = _key(s)
    assert len(set(others.values()) | {base}) == len(others) + 1, others
