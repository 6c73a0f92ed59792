"""Paper presets (Tables 2-4)."""

from __future__ import annotations

import pytest

from optocell.errors import InputError
from optocell import presets

KEYS = {"pattern", "area_um2", "lp_um", "sigma_back_kPa", "motor", "model", "profile", "sigma0_kPa", "t_act_s",
        "t_rel_s", "tau_act_s", "tau_rel_s", "source"}


def test_names():
    n = presets.names()
    assert n[:4] == ["disc500", "disc1000", "disc1500", "hazard"]
    for ms in (10, 20, 50, 100, 150, 200):
        assert f"disc-pulse-{ms}ms" in n and f"hazard-pulse-{ms}ms" in n
    assert len(n) == 16


@pytest.mark.parametrize("name", presets.names())
def test_keys_and_consistency(name):
    p = presets.get(name)
    assert KEYS <= set(p)
    assert p["model"] == "kelvin-voigt" and p["profile"] == "double-sigmoid"
    assert p["motor"] == ("y" if p["pattern"] == "disc" else "default")
    assert p["t_rel_s"] > p["t_act_s"]
    prof = presets.profile(name)
    assert prof.sigma_max_kPa <= p["sigma0_kPa"]


def test_table_values():
    p = presets.get("disc1000")
    assert (p["lp_um"], p["sigma_back_kPa"], p["area_um2"]) == (3.75, 3.91, 1000.0)
    assert (p["sigma0_kPa"], p["t_act_s"], p["t_rel_s"], p["tau_act_s"], p["tau_rel_s"]) == (1.8, 79, 416, 33, 60)
    assert p["source"] == "Table 2 + Table 3, Disc 1000 µm²"
    h = presets.get("hazard")
    assert (h["pattern"], h["lp_um"], h["sigma_back_kPa"], h["sigma0_kPa"], h["tau_rel_s"]) == ("hazard", 2.97, 3.58, 0.8, 78)
    q = presets.get("hazard-pulse-10ms")
    assert (q["sigma0_kPa"], q["t_act_s"], q["t_rel_s"], q["tau_act_s"], q["tau_rel_s"]) == (0.9, 34, 130, 16, 141)
    # Table 4 baseline assumption: disc1000 / hazard rows of Table 2
    assert (q["lp_um"], q["sigma_back_kPa"]) == (2.97, 3.58)
    d = presets.get("disc-pulse-200ms")
    assert (d["lp_um"], d["sigma_back_kPa"], d["sigma0_kPa"], d["tau_rel_s"]) == (3.75, 3.91, 1.9, 67)
    assert d["source"] == "Table 4, Disc 200 ms"
    assert d["assumptions"]


def test_get_returns_copy():
    p = presets.get("disc500")
    p["lp_um"] = 99.0
    assert presets.get("disc500")["lp_um"] == 2.65


def test_unknown_preset():
    with pytest.raises(InputError) as exc:
        presets.get("disc2000")
    msg = str(exc.value)
    assert msg.startswith("preset:") and "disc1000" in msg and "hazard-pulse-200ms" in msg
