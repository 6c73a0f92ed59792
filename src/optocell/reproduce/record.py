"""The record of one ``optocell reproduce`` run: command line, versions, git commit, load, timings."""

from __future__ import annotations

import datetime
import os
import subprocess
import sys
from pathlib import Path
from typing import Optional

__all__ = ["run_record", "git_commit"]

_REPO = Path(__file__).resolve().parents[3]


def git_commit(repo: Path = _REPO) -> Optional[str]:
    """HEAD of the source checkout optocell runs from (``+dirty`` with local changes), else None."""
    if not (repo / ".git").exists():
        return None
    try:
        head = subprocess.run(["git", "-C", str(repo), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(repo), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return head + ("+dirty" if dirty else "")


def run_record(argv: list, sections, wall_s: float) -> dict:
    """Everything a reader needs to rerun and judge the report (keys carry units)."""
    from ..io.provenance import software_versions

    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "argv": list(argv),
        "process_argv": list(sys.argv),
        "time_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "software": software_versions(),
        "git_commit": git_commit(),
        "load_average": None if load is None else [round(x, 2) for x in load],
        "cpu_count": os.cpu_count(),
        "cache_dir_env": os.environ.get("OPTOCELL_CACHE_DIR"),
        "wall_s": wall_s,
        "section_wall_s": {s.key: s.wall_s for s in sections},
        "supplement": "Andersen et al., Biophys. J. 2023, supplemental information (values as printed)",
    }
