"""Model selection (supplement Section 7, Fig. 4): every combination of constitutive law
{elastic, kelvin-voigt, maxwell} × PA profile {rectangular, exponential, double-sigmoid} is
fitted to the same curve (each law with its own baseline σ_back) and ranked by AIC (ties by
BIC). The viscous fluid is listed as excluded with its reason (no steady state).

``selection.table()`` is the ranking table (one row per combination, best first) with
ΔAIC and Akaike weights w_i = exp(-ΔAIC_i/2) / Σ exp(-ΔAIC_j/2).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from ..activation import PROFILE_NAMES
from ..laws import EXCLUDED_LAWS, FIT_LAWS, fittable_law
from .forward import Forward
from .parameters import check_profile
from .photoactivation import StressRangeError, fit_photoactivation
from .result import PAFit

__all__ = ["Selection", "select_models", "rank_per_condition"]

log = logging.getLogger(__name__)


@dataclass
class Selection:
    """All fitted combinations, best (lowest AIC) first."""

    fits: list  #: list[PAFit], ranked
    excluded: list  #: [{"model", "reason"}]
    failed: list = field(default_factory=list)  #: [{"model", "profile", "error"}]
    timing_s: float = 0.0

    @property
    def best(self) -> PAFit:
        return self.fits[0]

    def get(self, law: str, profile: str) -> Optional[PAFit]:
        for f in self.fits:
            if f.law == law and f.profile_name == profile:
                return f
        return None

    def table(self) -> list[dict]:
        aics = np.array([f.statistics["aic"] for f in self.fits])
        d = aics - aics.min()
        w = np.exp(-0.5 * d)
        w /= w.sum()
        rows = []
        for i, (f, da, wi) in enumerate(zip(self.fits, d, w)):
            st = f.statistics
            rows.append({
                "rank": i + 1, "model": f.law, "profile": f.profile_name, "n_params": st["n_params"],
                "rss": st["rss"], "chi2_red": st["chi2_red"], "aic": st["aic"], "bic": st["bic"], "delta_aic": float(da),
                "akaike_weight": float(wi), "sigma_back_kPa": f.sigma_back_kPa, "sigma_max_kPa": f.sigma_max_kPa,
                "n_warnings": len(f.warnings),
            })
        return rows

    def ranking(self) -> list[dict]:
        """``[{"model", "profile", "aic"}]``, best first (the CLI contract)."""
        return [{"model": f.law, "profile": f.profile_name, "aic": f.statistics["aic"]} for f in self.fits]

    def to_dict(self) -> dict:
        return {"ranking": self.ranking(), "table": self.table(), "excluded": self.excluded, "failed": self.failed,
                "time_s": self.timing_s}

    def columns(self) -> dict:
        """The ranking table as columns (for CSV output)."""
        rows = self.table()
        keys = list(rows[0]) if rows else []
        return {k: [r[k] for r in rows] for k in keys}


def select_models(curve, trace, laws: Sequence[str] = FIT_LAWS, profiles: Sequence[str] = PROFILE_NAMES,
                  dt_max_s: float = 1.0, lp_um=None, lp_stderr_um=None, lp_source: str = "given", decay=None,
                  starts: Optional[dict] = None, precomputed: Optional[Sequence[PAFit]] = None, drift: str = "none",
                  forwards: Optional[dict] = None, progress=None, **kw) -> Selection:
    """Fit every (law, profile) combination and rank by AIC.

    ``starts``: optional ``{profile: {param: value}}`` starting values; ``precomputed``: fits
    already done for some combinations (reused, not refitted); ``forwards``: ``{law: (Forward,
    BaselineFit)}`` already built for this curve, trace and options (as filled by
    :func:`~optocell.fit.photoactivation.fit_curve`), reused instead of built again;
    ``progress(law, profile)``: called after each combination fitted here; ``kw`` go to
    :func:`~optocell.fit.photoactivation.fit_photoactivation`.
    """
    from .baseline import fit_baseline

    t0 = time.perf_counter()
    laws = [fittable_law(x) for x in laws]
    profiles = [check_profile(x) for x in profiles]
    done = {(f.law, f.profile_name): f for f in (precomputed or [])}
    fits, failed = [], []
    out_of_range = None
    for law in laws:
        fwd, base = (forwards or {}).get(law, (None, None))
        for prof in profiles:
            if (law, prof.name) in done:
                fits.append(done[(law, prof.name)])
                continue
            try:
                if fwd is None:
                    fwd = Forward(trace, law, curve.time_s, dt_max_s)
                    base = fit_baseline(curve, fwd, lp_um=lp_um, lp_stderr_um=lp_stderr_um, lp_source=lp_source,
                                        decay=decay, drift=drift)
                kw.setdefault("quiet", True)
                fits.append(fit_photoactivation(curve, fwd, prof, baseline=base,
                                                start=(starts or {}).get(prof.name), drift=drift, **kw))
            except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError) as exc:
                from ..errors import InputError

                if isinstance(exc, InputError) and not isinstance(exc, StressRangeError):
                    raise
                out_of_range = exc if isinstance(exc, StressRangeError) else out_of_range
                log.warning("selection: %s + %s failed: %s", law, prof, exc)
                failed.append({"model": law, "profile": prof.name, "error": f"{type(exc).__name__}: {exc}"})
            if progress is not None:
                progress(law, prof.name)
    if not fits:
        if out_of_range is not None:
            raise out_of_range
        raise RuntimeError("model selection: every combination failed")
    fits.sort(key=lambda f: (_finite(f.statistics["aic"]), _finite(f.statistics["bic"])))
    excluded = [{"model": k, "reason": v} for k, v in EXCLUDED_LAWS.items()]
    sel = Selection(fits=fits, excluded=excluded, failed=failed, timing_s=time.perf_counter() - t0)
    log.info("selection: best %s + %s (AIC %.4g) of %d in %.2f s", sel.best.law, sel.best.profile_name,
             sel.best.statistics["aic"], len(fits), sel.timing_s)
    return sel


def _finite(x) -> float:
    x = float(x)
    return x if math.isfinite(x) else float("inf")


def rank_per_condition(cell_rankings: Sequence[dict]) -> dict:
    """Rank the (model, profile) combinations per condition from every cell's own ranking.

    ``cell_rankings``: ``[{"condition", "ranking": [{"model", "profile", "aic"}, ...]}]`` (one
    per fitted cell). The cells are independent, so a condition's AIC of a combination is the
    sum over its cells (only combinations fitted in every cell of the condition are ranked);
    also reported: ``n_best`` (cells whose own winner it is) and the mean ΔAIC to each cell's
    winner. Returns ``{condition: [row, ...]}`` best first, rows with ``rank, model, profile,
    n_cells, n_best, sum_aic, delta_sum_aic, mean_delta_aic, akaike_weight``.
    """
    by_cond: dict = {}
    for rec in cell_rankings:
        rk = [r for r in (rec.get("ranking") or []) if r.get("aic") is not None and math.isfinite(float(r["aic"]))]
        if rk:
            by_cond.setdefault(rec["condition"], []).append(rk)
    out = {}
    for cond, cells in by_cond.items():
        combos = set.intersection(*[{(r["model"], r["profile"]) for r in rk} for rk in cells])
        rows = []
        for m, p in combos:
            aics = [next(float(r["aic"]) for r in rk if (r["model"], r["profile"]) == (m, p)) for rk in cells]
            best = [min(float(r["aic"]) for r in rk) for rk in cells]
            rows.append({"model": m, "profile": p, "n_cells": len(cells),
                         "n_best": sum(a <= b + 1e-12 for a, b in zip(aics, best)),
                         "sum_aic": float(np.sum(aics)), "mean_delta_aic": float(np.mean(np.subtract(aics, best)))})
        rows.sort(key=lambda r: (r["sum_aic"], r["model"], r["profile"]))
        if rows:
            d = np.array([r["sum_aic"] for r in rows]) - rows[0]["sum_aic"]
            w = np.exp(-0.5 * d)
            w /= w.sum()
            for i, (r, di, wi) in enumerate(zip(rows, d, w)):
                r.update({"rank": i + 1, "delta_sum_aic": float(di), "akaike_weight": float(wi)})
        out[cond] = [{k: r[k] for k in ("rank", "model", "profile", "n_cells", "n_best", "sum_aic", "delta_sum_aic",
                                        "mean_delta_aic", "akaike_weight")} for r in rows]
    return out
