"""gauss sources: q = z + i zR from each way of giving a beam, with the index of
the space at the node, per plane (x/y variants), against closed forms."""

from __future__ import annotations

import cmath
import math

import pytest

from modesim.api import parse

LAM = 1064e-9
HEAD = "l l1\nm m1 R=0.5 T=0.5\ns s1 l1.p1 m1.p1 L=1 nr={nr}\n"


def gauss(args: str, nr: float = 1.0, node: str = "m1.p1.i", lam: float | None = None):
    text = HEAD.format(nr=nr) + (f"lambda({lam})\n" if lam else "")
    return parse(text + f"gauss g1 {node} {args}\n").gauss["g1"]


def waist_and_position(q: complex, lam: float, nr: float) -> tuple[float, float]:
    """Closed form: w0 = sqrt(zR lambda / (pi nr)), z = Re q."""
    return math.sqrt(q.imag * lam / (math.pi * nr)), q.real


@pytest.mark.parametrize("nr", [1.0, 1.45])
def test_waist_and_distance(nr):
    g = gauss("w0=1m z=-0.5", nr)
    zr = math.pi * 1e-3**2 * nr / LAM
    assert g.qx == g.qy
    assert g.qx.real == -0.5
    assert g.qx.imag == pytest.approx(zr, rel=1e-15)
    assert waist_and_position(g.qx, LAM, nr) == pytest.approx((1e-3, -0.5), rel=1e-14)


def test_rayleigh_range_and_distance():
    g = gauss("zr=2 z=1")
    assert g.qx == g.qy == complex(1, 2)


@pytest.mark.parametrize("nr", [1.0, 1.45])
def test_beam_radius_and_wavefront_curvature(nr):
    w, rc = 2e-3, -3.0
    g = gauss(f"w={w} Rc={rc}", nr)
    # 1/q = 1/R - i lambda / (pi nr w^2)
    inv = 1 / g.qx
    assert inv.real == pytest.approx(1 / rc, rel=1e-14)
    assert -inv.imag == pytest.approx(LAM / (math.pi * nr * w**2), rel=1e-14)
    # Converging beam (R < 0): the waist is ahead, z < 0.
    assert g.qx.real < 0


def test_beam_radius_and_curvature_s():
    g1 = gauss("w=2m S=-0.25")
    g2 = gauss("w=2m Rc=-4")
    assert g1.qx == pytest.approx(g2.qx, rel=1e-15)


def test_flat_wavefront_is_a_waist():
    g = gauss("w=1m Rc=inf")
    assert g.qx.real == 0.0
    assert g.qx.imag == pytest.approx(math.pi * 1e-6 / LAM, rel=1e-15)


def test_q_directly():
    assert gauss("q=-1+2j").qx == complex(-1, 2)


def test_astigmatic_planes():
    g = gauss("w0x=1m zx=0 w0y=2m zy=0.5")
    assert g.qx == pytest.approx(complex(0, math.pi * 1e-6 / LAM), rel=1e-15)
    assert g.qy == pytest.approx(complex(0.5, math.pi * 4e-6 / LAM), rel=1e-15)


def test_plane_specific_values_override_the_plain_ones():
    g = gauss("w0=1m z=0 zy=2")
    assert g.qx.real == 0.0 and g.qy.real == 2.0
    assert g.qx.imag == g.qy.imag


def test_mixed_forms_per_plane():
    g = gauss("qx=1+1j zry=3 zy=-1")
    assert (g.qx, g.qy) == (complex(1, 1), complex(-1, 3))


def test_wavelength_enters_the_rayleigh_range():
    g = gauss("w0=1m z=0", lam="1550n")
    assert g.qx.imag == pytest.approx(math.pi * 1e-6 / 1550e-9, rel=1e-15)


def test_node_without_a_space_uses_vacuum():
    g = gauss("w0=1m z=0", nr=1.5, node="m1.p2.o")
    assert g.qx.imag == pytest.approx(math.pi * 1e-6 / LAM, rel=1e-15)


def test_priority_and_position():
    g = gauss("w0=1m z=0 priority=3")
    assert g.priority == 3.0 and g.node == "m1.p1.i" and g.pos.line == 4


def test_round_trip_through_w_and_rc_recovers_w0_and_z():
    # From a known waist, compute w and R at z, feed them back: same q.
    w0, z = 0.7e-3, 1.3
    zr = math.pi * w0**2 / LAM
    w = w0 * math.sqrt(1 + (z / zr) ** 2)
    rc = z * (1 + (zr / z) ** 2)
    g = gauss(f"w={w!r} Rc={rc!r}")
    assert g.qx == pytest.approx(complex(z, zr), rel=1e-13)
    assert cmath.phase(g.qx) == pytest.approx(math.atan2(zr, z), rel=1e-13)
