"""Fig. FINESSELAYOUT / FINESSEresults from configs/paper/finesse_layout.kat: a locked
cavity's mode-mismatch error signals on BPDs and, behind a telescope and the converter,
QPDs at 0 and 45 degrees of Gouy phase (and issue 4's "reflection of a locked cavity"
requirement: eq. I slopes, and a QPD 45 degrees after another separating waist size from
waist position).

The closed form is the cavity reflection mode by mode, in the cavity basis: the input
HG00^q' is expanded at the modulator (where the basis changes) with the closed-form
overlaps; mode order N gets the Gouy phase N (psi_ITM - psi_EOM) to the ITM, the
reflectivity rho(theta_N(f)) with theta_N(f) = -4 pi f L / c + N psi_roundtrip, the
beamsplitter factors, the Gouy phases of the detection paths (45, 180, 225/315, 360/450
deg) and the RF delays; the diodes are the beat matrices of the local beam and the
demodulation is that of pd1 (docs/conventions.md).
"""

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from closed_forms import C0, LAMBDA0, cavity_reflectivity, hg_modes, round_overlaps
from scipy.special import jv

from modesim.api import load
from modesim.detectors import segmented
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "finesse_layout.kat"
LC, RC = 1.0, 1.2
ZRC = math.sqrt(LC * (RC - LC))
W0C = math.sqrt(ZRC * LAMBDA0 / math.pi)
F, GAMMA = 9e6, 0.1
R1, T1, R2 = math.sqrt(0.99), math.sqrt(0.01), math.sqrt(0.9999)
FR, F1, F2, FT = 0.5, 0.5, 0.25, 0.2
ZRQ = ZRC * (F2 / F1) ** 2
PSI_RT = 2 * math.atan(LC / ZRC)  # round-trip Gouy phase per plane
P_PAIR = 0.125  # W reaching each pair of diodes (input referred: 1 W x 0.5 x 0.5 x 0.5)
SQ = 1 / math.sqrt(2)
# name: (geometry, output, ITM -> diode distance, beam radius, Gouy x, y (deg), BS2 factor)
DIODES = {
    "BPD45": (segmented.BPDGeometry(rw=SQ), "mm", ZRC, W0C * math.sqrt(2), 45, 45, SQ),
    "BPD0": (segmented.BPDGeometry(rw=SQ), "mm", 4 * FR, W0C, 180, 180, SQ),
    "QPD45": (
        segmented.QPDGeometry(angle=45),
        "pringle",
        2 * F1 + 2 * F2 + ZRQ,
        W0C / 2 * math.sqrt(2),
        315,
        225,
        1j * SQ,
    ),
    "QPD0": (
        segmented.QPDGeometry(angle=45),
        "pringle",
        2 * F1 + 2 * F2 + 4 * FT,
        W0C / 2,
        450,
        360,
        1j * SQ,
    ),
}


def closed_form(waist_size, waist_location, maxtem):
    q_eom = complex(-0.4, ZRC)  # cavity mode at the modulator (ITM 0.4 m downstream)
    qp_eom = complex(
        -0.4 + 2 * ZRC * waist_location, math.pi * (W0C * (1 + waist_size)) ** 2 / LAMBDA0
    )
    modes = hg_modes(maxtem)
    order = np.array([n + m for n, m in modes])
    c = round_overlaps(qp_eom, q_eom, maxtem)
    psi_eom = math.atan2(q_eom.real, q_eom.imag)
    sidebands = {0.0: jv(0, GAMMA), F: 1j * jv(1, GAMMA), -F: 1j * jv(1, GAMMA)}
    out = {}
    for name, (geometry, output, dist, w, gx, gy, bs2) in DIODES.items():
        beat = segmented.beat_matrices(geometry, w, w, modes).matrix(output)
        gouy = np.exp(1j * np.deg2rad([n * gx + m * gy for n, m in modes]))
        amps = {}
        for f, mod in sidebands.items():
            rho = cavity_reflectivity(-4 * math.pi * f * LC / C0 + order * PSI_RT, R1, T1, R2)
            delay = np.exp(-2j * math.pi * f * (0.4 + dist) / C0)
            amps[f] = mod * c * np.exp(-1j * order * psi_eom) * (1j * SQ) * rho * SQ * bs2
            amps[f] = amps[f] * gouy * delay
        demod = amps[-F].conj() @ beat @ amps[0.0] + amps[0.0].conj() @ beat @ amps[F]
        phase = -360 * F * (0.4 + dist) / C0  # the layout's demodulation phase (deg)
        out[name] = float((demod * np.exp(-1j * np.deg2rad(phase))).real)
    return out


@cache
def simulation(maxtem):
    return Simulation(load(LAYOUT), maxtem=maxtem)


def signals(maxtem=4, **overrides):
    r = simulation(maxtem).evaluate(overrides)
    return {name: r[f"{name}.{DIODES[name][1]}"] for name in DIODES} | {
        k: v for k, v in r.items() if k.startswith(("gouy", "P_"))
    }


@pytest.mark.parametrize("maxtem", [4, 10])
@pytest.mark.parametrize(
    ("size", "location"), [(0.2, 0.0), (-0.15, 0.1), (0.0, 0.25), (0.0, -0.25), (1e-3, -1e-3)]
)
@pytest.mark.slow
def test_error_signals_equal_the_closed_form_cavity_reflection(maxtem, size, location):
    """1e-15 W absolute: 1e-14 of the 0.12 W on each pair (the cavity's finesse of 619
    amplifies the solver's rounding to ~1e-16 W)."""
    r = signals(maxtem, waist_size=size, waist_location=location)
    for name, value in closed_form(size, location, maxtem).items():
        assert abs(r[name] - value) < 1e-15, name


def test_design_gouy_phases_and_power():
    r = signals()
    expected = {
        "gouy_BPD45": 45,
        "gouy_BPD0": 180,
        "gouy_QPD45_y": 225,
        "gouy_QPD45_x": 315,
        "gouy_QPD0_y": 360,
        "gouy_QPD0_x": 450,
    }
    for name, value in expected.items():
        assert r[name] == pytest.approx(value, abs=1e-10), name
    assert r["P_BPD"] == pytest.approx(r["P_QPD"], rel=1e-13)


@cache
def sensing_matrix(h=1e-4):
    """Small-signal slopes d(diode)/d(waist_size, waist_location) by a fourth-order central
    difference (error ~h^4 ~ 1e-16 relative; rounding ~1e-18 W / h = 1e-14 W)."""

    def derivative(variable):
        f = {k: signals(**{variable: k * h}) for k in (-2, -1, 1, 2)}
        return {n: (8 * (f[1][n] - f[-1][n]) - (f[2][n] - f[-2][n])) / (12 * h) for n in DIODES}

    return derivative("waist_size"), derivative("waist_location")


@pytest.mark.slow
def test_each_pair_senses_one_degree_of_freedom():
    """The 45-deg diodes respond to the waist size, the 0-deg ones to the waist location;
    to first order the pair's response vectors are exactly orthogonal and equally long
    (e^{2i 45deg} = i turns Im(gamma eps) by 90 deg in the eps plane), so the two signals
    separate the two degrees of freedom; the cross-talk is the 0.46 % of the comments."""
    d_size, d_loc = sensing_matrix()
    for kind in ("BPD", "QPD"):
        a, b = d_size[f"{kind}45"], d_loc[f"{kind}45"]
        c, d = d_size[f"{kind}0"], d_loc[f"{kind}0"]
        assert a == pytest.approx(-d, rel=1e-9)
        assert b == pytest.approx(c, rel=1e-9)
        assert abs(b / a) == pytest.approx(0.0046, abs=5e-5)


def test_qpd_to_bpd_ratio_is_that_of_the_matrix_elements():
    """Same field, same Gouy phase: slope ratio (-2/pi)/(-2/e) = e/pi exactly (eq. I)."""
    d_size, d_loc = sensing_matrix()
    assert d_size["QPD45"] / d_size["BPD45"] == pytest.approx(math.e / math.pi, rel=1e-9)
    assert d_loc["QPD0"] / d_loc["BPD0"] == pytest.approx(math.e / math.pi, rel=1e-9)


def test_slopes_follow_eq_I_with_the_effective_power_of_a_locked_cavity():
    """eq. I: I = P Gamma Im(gamma eps) with gamma = -2/e e^{2 i phi}. For the ideal
    reflection of eq. PsiOut (sidebands and HOMs reflected promptly with r1, the resonant
    carrier with r_res) P Gamma = 2 J0 J1 r1 |r_res - r1| P_pair. The real cavity reflects
    the 9 MHz sidebands (0.377 rad from resonance) and the HOMs with extra phases of
    order T_ITM / |1 - r1 r2 e^{i theta}| = 0.027, so the slopes agree to within 3 %."""
    d_size, d_loc = sensing_matrix()
    r_res = (R1 - R2 * (R1**2 + T1**2)) / (1 - R1 * R2)
    p_gamma = 2 * jv(0, GAMMA) * jv(1, GAMMA) * R1 * abs(r_res - R1) * P_PAIR
    gamma_b = -2 / math.e
    assert d_size["BPD45"] == pytest.approx(p_gamma * gamma_b, rel=0.03)
    assert d_loc["BPD0"] == pytest.approx(-p_gamma * gamma_b, rel=0.03)
    assert d_size["QPD45"] == pytest.approx(p_gamma * (-2 / math.pi), rel=0.03)
    # the slopes quoted in finesse_layout.kat and the sweep configs
    assert d_size["BPD45"] == pytest.approx(-0.018141, abs=5e-7)
    assert d_size["QPD45"] == pytest.approx(-0.015697, abs=5e-7)
    assert d_loc["BPD0"] == pytest.approx(0.018141, abs=5e-7)
    assert d_loc["QPD0"] == pytest.approx(0.015697, abs=5e-7)
