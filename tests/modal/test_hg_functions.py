"""Hermite functions and Gouy-phase-free HG mode functions (modesim.optics.hermite)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import eval_hermite, gammaln, roots_hermite

from modesim.optics.hermite import beam_size, hermite_functions, hg_1d, hg_2d

LAMBDA = 1064e-9


def phi_reference(n: int, xi: np.ndarray) -> np.ndarray:
    """phi_n from scipy's physicists' Hermite polynomial, in log form (no overflow)."""
    h = eval_hermite(n, xi)
    log_norm = -0.5 * (n * math.log(2.0) + gammaln(n + 1) + 0.5 * math.log(math.pi))
    with np.errstate(divide="ignore"):
        return np.sign(h) * np.exp(np.log(np.abs(h)) + log_norm - 0.5 * xi * xi)


def test_hermite_functions_match_explicit_polynomials_low_order():
    xi = np.linspace(-7.0, 7.0, 141)
    phi = hermite_functions(12, xi)
    for n in range(13):
        # scipy's polynomial and exp(-xi^2/2) each carry ~n eps of rounding.
        np.testing.assert_allclose(phi[n], phi_reference(n, xi), rtol=0, atol=1e-14)


@pytest.mark.parametrize("xi", [40.0, -37.5, 25.0, 14.0])
def test_hermite_function_order_100_far_outside_the_gaussian_no_underflow(xi):
    # Beyond the largest zero of H_100 (~13.4) scipy's polynomial recurrence has no
    # cancellation, so it is an accurate reference; exp(-xi^2/2) alone underflows at 40.
    phi = hermite_functions(100, np.array([xi]))
    assert np.all(np.isfinite(phi))
    ref = phi_reference(100, np.array([xi]))
    np.testing.assert_allclose(phi[100], ref, rtol=1e-12)
    assert phi[100, 0] != 0.0


def test_hermite_functions_orthonormal_on_a_uniform_grid():
    # The trapezoidal rule is spectrally accurate for these smooth, Gaussian-decaying
    # products; the grid (spacing 0.01, |xi| <= 25) resolves orders up to 80 (turning point
    # 12.7, shortest local wavelength 2 pi / 12.7 ~ 0.5).
    xi = np.linspace(-25.0, 25.0, 5001)
    phi = hermite_functions(80, xi)
    gram = (phi * (xi[1] - xi[0])) @ phi.T
    np.testing.assert_allclose(gram, np.eye(81), atol=2e-14)


def test_hermite_functions_zero_at_the_gauss_hermite_nodes():
    # The nodes of the N-point Gauss-Hermite rule are the zeros of H_N.
    nodes, _ = roots_hermite(60)
    phi = hermite_functions(60, nodes)
    assert np.abs(phi[60]).max() < 1e-13 * np.abs(phi[59]).max()


def test_hermite_functions_parity():
    xi = np.linspace(0.1, 12.0, 50)
    plus, minus = hermite_functions(60, xi), hermite_functions(60, -xi)
    signs = (-1.0) ** np.arange(61)
    np.testing.assert_allclose(minus, signs[:, None] * plus, rtol=1e-14, atol=1e-300)


def test_hermite_functions_keep_shape_of_grid():
    xi = np.zeros((3, 4))
    assert hermite_functions(5, xi).shape == (6, 3, 4)
    assert hermite_functions(0, np.float64(0.5)).shape == (1,)


def test_beam_size_from_q():
    w0 = 1.0e-3
    zr = math.pi * w0**2 / LAMBDA
    z = 0.7 * zr
    w, inv_r = beam_size(complex(z, zr), LAMBDA)
    assert w == pytest.approx(w0 * math.sqrt(1 + (z / zr) ** 2), rel=1e-14)
    assert inv_r == pytest.approx(z / (z**2 + zr**2), rel=1e-14)
    with pytest.raises(ValueError):
        beam_size(1.0 + 0.0j, LAMBDA)


def test_hg_1d_is_the_convention_formula():
    # docs/conventions.md: u_n = (2/pi)^(1/4) (2^n n! w)^(-1/2) H_n(sqrt2 x / w) exp(-i k x^2/2q)
    q = complex(-0.4, 1.3)
    nr = 1.44
    k = 2 * math.pi * nr / LAMBDA
    w, _ = beam_size(q, LAMBDA, nr)
    x = np.linspace(-4 * w, 4 * w, 201)
    u = hg_1d(8, x, q, LAMBDA, nr)
    for n in range(9):
        ref = (
            (2 / math.pi) ** 0.25
            / math.sqrt(2.0**n * math.factorial(n) * w)
            * eval_hermite(n, math.sqrt(2) * x / w)
            * np.exp(-1j * k * x**2 / (2 * q))
        )
        np.testing.assert_allclose(u[n], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_hg_1d_orthonormal_on_a_dense_grid():
    q = complex(0.3, 0.9)
    w, _ = beam_size(q, LAMBDA)
    x = np.linspace(-14 * w, 14 * w, 8001)
    u = hg_1d(30, x, q, LAMBDA)
    gram = (u.conj() * (x[1] - x[0])) @ u.T
    np.testing.assert_allclose(gram, np.eye(31), atol=1e-12)


def test_hg_00_has_no_gouy_phase_on_axis():
    # Gouy-phase-free convention: u_n(0; q) is real for every q (the phase is in spaces).
    for q in (complex(-3.0, 0.2), complex(5.0, 1.0), complex(0.0, 2.0)):
        u0 = hg_1d(6, np.array([0.0]), q, LAMBDA)[:, 0]
        np.testing.assert_allclose(u0.imag, 0.0, atol=0.0)
        assert u0[0].real > 0


def test_free_space_propagation_adds_gouy_phase_n_plus_half():
    # Angular-spectrum propagation by L (paraxial transfer exp(i kx^2 L / 2k), the carrier
    # exp(-i k L) dropped) maps u_n(q) to u_n(q + L) exp(i (n + 1/2)(psi(q + L) - psi(q))),
    # psi = atan(z / zR): the phase modesim's spaces apply (HG00's half dropped).
    q = complex(-0.2, 0.5)
    length = 0.9
    k = 2 * math.pi / LAMBDA
    w_max = max(beam_size(q, LAMBDA)[0], beam_size(q + length, LAMBDA)[0])
    npts = 2**14
    x = (np.arange(npts) - npts // 2) * (40 * w_max / npts)
    kx = 2 * math.pi * np.fft.fftfreq(npts, d=x[1] - x[0])
    u_in = hg_1d(10, x, q, LAMBDA)
    u_out = np.fft.ifft(np.fft.fft(u_in, axis=-1) * np.exp(1j * kx**2 * length / (2 * k)), axis=-1)

    def psi(qq):
        return math.atan2(qq.real, qq.imag)

    dpsi = psi(q + length) - psi(q)
    expected = hg_1d(10, x, q + length, LAMBDA) * np.exp(1j * (np.arange(11) + 0.5) * dpsi)[:, None]
    scale = np.abs(expected).max()
    np.testing.assert_allclose(u_out, expected, atol=1e-10 * scale)


def test_hg_2d_is_the_product_of_the_planes():
    qx, qy = complex(0.1, 1.0), complex(-0.5, 2.0)
    x = np.linspace(-3e-3, 3e-3, 7)
    y = np.linspace(-2e-3, 2e-3, 5)
    modes = np.array([[0, 0], [3, 1], [0, 4], [2, 2]])
    u = hg_2d(modes, x[None, :], y[:, None], qx, qy, LAMBDA)
    assert u.shape == (4, 5, 7)
    ux, uy = hg_1d(3, x, qx, LAMBDA), hg_1d(4, y, qy, LAMBDA)
    for i, (n, m) in enumerate(modes):
        np.testing.assert_allclose(u[i], uy[m][:, None] * ux[n][None, :], rtol=1e-15)


@settings(max_examples=40, deadline=None)
@given(
    nmax=st.integers(0, 120),
    xi=st.floats(-45.0, 45.0, allow_nan=False),
)
def test_hermite_functions_finite_and_bounded(nmax, xi):
    # |phi_n(xi)| <= pi^(-1/4) for all n and xi (Cramer's inequality).
    phi = hermite_functions(nmax, np.array([xi]))
    assert np.all(np.isfinite(phi))
    assert np.all(np.abs(phi) <= np.pi**-0.25 * (1 + 1e-12))
