"""Mode-mismatch error signals of a locked cavity's reflection: paper eq. I, end to end.

An EOM (index Gamma = midx, 9 MHz) feeds an impedance-matched hemispherical cavity
(R1 = R2, flat ITM, so the cavity waist is at the ITM) through a directional
beamsplitter; the input beam is slightly mismatched, eps = (q_in - q)/(q - q*) at the
ITM (paper eq. epsilonDef: eps = dw0/w0 - i dz/(2 zR)). On resonance the cavity keeps
the carrier's HG00 and rejects its mismatched part, eps LG01; the sidebands are
reflected promptly. The reflection is split: one arm carries two bullseye diodes
(centre radius w/sqrt2 and w sqrt(ln2/2)) at Gouy phases 0.34 deg and 45 deg
later, the other a lens that re-images the waist, the pi/2 converter and two
45-deg QPDs 45 deg of Gouy phase apart.

To first order in eps the complex demodulated signal of a diode with matrix element
gamma (paper eqs. gammaBPD, gammaQPD) at Gouy phase phi is

    C = gamma [conj(F_c a0 g) F_+ a_+ + conj(F_- a_-) F_c a0 g],   g = eps e^{2 i phi},

with a0 = sqrt(P) J0, a_+- = sqrt(P) J1 e^{+-i pi/2} (times the sidebands' path phase),
F_c the cavity reflectivity for LG01 (round-trip Gouy phase of a second-order mode) and
F_+- for the sidebands. With F = 1 this is 2 P J0 J1 Im(gamma g) ~ P Gamma Im(gamma eps):
eq. I. The test compares the simulated C with this expression (relative error O(eps)),
and checks that the two QPDs separate waist size from waist position.
"""

import numpy as np
import pytest
from scipy.special import jv

from modesim.api import parse
from modesim.simulation import Simulation

C_LIGHT = 299792458.0
LAMBDA = 1064e-9
F_CL = 0.1
ZR = F_CL * (1 + 1 / np.sqrt(2))  # the converter's design Rayleigh range
D = np.sqrt(2) * F_CL
L_CAV = 0.1
RC = L_CAV + ZR**2 / L_CAV  # hemispherical cavity with waist zR at the flat ITM
R_MIRROR = 0.999
P, MIDX, FM = 1.0, 0.1, 9e6
L_EOM = 0.1  # EOM -> cavity
# BPD distances from the cavity waist: Gouy phases 0.34 deg and 45 deg later
ZB = (1e-3, ZR * np.tan(np.arctan(1e-3 / ZR) + np.pi / 4))
ZQ_A = D / 2 + 0.05  # QPD A: distance after the re-imaged waist
ZQ_B = ZR * np.tan(np.arctan(ZQ_A / ZR) + np.pi / 4)  # QPD B: 45 deg of Gouy later

GAMMA_B = -2 / np.e
GAMMA_B_NOBIAS = -np.log(2)
GAMMA_Q = 2 / np.pi


def layout(q_in: complex) -> str:
    w0 = np.sqrt(q_in.imag * LAMBDA / np.pi)
    return f"""
l L0 P={P}
s s0 L0.p1 EOM.p1 L=0.1
mod EOM f={FM} midx={MIDX}
s s1 EOM.p2 DB.p1 L={L_EOM}
dbs DB
s s2 DB.p3 ITM.p1 L=0
m ITM R={R_MIRROR} T={1 - R_MIRROR}
s sc ITM.p2 ETM.p1 L={L_CAV}
m ETM R={R_MIRROR} T={1 - R_MIRROR} Rc={RC}
cav FP ITM.p2.o
gauss gin DB.p1.i w0={w0} z={q_in.real}
s s3 DB.p4 BS.p1 L=0
bs BS R=0.5 T=0.5 alpha=0
s sb0 BS.p2 B0.p1 L={ZB[0]}
nothing B0
s sb1 B0.p2 B1.p1 L={ZB[1] - ZB[0]}
nothing B1
bpd BPD0 B0.p1.i f={FM}
bpd BPD0nb B0.p1.i f={FM} rw=sqrt(log(2)/2)
bpd BPD45 B1.p1.i f={FM}
s sa0 BS.p3 LA.p1 L={ZR}
lens LA f={ZR}
s sa1 LA.p2 CL1.p1 L={ZR - D / 2}
alens CL1 fx={F_CL}
s sa2 CL1.p2 CL2.p1 L={D}
alens CL2 fx={F_CL}
s sa3 CL2.p2 QA.p1 L={ZQ_A - D / 2}
nothing QA
s sa4 QA.p2 QB.p1 L={ZQ_B - ZQ_A}
nothing QB
qpd QPDA QA.p1.i f={FM} angle=45
qpd QPDB QB.p1.i f={FM} angle=45
"""


def reflectivity(theta: float) -> complex:
    """Cavity reflection r1 - t1^2 r2 e^{i theta} / (1 - r1 r2 e^{i theta})."""
    r = np.sqrt(R_MIRROR)
    e = np.exp(1j * theta)
    return r - (1 - R_MIRROR) * r * e / (1 - r * r * e)


def predicted(eps: complex, gamma: float, phi: float, path: float) -> complex:
    """First-order C for a diode at Gouy phase phi whose sidebands travelled ``path``
    metres from the EOM (module docstring)."""
    psi = np.arctan(L_CAV / ZR)  # one-way Gouy phase of the cavity
    f_c = reflectivity(4 * psi)  # LG01: order 2, both planes, there and back
    f_p = reflectivity(-4 * np.pi * FM * L_CAV / C_LIGHT)
    f_m = reflectivity(+4 * np.pi * FM * L_CAV / C_LIGHT)
    a0 = np.sqrt(P) * jv(0, MIDX)
    a_p = np.sqrt(P) * jv(1, MIDX) * 1j * np.exp(-2j * np.pi * FM * path / C_LIGHT)
    a_m = np.sqrt(P) * jv(1, MIDX) * 1j * np.exp(+2j * np.pi * FM * path / C_LIGHT)
    g = eps * np.exp(2j * phi)
    return gamma * (np.conj(f_c * a0 * g) * f_p * a_p + np.conj(f_m * a_m) * f_c * a0 * g)


def simulate(eps: complex) -> dict:
    q = 1j * ZR
    q_in = q + eps * (q - q.conjugate())
    return Simulation(parse(layout(q_in)), maxtem=6).evaluate()


# Gouy phases from the cavity waist (the ITM) and sideband paths from the EOM.
PHI_B = (np.arctan(ZB[0] / ZR), np.arctan(ZB[1] / ZR))
PHI_Q = (np.pi / 2 + np.arctan(ZQ_A / ZR), np.pi / 2 + np.arctan(ZQ_B / ZR))
PATH_B = (L_EOM + ZB[0], L_EOM + ZB[1])
PATH_Q = (L_EOM + 2 * ZR + ZQ_A, L_EOM + 2 * ZR + ZQ_B)
# The converter (lenses focusing in x) adds pi/2 of Gouy phase to x: LG01 arrives as
# -e^{2i phi_y} HG11-rot-45, whose pringle matrix element is +2/pi.
SENSORS = {
    "BPD0.mm": (GAMMA_B, PHI_B[0], PATH_B[0]),
    "BPD0nb.mm": (GAMMA_B_NOBIAS, PHI_B[0], PATH_B[0]),
    "BPD45.mm": (GAMMA_B, PHI_B[1], PATH_B[1]),
    "QPDA.pringle": (-GAMMA_Q, PHI_Q[0], PATH_Q[0]),
    "QPDB.pringle": (-GAMMA_Q, PHI_Q[1], PATH_Q[1]),
}
# Both arms see half of the reflected power (BS R = T = 0.5).
ARM = 0.5


@pytest.mark.parametrize(
    "eps", [1e-4, -1e-4j, 1e-4 * (0.6 - 0.8j)], ids=["size", "position", "mixed"]
)
def test_demodulated_signals_follow_paper_eq_I(eps):
    """Agreement to O(eps) relative to each sensor's full-scale response
    2 P J0 J1 |gamma| |eps| (a sensor in its null quadrature reads the O(eps^2) rest)."""
    out = simulate(eps)
    for name, (gamma, phi, path) in SENSORS.items():
        expected = ARM * predicted(eps, gamma, phi, path)
        full_scale = ARM * 2 * P * jv(0, MIDX) * jv(1, MIDX) * abs(gamma) * abs(eps)
        assert abs(out[name] - expected) <= 10 * abs(eps) * full_scale, name


def test_signals_are_linear_in_the_mismatch():
    """Doubling eps doubles every signal, up to O(eps^2) of the sensor's full scale."""
    eps = 1e-4 * (0.6 - 0.8j)
    small, large = simulate(eps / 2), simulate(eps)
    for name, (gamma, _, _) in SENSORS.items():
        full_scale = ARM * 2 * P * jv(0, MIDX) * jv(1, MIDX) * abs(gamma) * abs(eps)
        assert abs(large[name] - 2 * small[name]) <= 10 * abs(eps) * full_scale, name


def i_quadrature(c: complex, path: float) -> float:
    """The I signal with the demodulation phase set as a commissioner would: to remove
    the sidebands' path delay and the common phase of their reflection F_+ (then
    I = 2 P J0 J1 |F_+| Im(gamma F_c g), eq. I with the gain and Gouy offset of the
    real cavity)."""
    f_p = reflectivity(-4 * np.pi * FM * L_CAV / C_LIGHT)
    theta = np.angle(f_p) - 2 * np.pi * FM * path / C_LIGHT
    return float(np.real(c * np.exp(-1j * theta)))


def test_two_qpds_45_degrees_apart_separate_waist_size_from_position():
    """The 2x2 sensing matrix (QPD A, QPD B) x (waist size, waist position) of the I
    quadrature is a rotation by 2 x 45 deg: each QPD's response to one degree of freedom
    is as large as the other QPD's to the other, and the two rows are orthogonal."""
    size, position = simulate(1e-4), simulate(-1e-4j)

    def row(name, path):
        return [i_quadrature(size[name], path), i_quadrature(position[name], path)]

    m = np.array([row("QPDA.pringle", PATH_Q[0]), row("QPDB.pringle", PATH_Q[1])])
    sv = np.linalg.svd(m, compute_uv=False)
    assert sv[1] / sv[0] == pytest.approx(1.0, rel=1e-3)
    assert abs(m[0] @ m[1]) <= 1e-3 * sv[0] ** 2
    # the BPDs (same physics, other matrix element) share the structure
    b = np.array([row("BPD0.mm", PATH_B[0]), row("BPD45.mm", PATH_B[1])])
    svb = np.linalg.svd(b, compute_uv=False)
    assert svb[1] / svb[0] == pytest.approx(1.0, rel=1e-3)
    # QPD and BPD gains differ by gamma_Q / gamma_B = (2/pi) / (2/e) = e / pi
    assert sv[0] / svb[0] == pytest.approx(np.e / np.pi, rel=1e-3)
