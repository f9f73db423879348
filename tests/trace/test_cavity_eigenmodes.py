"""Cavity eigenmodes and properties against closed forms (symmetric, hemispherical,
near-concentric, astigmatic), and the unstable-cavity error."""

from __future__ import annotations

import math

import numpy as np
import pytest
import trace_layouts as tl

from modesim.constants import C_LIGHT
from modesim.errors import ModesimError, SourcePos
from modesim.model.core import CavitySource
from modesim.trace.cavity import eigenmode, stability_g
from modesim.trace.tracer import trace_beam

LAM = 1064e-9
RTOL = 1e-12


def two_mirror(L, rc1, rc2, R1=0.99, R2=0.999, pos=None, nr=1.0):
    """ITM (concave towards the cavity for rc1 > 0) - L - ETM (concave for rc2 > 0)."""
    cav = CavitySource("FP", "ITM.p2.o", None, 0.0, pos)
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "ITM.p1", 0.1),
            tl.mirror("ITM", R=R1, T=1 - R1, Rc=-rc1),
            tl.space("sc", "ITM.p2", "ETM.p1", L, nr=nr),
            tl.mirror("ETM", R=R2, T=1 - R2, Rc=rc2),
        ],
        cavities=[cav],
    )


@pytest.mark.parametrize("L,R", [(1.0, 2.5), (3994.5, 2245.0), (0.1, 0.15)])
def test_symmetric_cavity(L, R):
    """Waist at the centre: zR = sqrt(L (2R - L))/2; g = (1 - L/R)^2; psi_rt = 2 arccos(g1)
    (sign of g1 via sgn B); FSR = c / 2L."""
    cp = trace_beam(two_mirror(L, R, R)).cavities["FP"]
    g1 = 1 - L / R
    zr = math.sqrt(L * (2 * R - L)) / 2
    assert cp.q_x == pytest.approx(complex(-L / 2, zr), rel=RTOL)
    assert cp.q_y == pytest.approx(complex(-L / 2, zr), rel=RTOL)
    assert cp.g_x == pytest.approx(g1 * g1, rel=RTOL)
    assert cp.gouy_x == pytest.approx(math.degrees(2 * math.acos(g1)), rel=RTOL)
    assert cp.fsr == pytest.approx(C_LIGHT / (2 * L), rel=RTOL)
    assert cp.length == pytest.approx(2 * L, rel=RTOL)
    assert cp.w0_x == pytest.approx(math.sqrt(LAM * zr / math.pi), rel=RTOL)
    assert cp.waist_z_x == pytest.approx(-L / 2, rel=RTOL)
    df = cp.gouy_x / 360 * cp.fsr
    assert cp.modesep_x == pytest.approx(df if cp.gouy_x <= 180 else cp.fsr - df, rel=RTOL)


@pytest.mark.parametrize("L,R", [(0.5, 1.0), (0.2, 10.0), (0.99, 1.0)])
def test_hemispherical_cavity(L, R):
    """Flat ITM, curved ETM: waist on the flat mirror, zR = sqrt(L (R - L)),
    g = 1 - L/R, psi_rt = 2 arccos(sqrt(g))."""
    cp = trace_beam(two_mirror(L, math.inf, R)).cavities["FP"]
    zr = math.sqrt(L * (R - L))
    assert cp.q_x.real == pytest.approx(0.0, abs=1e-12 * zr)
    assert cp.q_x.imag == pytest.approx(zr, rel=RTOL)
    assert cp.g_x == pytest.approx(1 - L / R, rel=RTOL)
    assert cp.gouy_x == pytest.approx(math.degrees(2 * math.acos(math.sqrt(1 - L / R))), rel=RTOL)


@pytest.mark.parametrize("delta", [1e-2, 1e-4])
def test_near_concentric_cavity(delta):
    """L = 2R - delta: a tiny waist zR = sqrt(L delta)/2 still to 1e-12 relative (the
    eigenmode uses (2 - tr)(2 + tr), not 4 - tr^2)."""
    R = 1.0
    L = 2 * R - delta
    cp = trace_beam(two_mirror(L, R, R)).cavities["FP"]
    zr = math.sqrt(L * (2 * R - L)) / 2
    assert cp.q_x.imag == pytest.approx(zr, rel=RTOL)
    assert cp.q_x.real == pytest.approx(-L / 2, rel=RTOL)
    assert cp.gouy_x == pytest.approx(math.degrees(2 * math.acos(1 - L / R)), rel=RTOL)


def test_medium_inside_cavity():
    """A cavity filled with index nr: on q/nr the space is L/nr and the mirrors 2 nr/Rc, so
    the real q (z, zR in metres) is that of the same cavity in vacuum, the waist shrinks
    as w0^2 = lambda0 zR / (pi nr), and the optical round-trip length is 2 nr L."""
    L, R, nr = 1.0, 2.0, 1.5
    vac = trace_beam(two_mirror(L, R, R)).cavities["FP"]
    med = trace_beam(two_mirror(L, R, R, nr=nr)).cavities["FP"]
    assert med.q_x == pytest.approx(vac.q_x, rel=RTOL)
    assert med.w0_x == pytest.approx(vac.w0_x / math.sqrt(nr), rel=RTOL)
    assert med.length == pytest.approx(2 * nr * L, rel=RTOL)


def test_finesse_and_loss_definitions():
    """loss = 1 - R1 R2; finesse = pi sqrt(l)/(1 - l), l = sqrt(R1 R2) (FINESSE 3)."""
    R1, R2 = 0.99, 0.999
    cp = trace_beam(two_mirror(1.0, 2.0, 2.0, R1, R2)).cavities["FP"]
    lam = math.sqrt(R1 * R2)
    assert cp.loss == pytest.approx(1 - R1 * R2, rel=RTOL)
    assert cp.finesse == pytest.approx(math.pi * math.sqrt(lam) / (1 - lam), rel=RTOL)
    assert cp.fwhm == pytest.approx(cp.fsr / cp.finesse, rel=RTOL)
    assert cp.tau == pytest.approx(1 / (math.pi * cp.fwhm), rel=RTOL)


def test_astigmatic_mirror_gives_two_eigenmodes():
    m = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "ITM.p1", 0.1),
            tl.mirror("ITM"),
            tl.space("sc", "ITM.p2", "ETM.p1", 0.5),
            tl.mirror("ETM", Rc=(1.0, 2.0)),
        ],
        cavities=[tl.cavity("FP", "ITM.p2.o")],
    )
    cp = trace_beam(m).cavities["FP"]
    assert cp.q_x.imag == pytest.approx(math.sqrt(0.5 * 0.5), rel=RTOL)
    assert cp.q_y.imag == pytest.approx(math.sqrt(0.5 * 1.5), rel=RTOL)


def test_unstable_cavity_is_an_error_at_the_cav_statement():
    pos = SourcePos("fp.kat", 7, 1, 7, 4)
    with pytest.raises(ModesimError) as exc:
        trace_beam(two_mirror(3.0, 1.0, 1.0, pos=pos))
    d = exc.value.diagnostics[0]
    assert d.pos == pos
    assert "cavity 'FP' is unstable" in d.message
    assert "g_x = 4, g_y = 4" in d.message  # g1 = g2 = 1 - L/R = -2, g = g1 g2
    assert d.suggestion


def test_kernels_are_vectorised():
    Ms = np.array([[[1.0, 1.0], [-0.5, 0.5]], [[1.0, 0.0], [0.0, 1.0]]])
    g = stability_g(Ms)
    np.testing.assert_allclose(g, [0.875, 1.0], rtol=RTOL)
    q = eigenmode(Ms)
    assert np.isfinite(q[0]) and np.isnan(q[1])
    M = Ms[0]
    qr = q[0]
    assert (M[0, 0] * qr + M[0, 1]) / (M[1, 0] * qr + M[1, 1]) == pytest.approx(qr, rel=RTOL)
