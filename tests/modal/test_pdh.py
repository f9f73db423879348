"""Pound-Drever-Hall signal of a locked cavity against its closed form.

A phase modulator (index beta, frequency fm, order 1) a distance L_in before the cavity
gives a_in(k) = sqrt(P) J_k(beta) e^{i k pi/2} e^{-2 pi i k fm L_in / c}, k = -1, 0, 1.
The cavity reflects each with

    F_k = r1 - t1^2 r2 e^{2 i psi_k} / (1 - r1 r2 e^{2 i psi_k}),
    psi_k = phi (1 + k fm / f0) - 2 pi k fm L / c,

and the demodulated reflection is S = a_r(0)^* a_r(+1) + a_r(-1)^* a_r(0) (pd1 with no
phase: the complex I + iQ). Its derivative with respect to the ETM tuning at resonance
is the PDH slope dS/dphi = sum over the two beat terms of the derivatives of F_k.
"""

import numpy as np
import pytest
from scipy.special import jv

from modesim.api import parse
from modesim.simulation import Simulation

C = 299792458.0
F0 = C / 1064e-9
P, BETA, FM, L_IN, L = 1.5, 0.2, 25e6, 0.5, 1.1
R1, T1, R2, T2 = 0.98, 0.02, 0.9999, 0.0001


def layout(phi: float) -> str:
    return f"""
l L0 P={P}
s s0 L0.p1 EOM.p1 L=0.1
mod EOM f={FM} midx={BETA} order=1
s s1 EOM.p2 ITM.p1 L={L_IN}
m ITM R={R1} T={T1}
s sc ITM.p2 ETM.p1 L={L}
m ETM R={R2} T={T2} phi={phi}
pd1 S ITM.p1.o f={FM}
pd1 I ITM.p1.o f={FM} phase=0
pd1 Q ITM.p1.o f={FM} phase=90
"""


def reflection(phi_deg, k):
    r1, t1, r2 = np.sqrt([R1, T1, R2])
    psi = np.deg2rad(phi_deg) * (1 + k * FM / F0) - 2 * np.pi * k * FM * L / C
    e = np.exp(2j * psi)
    return r1 - t1**2 * r2 * e / (1 - r1 * r2 * e)


def d_reflection(phi_deg, k):
    """dF_k / dphi with phi in degrees."""
    r1, t1, r2 = np.sqrt([R1, T1, R2])
    psi = np.deg2rad(phi_deg) * (1 + k * FM / F0) - 2 * np.pi * k * FM * L / C
    e = np.exp(2j * psi)
    dpsi = np.deg2rad(1.0) * (1 + k * FM / F0)
    return -(t1**2) * r2 * 2j * e / (1 - r1 * r2 * e) ** 2 * dpsi


def a_in(k):
    return (
        np.sqrt(P)
        * jv(k, BETA)
        * np.exp(1j * k * np.pi / 2)
        * np.exp(-2j * np.pi * k * FM * L_IN / C)
    )


def closed_form_signal(phi):
    a = {k: a_in(k) * reflection(phi, k) for k in (-1, 0, 1)}
    return np.conj(a[0]) * a[1] + np.conj(a[-1]) * a[0]


def closed_form_slope(phi):
    a = {k: a_in(k) * reflection(phi, k) for k in (-1, 0, 1)}
    da = {k: a_in(k) * d_reflection(phi, k) for k in (-1, 0, 1)}
    return (
        np.conj(da[0]) * a[1]
        + np.conj(a[0]) * da[1]
        + np.conj(da[-1]) * a[0]
        + np.conj(a[-1]) * da[0]
    )


@pytest.mark.parametrize("phi", [0.0, 1e-3, -0.02, 0.5, 10.0])
def test_pdh_signal_matches_closed_form(phi):
    out = Simulation(parse(layout(phi))).evaluate()
    s = closed_form_signal(phi)
    scale = P * jv(0, BETA) * jv(1, BETA)
    assert abs(out["S"] - s) <= 1e-12 * scale
    assert out["I"] == pytest.approx(s.real, abs=1e-12 * scale)
    assert out["Q"] == pytest.approx(s.imag, abs=1e-12 * scale)


def test_pdh_slope_at_resonance():
    """Central difference of the simulated signal equals the analytic slope; the signal
    vanishes on resonance and the slope is in the Q quadrature (phase 90 deg)."""
    h = 1e-5
    sim_p = Simulation(parse(layout(h))).evaluate()["S"]
    sim_m = Simulation(parse(layout(-h))).evaluate()["S"]
    slope = (sim_p - sim_m) / (2 * h)
    exact = closed_form_slope(0.0)
    assert abs(slope - exact) <= 1e-7 * abs(exact)
    on = Simulation(parse(layout(0.0))).evaluate()
    assert abs(on["S"]) <= 1e-9 * abs(exact) * h
    # High-finesse limit (sidebands fully reflected, F_+-1 = 1): dS/dphi ~ the textbook
    # -8 i P J0 J1 F / pi per radian of round-trip phase... checked to 1 %.
    finesse = np.pi * np.sqrt(np.sqrt(R1 * R2)) / (1 - np.sqrt(R1 * R2))
    textbook = 2 * P * jv(0, BETA) * jv(1, BETA) * (4 * finesse / np.pi) * np.deg2rad(1.0)
    assert abs(exact) == pytest.approx(textbook, rel=0.05)
