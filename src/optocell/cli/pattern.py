"""``optocell pattern show|export``: check a micropattern before simulating it, or write it to a file.

* ``optocell pattern show NAME|FILE --out DIR`` draws the adhesive region, the cell outline
  and the mesh (``pattern.png``) and writes their areas and mesh size (``pattern.json``);
* ``optocell pattern export NAME|FILE --out FILE.geojson`` writes the pattern as a GeoJSON
  pattern file (see docs/patterns.md).

``NAME|FILE`` is a named pattern (``h``, ``crossbow``, ...), a GeoJSON pattern file, or a mask
image (``.png``/``.tif``, with ``--pixel-size``). The size options are those of ``static``.
"""

from __future__ import annotations

from pathlib import Path

from . import options
from .common import print_json, print_table

__all__ = ["register", "describe", "run"]

_IMAGE = (".png", ".tif", ".tiff")
_GEOJSON = (".geojson", ".json")


def register(sub):
    p = sub.add_parser("pattern", help="draw a micropattern with its outline and mesh, or export it as GeoJSON")
    actions = p.add_subparsers(dest="action", metavar="ACTION", parser_class=type(p))
    source = ("source", {"metavar": "NAME|FILE", "help": "named pattern, GeoJSON pattern file or mask image"})
    for action, text in (("show", "pattern.png (pattern, outline, mesh) and pattern.json in --out DIR"),
                         ("export", "write the pattern as a GeoJSON pattern file (--out FILE.geojson)")):
        # table rows "pattern show|export"; export's --out is a file, not an output folder to claim
        q = options.add_command(actions, action, run, text, source, table=f"pattern {action}")
        q.set_defaults(out_is_file=action == "export")
    p.set_defaults(func=lambda args: (p.print_help(), 1)[1])


def _values(args) -> dict:
    v = options.run_spec(args, options.table_command(args)).values()
    src = args.source
    suffix = Path(src).suffix.lower()
    if suffix in _GEOJSON:
        v["pattern_file"] = src
    elif suffix in _IMAGE:
        v["pattern_image"] = src
    else:
        from ..errors import InputError
        from ..patterns import PATTERN_NAMES

        src = src.strip().lower()  # names are case-insensitive (pattern show H)
        if src not in PATTERN_NAMES:
            raise InputError(f"NAME|FILE: must be a pattern name ({', '.join(PATTERN_NAMES)}), a .geojson file "
                             f"or a mask image (.png, .tif), got {src!r}")
        v["pattern"] = src
    return v


def describe(pattern, mesh=None) -> dict:
    """Areas (and mesh size) of a pattern, the content of ``pattern.json``."""
    from ..geometry import pattern_geometry

    adh, out = pattern_geometry(pattern)
    d = {
        "pattern": pattern.name,
        "kind": pattern.kind,
        "default_motor": pattern.default_motor,
        "outline_area_um2": float(pattern.cell_area_um2),
        "adhesive_area_um2": float(adh.area),
        "parameters": {k: v for k, v in pattern.params},
    }
    if mesh is not None:
        edges = {tuple(sorted(e)) for t in mesh.triangles.tolist() for e in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}
        d.update({
            "mesh_size_um": mesh.mesh_size_um,
            "mesh_grading": mesh.grading,
            "n_triangles": mesh.n_triangles,
            "n_vertices": int(len(mesh.points)),
            "n_dofs": 2 * (int(len(mesh.points)) + len(edges)),  # P2 vector: vertices + edge midpoints
            "mesh_cell_area_um2": mesh.cell_area_um2,
            "mesh_adhesive_area_um2": mesh.adhesive_area_um2,
        })
    return d


def run(args) -> int:
    from ..specs.build import build_pattern

    v = _values(args)
    pattern = build_pattern(v)
    if args.action == "export":
        from ..io.geojson import write_pattern_file

        out = Path(args.out)
        if out.exists() and not out.is_dir() and not getattr(args, "overwrite", False):
            from ..errors import InputError

            raise InputError(f"--out: {out} exists; pass --overwrite to replace it, or choose another file name")
        if out.is_symlink():
            import os

            out = Path(os.path.realpath(out))  # write the file the link points to; the link stays
        if out.is_dir():
            from ..errors import InputError

            raise InputError(f"--out: {out} is a folder; give the pattern file name (FILE.geojson)")
        if out.suffix.lower() not in _GEOJSON:
            from ..errors import InputError

            raise InputError(f"--out: the pattern file must end in .geojson, got {out.name!r}")
        d = describe(pattern)
        try:
            write_pattern_file(pattern, out)
        except OSError as exc:  # an input error: the path given cannot hold the file (was exit 2, no option)
            from ..errors import InputError

            raise InputError(f"--out: cannot write {out} ({exc.strerror or exc})") from None
        d["file"] = str(out)
    else:
        from ..io.jsoncsv import write_json
        from ..io.outdir import staged_dir
        from ..mesh import build_mesh
        from ..plot.pattern import pattern_figure

        mesh = build_mesh(pattern, v.get("mesh_size"), grading=v.get("mesh_grading"))
        d = describe(pattern, mesh)
        with staged_dir(args.out, "pattern") as tmp:
            pattern_figure(pattern, mesh, tmp / "pattern.png")
            write_json(tmp / "pattern.json", d)
    if args.json:
        print_json(d)
    else:
        print_table({k: val for k, val in d.items() if not isinstance(val, dict)})
    return 0
