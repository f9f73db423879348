"""Gaussian-beam propagation against closed forms: w(z), R(z), Gouy phase through spaces
and lenses, a lens-pair telescope, mirror/beamsplitter matrices, overlaps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from modesim.optics import abcd
from modesim.optics import gaussian as g

LAM = 1064e-9
RTOL = 1e-12


def test_q_from_waist_and_back():
    w0, z = 0.5e-3, -0.3
    q = g.q_from_w0_z(w0, z, LAM)
    zr = math.pi * w0**2 / LAM
    assert q == pytest.approx(complex(z, zr), rel=RTOL)
    assert g.waist_size(q, LAM) == pytest.approx(w0, rel=RTOL)
    assert g.waist_position(q) == z
    assert g.rayleigh_range(q) == pytest.approx(zr, rel=RTOL)


def test_refractive_index_scales_rayleigh_range():
    w0, nr = 0.3e-3, 1.45
    q = g.q_from_w0_z(w0, 0.0, LAM, nr)
    assert q.imag == pytest.approx(math.pi * w0**2 * nr / LAM, rel=RTOL)
    assert g.waist_size(q, LAM, nr) == pytest.approx(w0, rel=RTOL)
    assert g.beam_size(q, LAM, nr) == pytest.approx(w0, rel=RTOL)


@pytest.mark.parametrize("z", [-2.0, -0.1, 0.0, 0.05, 1.0, 30.0])
def test_free_space_beam_size_curvature_and_gouy(z):
    """Propagating a waist over L = z: w = w0 sqrt(1 + (z/zR)^2), R = z (1 + (zR/z)^2),
    dpsi = arctan(z/zR)."""
    w0 = 0.4e-3
    zr = math.pi * w0**2 / LAM
    q0 = complex(0.0, zr)
    M = abcd.space(z)
    q = abcd.propagate_q(M, q0)
    assert q == pytest.approx(complex(z, zr), rel=RTOL, abs=1e-15)
    assert g.beam_size(q, LAM) == pytest.approx(w0 * math.sqrt(1 + (z / zr) ** 2), rel=RTOL)
    expected_r = math.inf if z == 0 else z * (1 + (zr / z) ** 2)
    assert g.radius_of_curvature(q) == pytest.approx(expected_r, rel=RTOL)
    assert abcd.gouy_shift(M, q0) == pytest.approx(math.atan(z / zr), rel=RTOL, abs=1e-15)
    assert g.gouy_phase(q) == pytest.approx(math.atan(z / zr), rel=RTOL, abs=1e-15)


def test_gouy_between_two_points_in_a_medium():
    """In a medium of index nr the space matrix is [[1, L/nr], [0, 1]] on q/nr; the Gouy
    phase is still arctan(z2/zR) - arctan(z1/zR) with the real q."""
    nr = 1.5
    q1 = complex(-0.2, 0.3)
    L = 0.7
    M = abcd.space(L, nr)
    q2 = abcd.propagate_q(M, q1, nr, nr)
    assert q2 == pytest.approx(q1 + L, rel=RTOL)
    expected = math.atan(q2.real / 0.3) - math.atan(q1.real / 0.3)
    assert abcd.gouy_shift(M, q1, nr) == pytest.approx(expected, rel=RTOL)


def test_w_rc_round_trip():
    w, rc = 1.2e-3, -3.5
    q = g.q_from_w_rc(w, rc, LAM)
    assert g.beam_size(q, LAM) == pytest.approx(w, rel=RTOL)
    assert g.radius_of_curvature(q) == pytest.approx(rc, rel=RTOL)
    assert g.defocus(q) == pytest.approx(1 / rc, rel=RTOL)
    assert g.q_from_w_rc(w, math.inf, LAM).real == 0.0


def test_thin_lens_on_a_waist():
    """A waist (zR = z0) at a lens f: the new waist lies f z0^2/(z0^2 + f^2) behind the
    lens with Rayleigh range f^2 z0/(z0^2 + f^2); the lens adds no Gouy phase."""
    z0, f = 0.8, 0.5
    q = abcd.propagate_q(abcd.lens(f), complex(0, z0))
    d = z0**2 + f**2
    assert q.real == pytest.approx(-f * z0**2 / d, rel=RTOL)
    assert q.imag == pytest.approx(f**2 * z0 / d, rel=RTOL)
    assert abcd.gouy_shift(abcd.lens(f), complex(0.3, z0)) == pytest.approx(0.0, abs=1e-16)
    assert g.beam_size(q, LAM) == pytest.approx(g.beam_size(complex(0, z0), LAM), rel=RTOL)


@pytest.mark.parametrize("f1,f2", [(0.1, 0.3), (0.25, 0.05), (1.0, 1.0)])
def test_keplerian_telescope(f1, f2):
    """Waist at the front focal plane of lens 1 -> waist at the back focal plane of lens 2,
    magnified by f2/f1, with a Gouy phase of exactly pi (two Fourier transforms)."""
    w0 = 0.2e-3
    q0 = g.q_from_w0_z(w0, 0.0, LAM)
    parts = [abcd.space(f1), abcd.lens(f1), abcd.space(f1 + f2), abcd.lens(f2), abcd.space(f2)]
    q = q0
    psi = 0.0
    for m in parts:
        psi += abcd.gouy_shift(m, q)
        q = abcd.propagate_q(m, q)
    assert q.real == pytest.approx(0.0, abs=1e-12 * abs(q))
    assert g.waist_size(q, LAM) == pytest.approx(w0 * f2 / f1, rel=RTOL)
    assert psi == pytest.approx(math.pi, rel=RTOL)
    M = abcd.compose(*parts)
    np.testing.assert_allclose(M, [[-f2 / f1, 0.0], [0.0, -f1 / f2]], atol=1e-14)
    # The Gouy phase of the composed matrix is pi (mod 2 pi): -arg(-f2/f1) = -pi.
    assert abs(abcd.gouy_shift(M, q0)) == pytest.approx(math.pi, rel=RTOL)


def test_concave_mirror_acts_as_lens_rc_over_2():
    """Reflection from Rc > 0 (concave to the incident beam) focuses like f = Rc/2; the x
    plane carries FINESSE 3's coordinate-inversion factor -1, which leaves q unchanged."""
    rc = 2.4
    my = abcd.mirror_reflection(rc, plane="y")
    mx = abcd.mirror_reflection(rc, plane="x")
    np.testing.assert_array_equal(my, abcd.lens(rc / 2))
    np.testing.assert_array_equal(mx, -my)
    q = complex(-0.4, 0.9)
    assert abcd.propagate_q(mx, q) == pytest.approx(abcd.propagate_q(my, q), rel=RTOL)
    np.testing.assert_array_equal(abcd.mirror_reflection(math.inf, plane="y"), np.eye(2))


def test_curved_interface_transmission():
    rc, n1, n2 = 0.5, 1.0, 1.5
    m = abcd.mirror_transmission(rc, n1, n2)
    np.testing.assert_array_equal(m, [[1.0, 0.0], [(n2 - n1) / rc, 1.0]])


def test_beamsplitter_effective_curvatures():
    """At 45 deg: tangential radius Rc cos(alpha), sagittal Rc / cos(alpha)."""
    rc, alpha = 3.0, 45.0
    c = math.cos(math.radians(alpha))
    t = abcd.beamsplitter_reflection(rc, alpha, tangential=True)
    s = abcd.beamsplitter_reflection(rc, alpha, tangential=False)
    assert t[1, 0] == pytest.approx(2.0 / (rc * c), rel=RTOL)  # -1 * (-2/Re)
    assert t[0, 0] == -1.0
    assert s[1, 0] == pytest.approx(-2.0 * c / rc, rel=RTOL)
    assert s[0, 0] == 1.0


def test_beamsplitter_refraction():
    """Flat plate surface at 45 deg into glass: tangential A = cos a2 / cos a1, the
    sagittal matrix is the identity; total internal reflection is an error."""
    n2 = 1.45
    a2 = math.asin(math.sin(math.radians(45)) / n2)
    t = abcd.beamsplitter_transmission(math.inf, 45.0, 1.0, n2, tangential=True)
    assert t[0, 0] == pytest.approx(math.cos(a2) / math.cos(math.radians(45)), rel=RTOL)
    assert t[0, 0] * t[1, 1] == pytest.approx(1.0, rel=RTOL)
    s = abcd.beamsplitter_transmission(math.inf, 45.0, 1.0, n2, tangential=False)
    np.testing.assert_array_equal(s, np.eye(2))
    with pytest.raises(abcd.TotalInternalReflection):
        abcd.refraction_angle(60.0, 1.45, 1.0)


def test_inverse_law_inverts_the_law():
    M = abcd.compose(abcd.space(0.3), abcd.lens(0.2), abcd.space(1.1, 1.3))
    q1 = complex(0.1, 0.4)
    q2 = abcd.propagate_q(M, q1, 1.0, 1.3)
    assert abcd.inverse_propagate_q(M, q2, 1.0, 1.3) == pytest.approx(q1, rel=RTOL)


def test_vectorised_over_q_and_matrices():
    q = np.array([0.1 + 0.2j, -1 + 3j, 2j])
    L = np.array([0.5, 1.0, 2.0])
    out = abcd.propagate_q(abcd.space(L), q)
    np.testing.assert_allclose(out, q + L, rtol=RTOL)
    np.testing.assert_allclose(g.beam_size(q, LAM), [g.beam_size(x, LAM) for x in q], rtol=RTOL)


def test_overlap_and_mismatch_closed_forms():
    """Same waist position, waists w1, w2: overlap = (2 w1 w2 / (w1^2 + w2^2))^2; the
    mismatch |q1 - q2|^2 / |q1 - q2*|^2 is 1 - overlap, and 0 for equal beams."""
    w1, w2 = 1e-3, 1.3e-3
    q1 = g.q_from_w0_z(w1, 0.2, LAM)
    q2 = g.q_from_w0_z(w2, 0.2, LAM)
    o = (2 * w1 * w2 / (w1**2 + w2**2)) ** 2
    assert g.overlap(q1, q2) == pytest.approx(o, rel=RTOL)
    assert g.mismatch(q1, q2) == pytest.approx(1 - o, rel=1e-10)
    assert g.mismatch(q1, q1) == 0.0
    assert g.reverse(q1) == complex(-q1.real, q1.imag)
