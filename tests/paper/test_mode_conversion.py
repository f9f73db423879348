"""The pi/2 mode converter of configs/paper/mode_converter.kat (fig. ALLmodeconversions,
fig. ModeConverterGouyPhaseAccumulation): Gouy phases 3 pi/4 and pi/4 between the lenses,
qx = qy after, every injected mode before and after, LG01 -> HG11rot45 read by the QPD.

Closed forms: a laser at the plane of CL1 (local Gouy phase psi = -pi/8 for the beam with
its waist d/2 ahead) gives mode (n, m) the phase (n + m) psi; the converter multiplies it
by exp(i (3 pi/4 n + pi/4 m)). All these are exact (no truncation: the lenses change the
basis without coupling modes), so the tolerance is rounding: 1e-13 on O(1) amplitudes.
"""

import cmath
import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from modesim.api import load
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "mode_converter.kat"
FC = 0.1
D = math.sqrt(2) * FC
Z0 = FC * (1 + 1 / math.sqrt(2))
W0 = math.sqrt(Z0 * 1064e-9 / math.pi)
PSI = -math.pi / 8  # local Gouy phase at CL1
TOL = 1e-13
# RF phase of a 1 MHz beam over the converter (space of length d): exp(-2 pi i f d / c0)
RF = cmath.exp(-2j * math.pi * 1e6 * D / 299792458.0)


@cache
def outputs(maxtem=None, tprobe=None):
    sim = Simulation(load(LAYOUT), maxtem=maxtem)
    return sim.evaluate({} if tprobe is None else {"tprobe": tprobe})


def phase_in(n, m):
    return cmath.exp(1j * (n + m) * PSI)


def phase_converter(n, m):
    return cmath.exp(1j * (3 * math.pi / 4 * n + math.pi / 4 * m))


def test_gouy_phases_between_the_lenses_are_3pi4_and_pi4():
    r = outputs()
    assert r["gouy_x"] == pytest.approx(135.0, abs=1e-11)
    assert r["gouy_y"] == pytest.approx(45.0, abs=1e-11)


def test_beam_is_round_again_after_the_converter():
    r = outputs()
    q = complex(D / 2, Z0)  # the free beam d/2 past its waist
    assert abs(r["qx_out"] - q) < 1e-14
    assert abs(r["qy_out"] - q) < 1e-14


@pytest.mark.parametrize(
    ("name", "n", "m", "amp"),
    [
        ("A20", 2, 0, 1.0),
        ("B02", 0, 2, 1.0),
        ("C20", 2, 0, 1 / math.sqrt(2)),
        ("C02", 0, 2, 1 / math.sqrt(2)),
        ("D10", 1, 0, 1 / math.sqrt(2)),
        ("D01", 0, 1, 1 / math.sqrt(2)),
    ],
)
def test_mode_amplitudes_before_and_after(name, n, m, amp):
    r = outputs()
    before = amp * phase_in(n, m)
    assert abs(r[f"{name}_in"] - before) < TOL
    assert abs(r[f"{name}_out"] - before * phase_converter(n, m)) < TOL


def test_hg20_and_hg02_get_opposite_signs():
    r = outputs()
    flip = (r["A20_out"] / r["A20_in"]) / (r["B02_out"] / r["B02_in"])
    assert abs(flip - (-1)) < TOL


def test_lg01_leaves_as_the_45_degree_hg11():
    r = outputs()
    # LG01 = (HG20 + HG02)/sqrt2 before, (HG20 - HG02)/sqrt2 (times a phase) after
    assert abs(r["C20_in"] / r["C02_in"] - 1) < TOL
    assert abs(r["C20_out"] / r["C02_out"] - (-1)) < TOL
    # -i HG11rot45 relative to the input's phase; no axis-aligned HG11; power kept
    assert abs(r["C02_out"] / r["C02_in"] - 1j) < TOL
    assert abs(r["C11_in"]) < TOL and abs(r["C11_out"]) < TOL
    assert r["C_power_out"] == pytest.approx(1.0, abs=TOL)


def test_alignment_modes_pass_with_a_relative_gouy_shift_of_pi2():
    r = outputs()
    shift = (r["D10_out"] / r["D10_in"]) / (r["D01_out"] / r["D01_in"])
    assert abs(shift - 1j) < TOL


def test_qpd_reads_lg01_only_behind_the_converter_and_the_bpd_only_before():
    r = outputs()
    gamma_b = -2 / math.e
    gamma_q = 2 / math.pi
    # before CL1: the BPD sees gamma_B e^{2 i psi}, the QPD nothing
    assert abs(r["BE_in.mm"] - gamma_b * phase_in(2, 0)) < TOL
    assert abs(r["QE_in.pringle"]) < TOL
    # behind CL2: LG01 is -i HG11rot45 (times e^{2i psi}), read by the QPD with 2/pi
    expected_q = gamma_q * (-1j) * phase_in(2, 0) * RF
    assert abs(r["QE_out.pringle"] - expected_q) < TOL
    assert abs(r["QE_out.pringle"]) == pytest.approx(gamma_q, abs=TOL)
    assert abs(r["BE_out.mm"]) < TOL


def test_pitch_and_yaw_survive_the_converter():
    r = outputs()
    k = math.sqrt(2 / math.pi) / math.sqrt(2)  # <00|sign x|10> times the 1/sqrt2 content
    for out, (n, m) in (("yaw", (1, 0)), ("pitch", (0, 1))):
        assert abs(r[f"QF_in.{out}"] - k * phase_in(n, m)) < TOL
        expected = k * phase_in(n, m) * phase_converter(n, m) * RF
        assert abs(r[f"QF_out.{out}"] - expected) < TOL
    assert abs(r["QF_in.pringle"]) < TOL and abs(r["QF_out.pringle"]) < TOL


def test_nothing_changes_at_higher_maxtem():
    low, high = outputs(), outputs(maxtem=8)
    for name, value in low.items():
        assert np.all(np.abs(np.asarray(high[name]) - np.asarray(value)) < TOL), name


@pytest.mark.slow
def test_beam_size_and_gouy_phase_along_the_converter():
    """Fig. ModeConverterGouyPhaseAccumulation: per axis, between the lenses."""
    zr_focus = (D / 2) * math.tan(math.pi / 8)  # Rayleigh range of the focused x beam
    w_focus = math.sqrt(zr_focus * 1064e-9 / math.pi)
    mid = outputs(tprobe=D / 2)
    assert mid["w_y"] == pytest.approx(W0, rel=1e-12)
    assert mid["w_x"] == pytest.approx(w_focus, rel=1e-12)
    assert mid["gouy_probe_x"] == pytest.approx(67.5, abs=1e-11)
    assert mid["gouy_probe_y"] == pytest.approx(22.5, abs=1e-11)
    start = outputs(tprobe=0.0)
    w_lens = W0 / math.cos(math.pi / 8)  # w0 sqrt(1 + (d/2 / z0)^2), tan(pi/8) = d/2 / z0
    assert start["w_x"] == pytest.approx(w_lens, rel=1e-12)
    assert start["w_y"] == pytest.approx(w_lens, rel=1e-12)
    assert start["gouy_probe_x"] == pytest.approx(0.0, abs=1e-11)
