"""Draw the figures of docs/patterns.md: every named pattern at its documented defaults.

    PYTHONPATH=src MPLBACKEND=Agg python docs/make_pattern_figures.py      # -> docs/patterns/*.png
"""

from __future__ import annotations

from pathlib import Path

import optocell as oc
from optocell.mesh import build_mesh
from optocell.plot.pattern import pattern_figure

OUT = Path(__file__).resolve().parent / "patterns"

#: (name, options) as in docs/patterns.md
FIGURES = [
    ("disc", {}),
    ("donut", {}),
    ("hazard", {}),
    ("square", {}),
    ("rectangle", {"aspect": 2.0}),
    ("h", {"size_um": 45.0, "arm_width_um": 5.0}),
    ("crossbow", {"size_um": 45.0, "arm_width_um": 5.0}),
    ("y", {"size_um": 45.0, "arm_width_um": 5.0}),
    ("l", {"size_um": 40.0, "arm_width_um": 5.0}),
    ("triangle", {}),
]


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, kw in FIGURES:
        p = oc.make_pattern(name, 1000.0, **kw)
        pattern_figure(p, build_mesh(p, 2.0), OUT / f"{name}.png")
        print(f"{name:10s} outline {p.cell_area_um2:8.2f} µm²  -> {OUT / (name + '.png')}")


if __name__ == "__main__":
    main()
