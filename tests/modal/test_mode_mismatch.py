"""A mismatched beam entering a cavity basis, against the paper's closed forms.

The cavity (flat ITM, curved ETM) defines the basis inside; the input beam comes from a
`gauss` on the node just before the ITM. With R_ITM = 0 the ITM passes the beam once
(amplitude i) so the amplitudes at ITM.p2.o are the overlaps of the input beam with the
cavity's HG modes.
"""

import itertools

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

LAMBDA = 1064e-9
ZR_CAV = 1.0  # ETM Rc = 2 m, L = 1 m: waist at the flat ITM, zR = 1 m


def layout(w0: float, z: float, w0y: float | None = None, zy: float | None = None) -> str:
    gauss = f"w0={w0} z={z}" if w0y is None else f"w0x={w0} zx={z} w0y={w0y} zy={zy}"
    return f"""
l L0 P=3
s s0 L0.p1 ITM.p1 L=0.2
m ITM R=0 T=1
s sc ITM.p2 ETM.p1 L=1
m ETM R=0 T=1 Rc=2
cav FP ITM.p2.o
gauss gin L0.p1.o {gauss}
fd F ITM.p2.o f=0
ad a00 ITM.p2.o f=0 n=0 m=0
"""


def q_of(w0, z):
    return z + 1j * np.pi * w0**2 / LAMBDA


def amplitudes(text, maxtem):
    sim = Simulation(parse(text), maxtem=maxtem)
    vals = sim.evaluate()
    return sim.modes, vals["F"] / 1j  # remove the i of the ITM transmission


def w0_cav():
    return np.sqrt(ZR_CAV * LAMBDA / np.pi)


@pytest.mark.parametrize(("scale", "dz"), [(1.0, 0.0), (1.3, 0.0), (1.0, 0.4), (0.7, -0.5)])
def test_hg00_power_coupling_equals_exact_overlap(scale, dz):
    """Paper eq. epsilonPowerExact: |<00^q|00^q'>|^2 = |2i sqrt(Im q Im q')/(q' - q*)|^2."""
    w0 = w0_cav() * scale
    # The gauss sits at the laser, 0.2 m before the ITM.
    qin_at_itm = q_of(w0, -dz)  # beam parameter at the ITM: waist at distance dz after it
    text = layout(w0, -dz - 0.2)
    _modes, a = amplitudes(text, 4)
    q_cav = 1j * ZR_CAV
    exact = abs(2j * np.sqrt(qin_at_itm.imag * q_cav.imag) / (qin_at_itm - q_cav.conjugate())) ** 2
    assert abs(a[0]) ** 2 / 3.0 == pytest.approx(exact, rel=1e-12)


def test_astigmatic_hg00_coupling_is_product_of_planes():
    w0x, w0y = 1.2 * w0_cav(), 0.8 * w0_cav()
    text = layout(w0x, -0.5, w0y, -0.1)
    _, a = amplitudes(text, 2)
    q_cav = 1j * ZR_CAV
    qx, qy = q_of(w0x, -0.5 + 0.2), q_of(w0y, -0.1 + 0.2)
    kx = abs(2j * np.sqrt(qx.imag * q_cav.imag) / (qx - q_cav.conjugate()))
    ky = abs(2j * np.sqrt(qy.imag * q_cav.imag) / (qy - q_cav.conjugate()))
    assert abs(a[0]) ** 2 / 3.0 == pytest.approx(kx * ky, rel=1e-12)


@pytest.mark.parametrize("eps_target", [1e-3 * (1 + 0.5j), 1e-4 * (-0.3 + 1j)])
def test_small_mismatch_expansion_into_lg01(eps_target):
    """Paper eq. expansion: HG00^q' = e^{-i Im eps} sqrt(1-|eps|^2) HG00^q + eps LG01 +
    O(eps^2), eps = (q' - q)/(q - q*) and LG01 = (HG20 + HG02)/sqrt2; the cavity basis
    sits at its waist (Gouy phase 0) and the ratio LG01/HG00 removes the input beam's
    own Gouy phase."""
    q_cav = 1j * ZR_CAV
    q_in = q_cav + eps_target * (q_cav - q_cav.conjugate())
    zr = q_in.imag
    w0 = np.sqrt(zr * LAMBDA / np.pi)
    text = layout(w0, q_in.real - 0.2)
    modes, a = amplitudes(text, 4)
    idx = {tuple(m): i for i, m in enumerate(modes)}
    lg01 = (a[idx[(2, 0)]] + a[idx[(0, 2)]]) / np.sqrt(2)
    ratio = lg01 / a[idx[(0, 0)]]
    eps = (q_in - q_cav) / (q_cav - q_cav.conjugate())
    assert eps == pytest.approx(eps_target, rel=1e-9)
    assert abs(ratio - eps) < 3 * abs(eps) ** 2
    # HG20 - HG02 (the 45-degree HG11) is not excited by a round mismatch.
    assert abs(a[idx[(2, 0)]] - a[idx[(0, 2)]]) < 1e-14
    # |a00|^2 = 1 - |eps|^2 + O(eps^3)
    assert abs(a[idx[(0, 0)]]) ** 2 / 3.0 == pytest.approx(1 - abs(eps) ** 2, abs=5 * abs(eps) ** 3)


def test_higher_order_content_converges_with_maxtem():
    """The power kept in the modelled modes approaches the full input power as maxtem
    grows (the basis change is unitary in the limit); the missing fraction falls
    monotonically, to < 1e-9 at maxtem 20 for a 10 % waist-size error."""
    text = layout(1.1 * w0_cav(), -0.3)
    missing = []
    for n in (0, 2, 4, 8, 12, 20):
        _, a = amplitudes(text, n)
        missing.append(1 - np.sum(abs(a) ** 2) / 3.0)
    assert all(m2 < m1 for m1, m2 in itertools.pairwise(missing))
    assert missing[-1] < 1e-9
    assert missing[0] > 1e-3
