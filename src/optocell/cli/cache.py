"""``optocell cache info|clear``: the persistent cache of meshes, operators and reduced models.

Kinds of entries (``--kind``): ``mesh`` gmsh meshes of a pattern and mesh size; ``ops`` the
assembled P2 operators of a mesh and model (stiffness K, foundation M_Y, unit loads); ``adhq``
the quadrature of the adhesive region of a mesh (points and weights, reused by every model on
it); ``reduced`` the Ritz modes of a reduced time-course model; ``legacy`` files of optocell 0.1.
"""

from __future__ import annotations

import time

from ..errors import InputError
from . import options
from .common import print_json

__all__ = ["register", "run", "KIND_HELP"]


def register(sub):
    options.add_command(sub, "cache", run,
                        "show (info) or empty (clear) the disk cache of meshes, operators and reduced models",
                        ("action", {"choices": ("info", "clear"),
                                    "help": "info: entries and sizes per kind; clear: remove entries"}))


def _verify(root, kind: str) -> int:
    from .. import cache

    bad = 0
    for f in sorted((root / kind).glob("*.npz")):
        if not cache._ENTRY.fullmatch(f.name) or not cache._has_header(f):
            continue  # not one of the cache's entries
        try:
            cache.read_entry(f, kind, f.stem)
        except cache.CacheEntryError:
            bad += 1
    return bad


def run(args) -> int:
    from .. import cache

    args = options.checked(args)  # --kind, --verify, --json: rows of the table
    root = cache.cache_dir()
    if root is None:
        d = {"cache_dir": None, "enabled": False, "kinds": [], "total_entries": 0, "total_bytes": 0}
        if args.json:
            print_json(d)
        else:
            print("disk cache disabled (OPTOCELL_CACHE_DIR=off)")
        return 0
    cache.check_root(root, create=False)  # a folder that is not a cache: refused, nothing listed or removed
    if args.action == "clear":
        if args.verify:
            raise InputError("--verify: only with 'optocell cache info'")
        n, size = cache.clear(args.kind, root)
        if args.json:
            print_json({"cache_dir": str(root), "removed_entries": n, "freed_bytes": size})
        else:
            print(f"removed {n} entries ({_size(size)}) from {root}")
        return 0
    kinds = [k for k in cache.info(root) if args.kind is None or k.kind in args.kind]
    rows = []
    for k in kinds:
        row = {"kind": k.kind, "entries": k.entries, "bytes": k.bytes,
               "oldest_utc": _iso(k.oldest), "newest_utc": _iso(k.newest)}
        if args.verify and k.kind != "legacy":
            row["bad_entries"] = _verify(root, k.kind)
        rows.append(row)
    total_n, total_b = sum(r["entries"] for r in rows), sum(r["bytes"] for r in rows)
    if args.json:
        print_json({"cache_dir": str(root), "enabled": True, "format": cache.FORMAT, "kinds": rows,
                    "total_entries": total_n, "total_bytes": total_b, "limit_bytes": cache.max_bytes()})
        return 0
    print(f"cache dir {root} (entry format {cache.FORMAT}, limit {_size(cache.max_bytes())}: OPTOCELL_CACHE_MAX_MB)")
    if not rows:
        print("empty")
        return 0
    extra = f"  {'bad':>5}" if args.verify else ""
    print(f"{'kind':<10} {'entries':>8} {'size':>10}  {'newest (UTC)':<20}{extra}  what")
    for r in rows:
        bad = f"  {r.get('bad_entries', '-'):>5}" if args.verify else ""
        print(f"{r['kind']:<10} {r['entries']:>8} {_size(r['bytes']):>10}  {r['newest_utc'] or '-':<20}{bad}  "
              f"{KIND_HELP.get(r['kind'], '')}")
    print(f"{'total':<10} {total_n:>8} {_size(total_b):>10}")
    return 0


#: what each kind of entry holds (the last column of ``cache info``)
KIND_HELP = {"mesh": "gmsh meshes (pattern, mesh size)", "ops": "assembled FE operators (K, M_Y, unit loads)",
             "adhq": "adhesive-region quadrature of a mesh", "reduced": "reduced time-course models (Ritz modes)",
             "legacy": "files of optocell 0.1"}


def _size(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000.0
    return f"{n} B"  # pragma: no cover


def _iso(t):
    return None if t is None else time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))
