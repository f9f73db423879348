"""QPD sensing through the paper's pi/2 mode converter, end to end (issue 4).

Two lasers are combined on a beamsplitter: L1 (f = 0) carries HG00, the reference;
L2 (f = 1 MHz) carries the probe content (LG01, HG10, HG01) set with `tem`. The
combined beam passes the converter (f = 0.1 m cylindrical lenses focusing in x, sqrt2 f
apart, waist midway) and reaches a QPD rotated by 45 deg and a BPD. Demodulating at
1 MHz gives the beat of the reference with the probe, C = a_ref^H K a_probe.
"""

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

LAMBDA = 1064e-9
F = 0.1
D = np.sqrt(2) * F
W0 = np.sqrt(F * LAMBDA * (1 + 1 / np.sqrt(2)) / np.pi)


def layout(probe: str, maxtem: int = 4) -> str:
    return f"""
l L1 P=1
l L2 P=2 f=1M
{probe}
tem(L1, 0, 0, 1)
s s1 L1.p1 BS.p1 L=0.1
s s2 L2.p1 BS.p4 L=0.1
bs BS R=0.5 T=0.5 alpha=45
s s3 BS.p3 CL1.p1 L=0.2
alens CL1 fx={F} fy=inf
s smc CL1.p2 CL2.p1 L={D}
alens CL2 fx={F} fy=inf
s s4 CL2.p2 QPD.p1 L=0.3
nothing QPD
gauss gmc CL1.p1.i w0={W0} z={-D / 2}
modes(maxtem={maxtem})
fd before CL1.p1.i f=1M
fd after QPD.p1.i f=1M
fd ref QPD.p1.i f=0
qpd Q45 QPD.p1.i f=1M angle=45
qpd Q0 QPD.p1.i f=1M angle=0
bpd B QPD.p1.i f=1M
"""


LG01 = "tem(L2, 0, 0, 0)\ntem(L2, 2, 0, 0.5)\ntem(L2, 0, 2, 0.5)"
HG10_01 = "tem(L2, 0, 0, 0)\ntem(L2, 1, 0, 1)\ntem(L2, 0, 1, 1)"


def run(probe, maxtem=4):
    sim = Simulation(parse(layout(probe, maxtem)))
    out = sim.evaluate()
    idx = {tuple(m): i for i, m in enumerate(sim.modes)}
    return out, idx


def test_lg01_leaves_the_converter_as_a_45_degree_hg11():
    out, idx = run(LG01)
    b, a = out["before"], out["after"]
    # before: HG20 = HG02 (LG01); after: HG20 = -HG02 (HG11 rotated by 45 deg)
    assert b[idx[(2, 0)]] / b[idx[(0, 2)]] == pytest.approx(1.0, abs=1e-12)
    assert a[idx[(2, 0)]] / a[idx[(0, 2)]] == pytest.approx(-1.0, abs=1e-12)
    # the converter passes all the probe power into the two modes (it is matched)
    p2 = 2 * 0.5  # laser L2 power times the beamsplitter reflectivity
    assert abs(a[idx[(2, 0)]]) ** 2 + abs(a[idx[(0, 2)]]) ** 2 == pytest.approx(p2, rel=1e-12)


def test_pringle_of_a_45_degree_qpd_reads_two_over_pi_of_the_beat():
    out, idx = run(LG01)
    ref = out["ref"][idx[(0, 0)]]
    a = out["after"]
    probe = (a[idx[(2, 0)]] - a[idx[(0, 2)]]) / np.sqrt(2)  # the HG11-rot-45 amplitude
    beat = np.conj(ref) * probe
    assert abs(out["Q45.pringle"]) == pytest.approx(2 / np.pi * abs(beat), rel=1e-12)
    assert out["Q45.pringle"] == pytest.approx(2 / np.pi * beat, rel=1e-12)
    # ... and the bullseye's mm output sees nothing of a 45-degree HG11
    assert abs(out["B.mm"]) <= 1e-12 * abs(beat)
    # nor do pitch and yaw
    assert abs(out["Q45.pitch"]) <= 1e-12 * abs(beat)
    assert abs(out["Q0.yaw"]) <= 1e-12 * abs(beat)


def test_bullseye_before_the_converter_sees_lg01_with_minus_two_over_e():
    """The same probe read by a BPD (r = w/sqrt2) before the converter: gamma_B = -2/e."""
    text = layout(LG01).replace("bpd B QPD.p1.i f=1M", "bpd B CL1.p1.i f=1M")
    sim = Simulation(parse(text))
    out = sim.evaluate()
    st = sim.state()
    idx = {tuple(m): i for i, m in enumerate(sim.modes)}
    ref = st.fields.amplitude(int(np.argmin(abs(st.offsets))), "CL1.p1.i")[idx[(0, 0)]]
    b = out["before"]
    lg01 = (b[idx[(2, 0)]] + b[idx[(0, 2)]]) / np.sqrt(2)
    assert out["B.mm"] == pytest.approx(-2 / np.e * np.conj(ref) * lg01, rel=1e-12)


def test_alignment_modes_pass_with_a_quarter_wave_relative_gouy_shift():
    """HG10 and HG01 keep their shape through the converter, HG10 (the focusing axis)
    gaining pi/2 of Gouy phase on HG01, so pitch and yaw are still sensed: the yaw of
    an angle-0 QPD reads sqrt(2/pi) of the HG10 beat, pitch sqrt(2/pi) of the HG01 beat."""
    out, idx = run(HG10_01)
    b, a = out["before"], out["after"]
    shift = (a[idx[(1, 0)]] / a[idx[(0, 1)]]) / (b[idx[(1, 0)]] / b[idx[(0, 1)]])
    assert shift == pytest.approx(np.exp(1j * np.pi / 2), abs=1e-12)
    ref = np.conj(out["ref"][idx[(0, 0)]])
    assert out["Q0.yaw"] == pytest.approx(np.sqrt(2 / np.pi) * ref * a[idx[(1, 0)]], rel=1e-12)
    assert out["Q0.pitch"] == pytest.approx(np.sqrt(2 / np.pi) * ref * a[idx[(0, 1)]], rel=1e-12)
    assert abs(out["Q45.pringle"]) <= 1e-12 * abs(ref * a[idx[(1, 0)]])
