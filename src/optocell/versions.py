"""Installed distributions' versions without ``importlib.metadata`` (a start-up cost, never a result).

``importlib.metadata.version`` imports ``email`` and friends (~45 ms) and builds a path
finder per call (~15 ms each on the loaded 2-core EPYC; measured with cProfile in a warm
``optocell simulate --out``, issue 22.3): every result file records six versions and a mesh
cache lookup asks for gmsh's, ~0.1 s per command on the critical path. :func:`dist_version`
reads the same ``Version:`` field of the same ``<name>-<version>.dist-info/METADATA`` file,
found the way ``importlib.metadata`` finds it (first ``sys.path`` entry holding a dist-info
folder of that normalized name, PEP 503 / the wheel spec's escaping), listing each folder once
per process. Anything else (an ``.egg-info``, a zip on the path, no METADATA) falls back to
``importlib.metadata`` itself, so the answer is the same.
"""

from __future__ import annotations

import os
import re
import sys
from typing import Optional

_LISTINGS: dict = {}


def _normalized(name: str) -> str:
    return re.sub(r"[-_.]+", "_", name).lower()


def _listing(entry: str) -> list:
    if entry not in _LISTINGS:
        try:
            _LISTINGS[entry] = [n for n in os.listdir(entry or ".") if n.endswith((".dist-info", ".egg-info"))]
        except OSError:  # not a folder (a zip, a missing entry)
            _LISTINGS[entry] = None
    return _LISTINGS[entry]


def _from_metadata_file(path: str) -> Optional[str]:
    try:
        with open(path, encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.startswith("Version:"):
                    return line.split(":", 1)[1].strip()
                if not line.strip():  # end of the headers
                    return None
    except OSError:
        return None
    return None


def _fast(name: str):
    """The version, or ``...`` when only importlib.metadata can tell (None: not installed)."""
    want = _normalized(name)
    for entry in sys.path:
        names = _listing(entry)
        if names is None:
            if entry and not os.path.isdir(entry) and os.path.exists(entry):
                return ...  # a zip or an egg on the path: let importlib.metadata look inside
            continue
        for n in names:
            if _normalized(n.rsplit(".", 1)[0].split("-", 1)[0]) != want:
                continue
            if not n.endswith(".dist-info"):
                return ...
            version = _from_metadata_file(os.path.join(entry or ".", n, "METADATA"))
            return ... if version is None else version
    return None


def dist_version(name: str) -> Optional[str]:
    """Version of the installed distribution ``name`` (None when it is not installed).

    >>> import numpy
    >>> dist_version("numpy") == numpy.__version__, dist_version("no-such-dist-xyz")
    (True, None)
    """
    got = _fast(name)
    if got is not ...:
        return got
    from importlib import metadata

    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


__all__ = ["dist_version"]
