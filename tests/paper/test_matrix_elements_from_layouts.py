"""The paper's matrix elements read from configs/paper/matrix_elements.kat (qpd, bpd and
pd1 pdtype=xsplit outputs), with the Gouy factor e^{i (order) phi} of a diode at Gouy
phase phi.

gamma_B = <00|BPD|LG01> = -2/e (r = w/sqrt2) and -ln2 (r' = w sqrt(ln2/2)),
gamma_Q = <00|QPD|HG11rot45> = 2/pi, <00|BPD|00> = 1 - 2/e and 0, <00|QPD|00> = 0,
<00|sign x|10> = sqrt(2/pi). Only orders <= 2 enter and every space is 0 m long, so the
values are exact up to rounding (1e-13 on O(1) values).
"""

import cmath
import math
from functools import cache
from pathlib import Path

import pytest

from modesim.api import load
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "matrix_elements.kat"
TOL = 1e-13
GAMMA_B = -2 / math.e
GAMMA_B_NOBIAS = -math.log(2)
GAMMA_Q = 2 / math.pi
SIGN_X_10 = math.sqrt(2 / math.pi)


@cache
def simulation():
    return Simulation(load(LAYOUT))


@cache
def outputs(phi=0.0):
    return simulation().evaluate({"phi": phi})


def test_hg00_matrix_elements():
    r = outputs()
    assert r["B0r.mm"] == pytest.approx(1 - 2 / math.e, abs=TOL)
    assert abs(r["B0p.mm"]) < TOL
    assert abs(r["Q0.pringle"]) < TOL
    # pitch and yaw of a centred HG00 vanish; the sum is the power
    for name in ("B0r.pitch", "B0r.yaw", "Q0.pitch", "Q0.yaw"):
        assert abs(r[name]) < TOL
    assert r["Q0.sum"] == pytest.approx(1.0, abs=TOL)


@pytest.mark.parametrize("phi", [0.0, -60.0, 22.5, 45.0, 70.0])
def test_second_order_elements_turn_with_twice_the_gouy_phase(phi):
    r = outputs(phi)
    g = cmath.exp(2j * math.radians(phi))
    assert abs(r["B1r.mm"] - GAMMA_B * g) < TOL
    assert abs(r["B1p.mm"] - GAMMA_B_NOBIAS * g) < TOL
    assert abs(r["Q1.pringle"]) < TOL  # no converter: the QPD does not see LG01
    assert abs(r["Q2.pringle"] - GAMMA_Q * g) < TOL
    assert abs(r["B2r.mm"]) < TOL  # the BPD does not see HG11rot45
    # I and Q phases: Re and Im of the complex output
    assert r["B1r_I.mm"] == pytest.approx((GAMMA_B * g).real, abs=TOL)
    assert r["B1r_Q.mm"] == pytest.approx((GAMMA_B * g).imag, abs=TOL)
    assert r["Q2_I.pringle"] == pytest.approx((GAMMA_Q * g).real, abs=TOL)
    assert r["Q2_Q.pringle"] == pytest.approx((GAMMA_Q * g).imag, abs=TOL)


@pytest.mark.parametrize("phi", [0.0, 30.0, -45.0])
def test_first_order_element_of_the_split_detector(phi):
    r = outputs(phi)
    g = cmath.exp(1j * math.radians(phi))
    assert abs(r["X3"] - SIGN_X_10 * g) < TOL
    assert abs(r["Q3.yaw"] - SIGN_X_10 * g) < TOL  # x > 0 positive, as xsplit
    assert abs(r["Q3.pitch"]) < TOL
    assert abs(r["Q3.pringle"]) < TOL


def test_quoted_numbers():
    """The four-digit values the paper prints."""
    r = outputs()
    assert round(r["B1r.mm"].real, 4) == -0.7358
    assert round(r["B1p.mm"].real, 4) == -0.6931
    assert round(r["Q2.pringle"].real, 4) == 0.6366
    assert round(r["B0r.mm"], 4) == 0.2642
