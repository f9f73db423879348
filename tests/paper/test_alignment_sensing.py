"""Alignment sensing through the pi/2 converter, configs/paper/alignment.kat (paper section
"Maintaining alignment sensing"): a tilted end mirror read by an axis-aligned RF QPD
without (A) and behind (B) the converter.

Exact relations (1e-12 relative; the layouts differ only by the converter's lenses):
HG10 gains pi/2 relative to HG01; pitch is unchanged; the yaw signal behind the converter
at Gouy phase phi is minus that of path A at phi - 90 deg once the RF delay of the
sidebands over the different diode distance is removed.
"""

import cmath
import math
from functools import cache
from pathlib import Path

import pytest

from modesim.api import load
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "alignment.kat"
ZRC = math.sqrt(1.0 * (1.2 - 1.0))
ZRQ = ZRC / 4
DMC = math.sqrt(2) * ZRQ / (1 + 1 / math.sqrt(2))
Q_G = 1 / (1 / complex(DMC / 2, ZRQ) - 1 / 0.03)  # behind the focusing lens G
PDEMOD = math.radians(159.357)
F = 9e6
C0 = 299792458.0


@cache
def simulation(maxtem=None):
    return Simulation(load(LAYOUT), maxtem=maxtem)


@cache
def point(phi, maxtem=None):
    return simulation(maxtem).evaluate({"phi": phi})


def complex_signal(r, diode, output):
    """C from its I and Q outputs: I + iQ = C e^{-i p}."""
    return complex(r[f"{diode}.{output}"], r[f"{diode}_Q.{output}"]) * cmath.exp(1j * PDEMOD)


@pytest.mark.parametrize("phi", [-60.0, 0.0, 45.0])
def test_hg10_passes_pi_half_ahead_of_hg01(phi):
    r = point(phi)
    shift = (r["a10_B"] / r["a01_B"]) / (r["a10_A"] / r["a01_A"])
    assert abs(shift - 1j) < 1e-12
    assert abs(abs(r["a10_B"]) - abs(r["a10_A"])) < 1e-12 * abs(r["a10_A"])
    assert r["gouy_B_x"] - r["gouy_B_y"] == pytest.approx(90.0, abs=1e-10)
    assert r["gouy_A_x"] == pytest.approx(r["gouy_A_y"], abs=1e-10)


@pytest.mark.parametrize("phi", [-60.0, 0.0, 45.0])
def test_pitch_is_unchanged_and_equals_yaw_without_the_converter(phi):
    r = point(phi)
    scale = abs(complex_signal(r, "QPDA", "pitch"))
    for diode in ("QPDA", "QPDA_Q"):
        other = diode.replace("A", "B")
        assert abs(r[f"{other}.pitch"] - r[f"{diode}.pitch"]) < 1e-12 * scale
        assert abs(r[f"{diode}.yaw"] - r[f"{diode}.pitch"]) < 1e-12 * scale


@pytest.mark.parametrize("phi", [30.0, 60.0, 85.0])
def test_yaw_moves_by_90_degrees_of_gouy_phase(phi):
    """B(phi) = -A(phi - 90 deg) x exp(-i 2 pi f dL / c0), dL the extra diode distance
    zR (tan phi - tan(phi - 90 deg)) behind the focus (phi - 90 must stay above the
    Gouy phase of the lens G, -75.8 deg)."""
    b = complex_signal(point(phi), "QPDB", "yaw")
    a = complex_signal(point(phi - 90.0), "QPDA", "yaw")
    d_l = Q_G.imag * (math.tan(math.radians(phi)) - math.tan(math.radians(phi - 90.0)))
    delay = cmath.exp(-2j * math.pi * F * d_l / C0)
    assert abs(b - (-a) * delay) < 1e-12 * abs(a)


def test_tilt_signals_need_no_higher_modes():
    low, high = point(0.0), point(0.0, maxtem=6)
    for name in ("QPDA.pitch", "QPDB.yaw", "QPDB_Q.yaw"):
        assert high[name] == pytest.approx(low[name], rel=1e-12)


def test_quoted_pitch_signal():
    r = point(0.0)
    assert r["QPDA.pitch"] == pytest.approx(6.005e-6, abs=5e-10)
    assert abs(r["QPDA_Q.pitch"]) < 1e-3 * r["QPDA.pitch"]  # the tuned phase
