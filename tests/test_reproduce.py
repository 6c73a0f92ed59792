"""``optocell reproduce`` (issue 23): the supplement's numbers beside optocell's.

Checks: Section 10's rows equal ``optocell static`` for the same inputs (both commands run); a value
broken on purpose fails its row and the exit status; report.json / report.md / figures written;
every quantity the issue names is present; docs/reproduce.md is what this version generates; the
status rules themselves; bad --section input.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from optocell import reproduce
from optocell.cli import main
from optocell.reproduce import estimates
from optocell.reproduce.report import docs_markdown
from optocell.reproduce.rows import Expect, half_unit, judge
from optocell.specs import table as T

ROOT = Path(__file__).resolve().parents[1]
ROW_KEYS = {"section", "quantity", "paper", "optocell", "rel_diff", "status", "note"}


def _json_out(capsys):
    return json.loads(capsys.readouterr().out)


@pytest.fixture(scope="module")
def all_sections():
    return reproduce.run()


def test_section10_equals_optocell_static(capsys):
    assert main(["reproduce", "--section", "10", "--json"]) == 0
    rows = {r["quantity"]: r for r in _json_out(capsys)}
    assert all(r["section"] == "10" for r in rows.values()) and len(rows) == 5
    assert main(["static", "--pattern", "hazard", "--area", "1000", "--lp", "4", "--sigma-back", "4", "--json"]) == 0
    st = _json_out(capsys)
    assert rows["U_s hazard, σ_back 4 kPa, l_p 4 µm, 1000 µm² [pJ]"]["optocell"] == st["strain_energy_pJ"]
    assert rows["U_s disc, motor σ_yy (Eq. 30) [pJ]"]["optocell"] == st["disc_y_strain_energy_pJ"]
    assert rows["U_s hazard / U_s disc"]["optocell"] == st["strain_energy_ratio_to_disc_y"]
    assert rows["B_hazard / (2π r0), effective-boundary ratio"]["optocell"] == st["effective_boundary_ratio"]
    # the printed values and the verdicts: 0.29 / 0.24 pJ, 1.21, 1.23
    assert [rows[q]["paper"] for q in list(rows)[:4]] == [0.29, 0.24, 1.21, 1.23]
    assert [rows[q]["status"] for q in list(rows)[:4]] == ["deviation", "rounding", "deviation", "rounding"]
    assert 1.24 < st["strain_energy_ratio_to_disc_y"] < 1.26  # the hazard stores more: the paper's direction


def test_a_broken_value_fails_its_row_and_the_exit_status(tmp_path, capsys, monkeypatch):
    real = estimates.section10_values

    def broken():
        v = real()
        return {**v, "disc_y_pJ": v["disc_y_pJ"] * 1.05}  # 0.2542: outside 0.24 ± 0.005

    monkeypatch.setattr(estimates, "section10_values", broken)
    assert main(["reproduce", "--section", "10", "--json"]) == 1
    rows = {r["quantity"]: r for r in _json_out(capsys)}
    bad = rows["U_s disc, motor σ_yy (Eq. 30) [pJ]"]
    assert bad["status"] == "failed" and bad["tolerance"].startswith("|Δ| = 0.0142 > 0.005")
    assert rows["U_s hazard, σ_back 4 kPa, l_p 4 µm, 1000 µm² [pJ]"]["status"] == "deviation"  # untouched
    assert main(["reproduce", "--section", "10"]) == 1
    assert "FAILED [10] U_s disc, motor σ_yy (Eq. 30) [pJ]" in capsys.readouterr().out
    # with --out the report is still written (it is the result), and it says why the run failed
    out = tmp_path / "rep"
    assert main(["reproduce", "--section", "10", "--out", str(out), "--no-plots"]) == 1
    doc = json.loads((out / "report.json").read_text())
    assert doc["exit_status"] == 1 and doc["status_counts"]["failed"] == 1
    assert "| U_s disc, motor σ_yy (Eq. 30) [pJ] | 0.24 | 0.2542 | +5.9e-02 | **failed** |" in (out / "report.md").read_text()


def test_report_files_and_keys(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--section", "4", "--section", "9", "--out", str(out), "--quiet"]) == 0
    assert "wrote" in capsys.readouterr().out
    doc = json.loads((out / "report.json").read_text())
    assert doc["exit_status"] == 0 and {s["key"] for s in doc["sections"]} == {"4", "9"}
    assert all(ROW_KEYS <= set(r) for r in doc["rows"]) and len(doc["rows"]) == 19
    assert sum(doc["status_counts"].values()) == 19 and doc["status_counts"]["failed"] == 0
    rec = doc["record"]
    assert rec["argv"] == ["optocell", "reproduce", "--out", str(out), "--section", "4", "--section", "9", "--quiet"]
    assert rec["software"]["optocell"] and set(rec["section_wall_s"]) == {"4", "9"}
    for f in ("fig1_analytic.png", "fig2a_radial.png", "status_counts.png"):
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f
    md = (out / "report.md").read_text()
    assert "## Section 9: scaling estimates (Eqs. 35-37) (`--section 9`)" in md and "[fig2a_radial.png](fig2a_radial.png)" in md
    assert md.count("\n| ") == 19 + 2  # rows + the header line of two tables
    # Eq. 36's "≈ 1 µm" against the series value ≈ 7 µm, flagged as documented
    eq36 = next(r for r in doc["rows"] if r["quantity"].startswith("l_p, Eq. 36"))
    assert eq36["paper"] == 1.0 and round(eq36["optocell"], 2) == 6.95 and eq36["status"] == "deviation"


def test_bad_section_is_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "rep"
    assert main(["reproduce", "--section", "5", "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["optocell reproduce: error: --section: must be one or more of 4, 8, T2, T3, T4, 9, 10, "
                   "11, S1 (the flag repeated or comma-separated), got ['5']"]
    assert not out.exists() or not any(out.iterdir())


def test_table_sections_are_the_packages():
    assert T.REPRO_SECTIONS == tuple(reproduce.SECTIONS)
    assert reproduce.section_keys(["s1", "t2", "4"]) == ["4", "T2", "S1"]


def test_status_rules():
    assert half_unit("0.706280") == 5e-7 and half_unit("1e1") == 5.0
    assert judge("x", "q", "10", 10.0).status == "match"
    assert judge("x", "q", "0.24", 0.2449).status == "rounding"
    assert judge("x", "q", "0.24", 0.2451).status == "failed"
    dev = Expect(deviation="known", expected="0.50")
    assert judge("x", "q", "0.3", 0.503, dev).status == "deviation"
    assert judge("x", "q", "0.3", 0.51, dev).status == "failed"  # the documented value moved
    assert judge("x", "q", None, 1.0005, Expect(reference=1.0, reference_name="r", ref_tol=1e-3)).status == "computed"
    assert judge("x", "q", None, 1.002, Expect(reference=1.0, reference_name="r", ref_tol=1e-3)).status == "failed"
    assert judge("x", "q", None, 2.0, Expect(upper=1.0, bound_name="b")).status == "failed"
    assert judge("x", "q", "1", float("nan")).status == "failed"
    row = judge("x", "q", "0.24", 0.2421)
    assert row.broken(0.30).status == "failed" and row.status == "rounding"


#: every quantity issue 23 names: (section, a piece of the quantity's name)
REQUIRED = [
    ("8", "Y_s"), ("8", "Y_a = k_a/d²"), ("8", "tau = eta_c/E_c"),
    *[("8", f"l_p, Table 2 {c}") for c in ("Disc 500", "Disc 1000", "Disc 1500", "Hazard")],
    ("4", "U_s, Eq. 11"), ("4", "F_tot, Eq. 13"), ("4", "U_s, FE"), ("4", "F_tot, FE"), ("4", "max |u_r FE - Eq. 10|"),
    ("4", "(Eq. 16)"), ("4", "(Eq. 17)"), ("4", "(Eq. 23)"), ("4", "(Eq. 24)"),
    ("11", "peak U_s, listing protocol, vs legacy FEniCS"), ("11", "baseline U_s, listing as printed"),
    *[("T2", f"baseline U_s, {c}") for c in ("Disc 500", "Disc 1000", "Disc 1500", "Hazard")],
    *[("T3", f"σ_max, Eq. 34, {c}") for c in ("Disc 500", "Disc 1000", "Disc 1500", "Hazard")],
    *[("T4", f"σ_max, Eq. 34, {p} {ms} ms") for p in ("Disc", "Hazard") for ms in (10, 20, 50, 100, 150, 200)],
    *[("T4", f"peak U_s, {p} {ms} ms") for p in ("Disc", "Hazard") for ms in (10, 20, 50, 100, 150, 200)],
    ("9", "σ_back, Eq. 35"), ("9", "l_p, Eq. 36"), ("9", "U_s, Eq. 37"),
    ("10", "U_s hazard,"), ("10", "U_s disc"), ("10", "U_s hazard / U_s disc"), ("10", "B_hazard / (2π r0)"),
    ("S1", "Fig. S1a decay length"), ("S1", "Fig. S1g ANOVA"), ("S1", "actin order"), ("S1", "adhesion area"),
]


def test_every_quantity_of_the_issue_is_there(all_sections):
    rows = [r for s in all_sections for r in s.rows]
    missing = [(s, q) for s, q in REQUIRED if not any(r.section == s and q in r.quantity for r in rows)]
    assert not missing
    assert not reproduce.failed_rows(all_sections)
    by_q = {r.quantity: r for r in rows}
    # Table 4's hazard 10/20/50 ms σ_max are flagged; Table 3 rounds
    for ms in (10, 20, 50):
        assert by_q[f"σ_max, Eq. 34, Hazard {ms} ms [kPa]"].status == "deviation"
    assert all(by_q[f"σ_max, Eq. 34, {c} [kPa]"].status == "rounding" for c in ("Disc 500 µm²", "Disc 1000 µm²", "Hazard"))
    # the listing protocol reproduces the stored legacy FEniCS peak to its 6 printed digits
    fen = by_q["peak U_s, listing protocol, vs legacy FEniCS [pJ]"]
    assert fen.paper_text == "0.706280" and fen.status in ("match", "rounding")
    # every figure a section announces is linked from a row or listed under its table
    assert {f.name for s in all_sections for f in s.figures} >= {"fig1_analytic.png", "table3_timecourses.png",
                                                                  "table4_timecourses.png", "listing_timecourse.png"}


def test_docs_reproduce_md_is_generated_by_this_version(all_sections):
    committed = (ROOT / "docs" / "reproduce.md").read_text(encoding="utf-8")
    assert committed == docs_markdown(all_sections), "regenerate: python -m optocell.reproduce.docs"


def test_section9_estimates_from_the_printed_inputs(capsys):
    """Eqs. 35-37 by hand from Table 1 and Section 8 (F_tot 1 µN, r0 of a 1000 µm² disc)."""
    import math

    assert main(["reproduce", "--section", "9", "--json"]) == 0
    rows = {r["quantity"]: r for r in _json_out(capsys)}
    r0 = math.sqrt(1000 / math.pi)
    sigma = 1000.0 / (2 * math.pi * r0 * 1.0)  # nN / µm² = kPa
    h_eff = 1 / (1 / (50 * 2 * math.pi * 1.5) + 1 / 50)
    Ys = math.pi * 4.47 / h_eff  # nN/µm³
    Y = 1 / (1 / Ys + 1 / 2.5)
    lp = math.sqrt(10 * 1.0 / (Y * (1 - 0.25)))
    U37 = math.pi * sigma**2 * r0 / (2 * Ys * lp) / 1000  # fJ → pJ
    U37_printed = math.pi * 10.0**2 * r0 / (2 * Ys * 1.0) / 1000
    assert rows["σ_back, Eq. 35 (F_tot 1 µN, r0 of 1000 µm²) [kPa]"]["optocell"] == pytest.approx(sigma, rel=1e-12)
    assert rows["l_p, Eq. 36, Y from Y_s and Y_a in series [µm]"]["optocell"] == pytest.approx(lp, rel=1e-12)
    assert rows["U_s, Eq. 37 with Eq. 35's σ and Eq. 36's l_p (series value) [pJ]"]["optocell"] == pytest.approx(U37, rel=1e-12)
    assert rows["U_s, Eq. 37 with the printed σ ≈ 10 kPa and l_p ≈ 1 µm [pJ]"]["optocell"] == pytest.approx(U37_printed, rel=1e-12)
    assert [r["status"] for r in rows.values()] == ["rounding", "deviation", "rounding", "deviation", "computed"]


def test_table4_sigma_max_deviations_are_the_documented_five(all_sections):
    rows = [r for s in all_sections if s.key in ("T3", "T4") for r in s.rows if r.quantity.startswith("σ_max")]
    dev = {r.quantity: r for r in rows if r.status == "deviation"}
    assert sorted(dev) == sorted(f"σ_max, Eq. 34, {c} [kPa]" for c in
                                 ("Disc 150 ms", "Disc 200 ms", "Hazard 10 ms", "Hazard 20 ms", "Hazard 50 ms"))
    # the rounding of the printed σ0 (± 0.05 kPa) explains three of them, not Hazard 10 and 20 ms
    explained = {q for q, r in dev.items() if "explained by the rounding of σ0" in r.note}
    assert explained == {f"σ_max, Eq. 34, {c} [kPa]" for c in ("Disc 150 ms", "Disc 200 ms", "Hazard 50 ms")}
    assert all(r.status == "rounding" for r in rows if r.quantity not in dev)


def test_a_non_finite_value_is_a_failed_row_in_strict_json():
    from optocell.io.jsoncsv import dumps_json

    row = judge("x", "q", "1", float("inf"))
    assert row.status == "failed" and row.tolerance == "not a finite number"
    assert json.loads(dumps_json(row.to_dict()))["optocell"] is None
