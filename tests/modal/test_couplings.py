"""Coupling coefficients between HG bases: mode mismatch, tilt, offset (modesim.modal.couplings).

K[n, n'] = int conj(u_n(x; q2)) exp(-i k gamma x) u_n'(x - delta; q1) dx is checked against
dense quadrature of the mode functions, closed forms (HG00 overlap, coherent states of a
tilt/offset, the paper's small-mismatch expansion), unitarity and adjoint identities.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import eval_genlaguerre, gammaln

import modesim.modal.couplings as couplings
from modesim.modal.couplings import (
    apply_separable,
    coupling_is_identity,
    gouy_phase,
    k_1d,
    k_2d,
    real_frame,
    to_finesse_convention,
    with_gouy_phases,
)
from modesim.modal.modes import all_modes
from modesim.optics.hermite import beam_size, hg_1d, hg_2d

LAMBDA = 1064e-9


def q_of(w0: float, z: float, nr: float = 1.0) -> complex:
    """q = z + i zR for a waist w0 (m) at distance z behind the plane, in index nr."""
    return complex(z, math.pi * w0**2 * nr / LAMBDA)


def overlap_quadrature(nmax, q1, q2, nr=1.0, gamma=0.0, offset=0.0):
    """K by the trapezoidal rule on a uniform grid fine enough for every oscillation.

    Spectrally accurate for these smooth, Gaussian-decaying integrands; the grid resolves
    the Hermite oscillations (wavenumber <= 2 sqrt(2 nmax + 1) / w), the wavefront-curvature
    difference and the tilt.
    """
    k = 2 * math.pi * nr / LAMBDA
    (w1, r1), (w2, r2) = beam_size(q1, LAMBDA, nr), beam_size(q2, LAMBDA, nr)
    half = abs(offset) + max(w1, w2) * (math.sqrt(2 * nmax + 1) + 10)
    kmax = (
        2 * math.sqrt(2 * nmax + 1) / min(w1, w2) + k * half * (abs(r1) + abs(r2)) + k * abs(gamma)
    )
    npts = int(2 * half * kmax / 1.2) | 1
    x = np.linspace(-half, half, npts)
    u2 = hg_1d(nmax, x, q2, LAMBDA, nr)
    u1 = hg_1d(nmax, x - offset, q1, LAMBDA, nr) * np.exp(-1j * k * gamma * x)
    return (u2.conj() * (x[1] - x[0])) @ u1.T


CASES = {
    "matched": (q_of(1e-3, 0.4), q_of(1e-3, 0.4), 1.0, 0.0, 0.0),
    "waist size 20%": (q_of(1.2e-3, 0.0), q_of(1e-3, 0.0), 1.0, 0.0, 0.0),
    "waist position": (q_of(0.8e-3, 1.1), q_of(0.8e-3, 0.3), 1.0, 0.0, 0.0),
    "strong mismatch": (complex(-2.0, 0.2), complex(0.5, 1.0), 1.0, 0.0, 0.0),
    "converging to diverging": (complex(-1.5, 0.6), complex(2.0, 0.4), 1.0, 0.0, 0.0),
    "tilt": (q_of(0.6e-3, -0.2), q_of(0.6e-3, -0.2), 1.0, 2.0e-4, 0.0),
    "offset": (q_of(0.6e-3, 0.5), q_of(0.6e-3, 0.5), 1.0, 0.0, 3.0e-4),
    "mismatch, tilt, offset": (complex(0.5, 1.0), complex(0.4, 1.3), 1.0, 3.0e-4, -1.0e-4),
    "in glass": (q_of(0.5e-3, 0.1, 1.45), q_of(0.6e-3, -0.2, 1.45), 1.45, -1.0e-4, 5.0e-5),
}


@pytest.mark.parametrize("nmax", [6, 40])
@pytest.mark.parametrize("case", list(CASES))
def test_k_1d_equals_the_overlap_integral(case, nmax):
    q1, q2, nr, gamma, offset = CASES[case]
    kmat = k_1d(nmax, q1, q2, LAMBDA, nr, gamma, offset)
    ref = overlap_quadrature(nmax, q1, q2, nr, gamma, offset)
    np.testing.assert_allclose(kmat, ref, rtol=0, atol=1e-10)


@pytest.mark.slow
def test_k_2d_equals_the_2d_overlap_integral_for_an_astigmatic_beam():
    qx1, qx2 = q_of(0.9e-3, 0.2), q_of(1.1e-3, -0.3)
    qy1, qy2 = q_of(1.3e-3, 0.5), q_of(1.0e-3, 0.1)
    gx, gy = 1.5e-4, -1.0e-4
    modes = all_modes(5)
    kmat = k_2d(modes, qx1, qx2, qy1, qy2, LAMBDA, 1.0, gx, gy)
    k = 2 * math.pi / LAMBDA
    # beams <= 1.4 mm: |x| <= 7 mm holds them to 1e-20; 25 um spacing resolves the Hermite
    # oscillations and the curvature difference (<= 20 rad/mm at the edge)
    x = np.linspace(-7e-3, 7e-3, 561)
    dx = x[1] - x[0]
    xx, yy = x[None, :], x[:, None]
    u2 = hg_2d(modes, xx, yy, qx2, qy2, LAMBDA).reshape(len(modes), -1)
    tilt = np.exp(-1j * k * (gx * xx + gy * yy)).reshape(-1)
    u1 = hg_2d(modes, xx, yy, qx1, qy1, LAMBDA).reshape(len(modes), -1) * tilt
    ref = (u2.conj() * dx * dx) @ u1.T
    np.testing.assert_allclose(kmat, ref, rtol=0, atol=1e-10)


def test_k_2d_is_the_separable_product_in_mode_order():
    modes = np.array([[0, 0], [3, 1], [0, 2], [2, 2], [5, 0]])
    qx1, qx2, qy1, qy2 = complex(0.1, 1), complex(0.3, 0.8), complex(-0.2, 2), complex(0, 1.5)
    kmat = k_2d(modes, qx1, qx2, qy1, qy2, LAMBDA, 1.0, 1e-5, 0.0, 0.0, 2e-5)
    kx = k_1d(5, qx1, qx2, LAMBDA, 1.0, 1e-5)
    ky = k_1d(2, qy1, qy2, LAMBDA, 1.0, 0.0, 2e-5)
    for i, (n, m) in enumerate(modes):
        for j, (n2, m2) in enumerate(modes):
            assert kmat[i, j] == pytest.approx(kx[n, n2] * ky[m, m2], rel=1e-14)


@pytest.mark.parametrize(
    "modes",
    [all_modes(12), np.array([[3, 1], [0, 0], [2, 5], [0, 2]]), all_modes(3)[::-1]],
)
def test_apply_separable_equals_the_matrix_product(modes):
    qx1, qx2, qy1, qy2 = complex(0.1, 1), complex(0.3, 0.8), complex(-0.2, 2), complex(0, 1.5)
    kmat = k_2d(modes, qx1, qx2, qy1, qy2, LAMBDA, 1.0, 2e-5, -1e-5)
    kx = k_1d(int(modes[:, 0].max()), qx1, qx2, LAMBDA, 1.0, 2e-5)
    ky = k_1d(int(modes[:, 1].max()), qy1, qy2, LAMBDA, 1.0, -1e-5)
    rng = np.random.default_rng(1)
    vec = rng.normal(size=len(modes)) + 1j * rng.normal(size=len(modes))
    block = rng.normal(size=(len(modes), 3))
    np.testing.assert_allclose(apply_separable(modes, kx, ky, vec), kmat @ vec, atol=1e-14)
    np.testing.assert_allclose(apply_separable(modes, kx, ky, block), kmat @ block, atol=1e-14)


def test_identity_when_the_bases_agree():
    q = q_of(1e-3, 0.3)
    assert coupling_is_identity(q, q)
    assert not coupling_is_identity(q, q + 1e-9)
    assert not coupling_is_identity(q, q, gamma=1e-9)
    assert not coupling_is_identity(q, q, offset=1e-9)
    np.testing.assert_array_equal(k_1d(30, q, q, LAMBDA), np.eye(31))
    modes = all_modes(8)
    np.testing.assert_array_equal(k_2d(modes, q, q, q, q, LAMBDA), np.eye(len(modes)))
    # one plane mismatched: the other is still the identity
    kmat = k_2d(modes, q, q + 0.1, q, q, LAMBDA)
    ky_part = kmat[np.ix_(modes[:, 0] == 0, modes[:, 0] == 0)]
    k00 = k_1d(0, q, q + 0.1, LAMBDA)[0, 0]
    np.testing.assert_allclose(ky_part, k00 * np.eye(ky_part.shape[0]), atol=1e-15)


def test_near_identity_is_continuous():
    # a 1e-12 relative change of q gives |A| ~ 1e-12 |q| / Im q: entries O(1e-12 n), no jump
    # from the exact identity path; a 1e-15 rad tilt gives |K[n+1, n]| = |alpha| sqrt(n+1).
    q = q_of(1e-3, 0.3)
    kmat = k_1d(20, q, q * (1 + 1e-12), LAMBDA)
    np.testing.assert_allclose(kmat, np.eye(21), atol=1e-10)
    w, _ = beam_size(q, LAMBDA)
    alpha = math.pi * w * 1e-15 / LAMBDA
    kmat = k_1d(20, q, q, LAMBDA, 1.0, 1e-15)
    off_diag = np.abs(np.diag(kmat, -1))
    np.testing.assert_allclose(off_diag, alpha * np.sqrt(np.arange(1, 21)), rtol=1e-6)
    np.testing.assert_allclose(np.diag(kmat), 1.0, atol=1e-13)


@pytest.mark.parametrize(
    "q1, q2",
    [
        (q_of(1e-3, 0.0), q_of(1e-3, 0.0)),
        (q_of(1.2e-3, 0.2), q_of(1e-3, -0.1)),
        (complex(-2.0, 0.2), complex(0.5, 1.0)),
        (complex(0.0, 0.3), complex(0.0, 3.0)),
    ],
)
def test_hg00_overlap_closed_form(q1, q2):
    # 1-D: |K00|^2 = |2 i sqrt(Im q1 Im q2) / (q2 - conj q1)|; 2-D (paper eq.
    # epsilonPowerExact): the square. With Gouy-phase-carrying modes the 2-D amplitude is
    # exactly 2 i sqrt(Im q1 Im q2) / (q1 - conj q2).
    closed = 2j * math.sqrt(q1.imag * q2.imag) / (q2 - np.conj(q1))
    k00 = k_1d(0, q1, q2, LAMBDA)[0, 0]
    assert abs(k00) ** 2 == pytest.approx(abs(closed), rel=1e-13)
    modes = np.array([[0, 0]])
    k2 = k_2d(modes, q1, q2, q1, q2, LAMBDA)
    assert abs(k2[0, 0]) ** 2 == pytest.approx(abs(closed) ** 2, rel=1e-13)
    k2_gouy = with_gouy_phases(k2, modes, q1, q2, q1, q2)[0, 0]
    amplitude = 2j * math.sqrt(q1.imag * q2.imag) / (q1 - np.conj(q2))
    assert abs(k2_gouy - amplitude) < 1e-14


def test_astigmatic_hg00_power_is_the_product_of_the_planes():
    qx1, qx2, qy1, qy2 = q_of(1e-3, 0.1), q_of(1.3e-3, 0.4), q_of(0.7e-3, -0.2), q_of(0.8e-3, 0.9)
    k2 = k_2d(np.array([[0, 0]]), qx1, qx2, qy1, qy2, LAMBDA)[0, 0]
    px = abs(2 * math.sqrt(qx1.imag * qx2.imag) / (qx2 - np.conj(qx1)))
    py = abs(2 * math.sqrt(qy1.imag * qy2.imag) / (qy2 - np.conj(qy1)))
    assert abs(k2) ** 2 == pytest.approx(px * py, rel=1e-13)


LG_MODES = np.array([[0, 0], [2, 0], [1, 1], [0, 2]])


def lg01_and_hg00(eps: complex, q: complex, gouy_carrying: bool):
    """Coefficients of HG00(q') in HG00(q) and in LG01 = (HG20 + HG02)/sqrt2 of basis q."""
    q_src = q + eps * (q - np.conj(q))  # eps = (q' - q) / (q - q*)
    kmat = k_2d(LG_MODES, q_src, q, q_src, q, LAMBDA)
    if gouy_carrying:
        kmat = with_gouy_phases(kmat, LG_MODES, q_src, q, q_src, q)
    col = kmat[:, 0]
    return col[0], (col[1] + col[3]) / math.sqrt(2), col[2], (col[1] - col[3]) / math.sqrt(2)


@pytest.mark.parametrize("direction", [1.0, 1j, (0.6 - 0.8j)])
def test_paper_small_mismatch_expansion(direction):
    # Paper eq. expansion (Gouy-phase-carrying modes, eq. HGXY):
    # HG00^q' = exp(-i Im eps) sqrt(1 - |eps|^2) HG00^q + eps LG01^q + O(eps^2).
    q = q_of(0.9e-3, 0.35)
    ratios_00, ratios_lg = [], []
    for size in (1e-2, 1e-3, 1e-4):
        eps = size * direction
        c00, c_lg, c11, c_rot = lg01_and_hg00(eps, q, gouy_carrying=True)
        ratios_00.append(abs(c00 - np.exp(-1j * eps.imag) * math.sqrt(1 - abs(eps) ** 2)) / size**2)
        ratios_lg.append(abs(c_lg / eps - 1) / size)
        # a round mismatch couples into neither HG11 nor the 45-degree HG11 (HG20 - HG02)
        assert abs(c11) < 1e-15 and abs(c_rot) < 1e-14
    # remainders |c00 - ...| / |eps|^2 and |c_lg / eps - 1| / |eps| stay bounded as eps -> 0
    # (measured: <= 0.48 and <= 2.0; the HG00 remainder is even O(eps^3) for real or
    # imaginary eps, i.e. a pure waist-size or waist-position change)
    assert max(ratios_00) < 0.6 and ratios_00[2] <= 1.01 * ratios_00[1]
    assert max(ratios_lg) < 2.5
    assert ratios_lg[2] == pytest.approx(ratios_lg[1], rel=0.01)


def test_small_mismatch_expansion_in_modesim_convention():
    # Gouy-phase-free modes (what modesim carries): the LG01 coefficient is
    # eps exp(2 i psi(q)) (1 + O(eps)), the HG00 one exp(i(psi - psi')) times the paper's.
    q = q_of(0.9e-3, 0.35)
    eps = 1e-4 * (0.3 + 0.9j)
    q_src = q + eps * (q - np.conj(q))
    c00, c_lg, _, _ = lg01_and_hg00(eps, q, gouy_carrying=False)
    psi, psi_src = gouy_phase(q), gouy_phase(q_src)
    assert abs(c_lg / (eps * np.exp(2j * psi)) - 1) < 2 * abs(eps)
    paper_00 = np.exp(-1j * eps.imag) * math.sqrt(1 - abs(eps) ** 2)
    assert abs(c00 - np.exp(1j * (psi - psi_src)) * paper_00) < abs(eps) ** 2


def coherent_column(alpha: complex, nmax: int) -> np.ndarray:
    n = np.arange(nmax + 1)
    return np.exp(-0.5 * abs(alpha) ** 2) * alpha**n / np.exp(0.5 * gammaln(n + 1))


@pytest.mark.parametrize("z", [0.0, 0.7, -1.3])
@pytest.mark.parametrize("gamma", [1e-6, 1e-4, 6e-4])
def test_tilt_of_a_matched_beam_is_a_coherent_state(gamma, z):
    # K[n, 0] = exp(-|alpha|^2/2) alpha^n / sqrt(n!), alpha = -i pi nr w gamma / lambda with
    # w the beam radius at the tilt plane; first order: K[1, 0] = -i pi w gamma / lambda.
    nr = 1.2
    q = q_of(0.7e-3, z, nr)
    w, _ = beam_size(q, LAMBDA, nr)
    alpha = -1j * math.pi * nr * w * gamma / LAMBDA
    kmat = k_1d(40, q, q, LAMBDA, nr, gamma)
    np.testing.assert_allclose(kmat[:, 0], coherent_column(alpha, 40), rtol=0, atol=1e-13)
    if gamma == 1e-6:
        assert kmat[1, 0] == pytest.approx(alpha, rel=abs(alpha) ** 2)


def test_tilt_matrix_is_the_displacement_operator():
    # <n|D(alpha)|n'> = sqrt(n'!/n!) alpha^(n-n') exp(-|alpha|^2/2) L_n'^(n-n')(|alpha|^2), n >= n'
    # and D(alpha)[n, n'] = (-conj(alpha))^(n'-n) ... for n < n' (alpha imaginary here).
    q = q_of(0.7e-3, 0.4)
    gamma = 3e-4
    w, _ = beam_size(q, LAMBDA)
    alpha = -1j * math.pi * w * gamma / LAMBDA
    kmat = k_1d(20, q, q, LAMBDA, 1.0, gamma)
    a2 = abs(alpha) ** 2
    for n in range(21):
        for m in range(21):
            lo, hi = min(n, m), max(n, m)
            base = alpha if n >= m else -np.conj(alpha)
            ref = (
                math.exp(0.5 * (gammaln(lo + 1) - gammaln(hi + 1)))
                * base ** (hi - lo)
                * math.exp(-0.5 * a2)
                * eval_genlaguerre(lo, hi - lo, a2)
            )
            assert abs(kmat[n, m] - ref) < 1e-13


@pytest.mark.parametrize("z", [0.0, 0.9])
def test_offset_of_a_matched_beam_is_a_coherent_state(z):
    # alpha = i k delta w / (2 q); at the waist alpha = delta / w0 (real).
    q = q_of(0.6e-3, z)
    delta = 2.5e-4
    w, _ = beam_size(q, LAMBDA)
    alpha = 1j * (2 * math.pi / LAMBDA) * delta * w / (2 * q)
    if z == 0.0:
        assert alpha == pytest.approx(delta / 0.6e-3, rel=1e-14)
    kmat = k_1d(40, q, q, LAMBDA, 1.0, 0.0, delta)
    col = kmat[:, 0] / kmat[0, 0]
    n = np.arange(41)
    np.testing.assert_allclose(col, alpha**n / np.exp(0.5 * gammaln(n + 1)), rtol=0, atol=1e-12)
    assert abs(kmat[0, 0]) == pytest.approx(math.exp(-0.5 * abs(alpha) ** 2), rel=1e-14)


@pytest.mark.parametrize(
    "q1, q2, gamma, offset",
    [
        (q_of(1.2e-3, 0.2), q_of(1e-3, -0.1), 0.0, 0.0),
        (q_of(0.8e-3, 1.1), q_of(0.8e-3, 0.3), 5e-5, 1e-4),
        (complex(0.5, 1.0), complex(0.4, 1.3), 3e-4, -1e-4),
    ],
)
def test_unitarity_columns_converge_to_unit_norm(q1, q2, gamma, offset):
    # sum over n <= N of |K[n, n']|^2 -> 1 for each input mode n' as N grows; K^H K -> 1.
    deficits = []
    for nmax in (8, 12, 16, 160):
        kmat = k_1d(nmax, q1, q2, LAMBDA, 1.0, gamma, offset)
        norms = (np.abs(kmat[:, :8]) ** 2).sum(axis=0)
        assert np.all(norms <= 1 + 1e-13)  # Bessel's inequality
        deficits.append(np.max(1 - norms))
    # measured deficits ~0.4, 0.02-0.07, 2e-4-2e-3 for these cases, then rounding
    assert deficits[0] > deficits[1] > deficits[2] > 1e-6
    assert deficits[3] < 1e-13
    kmat = k_1d(160, q1, q2, LAMBDA, 1.0, gamma, offset)
    gram = kmat[:, :20].conj().T @ kmat[:, :20]
    np.testing.assert_allclose(gram, np.eye(20), atol=1e-13)


def test_strong_mismatch_converges_slowly_but_monotonically():
    # |A| = |q1 - q2| / |q1 - q2*| = 0.85: the HG00 column's missing power falls ~|A|^N.
    q1, q2 = complex(0.0, 0.1), complex(0.0, 1.2)
    t = abs(q1 - q2) / abs(q1 - np.conj(q2))
    prev = 1.0
    for nmax in (10, 40, 100):
        missing = 1 - np.sum(np.abs(k_1d(nmax, q1, q2, LAMBDA)[:, 0]) ** 2)
        assert 0 < missing < prev
        prev = missing
    # the exact tail of a squeezed vacuum: sum_{2j > 100} sqrt(1 - t^2) binom(2j, j) (t/2)^(2j)
    # (~6e-8; the computed 1 - sum carries ~1e-15 of rounding)
    j = np.arange(51, 4000)
    log_terms = gammaln(2 * j + 1) - 2 * gammaln(j + 1) + 2 * j * np.log(t / 2)
    tail = math.sqrt(1 - t * t) * np.exp(log_terms).sum()
    assert prev == pytest.approx(tail, rel=1e-7)


@pytest.mark.parametrize("case", list(CASES))
def test_adjoint_is_the_reverse_coupling(case):
    # K(q1 -> q2, gamma, delta)^H = exp(i k gamma delta) K(q2 -> q1, -gamma, -delta)
    q1, q2, nr, gamma, offset = CASES[case]
    k = 2 * math.pi * nr / LAMBDA
    fwd = k_1d(40, q1, q2, LAMBDA, nr, gamma, offset)
    back = k_1d(40, q2, q1, LAMBDA, nr, -gamma, -offset)
    np.testing.assert_allclose(fwd.conj().T, np.exp(1j * k * gamma * offset) * back, atol=1e-14)


def test_round_trip_is_the_identity():
    q1, q2 = q_of(1.3e-3, 0.4), q_of(1e-3, -0.2)
    fwd = k_1d(200, q1, q2, LAMBDA)
    back = k_1d(200, q2, q1, LAMBDA)
    np.testing.assert_allclose((back @ fwd)[:30, :30], np.eye(30), atol=1e-13)


def test_order_40_and_100_have_no_overflow():
    for nmax in (40, 100):
        for args in [(complex(-2.0, 0.2), complex(0.5, 1.0)), (complex(0, 0.05), complex(0, 5))]:
            kmat = k_1d(nmax, *args, LAMBDA, 1.0, 2e-4, 1e-4)
            assert np.all(np.isfinite(kmat))
            assert np.abs(kmat).max() <= 1 + 1e-13


@pytest.mark.parametrize("case", ["tilt", "mismatch, tilt, offset", "in glass"])
def test_kick_quadrature_is_converged(case, monkeypatch):
    q1, q2, nr, gamma, offset = CASES[case]
    gamma *= 3  # ~ a divergence angle: many extra nodes
    base = k_1d(60, q1, q2, LAMBDA, nr, gamma, offset)
    extra = couplings._extra_nodes
    monkeypatch.setattr(couplings, "_extra_nodes", lambda p, nmax: 2 * extra(p, nmax) + 60)
    more = k_1d(60, q1, q2, LAMBDA, nr, gamma, offset)
    np.testing.assert_allclose(base, more, rtol=0, atol=1e-13)


def test_to_finesse_convention():
    modes = all_modes(4)
    kmat = k_2d(modes, q_of(1e-3, 0.2), q_of(1.2e-3, 0.5), q_of(1e-3, 0.1), q_of(0.9e-3, 0), LAMBDA)
    np.testing.assert_array_equal(to_finesse_convention(kmat, modes), kmat)
    zeroed = to_finesse_convention(kmat, modes, zero_k00=True)
    assert zeroed[0, 0].imag == pytest.approx(0.0, abs=1e-16) and zeroed[0, 0].real > 0
    np.testing.assert_allclose(np.abs(zeroed), np.abs(kmat), rtol=1e-15)
    np.testing.assert_allclose(zeroed / kmat, zeroed[0, 0] / kmat[0, 0], rtol=1e-13)
    refl = to_finesse_convention(kmat, modes, reflection=True)
    sign = np.where(modes[:, 0] % 2 == 1, -1.0, 1.0)
    np.testing.assert_array_equal(refl, sign[:, None] * kmat)
    with pytest.raises(ValueError):
        to_finesse_convention(kmat[1:, 1:], modes[1:], zero_k00=True)


q_params = st.builds(
    complex,
    st.floats(-3.0, 3.0, allow_nan=False),
    st.floats(0.05, 4.0, allow_nan=False),
)


@settings(max_examples=60, deadline=None)
@given(
    q1=q_params,
    q2=q_params,
    tilt=st.floats(-1.5, 1.5, allow_nan=False),
    shift=st.floats(-1.5, 1.5, allow_nan=False),
)
@pytest.mark.slow
def test_properties_of_random_couplings(q1, q2, tilt, shift):
    # tilt and shift in units of the q1 beam's divergence angle and radius
    w1, _ = beam_size(q1, LAMBDA)
    w01 = math.sqrt(LAMBDA * q1.imag / math.pi)
    gamma = tilt * LAMBDA / (math.pi * w01)
    offset = shift * w1
    frame = real_frame(q1, q2, LAMBDA, 1.0, gamma, offset)
    assert frame.consistency < 1e-10 * (1 + abs(frame.shift) + abs(frame.kick))
    assert abs(abs(frame.phase) - 1) < 1e-10
    kmat = k_1d(30, q1, q2, LAMBDA, 1.0, gamma, offset)
    assert np.all(np.isfinite(kmat))
    assert np.all((np.abs(kmat) ** 2).sum(axis=0) <= 1 + 1e-12)
    assert np.all((np.abs(kmat) ** 2).sum(axis=1) <= 1 + 1e-12)
    k00 = abs(2 * math.sqrt(q1.imag * q2.imag) / (q2 - np.conj(q1)))
    # the tilt/offset factor of the HG00 overlap has modulus <= 1
    assert abs(kmat[0, 0]) ** 2 <= k00 * (1 + 1e-12)
    if gamma == 0.0 and offset == 0.0:
        assert abs(kmat[0, 0]) ** 2 == pytest.approx(k00, rel=1e-12)
