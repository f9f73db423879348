r"""Beat matrices of photodiode segments in a Hermite-Gauss basis (pure geometry kernels).

For a segment with weight w_s(x, y) (1 on the segment, 0 elsewhere) and the field
E(x, y) = sum_i a_i u_i(x, y), u_i = u_{n_i}(x; qx) u_{m_i}(y; qy) (Gouy-phase-free modes of
docs/conventions.md), the power on the segment is a^H K_s a with the beat matrix

    K_s[i, j] = int w_s(x, y) conj(u_i(x, y)) u_j(x, y) dx dy        (dimensionless).

Why K_s is real symmetric and depends only on (wx, wy): u_n(x; q) = sqrt(sqrt2/w)
phi_n(sqrt2 x/w) exp(-i k x^2/(2R)), and within one basis the curvature phase
exp(-i k x^2/2R) is the same for every mode, so it cancels in conj(u_i) u_j. With the scaled
coordinates xi = sqrt2 x / wx, eta = sqrt2 y / wy (dx dy = wx wy / 2 dxi deta),

    K_s[i, j] = int_{S'} phi_{n_i}(xi) phi_{n_j}(xi) phi_{m_i}(eta) phi_{m_j}(eta) dxi deta,

phi_n the orthonormal Hermite functions of :func:`modesim.optics.hermite.hermite_functions` and S'
the segment mapped into the scaled plane (a disc becomes an ellipse, angles change as
tan(gamma) = (wx/wy) tan(phi)).

Method
------
1-D building block, exact: the half-line overlaps G(c)[a, b] = int_c^inf phi_a phi_b dxi.
From phi_n'' = (xi^2 - 2n - 1) phi_n, for a != b

    G(c)[a, b] = -(phi_a(c) phi_b'(c) - phi_b(c) phi_a'(c)) / (2 (a - b)),
    phi_n' = sqrt(n/2) phi_{n-1} - sqrt((n+1)/2) phi_{n+1},

and on the diagonal (integrating (a^+ phi_n)^2 by parts, a^+ the raising operator)

    G(c)[0, 0] = erfc(c) / 2,   G(c)[n+1, n+1] = G(c)[n, n] + phi_n(c) phi_{n+1}(c) / sqrt(2(n+1)).

No cancellation-prone sums: every term is a product of bounded Hermite functions.

Separable segments (split detectors, axis-aligned quadrants with or without a gap, infinite
radius) are products of 1-D interval overlaps: K[i, j] = Jx[n_i, n_j] Jy[m_i, m_j] with
J(lo, hi) = G(lo) - G(hi). Exact to rounding.

Every other segment (rotated quadrants, gaps with rotation, discs, ring sectors, finite active
radius) is a union of *cones* {apex + r (cos g, sin g): r >= 0, g1 <= g <= g2} (g2 - g1 < pi in
the scaled plane), optionally intersected with the ellipse of the active radius. Each cone is
cut at the diagonal directions 45 + 90 k degrees, so that every piece has edges with slope
|d inner / d outer| <= 1 with respect to one axis (the "outer" axis). The piece is an iterated
integral: the inner integral over the other axis between the edge lines (clipped by the
ellipse) is the exact interval overlap J(lo(t), hi(t)); the outer integral over t is done by
Gauss-Legendre on sub-intervals between the points where an edge line meets the ellipse (the
integrand is smooth, in fact entire, on each), with t = A sin(theta) on pieces bounded by the
ellipse of half-axis A (this removes the square-root end-point singularity of
sqrt(1 - t^2/A^2)). The outer range is truncated where every phi_n^2, n <= nmax, is below
1e-18 (:func:`tail_cutoff`, T ~ sqrt(2 nmax + 1) + 3.5). The number of Gauss-Legendre nodes
on a sub-interval follows the local phase rate of the integrand: the Hermite functions up to
order nmax are effectively band-limited to |k| < T (phi_n is its own Fourier transform), so
the products vary at a rate of at most 2T per unit of t and per unit of change of each inner
limit; weighted by the node spacing profile sqrt((u - u1)(u2 - u)) this gives the required
nodes, times _RHO plus _M0 (rounded up to a multiple of 8 so that sweeps reuse rules). The
constants were calibrated against over-resolved results for astigmatism up to 2.5, radii
0.2 w .. 6 w, rotations and gaps, orders 4 .. 60: absolute errors <= 4e-15 (_RHO = 0.4 still
gives that up to order 40, 0.33 does not: 1.6e-7 on a wide disc of an astigmatic beam).
tests/detectors/test_segments.py checks against independent 2-D quadrature in physical
coordinates (agreement ~1e-15).

Assembly for all mode pairs at once: with X[a, q] = phi_a(t_q), weights w_q and J_q the inner
overlaps, K[i, j] = T[n_i, n_j, m_i, m_j] with T[a, b, c, d] = sum_q w_q X[a, q] X[b, q]
J_q[c, d] (outer axis xi; the roles swap for outer axis eta). T is computed by matrix products
(rows (a, b), a <= b, blocked by b) @ (columns (c, d) with d within the orders the mode list
needs for that block), which for a maxtem triangle is ~1/4 of the full ((nmax+1)^2, Q) @
(Q, (nmax+1)^2) product; K = K^T gives the rest.

Angles are in degrees (as in the layout), lengths in m. Geometry is in the detector plane
with x, y the axes of the local HG basis; the segment weights are documented per function.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence

import numpy as np

from modesim.optics.hermite import hermite_functions

#: |xi| beyond which every Hermite function and erfc are exactly 0 (or 2) in double precision:
#: infinite integration limits are clipped to +-_BIG before evaluation.
_BIG = 1.0e3
#: Truncate outer integrals where max_n phi_n(t)^2 < _TAIL (the neglected tail is < 1e-19).
_TAIL = 1.0e-18
#: Node-count calibration (module docstring): nodes = 8 ceil((_RHO * phase + _M0) / 8).
_RHO = 0.50
_M0 = 20

Modes = Sequence[tuple[int, int]]


# ----------------------------------------------------------------------------- 1-D overlaps
@functools.lru_cache(maxsize=32)
def _inverse_differences(nmax: int) -> np.ndarray:
    """1 / (2 (a - b)) for a != b and 0 on the diagonal, shape (nmax+1, nmax+1)."""
    n = np.arange(nmax + 1)
    d = 2.0 * (n[:, None] - n[None, :])
    out = np.zeros_like(d)
    np.divide(1.0, d, out=out, where=d != 0)
    out.flags.writeable = False
    return out


def _values_and_slopes(nmax: int, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """phi_n(c) and phi_n'(c), n = 0..nmax, for flat c (clipped): two (len(c), nmax+1) arrays.

    phi_n' = sqrt(n/2) phi_{n-1} - sqrt((n+1)/2) phi_{n+1}.
    """
    phi = hermite_functions(nmax + 1, np.clip(c, -_BIG, _BIG)).T  # (points, nmax+2)
    n = np.arange(nmax + 1)
    df = -np.sqrt(0.5 * (n + 1)) * phi[:, 1:]
    df[:, 1:] += np.sqrt(0.5 * n[1:]) * phi[:, :nmax]
    return phi[:, : nmax + 1], df


def _diagonal(nmax: int, c: np.ndarray, f: np.ndarray) -> np.ndarray:
    """G(c)[n, n] = erfc(c)/2 + sum_{k<n} phi_k(c) phi_{k+1}(c) / sqrt(2(k+1)), (points, n)."""
    out = np.empty_like(f)
    # Imported here: scipy.special is heavy, and only segmented diodes need it.
    from scipy.special import erfc

    out[:, 0] = 0.5 * erfc(np.clip(c, -_BIG, _BIG))
    steps = f[:, :-1] * f[:, 1:] / np.sqrt(2.0 * np.arange(1, nmax + 1))
    out[:, 1:] = out[:, :1] + np.cumsum(steps, axis=1)
    return out


def halfline_overlaps(nmax: int, c: np.ndarray | float) -> np.ndarray:
    """Half-line overlaps of the Hermite functions, G(c)[a, b] = int_c^inf phi_a phi_b dxi.

    Closed form (module docstring): the Wronskian formula off the diagonal, erfc plus an
    exact recurrence on it. ``c`` may contain +-inf (G(+inf) = 0, G(-inf) = identity).

    Returns an array of shape (*c.shape, nmax+1, nmax+1), symmetric in the last two axes.
    """
    return interval_overlaps(nmax, c, np.inf)


def interval_overlaps(nmax: int, lo: np.ndarray | float, hi: np.ndarray | float) -> np.ndarray:
    """Interval overlaps J[a, b] = int_lo^hi phi_a phi_b dxi = G(lo) - G(hi) (zero if hi <= lo).

    ``lo`` and ``hi`` broadcast; infinite limits allowed. Off the diagonal
    J[a, b] = (W_ab(hi) - W_ab(lo)) / (2 (a - b)) with the Wronskian
    W_ab = phi_a phi_b' - phi_b phi_a'. Shape (*shape, nmax+1, nmax+1).
    """
    lo_b, hi_b = np.broadcast_arrays(
        np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    )
    shape = lo_b.shape
    a_lo = lo_b.reshape(-1)
    a_hi = np.maximum(hi_b.reshape(-1), a_lo)
    size = nmax + 1
    f, df = _values_and_slopes(nmax, np.concatenate([a_lo, a_hi]))
    q = a_lo.size
    # A = phi(hi) (x) phi'(hi) - phi(lo) (x) phi'(lo) as one batched product over the two ends;
    # then W(hi) - W(lo) = A - A^T.
    ends_f = np.stack([f[q:], -f[:q]], axis=2)  # (q, size, 2)
    ends_d = np.stack([df[q:], df[:q]], axis=1)  # (q, 2, size)
    a = np.matmul(ends_f, ends_d)
    out = a - a.transpose(0, 2, 1)
    out *= _inverse_differences(nmax)
    idx = np.arange(size)
    out[:, idx, idx] = _diagonal(nmax, a_lo, f[:q]) - _diagonal(nmax, a_hi, f[q:])
    out[a_hi <= a_lo] = 0.0  # exactly empty (the batched product may round to ~1e-19 instead)
    return out.reshape(*shape, size, size)


@functools.lru_cache(maxsize=64)
def tail_cutoff(nmax: int) -> float:
    """Scaled coordinate T beyond which phi_n(t)^2 < 1e-18 for every n <= nmax and |t| >= T.

    (T ~ sqrt(2 nmax + 1) + 3.5; 6.4 for nmax = 0, 12.4 for nmax = 40.)
    """
    t = np.arange(0.0, math.sqrt(2 * nmax + 1) + 12.0, 0.01)
    peak = (hermite_functions(nmax, t) ** 2).max(axis=0)
    return float(t[np.nonzero(peak > _TAIL)[0][-1]] + 0.02)


def _legendre_and_slope(m: int, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """P_m(x) and P_m'(x) by the three-term recurrence (vectorised over x)."""
    p0, p1 = np.ones_like(x), x.copy()
    for n in range(2, m + 1):
        p0, p1 = p1, ((2 * n - 1) * x * p1 - (n - 1) * p0) / n
    return p1, m * (p0 - x * p1) / ((1.0 - x) * (1.0 + x))


@functools.lru_cache(maxsize=256)
def _gauss_legendre(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1], w_k = 2 / ((1 - x_k^2) P_m'(x_k)^2).

    Newton's method on P_m from Tricomi's initial guesses cos(pi (k - 1/4) / (m + 1/2)).
    Why not numpy/scipy: their weights carry absolute errors of 2e-15 .. 3e-14 for m of a
    few hundred, these ~1e-16 (checked against 40-digit arithmetic), and the rules are used
    with up to ~1000 nodes here. (m is rounded up to a multiple of 8 by the callers, so that
    a sweep reuses a few rules.)
    """
    k = np.arange(1, m + 1)
    x = np.cos(np.pi * (k - 0.25) / (m + 0.5))
    for _ in range(12):
        p, dp = _legendre_and_slope(m, x)
        dx = p / dp
        x = x - dx
        if np.abs(dx).max() < 4e-16:
            break
    _, dp = _legendre_and_slope(m, x)
    w = 2.0 / ((1.0 - x) * (1.0 + x) * dp * dp)
    x, w = x[::-1].copy(), w[::-1].copy()
    x.flags.writeable = False
    w.flags.writeable = False
    return x, w


# ----------------------------------------------------------------------------- mode sets
@functools.lru_cache(maxsize=32)
def _mode_arrays(modes: tuple[tuple[int, int], ...]) -> tuple[np.ndarray, np.ndarray]:
    arr = np.array(modes, dtype=np.int64).reshape(-1, 2)
    n = np.ascontiguousarray(arr[:, 0])
    m = np.ascontiguousarray(arr[:, 1])
    n.flags.writeable = False
    m.flags.writeable = False
    return n, m


def _as_modes(modes: Modes) -> tuple[tuple[int, int], ...]:
    key = tuple((int(n), int(m)) for n, m in modes)
    if not key:
        raise ValueError("the mode list is empty")
    if min(min(nm) for nm in key) < 0:
        raise ValueError("mode indices must be >= 0")
    return key


def _check_beam(wx: float, wy: float) -> tuple[float, float]:
    wx, wy = float(wx), float(wy)
    if not (math.isfinite(wx) and math.isfinite(wy) and wx > 0.0 and wy > 0.0):
        raise ValueError(f"beam radii must be finite and > 0, got wx={wx}, wy={wy}")
    return wx, wy


# ----------------------------------------------------------------------------- separable
def rectangle_matrix(
    modes: Modes,
    wx: float,
    wy: float,
    x_range: tuple[float, float] = (-math.inf, math.inf),
    y_range: tuple[float, float] = (-math.inf, math.inf),
) -> np.ndarray:
    """Beat matrix of the axis-aligned rectangle x1 < x < x2, y1 < y < y2 (m; inf allowed).

    Weight w = 1 on the rectangle. Separable and exact:
    K[i, j] = Jx[n_i, n_j] Jy[m_i, m_j], Jx = J(sqrt2 x1/wx, sqrt2 x2/wx), Jy likewise.
    A half plane (split detector half, e.g. x > 0) is x_range = (0, inf).
    """
    key = _as_modes(modes)
    wx, wy = _check_beam(wx, wy)
    n, m = _mode_arrays(key)
    sx, sy = math.sqrt(2.0) / wx, math.sqrt(2.0) / wy
    jx = interval_overlaps(int(n.max()), sx * x_range[0], sx * x_range[1])
    jy = interval_overlaps(int(m.max()), sy * y_range[0], sy * y_range[1])
    return jx[n[:, None], n[None, :]] * jy[m[:, None], m[None, :]]


# ----------------------------------------------------------------------------- cones
def _diagonal_split(g1: float, g2: float) -> list[tuple[int, float, float]]:
    """Cut the direction interval [g1, g2] (rad) at 45 + 90 k degrees.

    Returns (class, ga, gb) with class c in 0..3: directions within 45 degrees of the +xi
    (0), +eta (1), -xi (2) or -eta (3) axis.
    """
    q = 0.5 * math.pi
    cuts = [g1]
    k = math.floor((g1 - 0.25 * math.pi) / q) + 1
    while 0.25 * math.pi + k * q < g2:
        d = 0.25 * math.pi + k * q
        if d - cuts[-1] > 1e-15:
            cuts.append(d)
        k += 1
    if g2 - cuts[-1] > 1e-15:
        cuts.append(g2)
    else:
        cuts[-1] = g2
    out = []
    for ga, gb in itertools.pairwise(cuts):
        c = math.floor((0.5 * (ga + gb) + 0.25 * math.pi) / q) % 4
        out.append((c, ga, gb))
    return out


def _ellipse_crossings(vi: float, k: float, vo: float, ao: float, bi: float) -> list[float]:
    """Outer coordinates t where the line inner = vi + k (t - vo) meets the ellipse boundary
    t^2/ao^2 + inner^2/bi^2 = 1."""
    c0 = vi - k * vo
    qa = k * k / (bi * bi) + 1.0 / (ao * ao)
    qb = 2.0 * c0 * k / (bi * bi)
    qc = c0 * c0 / (bi * bi) - 1.0
    disc = qb * qb - 4.0 * qa * qc
    if disc <= 0.0:
        return []
    s = math.sqrt(disc)
    # Numerically stable pair of roots.
    r = -0.5 * (qb + math.copysign(s, qb))
    roots = [r / qa] if r == 0.0 else [r / qa, qc / r]
    return [float(x) for x in roots]


class _Piece:
    """Outer-variable sub-interval of a cone (or ellipse) piece, with its inner limits.

    ``outer`` is the axis of the outer variable t (0: xi, 1: eta); the inner limits are
    lines inner = vi + k (t - vo) (one per edge; none for the plain ellipse) clipped by the
    ellipse |inner| <= bi sqrt(1 - t^2/ao^2) when ``ellipse`` is given. With the ellipse the
    variable of integration is theta, t = ao sin(theta).
    """

    __slots__ = ("ao", "bi", "ellipse", "lines", "outer", "u1", "u2")

    def __init__(self, outer, lines, ellipse, ao, bi, t1, t2):
        self.outer = outer
        self.lines = lines
        self.ellipse = ellipse
        self.ao = ao
        self.bi = bi
        if ellipse:
            self.u1 = math.asin(max(-1.0, min(1.0, t1 / ao)))
            self.u2 = math.asin(max(-1.0, min(1.0, t2 / ao)))
        else:
            self.u1, self.u2 = t1, t2

    def _limits(self, u: np.ndarray):
        """t, dt/du, lo, dlo/du, hi, dhi/du at the points u."""
        if self.ellipse:
            t = self.ao * np.sin(u)
            dt = self.ao * np.cos(u)
            e = self.bi * np.cos(u)
            de = -self.bi * np.sin(u)
        else:
            t = u
            dt = np.ones_like(u)
        if self.lines:
            vals = np.stack([vi + k * (t - vo) for vi, k, vo in self.lines])
            ders = np.stack([k * dt for _, k, _ in self.lines])
            ilo = np.argmin(vals, axis=0)
            ihi = np.argmax(vals, axis=0)
            cols = np.arange(u.size)
            lo, dlo = vals[ilo, cols], ders[ilo, cols]
            hi, dhi = vals[ihi, cols], ders[ihi, cols]
            if self.ellipse:
                use = -e > lo
                lo, dlo = np.where(use, -e, lo), np.where(use, -de, dlo)
                use = e < hi
                hi, dhi = np.where(use, e, hi), np.where(use, de, dhi)
        else:
            lo, dlo, hi, dhi = -e, -de, e, de
        return t, dt, lo, dlo, hi, dhi

    def nodes(self, nmax: int, tmax: float):
        """Gauss-Legendre nodes: (t, weight * dt/du, lo, hi), lo <= hi."""
        u1, u2 = self.u1, self.u2
        # Phase rate of the integrand (module docstring), times the half-spacing profile of
        # Gauss-Legendre nodes sqrt((u - u1)(u2 - u)) -> number of nodes.
        s = 0.5 * (u1 + u2) + 0.5 * (u2 - u1) * np.cos(np.pi * (np.arange(48) + 0.5) / 48)
        t, dt, lo, dlo, hi, dhi = self._limits(s)
        rate = 2.0 * tmax
        kappa = rate * (
            np.abs(dt) * (np.abs(t) < tmax)
            + np.abs(dlo) * (np.abs(lo) < tmax)
            + np.abs(dhi) * (np.abs(hi) < tmax)
        )
        phase = float(np.max(kappa * np.sqrt(np.maximum((s - u1) * (u2 - s), 0.0))))
        m = 8 * math.ceil((_RHO * phase + _M0) / 8.0)
        x, w = _gauss_legendre(m)
        u = 0.5 * (u1 + u2) + 0.5 * (u2 - u1) * x
        t, dt, lo, dlo, hi, dhi = self._limits(u)
        return t, 0.5 * (u2 - u1) * w * dt, lo, np.maximum(hi, lo)


def _split_range(
    t1: float, t2: float, breaks: list[float], outer, lines, ellipse, ao, bi
) -> list[_Piece]:
    pts = sorted({t1, t2, *(b for b in breaks if t1 < b < t2)})
    return [
        _Piece(outer, lines, ellipse, ao, bi, a, b) for a, b in itertools.pairwise(pts) if b > a
    ]


def _cone_pieces(
    apex: tuple[float, float],
    g1: float,
    g2: float,
    axes: tuple[float, float] | None,
    tmax: float,
) -> list[_Piece]:
    """Pieces of the scaled-plane cone apex + r (cos g, sin g), g1 <= g <= g2 (< g1 + pi),
    intersected with the ellipse of half-axes ``axes`` (xi, eta) when given."""
    pieces: list[_Piece] = []
    for c, ga, gb in _diagonal_split(g1, g2):
        o = c % 2
        i = 1 - o
        sign = 1.0 if c < 2 else -1.0
        vo, vi = apex[o], apex[i]
        lines = []
        for g in (ga, gb):
            d = (math.cos(g), math.sin(g))
            lines.append((vi, d[i] / d[o], vo))
        # Beyond +-tmax the outer factor phi_a phi_b is negligible (the apex may lie there).
        t1, t2 = (max(vo, -tmax), tmax) if sign > 0 else (-tmax, min(vo, tmax))
        breaks: list[float] = []
        if axes is not None:
            ao, bi = axes[o], axes[i]
            t1, t2 = max(t1, -ao), min(t2, ao)
            for vi_, k, vo_ in lines:
                breaks.extend(_ellipse_crossings(vi_, k, vo_, ao, bi))
        else:
            ao = bi = math.inf
        if t2 <= t1:
            continue
        pieces.extend(_split_range(t1, t2, breaks, o, tuple(lines), axes is not None, ao, bi))
    return pieces


def _ellipse_pieces(axes: tuple[float, float], tmax: float) -> list[_Piece]:
    """The ellipse xi^2/ax^2 + eta^2/ay^2 < 1 as one piece, outer axis xi."""
    ao, bi = axes
    t1, t2 = max(-tmax, -ao), min(tmax, ao)
    return [_Piece(0, (), True, ao, bi, t1, t2)]


#: Width (in outer mode index b) of the row blocks of the contraction (see _plan).
_BLOCK = 8


@functools.lru_cache(maxsize=32)
def _plan(key: tuple[tuple[int, int], ...], axis: int) -> tuple:
    """Index plan of the contraction for outer axis ``axis`` (0: xi, 1: eta).

    With o = outer and i = inner mode indices of the list, K[p, r] for o_p <= o_r is
    T[(o_p, o_r), (i_p, i_r)]; the rest follows from K = K^T. Rows (a, b), a <= b, are
    grouped by b in blocks of _BLOCK; a block needs the columns (c, d) with c <= max i and
    d <= the largest inner index of a mode whose outer index is in the block (for a maxtem
    triangle this skips ~3/4 of the full (nmax+1)^4 tensor).

    Returns (upper, blocks): ``upper`` the boolean mask o_p <= o_r, and per block
    (rows_a, rows_b, d_max, source flat index into the block result, target flat index).
    """
    n, m = _mode_arrays(key)
    o, i = (n, m) if axis == 0 else (m, n)
    size = len(key)
    upper = o[:, None] <= o[None, :]
    p, r = np.nonzero(upper)
    a, b, c, d = o[p], o[r], i[p], i[r]
    c_count = int(i.max()) + 1
    blocks = []
    for b0 in range(0, int(o.max()) + 1, _BLOCK):
        b1 = b0 + _BLOCK
        sel = (b >= b0) & (b < b1)
        if not sel.any():
            continue
        bs = np.arange(b0, min(b1, int(o.max()) + 1))
        rows_b = np.repeat(bs, bs + 1)
        rows_a = np.concatenate([np.arange(v + 1) for v in bs])
        # Row of (a, b) in this block: offset of b's run plus a.
        run_start = np.concatenate([[0], np.cumsum(bs + 1)[:-1]])
        row = run_start[b[sel] - b0] + a[sel]
        d_count = int(d[sel].max()) + 1
        src = row * (c_count * d_count) + c[sel] * d_count + d[sel]
        dst = p[sel] * size + r[sel]
        blocks.append((rows_a, rows_b, d_count, src, dst))
    return upper, tuple(blocks)


def _assemble(key: tuple[tuple[int, int], ...], pieces: list[_Piece]) -> np.ndarray:
    """K[i, j] = sum over pieces of the iterated integrals (module docstring), all pairs.

    Per outer axis: X[a, q] = phi_a(t_q) and the inner overlaps J_q at all nodes, then per row
    block one matrix product (X[a] X[b] w)_(rows, q) @ J_(q, (c, d)) (see _plan).
    """
    n, m = _mode_arrays(key)
    nx, ny = int(n.max()), int(m.max())
    nmax = max(nx, ny)
    tmax = tail_cutoff(nmax)
    size = len(key)
    out = np.zeros((size, size))
    for axis in (0, 1):
        chunks = [p.nodes(nmax, tmax) for p in pieces if p.outer == axis]
        if not chunks:
            continue
        t, w, lo, hi = (np.concatenate(z) for z in zip(*chunks, strict=True))
        no, ni = (nx, ny) if axis == 0 else (ny, nx)
        x = hermite_functions(no, t)  # (no+1, Q)
        xw = x * w
        inner = interval_overlaps(ni, lo, hi)  # (Q, ni+1, ni+1)
        upper, blocks = _plan(key, axis)
        flat = np.zeros(size * size)
        for rows_a, rows_b, d_count, src, dst in blocks:
            cols = inner[:, :, :d_count].reshape(t.size, (ni + 1) * d_count)
            flat[dst] = ((x[rows_a] * xw[rows_b]) @ cols).ravel()[src]
        half = flat.reshape(size, size)
        out += np.where(upper, half, half.T)
    return 0.5 * (out + out.T)


def _scaled_direction(phi_deg: float, sx: float, sy: float) -> float:
    p = math.radians(phi_deg)
    return math.atan2(sy * math.sin(p), sx * math.cos(p))


def wedge_matrix(
    modes: Modes,
    wx: float,
    wy: float,
    apex: tuple[float, float],
    phi1: float,
    phi2: float,
    radius: float = math.inf,
) -> np.ndarray:
    """Beat matrix of the wedge {p : phi1 <= arg(p - apex) <= phi2} within |p| < radius.

    Weight w = 1 for points p = (x, y) (m) whose direction seen from ``apex`` (m) lies
    between the polar angles phi1 and phi2 (degrees, counter-clockwise from +x,
    0 < phi2 - phi1 <= 360) and whose distance from the beam axis is below ``radius`` (m,
    inf: no limit). phi2 - phi1 = 360 is the whole (disc-limited) plane.
    """
    key = _as_modes(modes)
    wx, wy = _check_beam(wx, wy)
    span = phi2 - phi1
    if not 0.0 < span <= 360.0 + 1e-9:
        raise ValueError(f"wedge opening phi2 - phi1 must be in (0, 360] degrees, got {span}")
    if span > 360.0 - 1e-9:  # a full turn (up to the rounding of phi1 + 360)
        return disc_matrix(key, wx, wy, radius)
    if not radius > 0.0:
        raise ValueError(f"radius must be > 0, got {radius}")
    sx, sy = math.sqrt(2.0) / wx, math.sqrt(2.0) / wy
    n, m = _mode_arrays(key)
    tmax = tail_cutoff(int(max(n.max(), m.max())))
    axes = None if math.isinf(radius) else (sx * radius, sy * radius)
    vs = (sx * apex[0], sy * apex[1])
    # Pieces of at most 120 degrees (physical), so that each scaled cone is below 180.
    parts = max(1, math.ceil(span / 120.0))
    pieces: list[_Piece] = []
    for k in range(parts):
        pa = phi1 + span * k / parts
        pb = phi1 + span * (k + 1) / parts
        ga = _scaled_direction(pa, sx, sy)
        gb_raw = _scaled_direction(pb, sx, sy)
        opening = (gb_raw - ga) % (2.0 * math.pi)
        pieces.extend(_cone_pieces(vs, ga, ga + opening, axes, tmax))
    return _assemble(key, pieces)


def disc_matrix(modes: Modes, wx: float, wy: float, radius: float) -> np.ndarray:
    """Beat matrix of the centred disc x^2 + y^2 < radius^2 (m); identity for radius = inf.

    Weight w = 1 inside the disc. In the scaled plane this is the ellipse with half-axes
    sqrt2 radius / wx and sqrt2 radius / wy (iterated integral, module docstring).
    """
    key = _as_modes(modes)
    wx, wy = _check_beam(wx, wy)
    if math.isinf(radius):
        return np.eye(len(key))
    if not radius > 0.0:
        raise ValueError(f"radius must be > 0, got {radius}")
    n, m = _mode_arrays(key)
    tmax = tail_cutoff(int(max(n.max(), m.max())))
    sx, sy = math.sqrt(2.0) / wx, math.sqrt(2.0) / wy
    return _assemble(key, _ellipse_pieces((sx * radius, sy * radius), tmax))


def annular_sector_matrix(
    modes: Modes,
    wx: float,
    wy: float,
    phi1: float,
    phi2: float,
    r_in: float,
    r_out: float = math.inf,
) -> np.ndarray:
    """Beat matrix of the ring sector r_in < rho < r_out, phi1 <= phi <= phi2.

    Weight w = 1 for polar coordinates (rho, phi) about the beam axis with rho between r_in
    and r_out (m; r_out = inf allowed, r_in = 0 a plain sector) and phi between phi1 and phi2
    (degrees, 0 < phi2 - phi1 <= 360). Computed as wedge(r_out) - wedge(r_in).
    """
    key = _as_modes(modes)
    if not 0.0 <= r_in:
        raise ValueError(f"r_in must be >= 0, got {r_in}")
    if r_out <= r_in:
        return np.zeros((len(key), len(key)))
    outer = wedge_matrix(key, wx, wy, (0.0, 0.0), phi1, phi2, r_out)
    if r_in == 0.0:
        return outer
    return outer - wedge_matrix(key, wx, wy, (0.0, 0.0), phi1, phi2, r_in)


def quadrant_matrix(
    modes: Modes,
    wx: float,
    wy: float,
    quadrant: int,
    angle: float = 0.0,
    gap: float = 0.0,
    radius: float = math.inf,
) -> np.ndarray:
    """Beat matrix of quadrant ``quadrant`` (1..4) of a quadrant photodiode.

    Detector-frame coordinates x' = x cos(angle) + y sin(angle), y' = -x sin(angle) +
    y cos(angle) (the pattern rotated counter-clockwise by ``angle`` degrees). Weights:
    quadrant 1: x' > gap/2, y' > gap/2; 2: x' < -gap/2, y' > gap/2; 3: x' < -gap/2,
    y' < -gap/2; 4: x' > gap/2, y' < -gap/2; and x^2 + y^2 < radius^2 (m). ``gap`` (m) is the
    full width of the insensitive cross.

    For angle a multiple of 90 degrees and radius = inf the quadrant is an axis-aligned
    rectangle (separable, exact); otherwise it is the wedge with apex
    R(angle) (+-gap/2, +-gap/2) between the polar angles angle + 90 (quadrant - 1) and
    angle + 90 quadrant.
    """
    if quadrant not in (1, 2, 3, 4):
        raise ValueError(f"quadrant must be 1..4, got {quadrant}")
    if gap < 0.0:
        raise ValueError(f"gap must be >= 0, got {gap}")
    qx, qy = {1: (1, 1), 2: (-1, 1), 3: (-1, -1), 4: (1, -1)}[quadrant]
    h = 0.5 * gap
    turns = angle / 90.0
    if math.isinf(radius) and turns == round(turns):
        c, s = {0: (1, 0), 1: (0, 1), 2: (-1, 0), 3: (0, -1)}[round(turns) % 4]
        # x' = c x + s y, y' = -s x + c y with integer c, s: each condition bounds x or y.
        if c != 0:
            sgn_x, sgn_y = qx * c, qy * c
        else:
            sgn_x, sgn_y = -qy * s, qx * s
        xr = (h, math.inf) if sgn_x > 0 else (-math.inf, -h)
        yr = (h, math.inf) if sgn_y > 0 else (-math.inf, -h)
        return rectangle_matrix(modes, wx, wy, xr, yr)
    a = math.radians(angle)
    ca, sa = math.cos(a), math.sin(a)
    ax, ay = qx * h, qy * h
    apex = (ca * ax - sa * ay, sa * ax + ca * ay)
    return wedge_matrix(
        modes, wx, wy, apex, angle + 90.0 * (quadrant - 1), angle + 90.0 * quadrant, radius
    )
