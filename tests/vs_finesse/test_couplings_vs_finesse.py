"""Coupling matrices against FINESSE 3.0.2 (Bayer-Helms, and as a simulation fills them).

FINESSE's ``make_bayerhelms_matrix(..., reverse_gouy=True)`` is the overlap of
Gouy-phase-free modes, i.e. modesim's :func:`k_2d`; inside a simulation FINESSE also flips
the sign of odd-n outputs on reflection, uses gamma = 2 xbeta, -/+2 ybeta (port 1 / port 2
reflection of a mirror) and, with ``phase_config(zero_k00=True)``, removes the phase of
K[00, 00]: :func:`to_finesse_convention` reproduces these. Only FINESSE's results are
used (it is AGPL; none of its code is).

Skipped when finesse is not importable; see the README (Running the FINESSE cross-checks).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from modesim.modal.couplings import k_2d, to_finesse_convention

finesse = pytest.importorskip("finesse")
pytestmark = pytest.mark.finesse

LAMBDA = 1064e-9

#: FINESSE's factorial double sums lose accuracy with the order (we measured 2.6e-12 at
#: maxtem 20 and 1.3e-8 at maxtem 40 for a 1.7-divergence tilt, where modesim agrees with
#: 60-digit arithmetic to 1e-14): 1e-10 absolute (entries are <= 1) holds to maxtem 20.
ATOL = 1e-10


def q_of(w0: float, z: float, nr: float = 1.0) -> complex:
    return complex(z, math.pi * w0**2 * nr / LAMBDA)


CASES = {
    "x mismatch": (q_of(1e-3, 0.3), q_of(1.3e-3, -0.2), q_of(1e-3, 0.3), q_of(1e-3, 0.3), 0, 0, 1),
    "astigmatic": (
        complex(-0.5, 0.3),
        complex(0.2, 1.0),
        complex(0.1, 1.0),
        complex(0.3, 0.7),
        0.0,
        0.0,
        1.0,
    ),
    "tilt": (q_of(0.8e-3, 0.1),) * 4 + (2e-4, -1e-4, 1.0),
    "mismatch and tilt in glass": (
        q_of(1e-3, 0.4, 1.45),
        q_of(1.05e-3, 0.1, 1.45),
        q_of(0.9e-3, 0.2, 1.45),
        q_of(0.95e-3, -0.3, 1.45),
        1e-4,
        3e-5,
        1.45,
    ),
}


@pytest.mark.parametrize("maxtem", [10, 20])
@pytest.mark.parametrize("case", list(CASES))
def test_k_2d_equals_finesse_bayer_helms(case, maxtem):
    from finesse.knm.bayerhelms import make_bayerhelms_matrix

    qx1, qx2, qy1, qy2, gx, gy, nr = CASES[case]
    kmat_f = make_bayerhelms_matrix(
        qx1, qx2, qy1, qy2, gx, gy, nr=nr, wavelength=LAMBDA, reverse_gouy=True, maxtem=maxtem
    )
    modes = np.asarray(kmat_f.modes, dtype=np.int64)
    ours = k_2d(modes, qx1, qx2, qy1, qy2, LAMBDA, nr, gx, gy)
    np.testing.assert_allclose(ours, np.asarray(kmat_f.data), rtol=0, atol=ATOL)


LAYOUT = """
laser l1 P=1
space s1 portA=l1.p1 portB=m1.p1 L=1
mirror m1 R=0.3 T=0.7 Rc=[-2.5, -3]
space s2 portA=m1.p2 portB=m2.p1 L=1
mirror m2 R=0.5 T=0.5
gauss g1 l1.p1.o w0x=1e-3 zx=-0.3 w0y=1.2e-3 zy=0.4
gauss g2 m1.p2.o w0=0.8e-3 z=0.2
"""


@pytest.mark.parametrize("zero_k00", [False, True])
def test_mirror_scattering_matrices_in_a_finesse_simulation(zero_k00):
    # A misaligned curved mirror between two mismatched bases: FINESSE's K11 (reflection
    # at port 1), K22, K12 and K21 as filled in a simulation, from modesim's k_2d.
    xbeta, ybeta = 3e-6, -2e-6
    rcx, rcy = -2.5, -3.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = finesse.Model()
        model.parse(LAYOUT)
        model.modes(maxtem=6)
        model.phase_config(zero_k00=zero_k00, zero_tem00_gouy=True)
        model.m1.xbeta = xbeta
        model.m1.ybeta = ybeta
        trace = model.beam_trace()
        q = {
            name: (complex(trace[model.get(name)].qx.q), complex(trace[model.get(name)].qy.q))
            for name in ("m1.p1.i", "m1.p1.o", "m1.p2.i", "m1.p2.o")
        }
        with model.built() as sim:
            sim.run_carrier()
            ws = sim.workspace_name_map["m1"]
            fin = {name: np.array(getattr(ws, name).data) for name in ("K11", "K12", "K21", "K22")}
            modes = np.asarray(model.homs, dtype=np.int64)

    def reflected(qin: complex, rc: float, side: int) -> complex:
        # thin curved mirror in reflection: C = -2/Rc seen from port 1, +2/Rc from port 2
        c = -2.0 / rc if side == 1 else 2.0 / rc
        return qin / (c * qin + 1.0)

    (qx11, qy11), (qx22, qy22) = q["m1.p1.i"], q["m1.p2.i"]
    expected = {
        "K11": to_finesse_convention(
            k_2d(
                modes,
                reflected(qx11, rcx, 1),
                q["m1.p1.o"][0],
                reflected(qy11, rcy, 1),
                q["m1.p1.o"][1],
                LAMBDA,
                1.0,
                2 * xbeta,
                -2 * ybeta,
            ),
            modes,
            zero_k00=zero_k00,
            reflection=True,
        ),
        "K22": to_finesse_convention(
            k_2d(
                modes,
                reflected(qx22, rcx, 2),
                q["m1.p2.o"][0],
                reflected(qy22, rcy, 2),
                q["m1.p2.o"][1],
                LAMBDA,
                1.0,
                2 * xbeta,
                2 * ybeta,
            ),
            modes,
            zero_k00=zero_k00,
            reflection=True,
        ),
        # transmission through a thin mirror between equal indices: no ABCD, no tilt
        "K12": to_finesse_convention(
            k_2d(modes, qx11, q["m1.p2.o"][0], qy11, q["m1.p2.o"][1], LAMBDA),
            modes,
            zero_k00=zero_k00,
        ),
        "K21": to_finesse_convention(
            k_2d(modes, qx22, q["m1.p1.o"][0], qy22, q["m1.p1.o"][1], LAMBDA),
            modes,
            zero_k00=zero_k00,
        ),
    }
    for name, mat in expected.items():
        np.testing.assert_allclose(mat, fin[name], rtol=0, atol=1e-13, err_msg=name)
