"""Fit one curve of a resolved fit problem: the requested (law, profile) and, with ``select``, the ranking.

The one place a curve is fitted for ``optocell fit``, every ``batch`` cell and ``demo``: the problem
(:class:`optocell.specs.assemble.FitProblem`, passed in: this layer does not import the specs) gives
the system, the options and the resolved l_p; the trace is built once and reused by the selection.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

__all__ = ["CurveFit", "fit_one"]


@dataclass(frozen=True)
class CurveFit:
    """The fit of one curve: the requested fit, the selection (``select``; else None) and the trace."""

    fit: object
    selection: object
    trace: object


def fit_one(problem, curve, quiet: bool = True, trace=None,
            step: Optional[Callable[[str, str], None]] = None) -> CurveFit:
    """Fit ``curve`` with ``problem`` (``trace``: its energy trace, if already built; ``quiet``:
    findings are only logged; ``step(law, profile)``: called after each --select combination)."""
    from .forward import system_trace
    from .photoactivation import fit_curve

    o = problem.options
    trace = system_trace(problem.system()) if trace is None else trace
    kw = problem.fit_kwargs()
    forwards: dict = {}  # the fitted law's forward model and baseline, reused by the selection
    fit = fit_curve(curve, trace, o.model, o.profile, start=problem.start, forwards=forwards, quiet=quiet, **kw)
    selection = None
    if o.select:
        from .selection import select_models

        starts = {o.profile: problem.start} if problem.start else None
        selection = select_models(curve, trace, starts=starts, precomputed=[fit], forwards=forwards, progress=step,
                                  **kw)
    return CurveFit(fit, selection, trace)
