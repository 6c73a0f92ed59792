"""Frozen, hashable specs built from the option table, and the one resolution of their values.

Resolution order (every command, config file and sweep run): built-in defaults < preset <
config file (or ``[base]`` table) < explicit values (flags, the run's own table). A value is
checked once, when it enters, by its table row (type, range, choices, finite); errors name
the spec field (``area: must be a finite number > 0 µm², got -5``); the command line turns
the field into its flag (:func:`cli_message`).

Preset rule (one for all commands): a preset sets every option it has a key for; if the
pattern is set explicitly to another pattern than the preset's, the preset's area and motor
are dropped (the defaults apply: 1000 µm² and the pattern's own motor).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from typing import Any, ClassVar, Mapping, Optional

from ..errors import InputError
from . import table as T
from .check import check_values, raise_all

__all__ = ["KINDS", "Spec", "GeometrySpec", "ModelSpec", "ProtocolSpec", "FitSpec", "OutputSpec", "EngineSpec",
           "SPEC_CLASSES", "RunSpec", "preset_values", "given_values", "cli_message", "cli_fields"]

#: spec kinds in the order of :class:`RunSpec`
KINDS = ("geometry", "model", "protocol", "fit", "output", "engine")

#: preset keys that only hold when the pattern is the preset's own
_PATTERN_BOUND = ("area", "motor")


class Spec:
    """Base of the spec classes: frozen dataclasses whose fields are table rows."""

    KIND: ClassVar[str] = ""

    @classmethod
    def rows(cls) -> list:
        return [o for o in T.OPTIONS if o.spec == cls.KIND]

    @classmethod
    def from_values(cls, values: Mapping[str, Any]):
        """The spec from ``{name: value}`` (missing names: the row's default; not re-checked)."""
        return cls(**{o.name: values.get(o.name, o.default) for o in cls.rows()})

    @classmethod
    def from_args(cls, args, command: str):
        """The spec from parsed command-line arguments (see :meth:`RunSpec.from_args`)."""
        return getattr(RunSpec.from_args(args, command), cls.KIND)

    @classmethod
    def from_toml(cls, path, command: str = "simulate"):
        """The spec from a TOML config file (see :meth:`RunSpec.from_toml`)."""
        return getattr(RunSpec.from_toml(path, command), cls.KIND)

    @classmethod
    def from_preset(cls, name: str, command: str = "simulate", **values):
        """The spec of a paper preset (see :meth:`RunSpec.from_preset`)."""
        return getattr(RunSpec.from_preset(name, command, **values), cls.KIND)

    def to_dict(self) -> dict:
        """``{key with unit: value}`` (the TOML/JSON keys of the table)."""
        return {T.BY_NAME[f.name].key: getattr(self, f.name) for f in dataclasses.fields(self)}

    def sha256(self) -> str:
        """Content hash of the values (a cache key: equal specs give equal hashes)."""
        payload = json.dumps([self.KIND, self.to_dict()], sort_keys=True, default=str)
        return hashlib.sha256(payload.encode()).hexdigest()

    def replace(self, **values):
        """A copy with some values replaced (each checked by its row)."""
        return dataclasses.replace(self, **{k: T.BY_NAME[k].check(v) for k, v in values.items()})


def _make_spec(class_name: str, kind: str, summary: str) -> type:
    rows = [o for o in T.OPTIONS if o.spec == kind]
    fields = [(o.name, Any, dataclasses.field(default=o.default)) for o in rows]
    cls = dataclasses.make_dataclass(class_name, fields, bases=(Spec,), frozen=True, namespace={"KIND": kind})
    cls.__module__ = __name__
    lines = [f"    {o.name} ({o.key}): {o.help}" for o in rows]
    first = rows[0]
    example = (f"\n    Examples\n    --------\n    >>> from optocell.specs import {class_name}\n"
               f"    >>> {class_name}().{first.name} == {first.default!r}\n    True\n")
    cls.__doc__ = (f"{summary}\n\n    Frozen and hashable; ``sha256()`` is its content hash. Fields (one per row of\n"
                   f"    :data:`optocell.specs.table.OPTIONS`)::\n\n" + "\n".join("    " + ln for ln in lines) + "\n"
                   + example)
    return cls


GeometrySpec = _make_spec("GeometrySpec", "geometry", "What is meshed: the pattern, its size and the mesh.")
ModelSpec = _make_spec("ModelSpec", "model", "The mechanics: cell, substrate, adhesion, l_p and the motor orientation.")
ProtocolSpec = _make_spec("ProtocolSpec", "protocol", "The time course: law, stresses, PA profile and time grid.")
FitSpec = _make_spec("FitSpec", "fit", "The fit of a measured curve: data options and fit switches.")
OutputSpec = _make_spec("OutputSpec", "output", "What is written and printed.")
EngineSpec = _make_spec("EngineSpec", "engine", "Where the tasks of a batch or sweep run.")
SPEC_CLASSES = {"geometry": GeometrySpec, "model": ModelSpec, "protocol": ProtocolSpec, "fit": FitSpec,
                "output": OutputSpec, "engine": EngineSpec}


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Every spec of one command call, plus where each value came from.

    ``origins``: ``((name, origin), ...)`` with origin ``default``, ``preset``, ``config`` or
    ``given``; ``preset``: the preset name or ``None``.

    Examples
    --------
    >>> run = RunSpec.resolve("simulate", {"preset": "disc1000", "sigma_back": 3.0})
    >>> run.geometry.area, run.model.lp, run.protocol.sigma_back, run.origin("lp")
    (1000.0, 3.75, 3.0, 'preset')
    """

    command: str
    geometry: Any
    model: Any
    protocol: Any
    fit: Any
    output: Any
    engine: Any
    preset: Optional[str] = None
    origins: tuple = ()

    # ------------------------------------------------------------------ constructors
    @classmethod
    def resolve(cls, command: str, given: Optional[Mapping] = None, config: Optional[Mapping] = None,
                preset: Optional[str] = None) -> "RunSpec":
        """Defaults < preset < ``config`` < ``given`` (``{name: value}``, already checked)."""
        given = {k: v for k, v in (given or {}).items() if v is not None}
        config = dict(config or {})
        name = given.pop("preset", None) or config.pop("preset", None) or preset
        values = T.defaults(command)
        origins = {k: "default" for k in values}
        explicit = {**config, **given}
        if name:
            for k, v in preset_values(name, command, explicit.get("pattern")).items():
                values[k] = v
                origins[k] = "preset"
        for src, d in (("config", config), ("given", given)):
            for k, v in d.items():
                values[k] = v
                origins[k] = src
        values["preset"] = name
        parts = {kind: SPEC_CLASSES[kind].from_values(values) for kind in KINDS}
        return cls(command, preset=name, origins=tuple(sorted(origins.items())), **parts)

    @classmethod
    def from_args(cls, args, command: str) -> "RunSpec":
        """From an argparse namespace made by :func:`optocell.cli.options.add_options`.

        Flag values are converted by argparse and range-checked here; ``args.config`` (a TOML
        file, static/simulate) supplies the config layer.
        """
        given = given_values(args, command)
        config = {}
        path = getattr(args, "config", None)
        if path and command in ("static", "simulate"):
            from .config import read_config

            config = read_config(path, command)
        return cls.resolve(command, given, config)

    @classmethod
    def from_toml(cls, path, command: str = "simulate", **given) -> "RunSpec":
        """From a TOML config file (``[static]``/``[simulate]`` table, keys with units)."""
        from .config import read_config

        return cls.resolve(command, check_values(given, command), read_config(path, command))

    @classmethod
    def from_preset(cls, name: str, command: str = "simulate", **given) -> "RunSpec":
        """A paper preset (:mod:`optocell.presets`) with optional overrides ``{name: value}``.

        >>> RunSpec.from_preset("disc500").geometry.area
        500.0
        """
        return cls.resolve(command, check_values(given, command), preset=name)

    # ------------------------------------------------------------------ access
    def values(self) -> dict:
        """Every value as ``{name: value}`` (what :mod:`optocell.specs.build` reads)."""
        d = {}
        for kind in KINDS:
            d.update(dataclasses.asdict(getattr(self, kind)))
        d["preset"] = self.preset
        return d

    def origin(self, name: str) -> str:
        return dict(self.origins).get(name, "default")

    def inputs(self) -> dict:
        """``{key with unit: value}`` of the command's options and ``preset`` (the ``inputs`` of a
        summary; command-line switches such as ``--out`` left out)."""
        v = self.values()
        d = {o.key: v[o.name] for o in T.options_for(self.command) if o.spec is not None and o.name not in T.CLI_ONLY}
        d["preset"] = self.preset
        return d

    def sha256(self) -> str:
        """Content hash of every spec (not of the origins)."""
        payload = json.dumps([self.command, self.preset] + [getattr(self, k).sha256() for k in KINDS])
        return hashlib.sha256(payload.encode()).hexdigest()


# --------------------------------------------------------------------------- helpers
def preset_values(name: str, command: str, pattern: Optional[str] = None) -> dict:
    """``{name: value}`` that the preset ``name`` sets for ``command`` (the one preset rule).

    ``pattern``: the pattern given explicitly; if it differs from the preset's, the preset's
    area and motor are not used.

    Examples
    --------
    >>> v = preset_values("disc500", "simulate", pattern="hazard")  # another pattern: no area, motor
    >>> "area" in v, v["lp"]
    (False, 2.65)
    """
    from .. import presets

    p = presets.get(name)
    out = {}
    for key, v in p.items():
        o = T.BY_KEY.get(key)
        if o is None or command not in o.commands:
            continue
        if o.name in _PATTERN_BOUND and pattern is not None and pattern != p["pattern"]:
            continue
        out[o.name] = v
    return out


def given_values(args, command: str) -> dict:
    """``{name: value}`` of the options of ``command`` given on the command line (``args``: an
    argparse namespace), each converted and checked by its row; every bad value at once."""
    given, errors = {}, []
    for o in T.options_for(command):
        v = getattr(args, o.name, None)
        if v is None:
            continue
        try:
            given[o.name] = o.check(v, text=True)
        except InputError as exc:
            errors.append(exc)
    raise_all(errors)
    return given


def cli_message(message: str, command: str) -> str:
    """A library/spec error line with its field as the command-line flag of ``command``.

    ``"area: must be ..."`` → ``"--area: must be ..."``; ``"nu_c: ..."`` → ``"--nu-c (nu_c): ..."``.
    Lines whose field is not an option of ``command`` are returned unchanged. Fields named
    inside the text in backticks (advice such as ``pass `force` ``) become flags too.

    Examples
    --------
    >>> cli_message("nu_c: Poisson ratio must lie in (-1, 0.5], got 0.7", "static")
    '--nu-c (nu_c): Poisson ratio must lie in (-1, 0.5], got 0.7'
    >>> cli_message("backend: full FE time stepping would take ~900 s; use `backend` auto or pass `force`", "simulate")
    '--backend: full FE time stepping would take ~900 s; use --backend auto or pass --force'
    """
    lines = []
    for line in message.splitlines() or [message]:
        field, sep, rest = line.partition(": ")
        o = T.lookup(field, command) if sep and not field.startswith("-") else None
        line = f"{o.label}: {rest}" if o is not None else line
        lines.append(cli_fields(line, command))
    return "\n".join(lines)


def cli_fields(text: str, command: str) -> str:
    """The fields ``text`` names in backticks as the flags of ``command`` (log lines, advice).

    >>> cli_fields("mesh is large; going on (`force`)", "static")
    'mesh is large; going on (--force)'
    """
    return _REF.sub(lambda m: _flag(m.group(1), command), text) if "`" in text else text


#: a field named inside a message: ```force```, ```mesh_size``` (see :mod:`optocell.errors`)
_REF = re.compile(r"`([A-Za-z][A-Za-z0-9_]*)`")


def _flag(name: str, command: str) -> str:
    """The flag of field ``name`` (in ``command``, else the row's flag; a name that is no row
    stays as it is)."""
    o = T.lookup(name, command) or T.lookup(name)
    return o.flag if o is not None else name
