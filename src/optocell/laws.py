"""The four linear constitutive laws (Section 2): one object per law, in this one file.

With K the elastic stiffness, τ = τ_c = η_c/E_c, M_Y the foundation, A = K + M_Y and the active
load F(t) = T_bck(t) f + T_act(t) f_pa (2D motor tensions times unit loads), force balance
(Eq. 27) becomes, for each law:

=================  ===========================================  =================================
law                continuous                                    backward Euler, step dt
=================  ===========================================  =================================
elastic            A u = -F                                      A u_{n+1} = -F_{n+1}
kelvin-voigt       τ K u̇ + A u = -F               (Eq. 2)       (τK + dt A) u_{n+1} = τK u_n - dt F_{n+1}
maxwell            s + τ ṡ = τ C ε̇, s = σ - σ_m  (Eq. 4)         q_{n+1} = a (q_n + K (u_{n+1} - u_n)),
                   ∫ s:ε(v) + M_Y u = -F                          a = τ/(τ+dt); (aK + M_Y) u_{n+1} = -F_{n+1} - a (q_n - K u_n)
viscous            τ K u̇ + M_Y u = -F   (τ→0 in Eq. 4, η fixed)   (τK + dt M_Y) u_{n+1} = τK u_n - dt F_{n+1}
=================  ===========================================  =================================

Maxwell stress history. The passive stress s lives at the quadrature points, but because the
same elasticity tensor C appears in every element, s_n = C ε(w_n) for a displacement-like
"history field" w_n with w_{n+1} = a (w_n + u_{n+1} - u_n), and its nodal work-conjugate is
q_n = K w_n. Holding w (one nodal vector) is therefore exact and equivalent to holding s per
quadrature point; the stress field is reconstructed from w when fields are written.

Modal form. In the A-orthonormal Ritz modes of :mod:`optocell.reduced` (K → κ, A → 1,
M_Y → 1 - κ, load L(t) = modal load) every law is one scalar linear ODE per mode,
``a ẋ + b x = s L(t)``:

=============  ===========  =======  ====  ==========================================
law            a            b        s     modal coordinates
=============  ===========  =======  ====  ==========================================
elastic        0            1        -1    c = x
kelvin-voigt   τ κ          1        -1    c = x
viscous        τ κ          1 - κ    -1    c = x
maxwell        τ            1 - κ    +1    x = d = w - c;  c = -L - κ d,  w = (1-κ) d - L
=============  ===========  =======  ====  ==========================================

(for Maxwell, force balance κ w + (1-κ) c = -L and ẇ = ċ - w/τ give τ ḋ + (1-κ) d = L). Backward
Euler of this ODE is exactly the rule of the table above in modal coordinates,
x_{n+1} = (a x_n + dt s L_{n+1}) / (a + b dt); the integrator ``"exact"`` integrates the ODE
exactly for a load that is linear between the grid times (exponential integrator), so it is
exact for piecewise-linear σ_act. Both run as one blocked linear scan over all modes
(:func:`linear_scan`), with no loop over time steps in Python.

Baselines. The solids start from the exact static equilibrium under the background stress (no
run-in). The fluids have no steady state of their own: they start at rest (u = w = 0) with
the background stress switched on ``run_in_s`` before the first output time (default 3 τ_c,
the listing's "lag time") and keep creeping; the drift is reported, not hidden.

Adding a law is one subclass of :class:`Law` here and one line in :data:`LAW_CLASSES`: every
command (``--model``, aliases in :data:`LAW_ALIASES`), the full and reduced backends and the
fits (``FIT_LAWS``, ``--select``) take it from there; ``fit_excluded`` keeps it out of fits.
"""

from __future__ import annotations

import math
import threading
from dataclasses import dataclass
from typing import Any, ClassVar, Optional

import numpy as np

from .errors import InputError, canonical_choice

__all__ = ["INTEGRATORS", "INTEGRATOR_ALIASES", "canonical_integrator", "FullContext",
           "step_coefficients", "filter_modes", "linear_scan", "run_in_state", "Law", "Elastic",
           "KelvinVoigt", "Viscous", "Maxwell", "LAW_CLASSES", "LAWS", "SOLIDS", "FLUIDS",
           "LAW_ALIASES", "canonical_law", "fit_laws", "excluded_laws", "fittable_law", "get_law",
           "step_matrix", "run_in_steps", "MAX_RUN_IN_STEPS"]

# --------------------------------------------------------------------------- names
INTEGRATORS = ("backward-euler", "exact")
INTEGRATOR_ALIASES = {"be": "backward-euler", "euler": "backward-euler", "implicit-euler": "backward-euler",
                      "backward_euler": "backward-euler", "backwardeuler": "backward-euler",
                      "exponential": "exact", "expint": "exact", "exponential-integrator": "exact"}


def canonical_integrator(name: str) -> str:
    """``backward-euler`` (the paper's method, default) or ``exact`` (aliases: be, exponential)."""
    return canonical_choice(name, "integrator", INTEGRATORS, INTEGRATOR_ALIASES)


@dataclass(frozen=True)
class FullContext:
    """What a full-FE step needs: operators, τ, dt and the factorized matrices."""

    K: Any
    A: Any
    M_Y: Any
    tau: float
    dt: float
    static: Any  # solver of A
    step: Any  # solver of the law's step matrix


# --------------------------------------------------------------------------- modal integration
def _phi1_psi(h: np.ndarray):
    """φ1(h) = (1 - e^{-h})/h and ψ(h) = (1 - e^{-h}(1 + h))/h², accurate for small h."""
    h = np.asarray(h, dtype=float)
    small = h < 0.5
    hs = np.where(small, h, 1.0)
    hl = np.where(small, 1.0, h)
    # series: ψ = Σ_k (-h)^k (k+1)/(k+2)!, φ1 = Σ_k (-h)^k/(k+1)!
    psi_s = np.zeros_like(hs)
    phi_s = np.zeros_like(hs)
    for k in range(16, -1, -1):
        psi_s = psi_s * (-hs) + (k + 1) / math.factorial(k + 2)
        phi_s = phi_s * (-hs) + 1.0 / math.factorial(k + 1)
    em = -np.expm1(-hl)
    phi_l = em / hl
    psi_l = (phi_l - np.exp(-hl)) / hl
    return np.where(small, phi_s, phi_l), np.where(small, psi_s, psi_l)


def step_coefficients(a, b, dt: float, integrator: str = "backward-euler"):
    """Per-mode (E, p, q) of x_{n+1} = E x_n + p f_n + q f_{n+1} for a ẋ + b x = f(t).

    Backward Euler: E = a/(a + b dt), p = 0, q = dt/(a + b dt). Exact (f linear between the grid
    times): E = e^{-h}, h = b dt/a, p = (dt/a) ψ(h), q = (dt/a)(φ1(h) - ψ(h)); written as
    P(h)/b, Q(h)/b for h ≥ 0.5 so that a → 0 (h → ∞) gives the quasi-static x = f/b.
    """
    a = np.asarray(a, dtype=float)
    b = np.broadcast_to(np.asarray(b, dtype=float), a.shape)
    if integrator == "backward-euler":
        den = a + b * dt
        return a / den, np.zeros_like(a), dt / den
    if integrator != "exact":
        raise ValueError(integrator)
    E, p, q = np.zeros_like(a), np.zeros_like(a), np.zeros_like(a)
    dyn = a > 0
    q[~dyn] = 1.0 / b[~dyn]  # a = 0: x = f/b at every time
    ad, bd = a[dyn], b[dyn]
    h = bd * dt / ad
    phi1, psi = _phi1_psi(h)
    small = h < 0.5
    bs = np.where(small, 1.0, bd)
    hl = np.where(small, 1.0, h)
    em = -np.expm1(-hl)  # h φ1(h)
    P = (em - hl * np.exp(-hl)) / hl  # h ψ(h)
    E[dyn] = np.exp(-h)
    p[dyn] = np.where(small, (dt / ad) * psi, P / bs)
    q[dyn] = np.where(small, (dt / ad) * (phi1 - psi), (em - P) / bs)
    return E, p, q


def filter_modes(E, p, q, f: np.ndarray, x0: np.ndarray, scale: Optional[np.ndarray] = None) -> np.ndarray:
    """x (m, N) with x[:, 0] = x0 and x_{n+1} = E x_n + p f_n + q f_{n+1} per mode (rows of f).

    With ``scale`` (m,), ``f`` is one shared input row (N,) and mode i sees ``scale[i] * f``.
    The recurrence runs as a blocked scan (:func:`linear_scan`) over all modes at once: no
    Python loop over time steps or modes, and no ``scipy.signal`` (whose import alone costs
    0.5-0.8 s of a 1-s command). Quasi-static modes (E = p = 0) come out as x = q f.
    """
    if scale is not None:
        pq = np.stack([p * scale, q * scale], axis=1)  # (m, 2): one product, no (m, N) temporaries
        g = pq @ np.stack([f[:-1], f[1:]])
    else:
        g = p[:, None] * f[:, :-1] + q[:, None] * f[:, 1:]
    return linear_scan(np.asarray(E, dtype=float), g, np.asarray(x0, dtype=float))


def linear_scan(E: np.ndarray, g: np.ndarray, x0: np.ndarray, block: int = 16) -> np.ndarray:
    """x (m, n+1) with x[:, 0] = x0 and x_{k+1} = E x_k + g_k, E (m,), g (m, n).

    Blocks of ``block`` steps: inside block b, x_{bB+j+1} = Σ_{k≤j} E^{j-k} g_{bB+k} + E^{j+1} c_b
    with c_b the value at the block's start, which is one batched matrix product of the
    inputs augmented by c_b, [g_b | c_b], with the lower-triangular Toeplitz matrix of powers
    of E augmented by the row E^{j+1}. The starts c_b obey the same recurrence with E^B and
    the blocks' last local sums, solved by recursion (depth log_B n). Only powers E^0..E^B
    appear, so |E| ≤ 1 (every law here) stays stable; the result equals the step-by-step
    recursion to rounding (tests/test_dynamics_integrators.py). The power matrices are kept
    per content of E (a fit calls this with the same E hundreds of times).

    >>> import numpy as np
    >>> linear_scan(np.array([0.5]), np.ones((1, 3)), np.array([0.0]))
    array([[0.  , 1.  , 1.5 , 1.75]])
    """
    m, n = g.shape
    out = np.empty((m, n + 1))
    out[:, 0] = x0
    if n == 0:
        return out
    nb = -(-n // block)
    width = block if nb > 1 else n
    aug, last_row, e_block = _scan_powers(E, width)
    G, Y = _workspace((m, nb, width + 1), (m, nb, width))  # G: [inputs of the block | its start value]
    full = n // width
    G[:, :full, :width] = g[:, :full * width].reshape(m, full, width)
    if full < nb:
        rest = n - full * width
        G[:, full, :rest] = g[:, full * width:]
        G[:, full, rest:width] = 0.0
    if nb == 1:
        G[:, 0, width] = x0
    else:
        local_last = np.matmul(G[:, :-1, :width], last_row[:, :, None])[:, :, 0]
        G[:, :, width] = linear_scan(e_block, local_last, x0, block)
    np.matmul(G, aug, out=Y)
    out[:, 1:] = Y.reshape(m, -1)[:, :n]
    return out


_WORK = threading.local()


def _workspace(*shapes):
    """Scratch arrays of these shapes, kept per thread and reused between calls.

    A fit calls the scan hundreds of times with the same shapes; fresh ~1 MB temporaries each
    time cost page faults (glibc returns freed large blocks to the kernel), which made the scan
    3× slower inside a fit than alone (0.85 vs 0.27 ms for 24 modes × 3540 steps).
    """
    store = getattr(_WORK, "arrays", None)
    if store is None:
        store = _WORK.arrays = {}
    if len(store) > 8 and shapes not in store:
        store.clear()
    arrays = store.get(shapes)
    if arrays is None:
        arrays = store[shapes] = tuple(np.empty(sh) for sh in shapes)
    return arrays


_SCAN_POWERS: dict = {}


def _scan_powers(E: np.ndarray, width: int):
    """(augmented Toeplitz (m, B+1, B), last Toeplitz row E^(B-1-k) (m, B), E^B (m,)), by content."""
    key = (E.tobytes(), E.shape, width)
    hit = _SCAN_POWERS.get(key)
    if hit is None:
        j = np.arange(width)
        lag = j[:, None] - j[None, :]
        powers = E[:, None] ** j[None, :]  # E^0 .. E^(B-1)
        aug = np.empty((E.size, width + 1, width))
        aug[:, :width, :] = np.where(lag >= 0, powers[:, np.maximum(lag, 0)], 0.0).transpose(0, 2, 1)
        aug[:, width, :] = powers * E[:, None]  # E^1 .. E^B: the start value's weights
        hit = (aug, np.ascontiguousarray(powers[:, ::-1]), powers[:, -1] * E)
        if len(_SCAN_POWERS) >= 16:
            _SCAN_POWERS.clear()
        _SCAN_POWERS[key] = hit
    return hit


def run_in_state(a, b, f0: np.ndarray, n_steps: int, dt: float, integrator: str) -> np.ndarray:
    """x after ``n_steps`` steps of constant f0 from rest (x = 0), in closed form.

    Backward Euler: x = (f0/b)(1 - ρ^n), ρ = a/(a + b dt) (n dt f0/a where b = 0). Exact: the
    load switched on at the start, x = (f0/b)(1 - e^{-b n dt/a}) (n dt f0/a where b = 0).
    """
    a = np.asarray(a, dtype=float)
    b = np.broadcast_to(np.asarray(b, dtype=float), a.shape)
    if n_steps <= 0:
        return np.zeros_like(f0)
    with np.errstate(divide="ignore", invalid="ignore"):
        if integrator == "backward-euler":
            one_minus_rho = b * dt / (a + b * dt)
            decay = -np.expm1(n_steps * np.log1p(-one_minus_rho))  # 1 - ρ^n, accurate near ρ = 1
        else:
            decay = -np.expm1(-b * n_steps * dt / np.where(a > 0, a, 1.0))
            decay = np.where(a > 0, decay, 1.0)
        pos = b > 0
        x = np.where(pos, f0 / np.where(pos, b, 1.0) * decay, n_steps * dt * f0 / np.where(a > 0, a, 1.0))
    return x


# --------------------------------------------------------------------------- the laws
class Law:
    """One constitutive law: step matrix, full FE step, modal ODE, steady state, residual."""

    name: ClassVar[str] = ""
    fluid: ClassVar[bool] = False  # no steady state: start at rest with a run-in
    history: ClassVar[bool] = False  # carries the Maxwell history field w
    #: why a measured strain-energy curve cannot be fitted with this law ("": it can; the fit's
    #: list of laws, ``optocell.fit.forward.FIT_LAWS``, follows from it)
    fit_excluded: ClassVar[str] = ""

    def __repr__(self) -> str:
        return f"<law {self.name}>"

    # -- full FE (backward Euler) ------------------------------------------------------------
    def step_matrix(self, K, A, M_Y, tau: float, dt: float):
        """The matrix factorized once per (law, dt) and its cache name."""
        raise NotImplementedError

    def full_step(self, ctx: FullContext, u, w, f):
        """(u, w) at the next step under the load f = F_{n+1}."""
        raise NotImplementedError

    def full_start(self, ctx: FullContext, f0, n_run_in: int):
        """State at the first output: the steady state under f0 (solids) or a run-in from rest."""
        if not self.fluid:
            return -ctx.static.solve(f0), None
        n = ctx.K.shape[0]
        u, w = np.zeros(n), (np.zeros(n) if self.history else None)
        for _ in range(n_run_in):
            u, w = self.full_step(ctx, u, w, f0)
        return u, w

    def residual(self, K, A, M_Y, tau: float, dt: float, U1, U0, W0, F):
        """(R, ref): the full backward-Euler equations evaluated on (U_{n+1}, U_n, W_n), columns."""
        raise NotImplementedError

    def shifts(self, tau: float, dt: float) -> list:
        """Shifts z of (K + zA) x = f the reduced basis must resolve for this law and step."""
        return []

    # -- modal --------------------------------------------------------------------------------
    def modal_ode(self, kappa: np.ndarray, tau: float):
        """(a, b, s) of a ẋ + b x = s L per mode (see the module table)."""
        raise NotImplementedError

    def modal_fields(self, x: np.ndarray, load: np.ndarray, kappa: np.ndarray, history: bool = True):
        """(c, w) modal displacement and history field (None unless ``history``) from the state x."""
        return x, None

    def modal_run(self, kappa, tau: float, dt: float, load: np.ndarray, n_run_in: int = 0,
                  integrator: str = "backward-euler", history: bool = True):
        """(c, w) of shape (m, N) for the modal load L (m, N) on a uniform grid of step dt."""
        a, b, s = self.modal_ode(np.asarray(kappa, dtype=float), tau)
        f0 = s * load[:, 0]
        if not self.fluid:  # steady state under the first load
            x0 = f0 / b
        else:
            x0 = run_in_state(a, b, f0, n_run_in, dt, integrator)
        E, p, q = step_coefficients(a, b, dt, integrator)
        x = filter_modes(E, s * p, s * q, load, x0)  # the sign s folded into the input weights
        return self.modal_fields(x, load, kappa, history)

    def modal_energy(self, kappa, tau: float, dt: float, g: np.ndarray, T: np.ndarray, weights: np.ndarray,
                     n_run_in: int = 0, integrator: str = "backward-euler") -> np.ndarray:
        """Σ_i weights_i c_i(t)² (N,) for the modal load L = g Tᵀ (g (m, J), T (N, J)).

        The same trajectory as :meth:`modal_run`, without forming the (m, N) arrays it does not
        need (one shared input row for one load field): the fit's forward model.
        """
        kappa = np.asarray(kappa, dtype=float)
        a, b, s = self.modal_ode(kappa, tau)
        f0 = s * (g @ T[0])
        x0 = f0 / b if not self.fluid else run_in_state(a, b, f0, n_run_in, dt, integrator)
        E, p, q = step_coefficients(a, b, dt, integrator)
        if g.shape[1] == 1:
            x = filter_modes(E, s * p, s * q, T[:, 0], x0, scale=g[:, 0])
        else:
            x = filter_modes(E, s * p, s * q, g @ T.T, x0)
        return self._energy_of_state(x, g, T, kappa, weights)

    def _energy_of_state(self, x, g, T, kappa, weights):
        """Σ w c² from the state x (here c = x)."""
        x *= x
        return weights @ x


class Elastic(Law):
    name = "elastic"

    def step_matrix(self, K, A, M_Y, tau, dt):
        return A, "static"

    def full_step(self, ctx, u, w, f):
        return -ctx.static.solve(f), None

    def residual(self, K, A, M_Y, tau, dt, U1, U0, W0, F):
        return A @ U1 + F, F

    def modal_ode(self, kappa, tau):
        return np.zeros_like(kappa), np.ones_like(kappa), -1.0

    def modal_run(self, kappa, tau, dt, load, n_run_in=0, integrator="backward-euler", history=True):
        return -load, None  # quasi-static: c = -L at every time (both integrators)

    def modal_energy(self, kappa, tau, dt, g, T, weights, n_run_in=0, integrator="backward-euler"):
        # c = -L = -g Tᵀ: Σ w c² = T (gᵀ W g) Tᵀ, row by row
        M = g.T @ (weights[:, None] * g)
        return np.einsum("nj,jk,nk->n", T, M, T)


class _FirstOrder(Law):
    """τ K u̇ + B u = -F with B = A (Kelvin-Voigt) or B = M_Y (viscous): one backward-Euler
    matrix τK + dt B, step u₁ = (τK + dt B)⁻¹ (τK u₀ - dt F)."""

    _tag: ClassVar[str] = ""  # the factorization's cache name

    @staticmethod
    def _B(A, M_Y):
        raise NotImplementedError

    def step_matrix(self, K, A, M_Y, tau, dt):
        return (tau * K + dt * self._B(A, M_Y)).tocsr(), f"{self._tag} dt={dt!r}"

    def full_step(self, ctx, u, w, f):
        return ctx.step.solve(ctx.tau * (ctx.K @ u) - ctx.dt * f), None

    def residual(self, K, A, M_Y, tau, dt, U1, U0, W0, F):
        return tau * (K @ (U1 - U0)) + dt * (self._B(A, M_Y) @ U1) + dt * F, dt * F


class KelvinVoigt(_FirstOrder):
    name = "kelvin-voigt"
    _tag = "kv"

    @staticmethod
    def _B(A, M_Y):
        return A

    def shifts(self, tau, dt):
        return [dt / tau]  # τK + dt A

    def modal_ode(self, kappa, tau):
        return tau * kappa, np.ones_like(kappa), -1.0


class Viscous(_FirstOrder):
    name = "viscous"
    fluid = True
    fit_excluded = ("a purely viscous layer has no steady state, it keeps contracting under the constant "
                    "background stress, so it cannot hold the steady baseline energy (Section 7)")
    _tag = "viscous"

    @staticmethod
    def _B(A, M_Y):
        return M_Y

    def shifts(self, tau, dt):
        # τK + dt M_Y = (τ - dt) K + dt A. The fluids creep towards M_Y u = -F (z = -1); that
        # limit is not a single-step shift, the trajectory check of the reduced model guards it.
        return [dt / (tau - dt)] if tau != dt else [math.inf]

    def modal_ode(self, kappa, tau):
        return tau * kappa, 1.0 - kappa, -1.0


class Maxwell(Law):
    name = "maxwell"
    fluid = True
    history = True

    def step_matrix(self, K, A, M_Y, tau, dt):
        a = tau / (tau + dt)
        return (a * K + M_Y).tocsr(), f"maxwell dt={dt!r}"

    def full_step(self, ctx, u, w, f):
        a = ctx.tau / (ctx.tau + ctx.dt)
        u_new = ctx.step.solve(-f - a * (ctx.K @ (w - u)))
        return u_new, a * (w + u_new - u)

    def residual(self, K, A, M_Y, tau, dt, U1, U0, W0, F):
        a = tau / (tau + dt)
        return a * (K @ (U1 + W0 - U0)) + M_Y @ U1 + F, F

    def shifts(self, tau, dt):
        a = tau / (tau + dt)
        return [-1.0 / (1.0 - a)]  # aK + M_Y = A - (1 - a) K

    def modal_ode(self, kappa, tau):
        return np.full_like(kappa, tau), 1.0 - kappa, 1.0

    def _energy_of_state(self, x, g, T, kappa, weights):
        # c = -(L + κ x), L = g Tᵀ: Σ w c² = Σ w L² + 2 Σ w κ L x + Σ w κ² x² (terms of one sign)
        M = g.T @ (weights[:, None] * g)
        out = np.einsum("nj,jk,nk->n", T, M, T)
        out += 2.0 * np.einsum("nj,jn->n", T, (g * (weights * kappa)[:, None]).T @ x)
        x *= x
        out += (weights * kappa * kappa) @ x
        return out

    def modal_fields(self, x, load, kappa, history=True):
        k = kappa[:, None]
        w = ((1.0 - k) * x - load) if history else None
        c = x
        c *= k  # in place: x is not needed any more
        c += load
        np.negative(c, out=c)
        return c, w


#: the laws by canonical name, in the order of the paper's Section 2 listing
LAW_CLASSES: dict = {cls.name: cls for cls in (KelvinVoigt, Elastic, Maxwell, Viscous)}
LAWS = tuple(LAW_CLASSES)
SOLIDS = tuple(n for n, c in LAW_CLASSES.items() if not c.fluid)
FLUIDS = tuple(n for n, c in LAW_CLASSES.items() if c.fluid)
_INSTANCES: dict = {}

#: every accepted spelling of a law, for every command (``simulate``, ``fit``, ``batch``, ...)
LAW_ALIASES = {
    "kv": "kelvin-voigt",
    "kelvinvoigt": "kelvin-voigt",
    "viscoelastic-solid": "kelvin-voigt",
    "elastic-solid": "elastic",
    "solid": "elastic",
    "viscoelastic-fluid": "maxwell",
    "viscous-fluid": "viscous",
    "fluid": "viscous",
}


def canonical_law(name) -> str:
    """The canonical law name for ``name`` (a name, an alias of :data:`LAW_ALIASES` or a Law)."""
    if isinstance(name, Law):
        return name.name
    return canonical_choice(name, "model", LAW_CLASSES, LAW_ALIASES)


def fit_laws() -> tuple:
    """The laws a curve can be fitted with (Section 2), in name order: every class of
    :data:`LAW_CLASSES` whose ``fit_excluded`` is empty (also ``laws.FIT_LAWS``)."""
    return tuple(sorted(n for n, c in LAW_CLASSES.items() if not c.fit_excluded))


def excluded_laws() -> dict:
    """The laws excluded from fitting, with the reason (also ``laws.EXCLUDED_LAWS``)."""
    return {n: f"excluded: {c.fit_excluded}" for n, c in LAW_CLASSES.items() if c.fit_excluded}


def __getattr__(name):
    # FIT_LAWS / EXCLUDED_LAWS are read when imported, so a law class registered before counts
    if name == "FIT_LAWS":
        return fit_laws()
    if name == "EXCLUDED_LAWS":
        return excluded_laws()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def fittable_law(name) -> str:
    """The canonical name of a law a curve can be fitted with (aliases of :data:`LAW_ALIASES`);
    a law whose class sets ``fit_excluded`` (the viscous fluid) or an unknown name →
    ``InputError`` naming ``model``. The one check, for the option layer and the fits."""
    try:
        key = canonical_law(name)
    except InputError:
        raise InputError(f"model: unknown model {name!r}; choose one of {', '.join(fit_laws())}") from None
    excluded = excluded_laws()
    if key in excluded:
        raise InputError(f"model: {key} cannot be fitted; {excluded[key]}")
    return key


def get_law(name) -> Law:
    """The :class:`Law` object for a name or alias."""
    n = canonical_law(name)
    law = _INSTANCES.get(n)
    if law is None or type(law) is not LAW_CLASSES[n]:
        law = _INSTANCES[n] = LAW_CLASSES[n]()
    return law


# --------------------------------------------------------------------------- former API
def step_matrix(law: str, K, A, M_Y, tau: float, dt: float):
    """The matrix factorized once per (law, dt): returns (matrix, name)."""
    return get_law(law).step_matrix(K, A, M_Y, tau, dt)


def run_in_steps(law, run_in_s: Optional[float], tau_c: float, dt: float) -> int:
    """Run-in steps of a fluid (default 3 τ_c, the listing's lag time); 0 for the solids."""
    if not get_law(law).fluid:
        return 0
    r = 3.0 * tau_c if run_in_s is None else run_in_s
    n = r / dt
    if n > MAX_RUN_IN_STEPS:  # bounded: a run-in that cannot finish is refused, naming the bound
        what = "the default run-in 3 τ_c" if run_in_s is None else "the run-in"
        raise InputError(f"run_in: {what} = {r:.3g} s is {n:.3g} steps of dt = {dt:g} s, more than the "
                         f"{MAX_RUN_IN_STEPS:.0e} allowed; give a shorter `run_in` [s] or a larger `dt`")
    return int(math.ceil(n - 1e-9))


#: at most this many run-in steps (the same bound as the time grid, timecourse.MAX_STEPS)
MAX_RUN_IN_STEPS = 2_000_000
