"""The vectorised assembly equals scikit-fem's form assembly (to round-off)."""

import numpy as np
import pytest

from optocell.mesh import HalfPlane, build_mesh
from optocell.motor import motor_field
from optocell.operators import assemble, assemble_reference
from optocell.patterns import disc, hazard


@pytest.mark.parametrize("pattern, motor, pa", [(disc(500), "isotropic", None), (hazard(1000), "default", HalfPlane(30.0, 1.0))])
def test_assembly_matches_skfem(pattern, motor, pa):
    mesh = build_mesh(pattern, 1.5, pa_region=pa)
    mf = motor_field(motor, pattern)
    ops = assemble(mesh, mf)
    ref = assemble_reference(mesh, mf)
    for name in ("K_lam", "K_mu", "M_adh"):
        A, B = getattr(ops, name), ref[name]
        assert abs(A - B).max() <= 1e-12 * abs(B).max(), name
    for name in ("f_motor", "f_pa"):
        a, b = getattr(ops, name), ref[name]
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(b)), name
    # the motor load of a uniform isotropic tension integrates to zero net force (∫ div N = boundary)
    assert np.sum(ops.f_motor[ops.basis.nodal_dofs[0]]) == pytest.approx(np.sum(ref["f_motor"][ops.basis.nodal_dofs[0]]), abs=1e-9)
