"""The PA fit's parameters: a profile class's internal parameter vector θ, its bounds and
scales, and the layout of the whole vector x = [σ_back (if free)] + θ + [β (if drift)].

What θ is, its bounds and its map to the reported (constructor) parameters belong to the
profile class (:class:`optocell.activation._Profile`, ``fit_*``); this module only adds what
is common to every profile: T = max(data span after PA, 2 dt), σ0 ≤ 10 σ_back + 1 kPa, scales
(σ_back for σ0, T/4 for the times) and the pulse train of equal pulses (``offsets``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..activation import PulseTrain, profile_class
from .forward import Forward

__all__ = ["check_profile", "ProfileParameters", "Layout", "layout"]


def check_profile(profile) -> type:
    """The fittable profile class of a name, an alias or a class (``InputError`` otherwise)."""
    return profile_class(profile, fittable=True)


class ProfileParameters:
    """Internal parameter vector θ ↔ profile and reported parameters for one profile class."""

    def __init__(self, cls: type, t_span: float, dt: float, sigma_back: float, offsets=None):
        self.cls = cls
        self.name = cls.name
        self.reported = cls.parameter_names()
        self.internal = tuple(cls.fit_names)
        #: pulse train: onsets relative to the first, every pulse with the same parameters
        self.offsets = None if offsets is None or len(offsets) < 2 else tuple(float(o) for o in offsets)
        T = max(t_span, 2.0 * dt)
        self.lower, self.upper = cls.fit_bounds(T, dt, 10.0 * sigma_back + 1.0)
        self.scale = np.array([max(sigma_back, 0.1)] + [T / 4.0] * (len(self.internal) - 1))

    def reported_values(self, th: np.ndarray) -> np.ndarray:
        return self.cls.fit_from_internal(th)

    def transform(self) -> np.ndarray:
        """d(reported)/d(internal) (constant)."""
        return self.cls.fit_transform()

    def from_reported(self, values: Mapping) -> np.ndarray:
        """θ from reported values by name (``KeyError`` naming a missing one), clipped inside."""
        return self.clip(self.cls.fit_to_internal(np.array([float(values[k]) for k in self.reported])))

    def clip(self, th: np.ndarray) -> np.ndarray:
        lo, hi = self.lower, self.upper
        eps = 1e-6 * (hi - lo)
        return np.clip(th, lo + eps, hi - eps)

    def profile(self, th: np.ndarray, t0: float):
        """The profile (or equal-pulse train) of θ; θ within its bounds, so not checked again."""
        one = self.cls.unchecked(t0, self.reported_values(th))
        if self.offsets is None:
            return one
        return PulseTrain(tuple(one.with_onset(t0 + o) for o in self.offsets))

    def sample_batch(self, TH: np.ndarray, t0: float, t: np.ndarray, dt: float) -> np.ndarray:
        """σ_act (k, N) of the k parameter rows of TH on the times t: one vectorised evaluation
        where the profile class broadcasts over parameter columns, else row by row."""
        if self.offsets is None:
            try:
                out = np.asarray(self.cls.unchecked_batch(t0, self.cls.fit_from_internal(TH.T).T).sample(t, dt))
                if out.shape == (TH.shape[0], t.size):
                    return out
            except (TypeError, ValueError):  # a class whose formulas take scalars only
                pass
        return np.array([self.profile(th, t0).sample(t, dt) for th in TH])

    def guesses(self, features: dict) -> list[np.ndarray]:
        """Starting points from features of the quasi-static stress estimate, clipped inside."""
        return [self.clip(th) for th in self.cls.fit_guesses(features)]

    def bounds(self) -> dict:
        """``{reported name: (lower, upper)}`` (through the linear internal → reported map)."""
        lo, hi = self.reported_values(self.lower), self.reported_values(self.upper)
        return {k: (float(a), float(b)) for k, a, b in zip(self.reported, lo, hi)}


@dataclass
class Layout:
    """One fit's parameter layout x = [σ_back (if free)] + θ (profile) + [β (if drift)]."""

    forward: Forward
    spec: ProfileParameters
    pa: float
    U: np.ndarray
    s: np.ndarray
    sb0: float
    nb: int
    nd: int
    beta0: float
    lower: np.ndarray
    upper: np.ndarray
    xscale: np.ndarray

    @property
    def tau(self) -> np.ndarray:
        return self.forward.time_s - self.pa

    def unpack(self, x):
        sb = x[0] if self.nb else self.sb0
        th = x[self.nb:len(x) - self.nd]
        beta = x[-1] if self.nd else 0.0
        return sb, th, beta

    def names(self) -> tuple:
        return (("sigma_back_kPa",) * self.nb) + tuple(self.spec.internal) + (("drift_pJ_per_s",) * self.nd)

    def bounds(self) -> dict:
        """Reported bounds by name (σ_back's when it is fitted)."""
        out = self.spec.bounds()
        if self.nb:
            out["sigma_back_kPa"] = (float(self.lower[0]), float(self.upper[0]))
        return out


def layout(curve, forward: Forward, spec: ProfileParameters, baseline, free_background: bool,
           drift: bool) -> Layout:
    from .drift import slope_scale

    sb0 = float(baseline.sigma_back_kPa)
    U = curve.strain_energy_pJ
    sig = curve.sigma_pJ
    s = np.ones_like(U) if sig is None else np.asarray(sig, float)
    nb, nd = int(bool(free_background)), int(bool(drift))
    beta0 = float(baseline.drift.slope_pJ_per_s) if (nd and baseline.drift is not None) else 0.0
    bscale = slope_scale(U, forward.time_s)
    lower = np.concatenate([[0.0] * nb, spec.lower, [-np.inf] * nd])
    upper = np.concatenate([[10.0 * sb0 + 1.0] * nb, spec.upper, [np.inf] * nd])
    xscale = np.concatenate([[max(sb0, 0.1)] * nb, spec.scale, [bscale] * nd])
    return Layout(forward, spec, float(curve.pa_time_s), U, s, sb0, nb, nd, beta0, lower, upper, xscale)
