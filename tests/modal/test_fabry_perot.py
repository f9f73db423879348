"""Plane-wave Fabry-Perot cavity against its closed forms.

With r = sqrt(R), t = sqrt(T), tuning phi of the end mirror and the FINESSE 3 phase
conventions (mirror transmission i t, p1-side reflection r e^{2i phi}), the fields are

    a_circ = i t1 a_in / (1 - r1 r2 e^{2 i psi}),   a_refl = r1 a_in + i t1 r2 e^{2 i psi} a_circ,
    a_trans = i t2 a_circ,                           psi = phi (1 + f/f0) - 2 pi f L / c

for a laser detuned by f. Finesse F = pi sqrt(r1 r2) / (1 - r1 r2); the exact full width
at half maximum is FWHM = (2 FSR / pi) arcsin((1 - r1 r2) / (2 sqrt(r1 r2))).
"""

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

C = 299792458.0
R1, T1, R2, T2, L = 0.9, 0.1, 0.99, 0.01, 1.3


def layout(phi: float = 0.0, f: float = 0.0) -> str:
    return f"""
l L0 P=2 f={f}
s s0 L0.p1 ITM.p1 L=0.7
m ITM R={R1} T={T1}
s sc ITM.p2 ETM.p1 L={L}
m ETM R={R2} T={T2} phi={phi}
pd Pr ITM.p1.o
pd Pt ETM.p2.o
pd Pc ETM.p1.i
ad ac ITM.p2.o f={f}
"""


def closed_form(phi_deg: float, f: float = 0.0, p: float = 2.0):
    r1, t1, r2, t2 = np.sqrt([R1, T1, R2, T2])
    f0 = C / 1064e-9
    psi = np.deg2rad(phi_deg) * (1 + f / f0) - 2 * np.pi * f * L / C
    a_in = np.sqrt(p) * np.exp(-2j * np.pi * f * 0.7 / C)
    a_circ = 1j * t1 * a_in / (1 - r1 * r2 * np.exp(2j * psi))
    a_refl = r1 * a_in + 1j * t1 * r2 * np.exp(2j * psi) * a_circ
    return a_circ, abs(a_refl) ** 2, abs(1j * t2 * a_circ) ** 2


@pytest.mark.parametrize("phi", [0.0, 0.01, 0.3, 5.0, 45.0, 90.0, 137.0, -20.0])
def test_fabry_perot_powers_versus_tuning(phi):
    out = Simulation(parse(layout(phi))).evaluate()
    a_circ, p_refl, p_trans = closed_form(phi)
    assert out["ac"] == pytest.approx(a_circ, rel=1e-12)
    assert out["Pc"] == pytest.approx(abs(a_circ) ** 2, rel=1e-12)
    assert out["Pr"] == pytest.approx(p_refl, rel=1e-12)
    assert out["Pt"] == pytest.approx(p_trans, rel=1e-12)


def test_energy_conservation_lossless_cavity():
    out = Simulation(parse(layout(17.0))).evaluate()
    assert out["Pr"] + out["Pt"] == pytest.approx(2.0, rel=1e-13)


def test_linewidth_and_finesse_from_laser_detuning():
    r1r2 = np.sqrt(R1 * R2)
    fsr = C / (2 * L)
    finesse = np.pi * np.sqrt(r1r2) / (1 - r1r2)
    fwhm = 2 * fsr / np.pi * np.arcsin((1 - r1r2) / (2 * np.sqrt(r1r2)))
    assert fsr / fwhm == pytest.approx(finesse, rel=2e-3)  # the usual approximation
    peak = Simulation(parse(layout(0.0, 0.0))).evaluate()["Pc"]
    half = Simulation(parse(layout(0.0, fwhm / 2))).evaluate()["Pc"]
    assert half / peak == pytest.approx(0.5, rel=1e-12)
    # One free spectral range away the cavity is resonant again (up to the tiny
    # (1 + f/f0) scaling of the tuning phase, zero here since phi = 0).
    again = Simulation(parse(layout(0.0, fsr))).evaluate()["Pc"]
    assert again == pytest.approx(peak, rel=1e-12)
    a_circ, _, _ = closed_form(0.0, fwhm / 2)
    assert half == pytest.approx(abs(a_circ) ** 2, rel=1e-12)
