"""One file per law: the fittable laws, the fit's model check and the option table follow
:data:`optocell.laws.LAW_CLASSES` (issue 10: "a new law is added by touching one file")."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

from optocell.laws import EXCLUDED_LAWS, FIT_LAWS
from optocell.laws import LAW_CLASSES

SRC = Path(__file__).resolve().parents[1] / "src"


def test_fit_laws_follow_the_law_classes():
    assert FIT_LAWS == ("elastic", "kelvin-voigt", "maxwell")  # the contract of --select and fit
    assert FIT_LAWS == tuple(sorted(n for n, c in LAW_CLASSES.items() if not c.fit_excluded))
    assert set(EXCLUDED_LAWS) == {"viscous"} and "no steady state" in EXCLUDED_LAWS["viscous"]
    assert set(FIT_LAWS) | set(EXCLUDED_LAWS) == set(LAW_CLASSES)


def test_a_law_registered_in_laws_is_fittable_everywhere():
    """A new Law subclass in LAW_CLASSES (nothing else) is a fit model, a --model value and one
    of the --select combinations."""
    code = textwrap.dedent("""
        import numpy as np
        from optocell import laws

        class Retarded(laws.KelvinVoigt):  # τ A u' + A u = -f: the whole layer retarded
            name = "retarded"

            def step_matrix(self, K, A, M_Y, tau, dt):
                return ((tau + dt) * A).tocsr(), f"retarded dt={dt!r}"

            def modal_ode(self, kappa, tau):
                return np.full_like(kappa, tau), np.ones_like(kappa), -1.0

        laws.LAW_CLASSES["retarded"] = Retarded
        from optocell.laws import FIT_LAWS, fittable_law as check_law
        from optocell.fit.selection import select_models
        from optocell.specs import table as T
        import inspect
        assert "retarded" in FIT_LAWS, FIT_LAWS
        assert check_law("retarded") == "retarded"
        assert T.BY_NAME["model"].check("retarded") == "retarded"
        assert "retarded" in inspect.signature(select_models).parameters["laws"].default
        print("ok")
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env={"PYTHONPATH": str(SRC), "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stderr
