"""The one l_p resolver (issue 21): the option ``lp`` (key ``lp_um``) of a resolved run → :class:`LpChoice`.

Order: ``series`` (given, or no decay profile: the l_p of 1/Y = 1/Y_s + 1/Y_a of the model the
run builds) < an explicit number < a displacement decay profile (Fig. S1a-b) < the preset's or
the table's default. An explicit l_p together with a decay profile is an error (checked here
only). The table row is the one default (4 µm, as :class:`optocell.params.Model`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional

from ..errors import InputError

__all__ = ["LpChoice", "resolve_lp", "series_lp_um", "SERIES_SOURCE"]

SERIES_SOURCE = "series (1/Y = 1/Y_s + 1/Y_a)"


@dataclass(frozen=True)
class LpChoice:
    """The resolved l_p [µm] (None: unknown), its standard error [µm] (None: not estimated), where
    it came from (``given``, ``preset NAME``, ``series ...``, ``decay profile (METHOD)``) and the
    decay-profile fit that gave it (or None)."""

    lp_um: Optional[float]
    stderr_um: Optional[float] = None
    source: str = "given"
    decay: object = None


def series_lp_um(values: Optional[Mapping] = None) -> float:
    """The l_p with 1/Y = 1/Y_s + 1/Y_a of the model built from ``values`` (cell, substrate and
    adhesion options; the simulate defaults where unset)."""
    from . import table as T
    from .build import build_model
    from .fitting import SYSTEM_NAMES

    v = T.defaults("simulate")
    v.update({n: values[n] for n in SYSTEM_NAMES if values and values.get(n) is not None})
    v["lp"] = "series"
    return float(build_model(v).penetration_length)


def resolve_lp(v: Mapping, origin: str = "given", decay=None, preset: Optional[str] = None,
               fit_decay=None) -> LpChoice:
    """The l_p of resolved values ``v`` (``v["lp"]``: a number, ``"series"`` or None; ``origin``:
    where it came from, see :meth:`RunSpec.origin`; ``preset``: the preset's name).

    A displacement decay profile (``decay``: a ``(distance_um, displacement_um)`` pair, or the
    file ``v["decay"]``) is fitted by ``fit_decay(v, decay)`` → a decay fit with ``lp_um``,
    ``lp_stderr_um`` and ``method`` (:func:`optocell.fit.baseline.lp_decay_fit`: the fit layer's,
    passed in because the specs do not import it).
    """
    lp = v.get("lp")
    explicit = origin in ("given", "config")
    has_decay = decay is not None or bool(v.get("decay"))
    if explicit and lp is not None and has_decay:
        raise InputError("lp: give either an l_p or a decay profile (decay), not both")
    if lp == "series" and (explicit or not has_decay):
        return LpChoice(series_lp_um(v), None, SERIES_SOURCE)
    if explicit and lp is not None:
        return LpChoice(float(lp), None, "given")
    if has_decay:
        if fit_decay is None:
            raise TypeError("resolve_lp: a decay profile needs fit_decay (optocell.fit.baseline.lp_decay_fit)")
        fit = fit_decay(v, decay)
        return LpChoice(fit.lp_um, fit.lp_stderr_um, f"decay profile ({fit.method})", fit)
    if lp is not None:
        return LpChoice(float(lp), None, f"preset {preset}" if origin == "preset" and preset else "given")
    return LpChoice(None, None, "given")
