"""Pattern files: GeoJSON FeatureCollections in µm (``--pattern-file``, ``pattern export``).

Format (coordinates in µm, x right, y up; the cell is usually centred at the origin)::

    {"type": "FeatureCollection",
     "units": "um",                                   # optional; µm is the only unit
     "features": [
       {"type": "Feature", "properties": {"role": "adhesive"},
        "geometry": {"type": "Polygon", "coordinates": [[[x, y], ...], [hole...]]}},
       {"type": "Feature", "properties": {"role": "outline"},
        "geometry": {"type": "Polygon", "coordinates": [[[x, y], ...]]}}]}

* ``"role": "adhesive"`` (in ``properties`` or on the feature itself): a Polygon or
  MultiPolygon of the adhesive (fibronectin) region. Holes are kept, several features and
  overlapping pieces are merged (shapely union).
* ``"role": "outline"`` (optional, at most one, a Polygon): the cell outline. Default: the
  convex hull of the adhesive region.

Anything else (invalid JSON, a self-intersecting ring, an empty region, adhesive area outside
the outline, a feature without a known role) is one :class:`~optocell.InputError` naming
the option and the file.
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path
from typing import Optional

from ..errors import InputError

__all__ = ["ROLES", "check_readable_file", "parse_pattern", "read_pattern_file", "pattern_to_geojson",
           "write_pattern_file"]

log = logging.getLogger(__name__)
ROLES = ("adhesive", "outline")
_UNITS = ("um", "µm", "μm", "micrometer", "micrometre", "micron", "microns")


def check_readable_file(p: Path, field: str, what: str = "file") -> None:
    """See :func:`optocell.inputfiles.check_readable`."""
    from ..inputfiles import check_readable

    check_readable(p, field, what)


def _role(feat: dict) -> Optional[str]:
    props = feat.get("properties") or {}
    role = props.get("role", feat.get("role")) if isinstance(props, dict) else feat.get("role")
    return role.strip().lower() if isinstance(role, str) else role


def parse_pattern(data, field: str = "pattern_file", name: str = "pattern_file"):
    """A GeoJSON object (already parsed) → :class:`~optocell.shapes.Pattern`."""
    from shapely.geometry import shape

    from ..geometry import check_geometry, from_geometry

    if not isinstance(data, dict) or data.get("type") != "FeatureCollection":
        raise InputError(f"{field}: expected a GeoJSON FeatureCollection, got {type(data).__name__ if not isinstance(data, dict) else repr(data.get('type'))}")
    units = data.get("units", (data.get("properties") or {}).get("units") if isinstance(data.get("properties"), dict) else None)
    if units is not None and str(units).strip().lower() not in _UNITS:
        raise InputError(f"{field}: coordinates must be in µm (\"units\": \"um\"), got units {units!r}")
    feats = data.get("features")
    if not isinstance(feats, list) or not feats:
        raise InputError(f"{field}: the FeatureCollection has no features")
    adhesive, outlines = [], []
    for i, feat in enumerate(feats):
        if not isinstance(feat, dict) or feat.get("type") != "Feature":
            raise InputError(f"{field}: feature {i} is not a GeoJSON Feature")
        role = _role(feat)
        if role not in ROLES:
            raise InputError(f"{field}: feature {i} needs \"role\": \"adhesive\" or \"outline\", got {role!r}")
        _check_positions(feat.get("geometry"), field, f"feature {i} ({role})")
        try:
            geom = shape(feat.get("geometry"))
        except Exception as exc:  # shapely raises several types for malformed coordinates
            raise InputError(f"{field}: feature {i} ({role}) has malformed geometry ({type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else 'bad coordinates'})") from None
        check_geometry(geom, field, f"feature {i} ({role})")
        (adhesive if role == "adhesive" else outlines).append(geom)
    if not adhesive:
        raise InputError(f"{field}: no feature with \"role\": \"adhesive\" (the adhesive region is empty)")
    if len(outlines) > 1:
        raise InputError(f"{field}: at most one feature with \"role\": \"outline\", got {len(outlines)}")
    props = data.get("properties") if isinstance(data.get("properties"), dict) else {}
    motor = _default_motor(props.get("default_motor", "isotropic"), field)
    pattern = from_geometry(adhesive, outlines[0] if outlines else None, name=str(props.get("name") or name),
                            default_motor=motor, field=field)
    from ..motor import motor_field

    try:
        motor_field(motor, pattern, "default_motor")
    except InputError as exc:
        raise InputError(f"{field}: properties.default_motor: {str(exc).split(': ', 1)[-1]}") from None
    return pattern


def _default_motor(motor, field: str) -> str:
    """The file's ``default_motor``; 'hazard' (Eq. 31: per-arm angles of the named hazard pattern,
    which a polygon file cannot carry) becomes 'isotropic' with a note."""
    if not isinstance(motor, str):
        raise InputError(f"{field}: properties.default_motor must be a motor name (isotropic, x, y, aic:A, "
                         f"tensor:Nxx,Nyy,Nxy or an angle), got {motor!r}")
    if motor.strip().lower() == "hazard":
        log.warning("%s: the file's default_motor 'hazard' (Eq. 31) needs the named hazard pattern; the polygons "
                    "are used with the isotropic motor (give `motor` for another)", field)
        return "isotropic"
    return motor


def _check_positions(geom, field: str, where: str) -> None:
    """Every position must be [x, y] (µm): 3-D positions are refused, saying so."""
    def walk(c, depth):
        if depth > 4 or not isinstance(c, list):
            return
        if c and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in c):
            if len(c) != 2:
                raise InputError(f"{field}: {where}: positions must be [x, y] in µm (2-D), got {len(c)} numbers "
                                 f"({c[:4]!r})")
            return
        for x in c:
            walk(x, depth + 1)

    if isinstance(geom, dict):
        walk(geom.get("coordinates"), 0)


def read_pattern_file(path, field: str = "pattern_file"):
    """Read a GeoJSON pattern file (see module doc) → :class:`~optocell.shapes.Pattern`.

    Errors read ``"<field>: <file name>: <problem>"``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from optocell import read_pattern_file, square, write_pattern_file
    >>> with tempfile.TemporaryDirectory() as d:
    ...     f = write_pattern_file(square(400.0), pathlib.Path(d) / "sq.geojson")
    ...     round(read_pattern_file(f).cell_area_um2, 6)
    400.0
    """
    p = Path(path)
    check_readable_file(p, field, "pattern file")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{field}: {p.name} is not valid JSON ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise InputError(f"{field}: {p.name}: arrays nested too deeply to be a pattern file "
                         "(GeoJSON polygons nest 4 levels)") from None
    except OSError as exc:
        raise InputError(f"{field}: cannot read {p} ({exc.strerror or exc})") from None
    try:
        return parse_pattern(data, field, name=p.stem)
    except InputError as exc:
        msg = str(exc)
        head = f"{field}: "
        raise InputError(head + p.name + ": " + (msg[len(head):] if msg.startswith(head) else msg)) from None
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise InputError(f"{field}: {p.name}: not a pattern file ({type(exc).__name__}: {exc})") from None


def pattern_to_geojson(pattern) -> dict:
    """Any pattern → GeoJSON FeatureCollection (µm). Curved boundaries (disc, donut, hazard
    arcs) are written as polygons with a vertex every 1° (see :mod:`optocell.geometry`)."""
    from shapely.geometry import mapping

    from ..geometry import pattern_geometry

    import shapely
    from shapely.geometry.polygon import orient

    adh, out = pattern_geometry(pattern)

    def geo(g):  # RFC 7946 winding: exteriors counter-clockwise, holes clockwise
        parts = [orient(q, 1.0) for q in shapely.get_parts(g)]
        g = parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)
        return json.loads(json.dumps(mapping(g), default=list))  # tuples → lists

    params = {k: (v if not isinstance(v, float) or math.isfinite(v) else None) for k, v in pattern.params}
    return {
        "type": "FeatureCollection",
        "units": "um",
        "properties": {"name": pattern.name, "kind": pattern.kind,
                       # Eq. 31 (per-arm angles) exists only on the named hazard pattern: not in a file
                       "default_motor": "isotropic" if pattern.default_motor == "hazard" else pattern.default_motor,
                       "adhesive_area_um2": float(adh.area), "outline_area_um2": float(out.area),
                       "parameters": params, "written_by": "optocell pattern export"},
        "features": [
            {"type": "Feature", "properties": {"role": "adhesive"}, "geometry": geo(adh)},
            {"type": "Feature", "properties": {"role": "outline"}, "geometry": geo(out)},
        ],
    }


def write_pattern_file(pattern, path) -> Path:
    """Write ``pattern`` as a GeoJSON pattern file (atomically).

    Examples
    --------
    See :func:`read_pattern_file` (a round trip through a temporary folder).
    """
    from .atomic import write_text

    import re

    text = json.dumps(pattern_to_geojson(pattern), indent=1)
    # one [x, y] pair per line instead of three
    text = re.sub(r"\[\s+(-?[0-9.eE+-]+),\s+(-?[0-9.eE+-]+)\s+\]", r"[\1, \2]", text)
    return write_text(Path(path), text + "\n")
