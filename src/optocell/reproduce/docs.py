"""``python -m optocell.reproduce.docs [PATH]``: regenerate ``docs/reproduce.md`` from the current version.

Runs every section (no figures) and writes :func:`optocell.reproduce.report.docs_markdown`
atomically to PATH (default: ``docs/reproduce.md`` of the source checkout).
"""

from __future__ import annotations

import sys
from pathlib import Path

from .sections import run
from .report import docs_markdown

__all__ = ["DOCS_PATH", "main"]

#: docs/reproduce.md of the source checkout
DOCS_PATH = Path(__file__).resolve().parents[3] / "docs" / "reproduce.md"


def main(argv=None) -> int:
    from ..io.atomic import write_text

    argv = sys.argv[1:] if argv is None else list(argv)
    path = Path(argv[0]) if argv else DOCS_PATH
    write_text(path, docs_markdown(run()))
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
