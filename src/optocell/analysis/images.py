"""Batch image analyses over many cells and conditions (Fig. S1d, e: ANOVA across patterns).

A manifest CSV lists one cell per row::

    cell_id,condition,image,mask
    disc-1,disc,cells/actin_disc_1.tif,cells/mask_disc_1.png
    ...

(``mask`` optional for ``actin``, required for ``adhesion``; relative paths are relative to
the manifest's folder). :func:`analyze_images` runs :func:`optocell.analysis.actin.analyze_actin`
or :func:`optocell.analysis.adhesion.analyze_adhesion` on every row and compares one
per-cell metric across conditions with one-way ANOVA and Tukey's HSD
(:func:`optocell.analysis.energy.anova_tukey`). Every image is read and checked before any
result is produced.
"""

from __future__ import annotations

import csv
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

__all__ = ["KINDS", "DEFAULT_METRIC", "METRICS", "ManifestRow", "read_manifest", "ImageSetResult", "analyze_images"]

log = logging.getLogger(__name__)

KINDS = ("actin", "adhesion")
DEFAULT_METRIC = {"actin": "order_parameter", "adhesion": "area_um2"}
METRICS = {
    "actin": ("order_parameter", "mean_angle_deg", "mean_coherence"),
    "adhesion": ("area_um2", "integrated_signal", "adhesion_signal", "area_fraction", "n_adhesions"),
}


@dataclass
class ManifestRow:
    cell_id: str
    condition: str
    image: Path
    mask: Path | None


def read_manifest(path: str | os.PathLike) -> list:
    """Read the manifest (columns ``cell_id, condition, image`` and optional ``mask``)."""
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise InputError(f"manifest: file {src!r} {'is not a regular file' if path.exists() else 'does not exist'}")
    base = path.parent
    rows = []
    try:
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.DictReader(fh)
            fields = [f.strip() for f in (reader.fieldnames or [])]
            missing = [c for c in ("cell_id", "condition", "image") if c not in fields]
            if missing:
                raise InputError(f"{src}: missing column(s) {', '.join(missing)}; required: cell_id, condition, image (mask optional)")
            for k, r in enumerate(reader, start=2):
                r = {(a or "").strip(): (b or "").strip() for a, b in r.items() if a is not None}
                if not any(r.values()):
                    continue
                if not r.get("cell_id") or not r.get("condition") or not r.get("image"):
                    raise InputError(f"{src}: line {k}: cell_id, condition and image must not be empty")
                img = Path(r["image"])
                m = Path(r["mask"]) if r.get("mask") else None
                rows.append(ManifestRow(r["cell_id"], r["condition"], img if img.is_absolute() else base / img, (m if m is None or m.is_absolute() else base / m)))
    except InputError:
        raise
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise InputError(f"{src}: cannot read the manifest ({type(exc).__name__})") from None
    if not rows:
        raise InputError(f"{src}: no rows")
    seen = set()
    for r in rows:
        key = (r.condition, r.cell_id)
        if key in seen:
            raise InputError(f"{src}: cell_id {r.cell_id!r} appears twice in condition {r.condition!r}")
        seen.add(key)
    return rows


@dataclass
class ImageSetResult:
    kind: str
    metric: str
    rows: list  #: dicts: cell_id, condition, image, + the per-cell results
    conditions: list
    summary: dict
    anova: dict | None
    tukey: list

    def groups(self, metric: str | None = None) -> dict:
        m = metric or self.metric
        return {c: np.array([r[m] for r in self.rows if r["condition"] == c], float) for c in self.conditions}

    def to_dict(self) -> dict:
        return {"kind": self.kind, "metric": self.metric, "cells": self.rows, "conditions": self.summary, "anova": self.anova, "tukey": self.tukey}

    def columns(self) -> dict:
        keys = list(self.rows[0])
        return {k: [r[k] for r in self.rows] for k in keys}


def _unit_suffix(metric: str) -> str:
    for u in ("_um2", "_deg"):
        if metric.endswith(u):
            return u
    return ""


def analyze_images(rows, kind: str = "actin", metric: str | None = None, *, pixel_size_um: float = 1.0, sigma_px: float = 2.0, weighting: str = "coherence", threshold="otsu", background: float = 0.0) -> ImageSetResult:
    """Per-cell image analysis for every manifest row, then ANOVA/Tukey of ``metric``."""
    from ..imagefiles import check_mask, read_image, read_mask
    from .energy import anova_tukey

    if kind not in KINDS:
        raise InputError(f"kind: {kind!r} is not allowed; choose one of {', '.join(KINDS)}")
    metric = metric or DEFAULT_METRIC[kind]
    if metric not in METRICS[kind]:
        raise InputError(f"metric: {metric!r} is not available for {kind}; choose one of {', '.join(METRICS[kind])}")
    if kind == "adhesion":
        from .adhesion import parse_threshold

        threshold = parse_threshold(threshold)
    # read and check everything first
    loaded = []
    for r in rows:
        img = read_image(r.image, field=f"image of {r.cell_id}")
        mask = None
        if r.mask is not None:
            mask = read_mask(r.mask, field=f"mask of {r.cell_id}")
            check_mask(mask, field=f"mask of {r.cell_id}", name=str(r.mask), shape=img.shape)
        elif kind == "adhesion":
            raise InputError(f"mask of {r.cell_id}: the adhesion analysis needs a mask column in the manifest")
        loaded.append((r, img, mask))
    out = []
    for r, img, mask in loaded:
        if kind == "actin":
            from .actin import analyze_actin

            res = analyze_actin(img, mask, sigma_px=sigma_px, weighting=weighting).to_dict()
            res.pop("angle_convention", None)
        else:
            from .adhesion import analyze_adhesion

            res = analyze_adhesion(img, mask, pixel_size_um, threshold, background=background).to_dict()
        out.append({"cell_id": r.cell_id, "condition": r.condition, "image": str(r.image), **res})
    conditions = list(dict.fromkeys(r["condition"] for r in out))
    summary = {}
    for c in conditions:
        sel = [r for r in out if r["condition"] == c]
        entry = {"n_cells": len(sel)}
        for m in METRICS[kind]:
            v = np.array([r[m] for r in sel], float)
            u = _unit_suffix(m)
            base = m[: -len(u)] if u else m
            entry[f"{base}_mean{u}"] = float(np.mean(v))
            entry[f"{base}_std{u}"] = float(np.std(v, ddof=1)) if len(v) > 1 else float("nan")
        summary[c] = entry
    res = ImageSetResult(kind, metric, out, conditions, summary, None, [])
    if kind == "actin" and metric == "mean_angle_deg":
        log.warning("ANOVA on angles ignores their periodicity (0° = 180°)")
    res.anova, res.tukey = anova_tukey(res.groups(), _unit_suffix(metric))
    log.info("images (%s): %d cells, %d conditions, ANOVA %s", kind, len(out), len(conditions), res.anova)
    return res
