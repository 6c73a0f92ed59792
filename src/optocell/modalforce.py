"""F_tot of a modal trajectory with a certified error: a series in the spread of directions.

F_tot(t) = Y Σ_q w_q |u_q(t)| over the adhesive quadrature points, u(t) = Φ c(t). |·| is not
linear, so the plain evaluation touches every point at every step (:func:`exact_sum`). Two facts
make it cheap without losing accuracy:

* positive homogeneity, F(λ a) = |λ| F(a): with the trajectory in SVD coordinates a(t) (the first
  direction carrying almost all of it), F(t) = |a_1(t)| F(e_1 + δ(t)) with δ_j = a_{j+1}/a_1;
* the directions hardly spread (max |δ_j| ≈ 1e-2, 2e-3, 1e-4, ... for the listing protocol), so
  per point, with the box of δ centred (κ_j the middle of δ_j's range, s_j its half-width, so
  ξ_j = (δ_j - κ_j) / s_j has |ξ_j| ≤ 1: a one-signed PA response halves the radius), x = u_q(e_1
  + Σ κ_j e_{j+1}), x̂ = x/|x|, n̂ = x̂ rotated by 90°,

      |u_q| / |a_1| = |x| h(P, G),  h(P, G) = sqrt((1 + P)² + G²) = Σ_{i,k} C_ik P^i G^{2k},

  with P = Σ_j b_j ξ_j, G = Σ_j g_j ξ_j (b_j = s_j x̂·v_j/|x|, g_j = s_j n̂·v_j/|x|, v_j the field of
  direction j+1 at the point) and C_ik = binom(1/2, k) binom(1 - 2k, i) (expand
  (1+P) sqrt(1 + (G/(1+P))²) twice by the binomial series). Summed over the points this is a
  polynomial in ξ whose coefficients are moments Σ_q w_q |x_q| b^β g^γ, computed once per call;
  each step then costs |S| monomials instead of n_q square roots.

Error control (rigorous, not a tolerance that happens to hold): replacing b, g, C by their absolute
values gives a majorant series with nonnegative coefficients that converges for
p̄ = Σ|b_j| < 1 and y = Σ|g_j| / (1 - p̄) < 1, with the closed form

      h̄(p̄, ȳ) = 1 + p̄ + (1 - p̄)(1 - sqrt(1 - y²))     (Σ_{k≥1} |binom(1/2,k)| u^k = 1 - sqrt(1-u)).

For |ξ_j| ≤ 1 every dropped monomial is bounded by its majorant coefficient (absolute convergence
allows the rearrangement), so the truncation error of point q is at most h̄_q minus the majorant of
the kept monomials. Points whose bound is too large (e.g. near a zero of u, where |v|/|x| is
large) are summed at every step in the leading SVD directions only (:func:`truncated_sum`: F is
a seminorm, so dropping the tail a_{≥k} costs at most F(a_{≥k}) ≤ sqrt(Σw · a_{≥k}ᵀ G a_{≥k}),
G their Gram matrix); steps whose direction is not in the certified box (near-zero states, sign
changes of a_1, strongly rotating trajectories) are summed exactly. If the certified bound cannot be
brought below the tolerance at a reasonable cost, the caller evaluates exactly. Floating-point
error of the sums is added to the bound (γ_n Σ|terms|).

Cost: the monomial set S (a threshold on Π scale_j^α_j) is chosen on a sample of the points, so
a hopeless case costs a sample, not a pass; the moments are then summed block by block of points
(the fields of the SVD directions are formed per block from Φ, nothing of size r × 2 n_q is kept).
Everything is deterministic: same inputs, same monomial set, bit-identical outputs.

Where it applies (listing protocol, 1301 steps, disc 1000 µm², default mesh, 9678 points, one
BLAS thread; CPU ms of the whole ``simulate`` with F_tot on the loaded 2-core EPYC, 1.0-1.3 ms of
it without F_tot; see tests/test_core_modalforce.py, tests/test_modalforce_certified.py):

* Kelvin-Voigt, global PA, isotropic motor: no point summed exactly, 26 monomials, 9.4-10.4 ms
  (unchanged);
* Kelvin-Voigt, global PA, ``y`` motor: its field vanishes along the x axis, where |v|/|x| is
  large; 22 % of the points (27 % before the centred box) are summed exactly in 11 of 15
  directions, 109 monomials; 56-60 ms (58-70 before, same runs);
* Kelvin-Voigt, hazard: 107 monomials, no exact point; 41-48 ms (50-54 before);
* the elastic law with global PA is rank 1 (one pass); with local PA (two load fields): series;
* the fluids (Maxwell, viscous; their run-in from rest turns the direction by 10-80 %) and
  Kelvin-Voigt with local PA on the default mesh (the PA half turns it by 11 %) spread too far
  for one expansion: summed exactly, as before (~110-180 ms).

Why not 5 ms (issue 22): at the certified 1e-10 the expansion needs degree ~8-10 in several
directions for the points whose relative spread ρ is 0.03-0.1 (22 % of the y motor's points,
109-220 monomials); the moments cost |S| × |γ| products per point, so such a pass costs as much
as summing those points exactly (measured: clusters of points by ρ, each with its own monomial
set, and windows of steps with their own SVD directions certify every case here, the fluids and
the half cell included, with bounds of 1e-11 and errors of 1e-12, but are 1-6× slower than this
code or the exact sum). What would reach it: the moments precomputed once per system in a
fixed basis (per-call cost then ~|S| × n_steps, ~1-2 ms even for 700 monomials); not done.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

__all__ = ["EPS", "CORE_CAPS", "THETA_FACTORS", "SAMPLE_STRIDE", "MAX_DEGREE", "MAX_MONOMIALS", "POINT_BLOCK",
           "SERIES_COST", "MAX_COST", "exact_sum", "monomial_set", "structure", "monomials", "certified_sum"]

EPS = np.finfo(float).eps
CORE_CAPS = (0.1, 0.01)  # steps with max_j |δ_j| above the cap are summed exactly; tried in order
THETA_FACTORS = (10.0, 0.1, 1e-3)  # monomial thresholds θ / rtol tried on the sample
SAMPLE_STRIDE = 32
MAX_DEGREE = 24
MAX_MONOMIALS = 200
POINT_BLOCK = 1536  # points per block of the moment sums (arrays stay in cache)
# cost model of the planner, in units of one (point, step) of the exact sum with r + 5 flops:
# one (point, monomial) of the series costs ~25 (measured: 4 ms for 9678 points × 47 against
# 55 ms for 1000 steps × 9678 points × 16, listing protocol, one BLAS thread)
SERIES_COST = 25.0
MAX_COST = 0.6  # accept a plan estimated at most at this fraction of the exact sum


def exact_sum(a: np.ndarray, B: np.ndarray, w: np.ndarray, chunk: int = 64) -> np.ndarray:
    """Σ_q w_q |(a B)_q| for each row of ``a`` (n, r); ``B`` (r, 2 nq), x rows then y rows."""
    nq = w.size
    vals = np.empty(a.shape[0])
    for i in range(0, a.shape[0], chunk):
        V = a[i:i + chunk] @ B
        np.square(V, out=V)
        mag = V[:, :nq]
        mag += V[:, nq:]
        np.sqrt(mag, out=mag)
        vals[i:i + chunk] = mag @ w
    return vals


def truncated_sum(a: np.ndarray, B: np.ndarray, w: np.ndarray, budget: float, chunk: int = 64):
    """:func:`exact_sum` over the leading directions only, with a computed bound per step.

    F is a seminorm of the state, so |F(a) - F(a_{<k})| ≤ F(a_{≥k}) ≤ sqrt(Σ w) · sqrt(Σ_q w_q
    |u_q(a_{≥k})|²) (Cauchy–Schwarz on the quadrature) = sqrt(Σ w · a_{≥k}ᵀ G a_{≥k}) with the
    Gram matrix G = B diag(w, w) Bᵀ of the directions (rows of ``B`` in SVD order, so the tail is
    small at every step). The smallest k whose bound stays ≤ ``budget`` at every step is used;
    the floating-point error of the Gram form (γ_n |a|ᵀ|B| W |B|ᵀ|a|) and of the sums
    (γ_n Σ|terms|) is added.

    Returns (values, bound per step, k).
    """
    r, nq = B.shape[0], w.size
    w2 = np.concatenate([w, w])
    G = (B * w2) @ B.T
    Gabs = (np.abs(B) * w2) @ np.abs(B).T
    area = float(w.sum())
    fp = 4.0 * (2 * nq + r) * EPS
    aa = np.abs(a)
    k, bound = r, np.zeros(a.shape[0])
    for j in range(r - 1, 0, -1):  # drop directions from the end while the bound holds
        t, ta = a[:, j:], aa[:, j:]
        q = np.maximum(((t @ G[j:, j:]) * t).sum(axis=1), 0.0) + fp * ((ta @ Gabs[j:, j:]) * ta).sum(axis=1)
        bj = np.sqrt(area * q)
        if float(bj.max()) > budget:
            break
        k, bound = j, bj
    vals = exact_sum(a[:, :k], np.ascontiguousarray(B[:k]), w, chunk)
    return vals, bound + 4.0 * (2 * k + nq) * EPS * np.abs(vals), k


@dataclass(frozen=True)
class _Structure:
    """Monomial set S (downward closed) and the (β, γ) pairs that build each coefficient."""

    S: tuple
    parent: np.ndarray  # S[i] = S[parent[i]] + e_{var[i]}
    var: np.ndarray
    degree: np.ndarray
    levels: tuple  # (lo, hi) index range of S of degree 1, 2, ...
    alpha: np.ndarray  # pair → index of α = β + γ in S
    beta: np.ndarray
    coeff: np.ndarray  # C_{|β|, |γ|/2} · multinomial(β) · multinomial(γ)
    grows: np.ndarray  # the distinct γ (indices into S), 0 first
    gpos: np.ndarray  # pair → position of its γ in grows
    tail_abs: np.ndarray  # (len(grows) - 1, |S|): |coeff| at (γ, β) for the pairs with |γ| ≥ 2
    gsub: tuple  # (parent, var, levels) of the downward closure of the γ (a sub-set of S)
    gsub_rows: np.ndarray  # positions of grows within that closure


def _half_binom(k: int) -> float:
    return math.prod((0.5 - m) / (m + 1) for m in range(k))


def _gen_binom(n: int, i: int) -> float:
    return math.prod((n - m) / (m + 1) for m in range(i))


def _multinomial(al) -> int:
    return math.factorial(sum(al)) // math.prod(math.factorial(x) for x in al)


def monomial_set(scale: np.ndarray, theta: float):
    """All α with Π scale_j^α_j ≥ θ (plus 0 and every e_j), degree ≤ MAX_DEGREE, sorted by degree;
    None if there are more than MAX_MONOMIALS.

    With scale_j < 1 the set is downward closed (dropping a factor raises the weight). The scales
    are rounded up and θ down to quarter powers of 2 (a slightly richer set; the bound is computed
    for whatever set is used), so that the enumeration (milliseconds of Python for a large set)
    is cached across calls: a warm system with the same protocol reuses it.
    """
    q = tuple(int(math.ceil(4.0 * math.log2(x))) if x > 0 else -4096 for x in np.asarray(scale, dtype=float))
    return _monomial_set(q, int(math.floor(4.0 * math.log2(theta))))


@lru_cache(maxsize=1024)
def _monomial_set(q_scale: tuple, q_theta: int):
    scale = [2.0 ** (e / 4.0) for e in q_scale]
    theta = 2.0 ** (q_theta / 4.0)
    d = len(scale)
    active = [j for j in range(d) if scale[j] >= theta]  # the others enter only as e_j
    found = []

    def rec(i, alpha, wt, deg):
        if len(found) > MAX_MONOMIALS:
            return
        if i == len(active):
            found.append(tuple(alpha))
            return
        k = 0
        while wt >= theta and deg + k <= MAX_DEGREE:
            alpha.append(k)
            rec(i + 1, alpha, wt, deg + k)
            alpha.pop()
            k += 1
            wt *= scale[active[i]]

    rec(0, [], 1.0, 0)
    if len(found) > MAX_MONOMIALS:  # enumeration stopped early: not downward closed, not used
        return None
    out = set()
    for sub in found:
        full = [0] * d
        for j, k in zip(active, sub):
            full[j] = k
        out.add(tuple(full))
    out.update(tuple(int(i == j) for i in range(d)) for j in range(d))
    return tuple(sorted(out, key=lambda a: (sum(a), tuple(-x for x in a))))


@lru_cache(maxsize=1024)
def structure(S: tuple) -> _Structure:
    """Pairs (β, γ) with β + γ = α ∈ S, |γ| even, and their coefficients (cached by S)."""
    index = {a: i for i, a in enumerate(S)}
    parent = np.zeros(len(S), dtype=np.intp)
    var = np.zeros(len(S), dtype=np.intp)
    for i, a in enumerate(S[1:], 1):
        j = max(jj for jj, x in enumerate(a) if x)
        p = list(a)
        p[j] -= 1
        parent[i], var[i] = index[tuple(p)], j
    rows = []
    for i, a in enumerate(S):
        for beta in itertools.product(*[range(x + 1) for x in a]):
            gamma = tuple(x - y for x, y in zip(a, beta))
            nb, ng = sum(beta), sum(gamma)
            if ng % 2 or (ng == 0 and nb >= 2):  # h has no P² term without G
                continue
            cik = _half_binom(ng // 2) * _gen_binom(1 - ng, nb)
            rows.append((i, index[beta], index[gamma], cik * _multinomial(beta) * _multinomial(gamma), ng))
    ai, bi, gi, k, ng = (np.array(col) for col in zip(*rows))
    deg = np.array([sum(a) for a in S])
    grows, gpos = np.unique(gi, return_inverse=True)  # γ = 0 has index 0 in S
    tail_abs = np.zeros((grows.size, len(S)))
    tail_abs[gpos[ng >= 2], bi[ng >= 2]] = np.abs(k[ng >= 2])
    closure = sorted({i for g in grows for i in _divisors(S[g], index)})
    return _Structure(S, parent, var, deg, _levels(deg), ai.astype(np.intp), bi.astype(np.intp), k.astype(float),
                      grows.astype(np.intp), gpos.astype(np.intp), tail_abs[1:],
                      _sub_chain(S, closure, index), np.searchsorted(closure, grows).astype(np.intp))


def _levels(deg: np.ndarray) -> tuple:
    return tuple((int(np.searchsorted(deg, k)), int(np.searchsorted(deg, k, side="right")))
                 for k in range(1, int(deg.max()) + 1))


def _divisors(a: tuple, index: dict):
    return (index[b] for b in itertools.product(*[range(x + 1) for x in a]))


def _sub_chain(S: tuple, closure: list, index: dict):
    """(parent, var, levels) of the monomials ``closure`` (indices into S, downward closed)."""
    pos = {i: p for p, i in enumerate(closure)}
    parent = np.zeros(len(closure), dtype=np.intp)
    var = np.zeros(len(closure), dtype=np.intp)
    for p, i in enumerate(closure[1:], 1):
        a = S[i]
        j = max(jj for jj, x in enumerate(a) if x)
        q = list(a)
        q[j] -= 1
        parent[p], var[p] = pos[index[tuple(q)]], j
    return parent, var, _levels(np.array([sum(S[i]) for i in closure]))


def monomials(z: np.ndarray, st: _Structure, rows: str = "all") -> np.ndarray:
    """Values of the monomials of S at the columns of ``z`` (d, n), one degree at a time.

    ``rows="all"``: (|S|, n); ``rows="gamma"``: only those needed as γ (and their divisors),
    returned in the order of ``st.grows``.
    """
    parent, var, levels = (st.parent, st.var, st.levels) if rows == "all" else st.gsub
    M = np.empty((parent.size, z.shape[1]))
    M[0] = 1.0
    for lo, hi in levels:  # each degree is a contiguous range (S is sorted by degree)
        np.multiply(M[parent[lo:hi]], z[var[lo:hi]], out=M[lo:hi])
    return M if rows == "all" else M[st.gsub_rows]


def _point_forms(Ws: np.ndarray, bq: np.ndarray, pts):
    """|x_q|, b (d, n), g (d, n) and the mask x = 0 at the points ``pts`` (a slice or an index
    array). ``Ws`` (1 + d, m): the first SVD direction, then the others scaled by s_j, in modal
    coordinates; their fields are formed here, block by block, from the modal values ``bq``
    (2 nq, m), so nothing of size r × 2 nq is ever stored."""
    nq = bq.shape[0] // 2
    Bx, By = Ws @ bq[:nq][pts].T, Ws @ bq[nq:][pts].T
    xx, xy = Bx[0], By[0]
    n2 = xx * xx + xy * xy
    nx = np.sqrt(n2)
    zero = n2 == 0
    inv2 = 1.0 / np.where(zero, 1.0, n2)
    inv2[zero] = 0.0
    ux, uy = xx * inv2, xy * inv2  # x / |x|²: b_j = s_j x·v_j / |x|², g_j = s_j (x × v_j) / |x|²
    Vx, Vy = Bx[1:], By[1:]
    b = ux * Vx
    b += uy * Vy
    g = ux * Vy
    g -= uy * Vx
    return nx, b, g, zero


def _majorant_excess(b: np.ndarray, g: np.ndarray, zero: np.ndarray):
    """h̄ - (1 + p̄) per point = (1 - p̄) y² / (1 + sqrt(1 - y²)); inf where the majorant diverges
    (or is too close to it to be useful: p̄ or y ≥ 0.9) and where x = 0. Also returns p̄."""
    pb = np.abs(b).sum(axis=0)
    gb = np.abs(g).sum(axis=0)
    ok = ~zero & (pb < 0.9)
    y = np.where(ok, gb / np.where(ok, 1.0 - pb, 1.0), np.inf)
    ok &= y < 0.9
    yy = np.where(ok, y, 0.0)
    ex = (1.0 - pb) * yy * yy / (1.0 + np.sqrt(1.0 - yy * yy))
    return np.where(ok, ex, np.inf), ok, pb


def _select_good(W: np.ndarray, tail: np.ndarray, budget: float):
    """Largest set of points (smallest contributions first) whose Σ W tail ≤ budget."""
    contrib = W * tail
    order = np.argsort(contrib, kind="stable")
    cs = np.cumsum(contrib[order])
    n = int(np.searchsorted(cs, budget, side="right"))
    good = np.zeros(W.size, dtype=bool)
    good[order[:n]] = True
    return good, (float(cs[n - 1]) if n else 0.0)


def _blocks(nq: int):
    return [slice(lo, min(lo + POINT_BLOCK, nq)) for lo in range(0, nq, POINT_BLOCK)]


def _block_terms(Ws, bq, w, pts, st):
    """Weights, validity, majorant excess, p̄ and monomials of the points ``pts`` (blocks keep
    the arrays in cache)."""
    nx, b, g, zero = _point_forms(Ws, bq, pts)
    excess, ok, pb = _majorant_excess(b, g, zero)
    W = w[pts] * nx
    return W, ok, excess, pb, monomials(b, st), monomials(g, st, "gamma")


def _tails(st, excess, ok, Bm, Gm):
    """Per point: the majorant of its dropped monomials, h̄ - (1 + p̄) - kept (inf where invalid)."""
    kept = np.einsum("gq,gq->q", np.abs(Gm[1:]), st.tail_abs @ np.abs(Bm))
    return np.where(ok, np.maximum(excess - kept, 0.0), np.inf)


def _plan(Ws, bq, w, rtol, n_steps):
    """Choose the monomial set on a sample of the points (every SAMPLE_STRIDE-th).

    For each threshold θ = f · rtol (f in THETA_FACTORS) the sample tells how many points would
    have to be summed exactly; the estimated cost (series + those points at every step, relative
    to the exact sum, see SERIES_COST) decides. Returns (structure, cutoff on W_q · tail_q for
    the points of the series) or None if no θ beats MAX_COST, so that a hopeless attempt costs a
    sample, not a pass. A heuristic: the full pass computes the rigorous bound.
    """
    pts = np.arange(0, w.size, SAMPLE_STRIDE)
    nx, b, g, zero = _point_forms(Ws, bq, pts)
    excess, ok, _ = _majorant_excess(b, g, zero)
    W = w[pts] * nx
    Wok = np.where(ok, W, 0.0)
    if not np.any(Wok > 0):
        return None
    scale = np.minimum((np.abs(b) @ Wok + np.abs(g) @ Wok) / Wok.sum(), 0.5)
    per_point_exact = n_steps * (Ws.shape[0] + 5)
    best = (MAX_COST, None)
    for f in THETA_FACTORS:
        S = monomial_set(scale, f * rtol)
        if S is None:
            break
        st = structure(S)
        tail = _tails(st, excess, ok, monomials(b, st), monomials(g, st, "gamma"))
        good, _ = _select_good(W, tail, 0.125 * rtol * float(Wok.sum()))
        frac_bad = np.count_nonzero(~good) / pts.size
        cost = SERIES_COST * (len(S) + 2 * b.shape[0]) / per_point_exact + frac_bad
        if cost < best[0]:  # cutoff: the largest W·tail the sample kept (none dropped: no cutoff)
            best = (cost, (st, float(np.max(W[good] * tail[good])) if frac_bad else np.inf))
        if frac_bad == 0:  # richer sets only cost more
            break
    return best[1]


def _point_tails(Ws, bq, w, st):
    """Per point: W_q and the majorant bound of its dropped monomials (inf where not valid)."""
    W, tail = np.empty(w.size), np.empty(w.size)
    for pts in _blocks(w.size):
        Wb, ok, excess, _, Bm, Gm = _block_terms(Ws, bq, w, pts, st)
        W[pts], tail[pts] = Wb, _tails(st, excess, ok, Bm, Gm)
    return W, tail


def _sums(Ws, bq, w, st, pts_list, cutoff=np.inf):
    """Moments over the good points of the blocks ``pts_list``: valid, with W_q · tail_q ≤ cutoff.

    Returns M (Σ W g^γ b^β over the γ of st and all β of S), Σ W over the valid points, the bound
    T = Σ W tail and Σ W h̄ over the good points, and the indices of the other (bad) points.
    """
    M = np.zeros((st.grows.size, len(st.S)))
    Wsum = T = hbar = 0.0
    bad = []
    for pts in pts_list:
        W, ok, excess, pb, Bm, Gm = _block_terms(Ws, bq, w, pts, st)
        good = ok
        if cutoff < np.inf:
            tail = _tails(st, excess, ok, Bm, Gm)
            good = ok & (W * tail <= cutoff)
        Wg, ex = (W, excess) if np.all(good) else (np.where(good, W, 0.0), np.where(good, excess, 0.0))
        M += (Gm * Wg) @ Bm.T
        # Σ W tail = Σ W (h̄ - 1 - p̄) - Σ W |kept majorant with |γ| ≥ 2| (no per-point pass)
        T += float(Wg @ ex) - float(np.sum(st.tail_abs * ((np.abs(Gm[1:]) * Wg) @ np.abs(Bm).T)))
        Wsum += float(W @ ok)
        hbar += float(Wg @ (1.0 + pb + ex))
        idx = np.flatnonzero(~good)
        bad.append(idx + pts.start if isinstance(pts, slice) else pts[idx])
    return M, Wsum, T, hbar, np.concatenate(bad)


def _moments(a1, delta, Wr, bq, w, rtol):
    """One certified series for the core steps (``delta`` (n, r-1)); None if it cannot be
    certified cheaply. Returns (values, bound, exactly summed points, |S|) for those steps."""
    lo, hi = delta.min(axis=0), delta.max(axis=0)
    kappa = 0.5 * (lo + hi)  # centre the box of δ: expand around e_1 + Σ κ_j e_{j+1}, |ξ| ≤ 1 still
    delta = delta - kappa
    s = 0.5 * (hi - lo)
    keep = s > 0
    s = s[keep]
    Ws = np.vstack([Wr[:1] + kappa @ Wr[1:], Wr[1:][keep] * s[:, None]])
    plan = _plan(Ws, bq, w, rtol, a1.size)
    if plan is None:
        return None
    st, cutoff = plan
    M, Wsum, T, hbar, bad = _sums(Ws, bq, w, st, _blocks(w.size), cutoff)
    budget = 0.25 * rtol * Wsum
    if T > budget:  # the sample's cutoff was too lax: choose the exact points over all points
        W, tail = _point_tails(Ws, bq, w, st)
        good, _ = _select_good(W, tail, budget)
        keep_pts = np.flatnonzero(good)
        chunks = [keep_pts[i:i + POINT_BLOCK] for i in range(0, keep_pts.size, POINT_BLOCK)]
        M, _, T, hbar, _ = _sums(Ws, bq, w, st, chunks)
        bad = np.flatnonzero(~good)
    if bad.size > MAX_COST * w.size or T > budget:
        return None
    mom = np.bincount(st.alpha, weights=st.coeff * M[st.gpos, st.beta], minlength=len(st.S))
    # floating point: the point sums, the monomial products and the evaluation (|ξ| ≤ 1) err by
    # at most γ_n Σ|terms| (Higham, Accuracy and Stability, §3.1) with Σ|terms| ≤ Σ W h̄
    T += 4.0 * (w.size + len(st.S) + MAX_DEGREE) * EPS * hbar
    X = monomials((delta[:, keep] / s).T, st)
    return np.abs(a1) * (mom @ X), np.abs(a1) * T, bad, len(st.S)


def certified_sum(a: np.ndarray, Wr: np.ndarray, bq: np.ndarray, w: np.ndarray, rtol: float = 1e-10,
                  chunk: int = 64):
    """Σ_q w_q |(a B)_q| for each row of ``a`` (n, r ≥ 2), B = Wr bqᵀ, certified to ``rtol`` · max.

    ``Wr`` (r, m): the SVD directions of the trajectory in modal coordinates; ``bq`` (2 nq, m):
    the modal fields at the quadrature points (x rows, then y rows); ``w`` (nq,) the weights.

    Tries the series of the module docstring on the steps whose direction lies within a cap of
    the first SVD direction (the others and the uncertifiable points are summed exactly); every
    attempt is accepted only if its rigorous bound is ≤ rtol/2 · max of the result, so the
    relative error (to the max) is < rtol. Otherwise falls back to :func:`exact_sum`.

    Returns
    -------
    values : ndarray (n,)
    info : dict
        ``method`` ("series" or "exact"), and for the series the bound relative to the max,
        the numbers of exactly summed points and steps and of monomials.
    """
    n, nq = a.shape[0], w.size
    a1 = np.abs(a[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        dmax = np.where(a1 > 0, np.abs(a[:, 1:]).max(axis=1) / np.where(a1 > 0, a1, 1.0), np.inf)
    tried = []
    for cap in CORE_CAPS:
        core = dmax <= cap
        nc = int(core.sum())
        if nc < 0.5 * n or any(np.array_equal(c, core) for c in tried):
            continue
        tried.append(core)
        ac = a[core]
        res = _moments(ac[:, 0], ac[:, 1:] / ac[:, :1], Wr, bq, w, rtol)
        if res is None:
            continue
        sv, bound, bad, n_mono = res
        if bad.size:  # the points the series cannot certify: summed in the leading directions
            cols = np.concatenate([bad, bad + nq])
            ev, eb, _ = truncated_sum(ac, Wr @ bq[cols].T, w[bad], 0.125 * rtol * float(np.max(sv)), chunk)
            sv, bound = sv + ev, bound + eb
        vals = np.empty(n)
        vals[core] = sv
        if nc < n:
            vals[~core] = exact_sum(a[~core], Wr @ bq.T, w, chunk)
        top = float(np.abs(vals).max())
        if top > 0 and float(bound.max()) <= 0.5 * rtol * top:
            return vals, {"method": "series", "bound_rel": float(bound.max()) / top, "exact_points": int(bad.size),
                          "exact_steps": n - nc, "monomials": n_mono, "cap": cap}
    return exact_sum(a, Wr @ bq.T, w, chunk), {"method": "exact"}
