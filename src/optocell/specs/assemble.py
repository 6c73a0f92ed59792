"""One assembly step (issue 21): resolved option values → a ready problem, the same for every command.

* :func:`build_system_of` — values (``RunSpec.values()``) → :class:`~optocell.system.System`: the
  one place option values become a System (``static``, ``simulate``, ``sweep``, ``fit``, ``batch``);
* :func:`build_run` — values → ``(System, Protocol)`` (``simulate``, sweep runs);
* :func:`solve_static_run` — values → ``(StaticResult, summary)`` with the closed-form and
  Section 10 comparison of :func:`optocell.scaling.static_comparison` (``static``);
* :func:`fit_problem` — a ``fit``/``batch`` :class:`~optocell.specs.RunSpec` → one
  :class:`FitProblem` (options, read options, l_p resolved once by :func:`resolve_lp` with its
  source and error, starting values); :meth:`FitProblem.from_options` rebuilds it in a batch worker.

l_p: ``lp_um`` at the spec edge (the table row ``lp``, default 4 µm), ``lp`` in the core
(:class:`optocell.params.Model`); it is resolved here once and never re-applied.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Optional

from ..errors import InputError
from . import build as B
from .fitting import FitOptions, options_record
from .lp import LpChoice, resolve_lp

__all__ = ["build_system_of", "build_run", "solve_static_run", "FitProblem", "fit_problem", "fit_values",
           "fit_options_from"]


def build_system_of(v: Mapping, pattern=None):
    """The :class:`~optocell.system.System` of resolved values: model, pattern (``pattern``: one
    already built), motor, PA orientation and region, mesh size and grading."""
    from ..system import build_system

    pattern = B.build_pattern(v) if pattern is None else pattern
    return build_system(pattern, B.build_model(v), B.build_motor(v, pattern), v["mesh_size"],
                        pa_region=B.build_pa_region(v, pattern), mesh_grading=v.get("mesh_grading"),
                        pa_motor=B.build_pa_motor(v, pattern))


def build_run(v: Mapping):
    """``(System, Protocol)`` of resolved ``simulate`` (or sweep-run) values."""
    model, pattern, motor, profile, pa, protocol = B.build_simulation(v)
    return build_system_of(v, pattern), protocol


def solve_static_run(v: Mapping):
    """Solve the static problem of resolved ``static`` values → ``(result, summary dict)``."""
    from ..scaling import static_comparison
    from ..static import solve_static

    system = build_system_of(v)
    res = solve_static(system, v["sigma_back"])
    d = res.summary()
    d.update(static_comparison(system, res, v["sigma_back"], v["mesh_size"], v["mesh_grading"]))
    return res, d


# --------------------------------------------------------------------------- fits
@dataclass(frozen=True)
class FitProblem:
    """Everything one fit of a curve needs, resolved once (``fit``, every ``batch`` cell, ``demo``).

    ``options``: the plain :class:`~optocell.specs.fitting.FitOptions` record (what a batch worker
    receives and what the resume hash covers); ``lp``: the resolved l_p with its source and error
    (and the decay fit that gave it); ``start``: the starting PA parameters or None.
    """

    options: object
    lp: LpChoice

    @classmethod
    def from_options(cls, opts) -> "FitProblem":
        """The problem of a resolved options record (a batch worker; l_p already in ``opts``)."""
        return cls(opts, LpChoice(opts.lp_um, opts.lp_stderr_um, opts.lp_source))

    @property
    def start(self) -> Optional[dict]:
        return self.options.start_dict

    def read_fields(self) -> dict:
        """How the curve files are read: the fields of :class:`optocell.fit.columns.ReadOptions`."""
        return dict(self.options.read)

    def require_lp(self, condition: Optional[str] = None) -> None:
        """l_p must be known: the baseline energy alone cannot fix both l_p and σ_back."""
        if self.lp.lp_um is None:
            where = f" for condition {condition!r}" if condition is not None else ""
            raise InputError(f"lp: required{where}: the baseline energy alone cannot fix both l_p and sigma_back "
                             "(U_s = sigma_back² · U_unit(l_p) for any l_p); give l_p, a displacement decay "
                             "profile (decay), a preset or lp in the conditions map")

    def pattern(self):
        """The fitted pattern, built (errors: one InputError naming the field), without meshing."""
        o = self.options
        if not o.pattern_options:
            from ..patterns import make_pattern

            return make_pattern(o.pattern, o.area_um2)
        extra = {k: val for k, val in dict(o.pattern_options).items() if not k.endswith("_sha256")}
        return B.build_pattern({"pattern": o.pattern, "area": o.area_um2, **extra})

    def system(self):
        """The fitted :class:`~optocell.system.System` (cached by content by ``build_system``)."""
        self.require_lp()
        return build_system_of(fit_values(self.options), self.pattern())

    def fit_kwargs(self) -> dict:
        """The options of :func:`optocell.fit.photoactivation.fit_curve` this problem fixes."""
        o = self.options
        return dict(dt_max_s=o.dt_max_s, lp_um=self.lp.lp_um, lp_stderr_um=self.lp.stderr_um,
                    lp_source=self.lp.source, decay=self.lp.decay, free_background=o.free_background, absolute_sigma=o.absolute_sigma,
                    drift=o.drift, pulse_onsets_s=o.pulse_onsets_s, tried=("select",) if o.select else ())


def fit_values(opts) -> dict:
    """``{name: value}`` the fitted system is built from: the simulate defaults, then the fit's
    pattern, area, resolved l_p, motor, mesh size and further model options."""
    from . import table as T

    v = T.defaults("simulate")
    v.update({"pattern": opts.pattern, "area": opts.area_um2, "lp": opts.lp_um, "motor": opts.motor,
              "mesh_size": opts.mesh_size_um, "pa_motor": opts.pa_motor})
    v.update(dict(opts.system))
    return v


def fit_problem(run, decay=None, fit_decay=None) -> FitProblem:
    """The :class:`FitProblem` of a resolved ``fit``/``batch`` :class:`~optocell.specs.RunSpec`.

    ``decay``: a ``(distance_um, displacement_um)`` pair to fit l_p from (default: the run's
    ``decay`` file, if any), fitted by ``fit_decay`` (see :func:`~optocell.specs.lp.resolve_lp`).
    """
    v = run.values()
    lp = resolve_lp(v, run.origin("lp"), decay, run.preset, fit_decay)
    return FitProblem(options_record(run, lp), lp)


#: FitOptions field names that are not a table name or key
_FIELD_NAMES = {"dt_max_s": "dt"}


def fit_options_from(values: Mapping, command: str = "batch", decay=None, fit_decay=None) -> FitOptions:
    """The :class:`FitOptions` record of :func:`fit_problem` from ``{name or key: value}`` (e.g. ``{"area_um2": 500, "lp_um": 2.65}``)."""
    from .check import check_values
    from .spec import RunSpec

    vals = {_FIELD_NAMES.get(k, k): v for k, v in values.items()}
    if decay is None and vals.get("decay") is not None and not isinstance(vals["decay"], (str, bytes)) and \
            not hasattr(vals["decay"], "__fspath__"):
        decay = vals.pop("decay")
    given = check_values({k: v for k, v in vals.items() if v is not None}, command)
    return fit_problem(RunSpec.resolve(command, given), decay, fit_decay).options
