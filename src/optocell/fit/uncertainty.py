"""The PA fit's uncertainties and warnings: covariance of the reported parameters from the
Jacobian of the weighted residuals (:mod:`.stats`), standard errors, correlations, σ_max with a
delta-method error; RSS, reduced χ², AIC, BIC; parameters on a bound, with a relative error > 1
or |correlation| > 0.95 reported as not identifiable.
"""

from __future__ import annotations

import logging
import math

import numpy as np

from . import stats
from .parameters import Layout

log = logging.getLogger(__name__)

__all__ = ["uncertainties", "fit_warnings", "unweighted_statistics"]


def uncertainties(prob: Layout, best, absolute_sigma: bool) -> dict:
    """Covariance of the reported parameters, standard errors, σ_max with its delta-method error."""
    spec, nb, nd = prob.spec, prob.nb, prob.nd
    x = best.x
    sb, th, beta = prob.unpack(x)
    r = best.fun
    st = stats.information_criteria(float(np.sum(r * r)), r.size, len(spec.internal) + 1 + nd)
    cov_int, rank = stats.covariance(best.jac, 1.0 if absolute_sigma else st["chi2_red"])
    p = len(x)
    Tm = np.eye(p)
    Tm[nb:p - nd, nb:p - nd] = spec.transform()
    inf_int = ~np.isfinite(np.diag(cov_int))
    cov_fin = np.where(np.isfinite(cov_int), cov_int, 0.0)
    cov = Tm @ cov_fin @ Tm.T
    inf_rep = (np.abs(Tm) @ inf_int.astype(float)) > 0
    cov[inf_rep, :] = np.inf
    cov[:, inf_rep] = np.inf
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    rep = spec.reported_values(th)
    prof = spec.profile(th, prob.pa)
    g = np.zeros(p)
    for i in range(len(th)):
        h = 1e-5 * max(abs(th[i]), spec.scale[i] * 1e-2)
        tp_, tm_ = th.copy(), th.copy()
        tp_[i] = min(th[i] + h, spec.upper[i])
        tm_[i] = max(th[i] - h, spec.lower[i])
        if tp_[i] > tm_[i]:
            g[nb + i] = (spec.profile(tp_, prob.pa).sigma_max_kPa
                         - spec.profile(tm_, prob.pa).sigma_max_kPa) / (tp_[i] - tm_[i])
    var_smax = float("inf") if np.any((g != 0) & inf_int) else float(g @ cov_fin @ g)
    return {"x": x, "sb": float(sb), "th": th, "beta": float(beta), "profile": prof, "rep": rep, "cov": cov,
            "se": se, "rank": rank, "stats": st, "corr": stats.correlation(cov),
            "smax": float(prof.sigma_max_kPa), "smax_se": math.sqrt(var_smax) if var_smax >= 0 else float("nan")}


def fit_warnings(prob: Layout, best, u: dict, law: str, quiet: bool) -> list:
    spec, nb, nd = prob.spec, prob.nb, prob.nd
    corr_names = (("sigma_back_kPa",) * nb) + tuple(spec.reported) + (("drift_pJ_per_s",) * nd)
    rep_x = np.concatenate([[u["sb"]] * nb, u["rep"], [u["beta"]] * nd])
    warns = stats.identifiability(prob.names()[:len(prob.names()) - nd], u["x"][:len(u["x"]) - nd],
                                  prob.lower[:len(prob.lower) - nd], prob.upper[:len(prob.upper) - nd])
    warns += stats.identifiability(corr_names[:len(corr_names) - nd], rep_x[:len(rep_x) - nd],
                                   stderr=u["se"][:len(u["se"]) - nd], corr=u["corr"][:len(rep_x) - nd, :len(rep_x) - nd])
    if nd:  # the drift may well be ~0: only its correlations are flagged
        c = u["corr"]
        for i, n in enumerate(corr_names[:-1]):
            if np.isfinite(c[i, -1]) and abs(c[i, -1]) > stats.CORRELATION_LIMIT:
                warns.append(f"{n}, drift_pJ_per_s: correlation {c[i, -1]:+.3f} (not separately identifiable)")
    if u["rank"] < len(u["x"]):
        warns.append(f"Jacobian rank {u['rank']} < {len(u['x'])} parameters: some combinations are not determined "
                     "by the data")
    if not best.success:
        warns.append(f"optimizer did not converge: {best.message}")
    for w in warns:
        log.log(logging.INFO if quiet else logging.WARNING, "%s + %s fit: %s", law, spec.name, w)
    return warns


def unweighted_statistics(st: dict, weighted: bool) -> dict:
    """The statistics named for what they are: without per-point std/sem the "chi2_red" key
    (kept for old readers) is RSS/dof in pJ², not a reduced χ²; then ``rss_pJ2``,
    ``rss_per_dof_pJ2`` and ``noise_estimate_pJ`` = √(RSS/dof) (the ±2σ band of fit.png) say
    so, and ``weighted`` is False."""
    if weighted:
        return {"weighted": True}
    q = st.get("chi2_red")
    return {"weighted": False, "rss_pJ2": st.get("rss"), "rss_per_dof_pJ2": q,
            "noise_estimate_pJ": math.sqrt(q) if q is not None and math.isfinite(q) and q >= 0 else None}
