"""Stage 2 of the PA fit: weighted least squares with the full forward model from every
start (``scipy.optimize.least_squares``, trust-region reflective, bounds), the lowest cost
wins; a linear drift is eliminated by variable projection.
"""

from __future__ import annotations

import logging

import numpy as np

from .parameters import Layout

log = logging.getLogger(__name__)

__all__ = ["polish", "DriftProjection", "drift_result", "model_jacobian", "forward_jacobian"]


def polish(prob: Layout, starts: list, max_nfev: int):
    """Stage 2: least squares with the full forward model from every start; the best wins.

    With a drift the slope β enters the residuals linearly with a constant column τ/s: it is
    eliminated by variable projection (Golub & Pereyra 1973; for a constant linear column the
    projected residual P⊥ r and its Jacobian P⊥ J are exact), so the nonlinear search runs over
    σ_back and θ only; the result carries the full x and Jacobian (:func:`drift_result`)."""
    from scipy.optimize import least_squares

    fwd, spec, pa = prob.forward, prob.spec, prob.pa
    cache: dict = {}
    n_nl = len(prob.lower) - prob.nd
    lo, hi, xs = prob.lower[:n_nl], prob.upper[:n_nl], prob.xscale[:n_nl]

    def model_resid(y):  # residuals without the drift, at the nonlinear parameters y
        key = y.tobytes()
        if key not in cache:
            sb, th, _ = prob.unpack(np.concatenate([y, [0.0] * prob.nd]))
            if len(cache) > 64:
                cache.clear()
            cache[key] = (fwd.energy_data(sb, spec.profile(th, pa)) - prob.U) / prob.s
        return cache[key]

    proj = DriftProjection(prob.tau / prob.s) if prob.nd else None
    resid = model_resid if proj is None else (lambda y: proj.apply(model_resid(y)))

    quadratic = bool(prob.nb) and fwd.stress_quadratic()

    def jac(y):
        J = model_jacobian(model_resid, y, lo, hi, xs, prob if quadratic else None)
        return J if proj is None else proj.apply(J)

    best, best_label, nfev = None, None, 0
    for label, th in starts:
        x0 = np.concatenate([[prob.sb0] * prob.nb, th])
        span = np.where(np.isfinite(hi - lo), hi - lo, 0.0)
        x0 = np.clip(x0, lo + 1e-9 * span, hi - 1e-9 * span)
        r = least_squares(resid, x0, jac=jac, bounds=(lo, hi), x_scale=xs, max_nfev=max_nfev,
                          xtol=1e-10, ftol=1e-10, gtol=1e-10)
        nfev += int(r.nfev) + int(r.njev or 0) * len(x0)
        log.debug("start %s: cost %.6g (%d evaluations)", label, r.cost, r.nfev)
        if best is None or r.cost < best.cost:
            best, best_label = r, label
    if proj is not None:
        best = drift_result(best, model_resid, proj, lo, hi, xs, prob if quadratic else None)
        nfev += n_nl + 1
    return best, best_label, nfev


class DriftProjection:
    """Least squares in the one linear column ``c`` (the weighted drift τ/s): β(r) = -c·r / c·c
    minimizes |r + β c|, and P⊥ r = r + β(r) c."""

    def __init__(self, c: np.ndarray):
        self.c = c
        self.cc = float(c @ c)

    def beta(self, r: np.ndarray):
        return -(self.c @ r) / self.cc

    def apply(self, r: np.ndarray) -> np.ndarray:
        b = self.beta(r)
        return r + (self.c * b if r.ndim == 1 else np.outer(self.c, b))


def drift_result(best, model_resid, proj: DriftProjection, lo, hi, xs, quadratic=None):
    """The projected fit as the joint one: x = [y, β(y)], the residuals at it and the full
    Jacobian [J_model, τ/s] (all parameters, for the reported errors)."""
    y = best.x
    m = model_resid(y)
    beta = float(proj.beta(m))
    best.x = np.concatenate([y, [beta]])
    best.fun = m + beta * proj.c
    best.cost = 0.5 * float(best.fun @ best.fun)
    best.jac = np.column_stack([model_jacobian(model_resid, y, lo, hi, xs, quadratic), proj.c])
    return best


def model_jacobian(model_resid, y, lo, hi, xs, quadratic=None) -> np.ndarray:
    """Jacobian of the model residuals at y = [σ_back, σ0, ...]: finite differences, except, when
    ``quadratic`` (the :class:`~.parameters.Layout` of a fit with σ_back free whose forward model
    is a quadratic form of the stresses, ``Forward.stress_quadratic``), the σ_back and σ0 columns.

    Every profile is σ0 × a shape, so at each data time U = a σb² + 2 b σb σ0 + c σ0² with a the
    known unit energy: U at y and at the σ0 difference step give b and c, hence both columns
    exactly, from one model run instead of two."""
    if quadratic is None or not (y[0] > 0 and y[1] > 1e-9 * xs[1]):
        return forward_jacobian(model_resid, y, lo, hi, xs)
    steps: list = []
    J = np.empty((quadratic.U.size, y.size))
    J[:, 1:] = forward_jacobian(lambda z: model_resid(np.concatenate([y[:1], z])), y[1:], lo[1:], hi[1:], xs[1:],
                                steps=steps)
    sb, s0, h = float(y[0]), float(y[1]), steps[0]
    ratio = quadratic.forward.unit_data / quadratic.s  # a/s: σ_back alone, per unit σb²
    rest = model_resid(y) + quadratic.U / quadratic.s - ratio * sb * sb  # (2 b σb σ0 + c σ0²)/s
    rest_h = rest + h * J[:, 1]  # the same at σ0 + h
    c = (rest_h / (s0 + h) - rest / s0) / h
    u = rest / s0 - s0 * c  # 2 b σb / s
    J[:, 1] = u + 2.0 * c * s0
    J[:, 0] = 2.0 * ratio * sb + u * s0 / sb
    return J


def forward_jacobian(fun, x, lower, upper, scale, rel: float = 1e-6, steps: list = None) -> np.ndarray:
    """One-sided finite-difference Jacobian with steps ``rel · max(|x_i|, scale_i)`` (absolute
    steps that stay finite at x_i = 0), stepping away from the nearer bound (``steps``: a list
    that receives them)."""
    f0 = fun(x)
    J = np.empty((f0.size, x.size))
    for i in range(x.size):
        h = rel * max(abs(float(x[i])), float(scale[i]))
        if x[i] + h > upper[i]:
            h = -h
        xp = x.copy()
        xp[i] = x[i] + h
        J[:, i] = (fun(xp) - f0) / h
        if steps is not None:
            steps.append(h)
    return J
