"""Photoactivation fit (supplement Section 8, Tables 3-4): the PA stress profile parameters
from a measured strain-energy curve; this module drives the stages, each in its own module:

* :mod:`.forward`: the forward model (a system's energy trace on one uniform simulation grid
  from the first to the last data time, interpolated linearly to the data times);
* :mod:`.parameters`: the parameter vector (the profile class's own parametrisation: internal
  names, bounds, internal ↔ reported map, e.g. Δ = t_rel - t_act > 0 for the double sigmoid,
  whose covariances are transformed back exactly) and the layout [σ_back] + θ + [drift];
* :mod:`.starts`: stage 1, starting values from the quasi-static stress estimate;
* :mod:`.solver`: stage 2, weighted least squares with the full model from every start
  (``scipy.optimize.least_squares``, trust-region reflective, bounds), the lowest cost wins;
  a linear drift eliminated by variable projection;
* :mod:`.uncertainty`: covariance, standard errors, σ_max's delta-method error, statistics and
  identifiability warnings; :mod:`.result`: the :class:`~.result.PAFit`.

Fit: r_i = (U_model - U_data)/s_i (s_i from the curve's std/sem, or 1 pJ). σ_back is taken from
the baseline fit (the paper's two-stage procedure; ``free_background=True`` fits it jointly).
Bounds (T = data span after PA, dt = simulation step; each profile class's ``fit_bounds``):

* rectangular: σ0 ∈ [0, 10 σ_back + 1] kPa, duration t_act ∈ [dt, T];
* exponential: σ0 as above, duration t_act ∈ [dt, T], τ_act ∈ [dt/5, T], τ_rel ∈ [dt/5, 2T];
* double-sigmoid: σ0 as above, centre t_act ∈ [0, T], t_rel - t_act ∈ [dt, 2T],
  τ_act ∈ [dt/5, T], τ_rel ∈ [dt/5, 2T].

Parameters on a bound, with a relative error > 1 or |correlation| > 0.95 are reported (logged
and in ``warnings``) as not identifiable.
"""

from __future__ import annotations

import logging
import math
import time
from typing import Mapping, Optional

from ..errors import InputError
from .forward import Forward, TraceFn
from .parameters import ProfileParameters, check_profile, layout
from .result import PAFit
from .solver import polish
from .starts import proxy_starts
from .uncertainty import fit_warnings, uncertainties, unweighted_statistics

log = logging.getLogger(__name__)

__all__ = ["fit_photoactivation", "fit_curve", "StressRangeError", "STRESS_MAX_KPA"]


def fit_photoactivation(curve, forward: Forward, profile="double-sigmoid", baseline=None,
                        start: Optional[Mapping] = None, free_background: bool = False, n_polish: int = 2,
                        absolute_sigma: bool = False, max_nfev: int = 400, quiet: bool = False,
                        pulse_onsets_s=None, drift: str = "none", tried: tuple = ()) -> PAFit:
    """Fit a PA stress profile to ``curve`` (see the module docstring).

    ``profile``: a profile class of :mod:`optocell.activation` or its name; ``baseline``: a
    :class:`~optocell.fit.baseline.BaselineFit` for this law (fitted here if None); ``start``:
    optional starting values by reported name (e.g. a preset), always polished in addition to
    the data-driven starts; ``n_polish``: number of data-driven candidates polished with the
    full model; ``quiet``: log identifiability warnings at INFO instead of WARNING (used by the
    model selection for the combinations nobody asked for); ``pulse_onsets_s``: a pulse train
    (absolute onsets [s], the first one the curve's PA onset), every pulse with the same profile
    parameters; ``drift``: ``"none"`` or ``"linear"`` (:mod:`.drift`; σ_back is then always
    fitted jointly with the slope: held at its baseline value the level at PA onset would be
    taken as exact and the slope's error underestimated, by ≈ 2× on the synthetic test curves).
    A local-PA forward model (``trace.local_pa``) fits the PA inside its region.
    """
    from .baseline import fit_baseline
    from .drift import check_drift

    t_begin = time.perf_counter()
    n_evals0 = forward.n_evals  # a Forward serves several fits (selection): count this one's only
    cls = check_profile(profile)
    linear = check_drift(drift) == "linear"
    onsets = _check_onsets(pulse_onsets_s, curve)
    if baseline is None:
        baseline = fit_baseline(curve, forward, drift=drift)
    elif linear and baseline.drift is None:
        raise InputError("baseline_drift: the given baseline was fitted without drift")
    pa = float(curve.pa_time_s)
    offsets = None if onsets is None else [o - pa for o in onsets]
    spec = ProfileParameters(cls, float(forward.time_s[-1] - pa), forward.dt_s, float(baseline.sigma_back_kPa),
                             offsets)
    prob = layout(curve, forward, spec, baseline, free_background or linear, linear)
    starts = proxy_starts(prob, n_polish, offsets[1] if offsets else None)
    if start:
        try:
            starts.insert(0, ("given", spec.from_reported(start)))
        except KeyError as exc:
            raise InputError(f"start: missing parameter {exc.args[0]} for the {cls.name} profile") from None
    best, best_label, nfev = polish(prob, starts, max_nfev)
    u = uncertainties(prob, best, absolute_sigma)
    warns = fit_warnings(prob, best, u, forward.law, quiet)
    run = {"best": best, "label": best_label, "starts": starts, "nfev": nfev, "t_begin": t_begin,
           "n_evals0": n_evals0, "onsets": onsets, "linear": linear, "tried": tried}
    return _result(curve, prob, baseline, u, warns, run, quiet)


def _result(curve, prob, baseline, u: dict, warns: list, run: dict, quiet: bool) -> PAFit:
    """The :class:`PAFit` of a finished fit: model curves, residual diagnostics, statistics."""
    from .diagnostics import residual_diagnostics
    from .drift import Drift

    forward, spec, nb, nd, pa = prob.forward, prob.spec, prob.nb, prob.nd, prob.pa
    law, name, best = forward.law, spec.name, run["best"]
    dr = Drift(u["beta"], float(u["se"][-1]), pa, stage="joint") if nd else None
    drift_grid = dr.at(forward.t_grid) if dr else 0.0
    base_grid = u["sb"] ** 2 * forward.unit_grid + drift_grid
    U_grid = forward.energy_grid(u["sb"], u["profile"]) + drift_grid
    model = forward.at_data(U_grid)
    used = tuple(dict.fromkeys(tuple(run["tried"]) + (("baseline_drift",) if run["linear"] else ())))
    diag = residual_diagnostics((curve.strain_energy_pJ - model) / prob.s, data=curve.strain_energy_pJ,
                                raw_residuals=curve.strain_energy_pJ - model, tried=used)
    if diag.exact:
        log.info("%s + %s fit: %s", law, name, diag.message())
    if diag.systematic:
        warns.append(diag.message())
        log.log(logging.INFO if quiet else logging.WARNING, "%s + %s fit: %s", law, name, diag.message())
    elapsed = time.perf_counter() - run["t_begin"]
    st = {**u["stats"], **unweighted_statistics(u["stats"], curve.sigma_pJ is not None)}
    log.info("%s + %s: cost %.6g, aic %.4g, %d evaluations, %.3f s", law, name, best.cost, st["aic"], run["nfev"],
             elapsed)
    _check_stress_range(u["sb"], u["smax"])
    se, onsets = u["se"], run["onsets"]
    return PAFit(
        law=law, profile_name=name, profile=u["profile"], sigma_back_kPa=u["sb"],
        sigma_back_stderr_kPa=float(se[0]) if nb else float(baseline.sigma_back_stderr_kPa),
        background_free=bool(nb), names=tuple(spec.reported), values=dict(zip(spec.reported, map(float, u["rep"]))),
        stderr=dict(zip(spec.reported, map(float, se[nb:len(se) - nd]))), correlation=u["corr"],
        correlation_names=(("sigma_back_kPa",) * nb) + tuple(spec.reported) + (("drift_pJ_per_s",) * nd),
        sigma_max_kPa=u["smax"], sigma_max_stderr_kPa=u["smax_se"], statistics=st, bounds=prob.bounds(),
        warnings=warns, success=bool(best.success), message=str(best.message), nfev=run["nfev"],
        n_model_evaluations=1 + forward.n_evals - run["n_evals0"], dt_sim_s=forward.dt_s, pa_time_s=pa, time_s=forward.time_s,
        data_pJ=curve.strain_energy_pJ, sigma_pJ=curve.sigma_pJ, model_pJ=model, t_grid_s=forward.t_grid,
        model_grid_pJ=U_grid, sigma_act_grid_kPa=forward.sample(u["profile"]), baseline=baseline,
        start={"chosen": run["label"], "candidates": [lbl for lbl, _ in run["starts"]]}, timing_s=elapsed, drift=dr,
        diagnostics=diag, pulse_onsets_s=None if onsets is None else tuple(onsets),
        local_pa=bool(getattr(forward.trace, "local_pa", False)), baseline_grid_pJ=base_grid,
    )


#: the stress range [kPa] a result is trusted in (the limits of `sigma_back`)
STRESS_MAX_KPA = 1e6


class StressRangeError(InputError):
    """A fit whose stresses leave the trusted range (``--select`` records the combination as
    failed and goes on; refused if every combination fails so)."""


def _check_stress_range(sigma_back_kPa: float, sigma_max_kPa: float) -> None:
    """Refuse a fit whose stresses leave the stress range (``fit --lp 1e4`` reported σ_back 2.9e6
    kPa with exit 0): the inputs, most often l_p far beyond the pattern, cannot describe the data."""
    worst = max(abs(float(sigma_back_kPa)), abs(float(sigma_max_kPa)))
    if worst > STRESS_MAX_KPA or not math.isfinite(worst):
        raise StressRangeError(f"lp: the fit needs stresses of {worst:.3g} kPa (σ_back {sigma_back_kPa:.3g}, σ_max "
                         f"{sigma_max_kPa:.3g} kPa), beyond the stress range [-{STRESS_MAX_KPA:g}, {STRESS_MAX_KPA:g}] "
                         "kPa: check `lp` (an l_p far beyond the pattern leaves the substrate almost no energy) and "
                         "the energy unit of the data")


def _check_onsets(pulse_onsets_s, curve) -> Optional[list]:
    if pulse_onsets_s is None:
        return None
    try:
        onsets = sorted(float(o) for o in pulse_onsets_s)
    except (TypeError, ValueError):
        raise InputError(f"pulse_onsets: expected numbers [s], got {pulse_onsets_s!r}") from None
    if not onsets or not all(math.isfinite(o) for o in onsets):
        raise InputError("pulse_onsets: give at least one finite onset time [s]")
    if len(set(onsets)) < len(onsets):
        raise InputError("pulse_onsets: onset times must differ")
    if abs(onsets[0] - curve.pa_time_s) > 1e-9 * max(1.0, abs(onsets[0])):
        raise InputError(f"pulse_onsets: the first onset ({onsets[0]:g} s) must be the PA onset of the curve "
                         f"({curve.pa_time_s:g} s); give `pa_time` {onsets[0]:g} or leave `pa_time` out")
    if onsets[-1] >= float(curve.time_s[-1]):
        raise InputError(f"pulse_onsets: the last onset ({onsets[-1]:g} s) is after the data end ({curve.time_s[-1]:g} s)")
    return onsets


def fit_curve(curve, trace: TraceFn, law: str = "kelvin-voigt", profile="double-sigmoid",
              dt_max_s: float = 1.0, lp_um: Optional[float] = None, lp_stderr_um: Optional[float] = None,
              lp_source: str = "given", decay=None, drift: str = "none", forwards: Optional[dict] = None,
              **kw) -> PAFit:
    """Baseline + PA fit of one (law, profile) combination with an already built trace.

    ``forwards``: a dict that receives ``{law: (Forward, BaselineFit)}``, for
    :func:`~optocell.fit.selection.select_models` (same curve, trace and options) to reuse."""
    from .baseline import fit_baseline

    fwd = Forward(trace, law, curve.time_s, dt_max_s)
    base = fit_baseline(curve, fwd, lp_um=lp_um, lp_stderr_um=lp_stderr_um, lp_source=lp_source, decay=decay,
                        drift=drift)
    if forwards is not None:
        forwards[fwd.law] = (fwd, base)
    return fit_photoactivation(curve, fwd, profile, baseline=base, drift=drift, **kw)
