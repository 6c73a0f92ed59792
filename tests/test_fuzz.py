"""Fuzz test of the command line (issue 14): generated option values and CSV contents.

Every generated input must give either exit 0 with finite, strict JSON on stdout, or exit 1
with error lines only (each ``optocell CMD: error: ...``, one line per bad field, no
traceback). Exit 2 (a runtime error: a bug, since every input here is a user input) fails.

Generated with hypothesis (derandomized: the same inputs on every run, no example database),
calling :func:`optocell.cli.main` in-process with tiny meshes so that it is fast. The
numbers of inputs per test are in ``N_EXAMPLES`` (measured: see the test report).
"""

from __future__ import annotations

import json
import math

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, example, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from optocell.cli import main  # noqa: E402

N_EXAMPLES = {"analytic": 300, "static": 40, "simulate": 60, "energy_csv": 200, "fit_csv": 30, "fit_options": 30,
              "batch_csv": 25, "validate": 100,
              # issue 20: the new surfaces
              "geojson": 50, "tensor": 60, "lab_csv": 25, "cache": 100}

SETTINGS = dict(deadline=None, derandomize=True, database=None, print_blob=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                       HealthCheck.data_too_large])

#: number texts: ordinary, edges, overflow, non-finite, not numbers
EDGE_NUMBERS = ["0", "-0", "1", "-1", "0.5", "1e-300", "-1e-300", "1e300", "-1e300", "1e308", "1e400", "inf", "-inf",
                "nan", "NaN", "", " ", "abc", "1,5", "0x10", "1e", "--1", "5e-324", "1e-12", "1e12", "3.75"]


def numbers(lo: float = -1e4, hi: float = 1e4):
    """Number texts: 3 in 4 drawn from the plausible range [lo, hi], else an edge case."""
    plausible = st.floats(lo, hi, allow_nan=False).map(lambda x: repr(float(x)))
    return st.one_of(plausible, plausible, plausible, st.sampled_from(EDGE_NUMBERS))


def _strict(text: str):
    def bad(c):
        raise AssertionError(f"non-strict JSON constant {c}")

    return json.loads(text, parse_constant=bad)


def _finite(obj, where="$"):
    if isinstance(obj, dict):
        for k, v in obj.items():
            _finite(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _finite(v, f"{where}[{i}]")
    elif isinstance(obj, float):
        assert math.isfinite(obj), where


def check(argv, capsys, command: str, stats=None, out_dir=None):
    """The contract: exit 0 + finite strict JSON (stdout and every JSON file in ``out_dir``),
    or exit 1 + error lines only and nothing written to ``out_dir``."""
    capsys.readouterr()
    code = main(argv + ([] if out_dir is None else ["--out", str(out_dir)]))
    if stats is not None:
        stats[code] = stats.get(code, 0) + 1
    out, err = capsys.readouterr()
    assert "Traceback" not in err, (argv, err)
    if out_dir is not None:
        leftovers = [p.name for p in out_dir.parent.iterdir() if p.name.startswith(f".{out_dir.name}.")]
        assert not leftovers, leftovers  # no staging folder or lock file left behind
    if code == 0:
        doc = _strict(out)
        _finite(doc)
        for f in ([] if out_dir is None else sorted(out_dir.rglob("*.json"))):
            _finite(_strict(f.read_text(encoding="utf-8")))
        return doc
    if out_dir is not None and "cell(s) failed" not in err:  # (batch records its failed cells, then exits 1)
        assert not out_dir.exists(), (argv, sorted(p.name for p in out_dir.iterdir()))
    assert code == 1, (argv, code, err)
    lines = [ln for ln in err.strip().splitlines() if not ln.startswith("WARNING ")]
    assert lines, (argv, err)
    for ln in lines:
        assert ln.startswith(f"optocell {command}: error: ") or ln.startswith("optocell: error: "), (argv, err)
    return None


ANALYTIC_OPTS = {"--area": numbers(1, 1e5), "--radius": numbers(0.5, 200), "--lp": numbers(0.01, 100),
                 "--sigma-back": numbers(-50, 50), "--E-c": numbers(0.01, 1e3), "--nu-c": numbers(-1, 0.5),
                 "--h-c": numbers(0.01, 10), "--E-s": numbers(0.01, 1e3)}

STATIC_OPTS = {
    "--area": numbers(200, 3000), "--lp": numbers(0.5, 50), "--sigma-back": numbers(-10, 10),
    "--E-c": numbers(0.1, 1e3), "--nu-c": numbers(-0.9, 0.5),
    "--motor": st.sampled_from(["y", "x", "isotropic", "default", "30", "inf", "nan", "sideways", "", "1e400",
                                "tensor:1,0,0", "aic:2"]),
    "--pattern": st.sampled_from(["disc", "disc", "donut", "hazard", "square", "h", "foo", ""]),
    "--mesh-grading": numbers(1, 4),
}

SIM_OPTS = {
    "--model": st.sampled_from(["kelvin-voigt", "elastic", "maxwell", "viscous", "solid", "foo"]),
    "--profile": st.sampled_from(["double-sigmoid", "rectangular", "exponential", "none", "sigmoid", "bar"]),
    "--sigma0": numbers(0, 10), "--t-act": numbers(0, 80), "--tau-act": numbers(0.5, 60),
    "--eta-c": numbers(1, 1e4), "--dt": st.sampled_from(["1", "2", "0.5", "0", "-1", "7", "nan", "1e-9"]),
    "--run-in": numbers(0, 1e3),
    "--pa-region": st.sampled_from(["disc:0,0,5", "disc:0,0,inf", "disc:nan,0,5", "half:0,inf", "half:30,2",
                                    "foo", "disc:0,0", "disc:100,100,1"]),
    "--pulse-onsets": st.sampled_from(["0,200", "0", "a,b", "inf", ""]),
}


def _argv(base, opts):
    return list(base) + [f"{k}={v}" for k, v in opts.items()]


def _options(table, max_size=3):
    return st.dictionaries(st.sampled_from(sorted(table)), st.just(None), max_size=max_size).flatmap(
        lambda keys: st.fixed_dictionaries({k: table[k] for k in keys}))


def _report(name, stats, record_property):
    n = sum(stats.values())
    record_property(f"fuzz_{name}_inputs", n)
    record_property(f"fuzz_{name}_exit_codes", dict(stats))
    print(f"fuzz {name}: {n} inputs, exit codes {dict(sorted(stats.items()))}")
    assert stats.get(0, 0) >= max(1, 0.05 * n), stats  # the generator also reaches the working paths
    return n


#: command-line option fuzzing: (name, base argv, option table, writes an --out folder)
OPTION_FUZZ = [
    ("analytic", ["analytic", "--json"], ANALYTIC_OPTS, False),
    ("static", ["static", "--json", "--mesh-size", "4"], STATIC_OPTS, True),
    ("simulate", ["simulate", "--json", "--no-progress", "--mesh-size", "4", "--t-start", "-20", "--t-end", "100",
                  "--area", "500"], SIM_OPTS, True),
]


@pytest.mark.parametrize("name, base, table, with_out", OPTION_FUZZ, ids=[c[0] for c in OPTION_FUZZ])
def test_fuzz_options(name, base, table, with_out, tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES[name], **SETTINGS)
    @given(_options(table))
    @example({})  # the defaults: a working run is always among the inputs
    def run(opts):
        out = tmp_path / f"o{sum(stats.values())}" if with_out else None
        check(_argv(base, opts), capsys, base[0], stats, out_dir=out)

    run()
    _report(name, stats, record_property)


# ------------------------------------------------------------------------ CSV contents
CELLS = st.one_of(numbers(0, 2), st.sampled_from(["", "NA", "nan", "inf", "-inf", "1e309", '"1,5"', "x"]))


@st.composite
def csv_texts(draw, header=("cell_id", "condition", "time_s", "strain_energy_pJ"), good=0.97):
    """A table: mostly well-formed rows (a plausible curve), some bad cells, ragged rows,
    duplicate or missing columns, other delimiters and encodings."""
    cols = list(draw(st.sampled_from([header] * 6 + [header[-2:], header + ("strain_energy_pJ",), ("a", "b"),
                                                     header[:-1], ("time_s", "time_s")])))
    delim = draw(st.sampled_from([",", ",", ";", "\t"]))
    n = draw(st.one_of(st.integers(0, 6), st.integers(25, 40), st.integers(25, 40)))
    cid = draw(st.sampled_from(["c1", "c2"]))
    clean = draw(st.integers(0, 2)) > 0  # two in three tables have no bad cell at all
    rows = []
    for i in range(n):
        t = 10 * i - 100
        row = []
        for c in cols:
            bad = not clean and draw(st.floats(0, 1)) > good
            if c == "cell_id":
                row.append(draw(st.sampled_from(["", "c1", "c2"])) if bad else (cid if i % 2 else "c3"))
            elif c == "condition":
                row.append(draw(st.sampled_from(["ctrl", "drug"])))
            elif c == "time_s":
                row.append(draw(CELLS) if bad else str(t))
            else:
                row.append(draw(CELLS) if bad else repr(0.3 + (0.2 * math.exp(-max(t, 0) / 100) if t > 0 else 0)))
        if not clean and draw(st.integers(0, 30)) == 0:
            row = row[:-1]  # a ragged row
        rows.append(delim.join(row))
    text = delim.join(cols) + "\n" + "\n".join(rows) + ("\n" if rows else "")
    enc = draw(st.sampled_from(["utf-8", "utf-8", "utf-8", "utf-8-sig", "utf-16", "latin-1"]))
    return text.encode(enc, errors="replace")


def _good_table(cols, cells=("c1", "c3")) -> bytes:
    rows = []
    for i in range(30):
        t = 10 * i - 100
        u = 0.3 + (0.2 * math.exp(-t / 100) if t > 0 else 0)
        for c in cells:
            vals = {"cell_id": c, "condition": "ctrl", "time_s": str(t), "strain_energy_pJ": repr(u), "std_pJ": "0.01"}
            rows.append(",".join(vals[k] for k in cols))
    return (",".join(cols) + "\n" + "\n".join(rows) + "\n").encode()


GOOD_CELLS = _good_table(("cell_id", "condition", "time_s", "strain_energy_pJ"))
GOOD_CURVE = _good_table(("time_s", "strain_energy_pJ", "std_pJ"), cells=("c1",))


def test_fuzz_analyze_energy_csv(tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES["energy_csv"], **SETTINGS)
    @given(csv_texts())
    @example(GOOD_CELLS)
    def run(data):
        f = tmp_path / "cells.csv"
        f.write_bytes(data)
        check(["analyze", "energy", str(f), "--pa-time", "0", "--json"], capsys, "analyze", stats)

    run()
    _report("energy_csv", stats, record_property)


def test_fuzz_fit_csv(tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES["fit_csv"], **SETTINGS)
    @given(csv_texts(header=("time_s", "strain_energy_pJ", "std_pJ")))
    @example(GOOD_CURVE)
    def run(data):
        f = tmp_path / "curve.csv"
        f.write_bytes(data)
        check(["fit", str(f), "--lp", "3", "--area", "500", "--mesh-size", "4", "--model", "elastic",
               "--profile", "rectangular", "--json"], capsys, "fit", stats)

    run()
    _report("fit_csv", stats, record_property)


FIT_OPTS = {
    "--pa-time": numbers(-50, 50), "--dt": st.sampled_from(["1", "0.5", "5", "0", "nan", "1e9"]),
    "--model": st.sampled_from(["elastic", "kelvin-voigt", "maxwell", "viscous", "foo"]),
    "--profile": st.sampled_from(["rectangular", "exponential", "double-sigmoid", "none"]),
    "--lp": numbers(0.5, 20), "--area": numbers(200, 2000), "--motor": st.sampled_from(["y", "isotropic", "45", "q"]),
    "--pattern": st.sampled_from(["disc", "donut", "hazard", "nope"]),
}


def _curve_file(path):
    t = [10.0 * i - 100 for i in range(40)]
    u = [0.3 + (0.2 * math.exp(-tt / 100) if tt > 0 else 0) for tt in t]
    path.write_text("time_s,strain_energy_pJ\n" + "".join(f"{a},{b!r}\n" for a, b in zip(t, u)))
    return path


def test_fuzz_fit_options(tmp_path, capsys, record_property):
    stats = {}
    curve = _curve_file(tmp_path / "curve.csv")

    @settings(max_examples=N_EXAMPLES["fit_options"], **SETTINGS)
    @given(_options(FIT_OPTS, max_size=2))
    @example({})  # the defaults: a working run is always among the inputs
    def run(opts):
        base = ["fit", str(curve), "--mesh-size", "4", "--no-plot", "--json"]
        opts = {"--lp": "3", "--area": "500", "--model": "elastic", "--profile": "rectangular", **opts}
        check(_argv(base, opts), capsys, "fit", stats, out_dir=tmp_path / f"o{sum(stats.values())}")

    run()
    _report("fit_options", stats, record_property)


def test_fuzz_batch_csv(tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES["batch_csv"], **SETTINGS)
    @given(csv_texts())
    @example(GOOD_CELLS)
    def run(data):
        f = tmp_path / "cells.csv"
        f.write_bytes(data)
        check(["batch", str(f), "--lp", "3", "--area", "500", "--mesh-size", "4", "--model", "elastic",
               "--profile", "rectangular", "--workers", "1", "--no-plot", "--no-progress", "--json"], capsys,
              "batch", stats, out_dir=tmp_path / f"o{sum(stats.values())}")

    run()
    _report("batch_csv", stats, record_property)


CONFIG_KEYS = {
    "area_um2": st.one_of(st.floats(100, 3000), st.sampled_from([0, -5, 1e-2, 1e308, float("nan"), float("inf"), "big"])),
    "mesh_size_um": st.sampled_from([0, -1, 4, 1e-9, float("nan"), "x"]),
    "motor": st.sampled_from(["y", "sideways", 45, float("inf"), True]),
    "pa_region": st.sampled_from(["disc:0,0,5", "foo", "half:0,inf"]),
    "fields_every": st.sampled_from([1, 0, 2.7, -3, "ten"]),
    "model": st.sampled_from(["maxwell", "foo", 3]),
    "sigma_back_kPa": st.one_of(st.floats(-20, 20), st.floats(allow_nan=True, allow_infinity=True), st.just("4")),
    "unknown_key": st.just(1),
}


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if v != v else ("inf" if v > 0 else "-inf")
    return repr(v)


def test_fuzz_validate_config_agrees_with_simulate(tmp_path, capsys, record_property):
    """validate-config says valid exactly when simulate accepts the config."""
    stats = {}

    @settings(max_examples=N_EXAMPLES["validate"], **SETTINGS)
    @given(_options(CONFIG_KEYS, max_size=2))
    @example({})  # the defaults: a working run is always among the inputs
    def run(cfg):
        f = tmp_path / "run.toml"
        cfg = {"mesh_size_um": 4, "t_start_s": -10, "t_end_s": 20, **cfg}  # small and short unless drawn
        f.write_text("[simulate]\n" + "".join(f"{k} = {_toml_value(v)}\n" for k, v in cfg.items()), encoding="utf-8")
        capsys.readouterr()
        valid = main(["validate-config", str(f)])
        _, err = capsys.readouterr()
        assert valid in (0, 1) and "Traceback" not in err
        argv = ["simulate", str(f), "--json", "--no-progress"]
        code = check(argv, capsys, "simulate", stats) is not None
        assert (valid == 0) == code, (cfg, err)

    run()
    _report("validate", stats, record_property)


# ---------------------------------------------------------------- issue 20: new surfaces
COORD = st.one_of(st.floats(-40, 40), st.floats(-40, 40), st.sampled_from(
    [0.0, 1e-7, -1e-7, 1e7, 1e9, 1e15, 1e300, float("inf"), float("nan"), "x", None, True]))


@st.composite
def geojson_texts(draw):
    """Pattern files: squares/polygons (near, far off, tiny), holes, islands, 3-D positions,
    bad types and nesting, outlines, motors; a few are not JSON at all."""
    kind = draw(st.integers(0, 19))
    if kind == 0:
        return draw(st.sampled_from(["", "{", "[]", "null", '{"type":"FeatureCollection","features":' + "[" * 3000 + "]" * 3000 + "}"]))
    c = draw(st.sampled_from([0.0, 0.0, 0.0, 3.0, 1e4, 1e7, 1e9]))
    h = draw(st.sampled_from([15.0, 15.0, 20.0, 8.0, 1e-7, 1e-3, 1e5]))
    ring = [[c - h, c - h], [c + h, c - h], [c + h, c + h], [c - h, c + h], [c - h, c - h]]
    if kind in (1, 2):  # random vertices (self-intersections, degenerate rings, bad values)
        ring = [[draw(COORD), draw(COORD)] for _ in range(draw(st.integers(0, 6)))]
    if kind == 3:
        ring = [p + [draw(COORD)] for p in ring]  # 3-D positions
    rings = [ring]
    if draw(st.integers(0, 3)) == 0:  # a hole, maybe tiny or outside
        hh = draw(st.sampled_from([3.0, 1e-7, 30.0]))
        rings.append([[c - hh, c - hh], [c - hh, c + hh], [c + hh, c + hh], [c + hh, c - hh], [c - hh, c - hh]])
    feats = [{"type": "Feature", "properties": {"role": "adhesive"}, "geometry": {"type": "Polygon", "coordinates": rings}}]
    if draw(st.integers(0, 3)) == 0:  # an island (maybe tiny)
        e = draw(st.sampled_from([2.0, 1e-7]))
        feats.append({"type": "Feature", "properties": {"role": "adhesive"}, "geometry": {
            "type": "Polygon", "coordinates": [[[c + h + 1, c], [c + h + 1 + e, c], [c + h + 1 + e, c + e], [c + h + 1, c]]]}})
    if draw(st.integers(0, 4)) == 0:
        feats.append({"type": "Feature", "properties": {"role": draw(st.sampled_from(["outline", "outline", "cell", None]))},
                      "geometry": {"type": "Polygon", "coordinates": [[[c - 2 * h, c - 2 * h], [c + 2 * h, c - 2 * h],
                                                                       [c + 2 * h, c + 2 * h], [c - 2 * h, c - 2 * h]]]}})
    doc = {"type": draw(st.sampled_from(["FeatureCollection"] * 9 + ["Feature"])), "features": feats}
    if draw(st.integers(0, 3)) == 0:
        doc["properties"] = {"default_motor": draw(st.sampled_from(["y", "hazard", "bogus", 5, None, "tensor:1,0,0"]))}
    if draw(st.integers(0, 9)) == 0:
        doc["units"] = draw(st.sampled_from(["um", "mm", 3]))
    return json.dumps(doc, allow_nan=True)


def test_fuzz_geojson_pattern_files(tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES["geojson"], **SETTINGS)
    @given(geojson_texts())
    def run(text):
        f = tmp_path / "p.geojson"
        f.write_text(text, encoding="utf-8")
        doc = check(["static", "--pattern-file", str(f), "--mesh-size", "4", "--no-plots", "--json"], capsys,
                    "static", stats)
        if doc is not None:
            assert doc["strain_energy_pJ"] >= 0

    run()
    _report("geojson", stats, record_property)


TENSOR_PART = st.one_of(numbers(-2, 2), st.sampled_from(["1e-300", "1e150", "-1e-300", "1e-7", "1e3", "1001"]))
MOTORS = st.one_of(
    st.tuples(TENSOR_PART, TENSOR_PART, TENSOR_PART).map(lambda t: "tensor:" + ",".join(t)),
    st.one_of(numbers(-1, 1), st.sampled_from(["-0.999999999", "-0.998", "0.999999", "-1", "1"])).map(lambda a: "aic:" + a),
)


def test_fuzz_motor_tensors(tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES["tensor"], **SETTINGS)
    @given(MOTORS)
    @example("tensor:1,0.5,0.1")
    def run(motor):
        doc = check(["static", "--motor", motor, "--mesh-size", "4", "--area", "500", "--no-plots", "--json"], capsys,
                    "static", stats)
        if doc is not None:  # accepted: inside the stress range, so a result of ordinary size
            assert 0 <= doc["strain_energy_pJ"] < 1e6

    run()
    _report("tensor", stats, record_property)


LAB_TIME = st.sampled_from([("time_s", 1.0), ("time_min", 1 / 60), ("Time (s)", 1.0), ("t [min]", 1 / 60),
                            ("time_h", 1 / 3600), ("frame", None), ("time_ms", 1000.0)])
LAB_ENERGY = st.sampled_from([("strain_energy_pJ", 1.0), ("strain_energy_J", 1e-12), ("U_s (fJ)", 1e3),
                              ("energy_pJ", 1.0), ("strain energy [pJ]", 1.0), ("Us", 1.0)])


@st.composite
def lab_csvs(draw):
    """Lab tables: unit-bearing names in several spellings, comments, decimal commas, extra
    columns, PA marker columns."""
    (tname, tf), (ename, ef) = draw(LAB_TIME), draw(LAB_ENERGY)
    delim = draw(st.sampled_from([",", ";", "\t"]))
    comma = delim == ";" and draw(st.booleans())
    extra = draw(st.sampled_from([[], ["std_pJ"], ["cell"], ["pa"]]))
    lines = ["# exported by the lab's TFM pipeline"] if draw(st.booleans()) else []
    lines.append(delim.join([tname, ename] + extra))
    for i in range(draw(st.sampled_from([40, 40, 3, 0]))):
        t = 10.0 * i - 100
        u = 0.3 + (0.2 * math.exp(-t / 100) if t > 0 else 0)
        vals = [repr(i if tf is None else t * tf), repr(u * ef)]
        vals += [{"std_pJ": "0.01", "cell": "c1", "pa": "1" if i == 10 else "0"}[x] for x in extra]
        if comma:
            vals = [v.replace(".", ",") for v in vals]
        lines.append(delim.join(vals))
    return "\n".join(lines) + "\n"


def test_fuzz_lab_csvs(tmp_path, capsys, record_property):
    stats = {}

    @settings(max_examples=N_EXAMPLES["lab_csv"], **SETTINGS)
    @given(lab_csvs(), st.sampled_from([[], ["--frame-interval", "10"], ["--time-unit", "min"], ["--pa-time", "0"]]))
    @example(GOOD_CURVE.decode(), [])
    def run(text, extra):
        f = tmp_path / "lab.csv"
        f.write_text(text, encoding="utf-8")
        check(["fit", str(f), "--lp", "3", "--area", "500", "--mesh-size", "4", "--model", "elastic",
               "--profile", "rectangular", "--no-plot", "--json", *extra], capsys, "fit", stats)

    run()
    _report("lab_csv", stats, record_property)


def _tamper_entry(f, how: int, k: int, other):
    """One way of damaging a cache entry on disk (``k`` picks offsets and values)."""
    import numpy as np

    data = f.read_bytes()
    if how == 0:  # flip a byte
        i = k % max(1, len(data))
        f.write_bytes(data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1:] if data else b"x")
    elif how == 1:  # truncate
        f.write_bytes(data[: k % max(1, len(data))])
    elif how in (2, 3, 4):  # edit content or header, recompute the checksum (a careful forger)
        with np.load(f) as z:
            d = {n: z[n] for n in z.files}
        meta = json.loads(bytes(d.pop("__meta__")).decode())
        if how == 2:
            d["x"] = d["x"] * (1.0 + 1e-3 * (1 + k % 7))
        elif how == 3:
            meta[["kind", "key", "format", "optocell", "hmac", "arrays"][k % 6]] = ["zz", "0" * 32, 9, "0.0", "0" * 64, []][k % 6]
        else:
            d["extra"] = np.arange(3)
        meta["checksum"] = __import__("optocell").cache.checksum(d)
        if how == 4:
            meta["arrays"] = sorted(d)
        with open(f, "wb") as fh:
            np.savez(fh, **d, __meta__=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8))
    elif how == 5:  # the entry of another key under this name, header edited to match
        f.write_bytes(other.read_bytes())
        _tamper_entry(f, 3, 1, None)  # key field set to "000..": still signed for the other key
    else:  # replaced by someone else's file
        f.write_bytes(b"not an entry" * (k % 5))


def test_fuzz_cache_tampering(tmp_path, monkeypatch, record_property):
    """Any damage to an entry: the value returned is always the one a fresh build gives."""
    import numpy as np

    from optocell import cache

    monkeypatch.setenv("OPTOCELL_CACHE_DIR", str(tmp_path / "cache"))
    stats = {}

    def build(v):
        return lambda: {"x": np.linspace(0.0, 1.0, 50) * v, "i": np.arange(4)}

    @settings(max_examples=N_EXAMPLES["cache"], **SETTINGS)
    @given(st.integers(0, 6), st.integers(0, 10**6), st.sampled_from([1.0, 2.0, 3.0]))
    def run(how, k, v):
        cache.load_or_build("demo", [v], build(v))
        other = cache.load_or_build("demo", [v + 10], build(v + 10)) and cache.entry_path("demo", cache.make_key("demo", [v + 10]))
        f = cache.entry_path("demo", cache.make_key("demo", [v]))
        _tamper_entry(f, how, k, other)
        got = cache.load_or_build("demo", [v], build(v))
        np.testing.assert_array_equal(got["x"], build(v)()["x"])
        again = cache.read_entry(f, "demo", f.stem)  # rebuilt and signed again
        np.testing.assert_array_equal(again["x"], build(v)()["x"])
        stats[how] = stats.get(how, 0) + 1

    run()
    n = sum(stats.values())
    record_property("fuzz_cache_inputs", n)
    print(f"fuzz cache: {n} tamperings, by kind {dict(sorted(stats.items()))}")
    assert len(stats) == 7  # every kind of damage was tried
