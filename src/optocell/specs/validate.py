"""``validate-config`` of a run config: the checks of ``optocell static|simulate CONFIG``
(values, the objects the command builds, the mesh plan) without meshing, every problem at once."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError, InputErrors
from .config import check_config, config_table

__all__ = ["validate_run_config"]


def validate_run_config(data: dict, path, command: str) -> int:
    """The checks of ``optocell static|simulate CONFIG`` without meshing → number of keys set."""
    from .build import build_model, build_motor, build_pattern, build_simulation
    from .spec import RunSpec

    p = Path(path)
    source = f"config {p.name} [{command}]"
    errors = []
    try:
        cfg = check_config(config_table(data, path, command), command, source)
    except InputErrors as exc:
        raise InputErrors(exc.errors) from None
    run = RunSpec.resolve(command, config=cfg)
    v = run.values()
    try:  # the objects the command builds (static: model, pattern, motor)
        if command == "static":
            build_motor(v, build_pattern(v))
            build_model(v)
        else:
            build_simulation(v)
    except InputError as exc:
        errors.append(InputError(f"{source}: {str(exc)}"))
    if not errors:  # the mesh checks of the command (size bound, memory estimate), without meshing
        from ..mesh import plan_mesh
        from .build import build_pa_region

        try:
            model, pattern = build_model(v), build_pattern(v)
            plan_mesh(pattern, v.get("mesh_size"), build_pa_region(v) if command != "static" else None,
                      v.get("mesh_grading"), model.penetration_length)
        except InputError as exc:
            errors.append(InputError(f"{source}: {str(exc)}"))
    if errors:
        raise InputErrors(errors)
    return len(cfg)
