"""The result of a PA fit (:class:`PAFit`) and its command-line/JSON contract."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

__all__ = ["PAFit", "CONTRACT_KEYS"]

#: keys of the command-line/JSON contract, in order
CONTRACT_KEYS = ("sigma_back_kPa", "sigma0_kPa", "sigma_max_kPa", "t_act_s", "t_rel_s", "tau_act_s", "tau_rel_s")


@dataclass
class PAFit:
    """Result of a photoactivation fit (all units in the field names / keys)."""

    law: str
    profile_name: str
    profile: object
    sigma_back_kPa: float
    sigma_back_stderr_kPa: float
    background_free: bool
    names: tuple  #: reported PA parameter names
    values: dict
    stderr: dict
    correlation: np.ndarray  #: over (sigma_back_kPa if free) + names
    correlation_names: tuple
    sigma_max_kPa: float
    sigma_max_stderr_kPa: float
    statistics: dict
    bounds: dict
    warnings: list
    success: bool
    message: str
    nfev: int
    n_model_evaluations: int  #: forward-model runs of this fit (+ 1: the forward model's σ_back-only run)
    dt_sim_s: float
    pa_time_s: float
    time_s: np.ndarray = field(repr=False)
    data_pJ: np.ndarray = field(repr=False)
    sigma_pJ: Optional[np.ndarray] = field(repr=False)
    model_pJ: np.ndarray = field(repr=False)
    t_grid_s: np.ndarray = field(repr=False)
    model_grid_pJ: np.ndarray = field(repr=False)
    sigma_act_grid_kPa: np.ndarray = field(repr=False)
    baseline: Optional[object] = None
    start: dict = field(default_factory=dict)
    timing_s: float = 0.0
    drift: Optional[object] = None  #: :class:`~optocell.fit.drift.Drift` (``--baseline-drift linear``) or None
    diagnostics: Optional[object] = None  #: :class:`~optocell.fit.diagnostics.ResidualDiagnostics`
    pulse_onsets_s: Optional[tuple] = None  #: a pulse train's onsets (one shared set of parameters)
    local_pa: bool = False  #: σ_act only inside a PA region
    baseline_grid_pJ: Optional[np.ndarray] = field(default=None, repr=False)  #: model without PA (+ drift)

    @property
    def residual_pJ(self) -> np.ndarray:
        return self.data_pJ - self.model_pJ

    @property
    def aic(self) -> float:
        return self.statistics["aic"]

    def contract(self) -> dict:
        """The command-line contract: the seven keys + ``stderr`` (None where not applicable)."""
        vals = {"sigma_back_kPa": self.sigma_back_kPa, "sigma_max_kPa": self.sigma_max_kPa}
        errs = {"sigma_back_kPa": self.sigma_back_stderr_kPa, "sigma_max_kPa": self.sigma_max_stderr_kPa}
        for k in CONTRACT_KEYS:
            if k in self.values:
                vals[k] = self.values[k]
                errs[k] = self.stderr[k]
        out = {k: _num(vals.get(k)) for k in CONTRACT_KEYS}
        out["stderr"] = {k: _num(errs.get(k)) for k in CONTRACT_KEYS}
        return out

    def to_dict(self) -> dict:
        d = {"model": self.law, "profile": self.profile_name}
        d.update(self.contract())
        d["parameters"] = {k: {"value": _num(self.values[k]), "stderr": _num(self.stderr[k]),
                               "lower": _num(self.bounds[k][0]), "upper": _num(self.bounds[k][1])} for k in self.names}
        d["sigma_back_fitted_jointly"] = self.background_free
        d["profile_parameters"] = self.profile.params()
        d["statistics"] = {k: _num(v) for k, v in self.statistics.items()}
        d["correlation"] = {"names": list(self.correlation_names),
                            "matrix": [[_num(x) for x in row] for row in np.asarray(self.correlation)]}
        d["warnings"] = list(self.warnings)
        d["optimizer"] = {"success": self.success, "message": self.message, "nfev": self.nfev,
                          "n_model_evaluations": self.n_model_evaluations, "start": self.start,
                          "time_s": self.timing_s}
        d["simulation_dt_s"] = self.dt_sim_s
        d["pa_time_s"] = self.pa_time_s
        d["baseline_drift"] = {"model": "none"} if self.drift is None else self.drift.to_dict()
        d["residual_diagnostics"] = None if self.diagnostics is None else self.diagnostics.to_dict()
        d["pulse_onsets_s"] = None if self.pulse_onsets_s is None else list(self.pulse_onsets_s)
        d["local_pa"] = self.local_pa
        if self.baseline is not None:
            d["baseline"] = self.baseline.to_dict()
        return d


def _num(v):
    if v is None or isinstance(v, (bool, np.bool_)):
        return v if v is None else bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    v = float(v)
    return v if math.isfinite(v) else None
