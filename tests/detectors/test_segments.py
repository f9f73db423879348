"""Segment beat-matrix kernels (modesim.detectors.segments) against independent integrals.

K[i, j] = int_segment conj(u_i) u_j dx dy. The references here integrate the HG modes of
modesim.optics.hermite directly in *physical* coordinates (polar about the beam axis, or Cartesian /
polar in the rotated detector frame) with tensor Gauss-Legendre rules whose edges follow the
segment, so they share nothing with the kernels' scaled-plane cone decomposition and
closed-form inner integrals. Both are accurate to ~1e-15 (measured); the tolerance 1e-13 is
ten times stricter than the issue's target of ~1e-12.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import dblquad, quad

from modesim.detectors.segments import (
    annular_sector_matrix,
    disc_matrix,
    halfline_overlaps,
    interval_overlaps,
    quadrant_matrix,
    rectangle_matrix,
    tail_cutoff,
    wedge_matrix,
)
from modesim.optics.hermite import hermite_functions, hg_2d

SQ2 = math.sqrt(2.0)
TOL = 1e-13


def all_modes(maxtem: int) -> list[tuple[int, int]]:
    return [(n - m, m) for n in range(maxtem + 1) for m in range(n + 1)]


#: A sparse list reaching order 40 in both planes (keeps the 2-D references cheap).
HIGH = [
    (0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (5, 3), (3, 5), (10, 0), (0, 10),
    (7, 8), (20, 0), (0, 20), (13, 14), (40, 0), (0, 40), (39, 1), (1, 39), (20, 20),
    (25, 15), (11, 29), (33, 0), (0, 33),
]  # fmt: skip


def real_modes(modes, wx, wy, x, y):
    """u_nm(x, y) for a flat beam (R = inf), real, shape (len(modes), *x.shape)."""
    arr = np.asarray(modes)
    sx, sy = SQ2 / wx, SQ2 / wy
    fx = hermite_functions(int(arr[:, 0].max()), sx * x)
    fy = hermite_functions(int(arr[:, 1].max()), sy * y)
    return fx[arr[:, 0]] * fy[arr[:, 1]] * math.sqrt(sx * sy)


_X32, _W32 = np.polynomial.legendre.leggauss(32)


def gl(a, b, n):
    """Composite 32-point Gauss-Legendre with about n nodes on [a, b] (low-order panels keep
    the weights accurate to rounding, unlike single rules of several hundred nodes)."""
    panels = max(1, math.ceil(n / 32))
    edges = np.linspace(a, b, panels + 1)
    mid, half = 0.5 * (edges[1:] + edges[:-1]), 0.5 * np.diff(edges)
    x = (mid[:, None] + half[:, None] * _X32[None, :]).ravel()
    w = (half[:, None] * _W32[None, :]).ravel()
    return x, w


def rho_cut(modes, wx, wy):
    """Radius (m) beyond which every mode is negligible (independent generous bound)."""
    nmax = int(np.max(modes))
    return (math.sqrt(2 * nmax + 1) + 8.0) * max(wx, wy) / SQ2


def ref_polar(modes, wx, wy, phi1, phi2, r1, r2, nphi=240, nr=300, fields=None):
    """int over phi1 < phi < phi2 (deg), r1 < rho < r2 (m) in physical polar coordinates."""
    r2 = min(r2, rho_cut(modes, wx, wy))
    if r2 <= r1:
        return np.zeros((len(modes), len(modes)))
    ph, wph = gl(math.radians(phi1), math.radians(phi2), nphi)
    rr, wr = gl(r1, r2, nr)
    p, r = np.meshgrid(ph, rr, indexing="ij")
    w = (wph[:, None] * (wr * rr)[None, :]).ravel()
    x, y = (r * np.cos(p)).ravel(), (r * np.sin(p)).ravel()
    f = real_modes(modes, wx, wy, x, y) if fields is None else fields(x, y)
    return (f.conj() * w) @ f.T


def to_physical(angle, xp, yp):
    a = math.radians(angle)
    return xp * math.cos(a) - yp * math.sin(a), xp * math.sin(a) + yp * math.cos(a)


def ref_quadrant1(modes, wx, wy, angle, gap, radius, n=300):
    """Quadrant 1 (x' > gap/2, y' > gap/2, rho < radius) in the rotated detector frame."""
    h = 0.5 * gap
    if math.isinf(radius):
        # Cartesian rectangle [h, L]^2 in the detector frame.
        lim = rho_cut(modes, wx, wy)
        t, wt = gl(h, lim, n)
        xp, yp = np.meshgrid(t, t, indexing="ij")
        w = np.outer(wt, wt).ravel()
        x, y = to_physical(angle, xp.ravel(), yp.ravel())
        f = real_modes(modes, wx, wy, x, y)
        return (f * w) @ f.T
    # Detector-frame polar: below 45 deg the edge y' = h binds (rho > h / sin), above x' = h.
    p0 = math.asin(min(1.0, h / radius)) if h > 0 else 0.0
    out = 0.0
    for pa, pb, edge in ((p0, math.pi / 4, np.sin), (math.pi / 4, math.pi / 2 - p0, np.cos)):
        ph, wph = gl(pa, pb, n)
        s, ws = gl(0.0, 1.0, n)
        rmin = h / edge(ph) if h > 0 else np.zeros_like(ph)
        r = rmin[:, None] + (radius - rmin)[:, None] * s[None, :]
        w = (wph * (radius - rmin))[:, None] * ws[None, :] * r
        xp, yp = r * np.cos(ph)[:, None], r * np.sin(ph)[:, None]
        x, y = to_physical(angle, xp.ravel(), yp.ravel())
        f = real_modes(modes, wx, wy, x, y)
        out = out + (f * w.ravel()) @ f.T
    return out


# ----------------------------------------------------------------------------- 1-D overlaps
# quad is asked for 1e-14 and says it may not reach it (a roundoff warning); the
# assertion below checks the agreement that matters.
@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("c", [-2.3, -0.4, 0.0, 0.9, 3.1])
def test_halfline_overlaps_match_adaptive_quadrature(c):
    """G(c)[a, b] = int_c^inf phi_a phi_b (Wronskian closed form, diagonal recurrence)."""
    nmax = 8
    g = halfline_overlaps(nmax, c)
    for a, b in [(0, 0), (1, 1), (8, 8), (0, 1), (2, 7), (3, 5), (8, 0)]:
        ref = quad(
            lambda x, a=a, b=b: float(np.prod(hermite_functions(nmax, np.array([x]))[[a, b], 0])),
            c,
            np.inf,
            epsabs=1e-15,
            epsrel=1e-14,
            limit=200,
        )[0]
        assert g[a, b] == pytest.approx(ref, abs=1e-14)


def test_halfline_overlaps_high_order_against_gauss_legendre():
    """Order 60 on [c, inf): polynomial x Gaussian integrand, 400-point Gauss-Legendre on
    [c, 20] is converged to rounding."""
    nmax = 60
    for c in (-3.7, 0.35, 5.2):
        t, w = gl(c, 20.0, 400)
        f = hermite_functions(nmax, t)
        ref = (f * w) @ f.T
        assert np.abs(halfline_overlaps(nmax, c) - ref).max() < 1e-13


def test_halfline_limits_and_parity():
    """G(-inf) = identity, G(inf) = 0, G(0) = 1/2 on same-parity pairs, and the reflection
    G(-c)[a, b] = delta_ab - (-1)^(a+b) G(c)[a, b]."""
    nmax = 30
    n = np.arange(nmax + 1)
    par = (-1.0) ** (n[:, None] + n[None, :])
    assert np.array_equal(halfline_overlaps(nmax, -np.inf), np.eye(nmax + 1))
    assert np.array_equal(halfline_overlaps(nmax, np.inf), np.zeros((nmax + 1, nmax + 1)))
    g0 = halfline_overlaps(nmax, 0.0)
    assert np.abs(np.where(par > 0, g0 - 0.5 * np.eye(nmax + 1), 0.0)).max() < 1e-15
    for c in (0.3, 1.7, 4.0):
        reflected = np.eye(nmax + 1) - par * halfline_overlaps(nmax, c)
        assert np.abs(halfline_overlaps(nmax, -c) - reflected).max() < 1e-14


def test_interval_overlaps_add_and_vanish_when_reversed():
    nmax = 20
    a, b, c = -1.2, 0.4, 2.2
    j = interval_overlaps(nmax, a, b) + interval_overlaps(nmax, b, c)
    assert np.abs(j - interval_overlaps(nmax, a, c)).max() < 1e-15
    assert not interval_overlaps(nmax, c, a).any()
    lo, hi = np.array([0.0, -1.0]), np.array([1.0, 3.0])
    stack = interval_overlaps(nmax, lo, hi)
    assert stack.shape == (2, nmax + 1, nmax + 1)
    assert np.array_equal(stack[1], interval_overlaps(nmax, -1.0, 3.0))


def test_tail_cutoff_bounds_every_hermite_function():
    for nmax in (0, 10, 40):
        t = tail_cutoff(nmax)
        x = np.linspace(t, t + 10, 200)
        assert (hermite_functions(nmax, x) ** 2).max() < 1e-18
        assert t < math.sqrt(2 * nmax + 1) + 6


# ----------------------------------------------------------------------------- separable
def test_rectangle_is_product_of_interval_overlaps_and_matches_2d_quadrature():
    modes, wx, wy = all_modes(12), 1.3e-3, 0.7e-3
    xr, yr = (-0.4e-3, 2.0e-3), (0.25e-3, np.inf)
    k = rectangle_matrix(modes, wx, wy, xr, yr)
    xs, wxs = gl(xr[0], xr[1], 200)
    ys, wys = gl(yr[0], rho_cut(modes, wx, wy), 200)
    x, y = np.meshgrid(xs, ys, indexing="ij")
    f = real_modes(modes, wx, wy, x.ravel(), y.ravel())
    ref = (f * np.outer(wxs, wys).ravel()) @ f.T
    assert np.abs(k - ref).max() < TOL
    assert np.array_equal(k, k.T)


def test_half_planes_add_to_identity_exactly_in_parity_blocks():
    modes = all_modes(40)
    right = rectangle_matrix(modes, 1.0, 2.0, (0.0, np.inf))
    left = rectangle_matrix(modes, 1.0, 2.0, (-np.inf, 0.0))
    assert np.abs(right + left - np.eye(len(modes))).max() < 1e-15


# ----------------------------------------------------------------------------- quadrants
@pytest.mark.parametrize(
    ("wx", "wy", "angle", "gap", "radius"),
    [
        (1.0, 1.0, 45.0, 0.0, np.inf),
        (1.0, 1.6, 30.0, 0.0, np.inf),
        (1.7, 1.0, 45.0, 0.25, np.inf),
        (1.0, 1.6, -63.0, 0.4, np.inf),
        (1.0, 1.6, 0.0, 0.3, 2.2),
        (1.4, 1.0, 45.0, 0.0, 1.1),
        (1.0, 2.5, 12.0, 0.5, 3.0),
    ],
)
@pytest.mark.slow
def test_quadrants_match_detector_frame_quadrature_to_order_40(wx, wy, angle, gap, radius):
    """Every quadrant, astigmatic, rotated, with gap and active radius, modes to order 40."""
    for q in (1, 2, 3, 4):
        k = quadrant_matrix(HIGH, wx, wy, q, angle, gap, radius)
        ref = ref_quadrant1(HIGH, wx, wy, angle + 90.0 * (q - 1), gap, radius)
        assert np.abs(k - ref).max() < TOL, q
        assert np.array_equal(k, k.T)


@pytest.mark.parametrize(("angle", "gap"), [(0.0, 0.0), (0.0, 0.3), (90.0, 0.3), (-180.0, 0.2)])
def test_axis_aligned_quadrants_separable_path_agrees_with_cone_path(angle, gap):
    """angle = k 90 deg, radius = inf uses the exact separable product; an angle 1e-300 off
    goes through the general cone integration: both must agree."""
    modes = all_modes(20)
    for q in (1, 2, 3, 4):
        exact = quadrant_matrix(modes, 1.0, 1.9, q, angle, gap)
        cone = quadrant_matrix(modes, 1.0, 1.9, q, angle + 1e-300, gap)
        assert np.abs(exact - cone).max() < TOL


@pytest.mark.slow
def test_quadrants_add_to_identity_at_order_40():
    """Without gap and radius the four quadrants tile the plane: sum = identity."""
    modes = all_modes(40)
    for wx, wy, angle in [(1.0, 1.0, 45.0), (1.0, 2.3, 27.0)]:
        total = sum(quadrant_matrix(modes, wx, wy, q, angle) for q in (1, 2, 3, 4))
        assert np.abs(total - np.eye(len(modes))).max() < TOL


def test_quadrants_with_radius_add_to_the_disc_and_with_gap_leave_the_cross():
    """Finite radius: the quadrants add to the disc matrix. Gap (angle 0): quadrants plus the
    dead cross (two strips minus their overlap, separable) add to the identity."""
    modes, wx, wy = all_modes(24), 1.0, 1.45
    total = sum(quadrant_matrix(modes, wx, wy, q, 33.0, 0.0, 1.7) for q in (1, 2, 3, 4))
    assert np.abs(total - disc_matrix(modes, wx, wy, 1.7)).max() < TOL
    g = 0.3
    strip = (-g / 2, g / 2)
    cross = (
        rectangle_matrix(modes, wx, wy, strip)
        + rectangle_matrix(modes, wx, wy, (-np.inf, np.inf), strip)
        - rectangle_matrix(modes, wx, wy, strip, strip)
    )
    gapped = sum(quadrant_matrix(modes, wx, wy, q, 1e-300, g) for q in (1, 2, 3, 4))
    assert np.abs(gapped + cross - np.eye(len(modes))).max() < TOL


def rotation_in_hg_basis(modes, theta_deg):
    """U[i, k] = int u_i(R p) u_k(p) dp for a round beam (w = 1), exact by Gauss-Hermite
    quadrature (the integrand is a polynomial times exp(-(xi^2 + eta^2)))."""
    x, w = np.polynomial.hermite.hermgauss(48)
    xi, eta = np.meshgrid(x, x, indexing="ij")
    ww = np.outer(w, w).ravel() * np.exp((xi**2 + eta**2).ravel())
    a = math.radians(theta_deg)
    xr = math.cos(a) * xi - math.sin(a) * eta
    yr = math.sin(a) * xi + math.cos(a) * eta
    w1 = 1.0 / SQ2  # scaled coordinate xi = sqrt2 x / w with w = 1 -> x = xi / sqrt2
    f = real_modes(modes, 1.0, 1.0, xi.ravel() * w1, eta.ravel() * w1) / SQ2
    fr = real_modes(modes, 1.0, 1.0, xr.ravel() * w1, yr.ravel() * w1) / SQ2
    return (fr * ww) @ f.T


@pytest.mark.slow
def test_rotated_gapped_quadrants_are_the_basis_rotation_of_the_unrotated_ones():
    """Round beam: K(angle) = U K(0) U^T with U the rotation of the HG basis (mixes modes of
    equal order only), for quadrants with gap and active radius, modes to order 30."""
    modes = all_modes(30)
    theta = 37.0
    u = rotation_in_hg_basis(modes, theta)
    assert np.abs(u @ u.T - np.eye(len(modes))).max() < TOL
    for gap, radius in [(0.2, np.inf), (0.35, 1.6)]:
        for q in (1, 3):
            k0 = quadrant_matrix(modes, 1.0, 1.0, q, 1e-300, gap, radius)
            k = quadrant_matrix(modes, 1.0, 1.0, q, theta, gap, radius)
            assert np.abs(k - u @ k0 @ u.T).max() < TOL


@pytest.mark.slow
def test_quadrant_elements_match_scipy_dblquad():
    """A few elements by adaptive 2-D integration over the segment's own limits."""
    wx, wy, angle, gap, radius = 1.0, 1.5, 30.0, 0.2, 2.0
    modes = [(0, 0), (1, 0), (2, 1), (0, 3)]
    k = quadrant_matrix(modes, wx, wy, 1, angle, gap, radius)
    h = gap / 2
    xmax = math.sqrt(radius**2 - h**2)

    def integrand(yp, xp, i, j):
        x, y = to_physical(angle, np.array([xp]), np.array([yp]))
        f = real_modes(modes, wx, wy, x, y)[:, 0]
        return f[i] * f[j]

    for i, j in [(0, 0), (0, 1), (1, 2), (2, 3)]:
        ref = dblquad(
            integrand,
            h,
            xmax,
            lambda xp: h,
            lambda xp: math.sqrt(max(radius**2 - xp**2, h * h)),
            args=(i, j),
            epsabs=1e-13,
            epsrel=1e-12,
        )[0]
        assert k[i, j] == pytest.approx(ref, abs=1e-11)


# ----------------------------------------------------------------------------- discs, sectors
@pytest.mark.parametrize(
    ("wx", "wy", "radius"),
    [(1.0, 1.0, 0.3), (1.0, 1.0, 1.2), (1.0, 2.0, 0.9), (2.4, 1.0, 2.5), (1.0, 1.3, 7.0)],
)
@pytest.mark.slow
def test_disc_matches_polar_quadrature_to_order_40(wx, wy, radius):
    k = disc_matrix(HIGH, wx, wy, radius)
    ref = ref_polar(HIGH, wx, wy, 0.0, 360.0, 0.0, radius, nphi=400)
    assert np.abs(k - ref).max() < TOL


@pytest.mark.parametrize(
    ("wx", "wy", "phi1", "phi2", "r_in", "r_out"),
    [
        (1.0, 1.0, 0.0, 120.0, 0.7, np.inf),
        (1.0, 1.8, 120.0, 240.0, 0.7, np.inf),
        (1.6, 1.0, 17.0, 107.0, 0.4, 1.9),
        (1.0, 1.4, -45.0, 135.0, 0.0, 1.3),
        (1.0, 1.2, 200.0, 230.0, 1.0, 2.0),
    ],
)
def test_ring_sectors_match_polar_quadrature_to_order_40(wx, wy, phi1, phi2, r_in, r_out):
    k = annular_sector_matrix(HIGH, wx, wy, phi1, phi2, r_in, r_out)
    ref = ref_polar(HIGH, wx, wy, phi1, phi2, r_in, r_out)
    assert np.abs(k - ref).max() < TOL
    assert np.array_equal(k, k.T)


@pytest.mark.slow
def test_wedge_with_off_axis_apex_matches_detector_frame_quadrature():
    """A wedge whose apex is off the beam axis, clipped by the active disc: reference in polar
    coordinates about the apex (distance to the circle along each direction)."""
    modes = all_modes(15)
    apex, radius = (0.3, -0.2), 2.0
    a = math.radians(10.0)
    ph, wph = gl(a, a + math.pi / 2, 300)
    s, ws = gl(0.0, 1.0, 300)
    # Distance from the apex to the circle |p| = radius along direction ph.
    ax, ay = apex
    dx, dy = np.cos(ph), np.sin(ph)
    b = ax * dx + ay * dy
    lmax = -b + np.sqrt(b * b - (ax * ax + ay * ay - radius**2))
    r = lmax[:, None] * s[None, :]
    w = (wph * lmax)[:, None] * ws[None, :] * r
    x, y = ax + r * dx[:, None], ay + r * dy[:, None]
    f = real_modes(modes, 1.0, 1.5, x.ravel(), y.ravel())
    ref = (f * w.ravel()) @ f.T
    k = wedge_matrix(modes, 1.0, 1.5, apex, 10.0, 100.0, radius)
    assert np.abs(k - ref).max() < TOL


def test_sectors_tile_the_ring_and_the_disc():
    """Sectors of a ring add to disc(r_out) - disc(r_in); a full-turn wedge is the disc."""
    modes, wx, wy = all_modes(25), 1.0, 1.6
    ring = sum(
        annular_sector_matrix(modes, wx, wy, 40 + 72 * k, 112 + 72 * k, 0.6, 2.1) for k in range(5)
    )
    annulus = disc_matrix(modes, wx, wy, 2.1) - disc_matrix(modes, wx, wy, 0.6)
    assert np.abs(ring - annulus).max() < TOL
    full_turn = wedge_matrix(modes, wx, wy, (0.0, 0.0), 5.0, 365.0, 1.3)
    assert np.array_equal(full_turn, disc_matrix(modes, wx, wy, 1.3))
    assert np.array_equal(disc_matrix(modes, wx, wy, np.inf), np.eye(len(modes)))
    half = wedge_matrix(modes, wx, wy, (0.0, 0.0), -90.0, 90.0)
    assert np.abs(half - rectangle_matrix(modes, wx, wy, (0.0, np.inf))).max() < TOL


def test_large_disc_tends_to_identity():
    modes = all_modes(20)
    assert np.abs(disc_matrix(modes, 1.0, 1.0, 12.0) - np.eye(len(modes))).max() < TOL


# ----------------------------------------------------------------------------- curvature
@pytest.mark.slow
def test_curvature_phase_cancels_beat_matrix_depends_on_w_only():
    """K from the complex modes u_n(x; q) with finite, different Rx and Ry (hg_2d) equals the
    real K of (wx, wy): the common phase exp(-ik(x^2/2Rx + y^2/2Ry)) cancels in conj(u_i) u_j."""
    lam = 1064e-9
    qx, qy = complex(-0.7, 0.31), complex(0.45, 0.52)  # converging in x, diverging in y
    modes = all_modes(8)

    def fields(x, y):
        return hg_2d(modes, x, y, qx, qy, lam)

    from modesim.optics.hermite import beam_size

    wx, wy = beam_size(qx, lam)[0], beam_size(qy, lam)[0]
    for phi1, phi2, r1, r2 in [(20.0, 110.0, 0.0, 1.5 * wx), (0.0, 360.0, 0.4 * wy, np.inf)]:
        ref = ref_polar(modes, wx, wy, phi1, phi2, r1, r2, fields=fields)
        assert np.abs(ref.imag).max() < 1e-13
        k = annular_sector_matrix(modes, wx, wy, phi1, phi2, r1, r2)
        assert np.abs(k - ref.real).max() < TOL


# ----------------------------------------------------------------------------- input checks
def test_kernel_rejects_invalid_arguments():
    modes = all_modes(2)
    with pytest.raises(ValueError, match="beam radii"):
        disc_matrix(modes, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="quadrant"):
        quadrant_matrix(modes, 1.0, 1.0, 5)
    with pytest.raises(ValueError, match="opening"):
        wedge_matrix(modes, 1.0, 1.0, (0.0, 0.0), 10.0, 10.0)
    with pytest.raises(ValueError, match="empty"):
        disc_matrix([], 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=">= 0"):
        disc_matrix([(0, -1)], 1.0, 1.0, 1.0)
