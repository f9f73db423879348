"""Fig. LargeSignal from configs/paper/large_signal.kat: the sums of eqs.
matrixElement_lsig_BPD/_QPD, their small-signal limit (eq. I with eqs. gammaBPD/gammaQPD)
and their convergence with the mode order.

The closed form evaluates sum_nm e^{i(n phi_x + m phi_y)} <00|PD|nm> <nm|00^q'> with the
closed-form overlaps of closed_forms.hg00_overlaps (the beat matrices <00|PD|nm> come from
modesim.detectors.segmented, tested against brute-force integration in
tests/detectors/test_segments.py), times conj(c0) when the carrier is locked (a cavity on
resonance) or times the Gouy factor e^{i psi'} of the paper's HG00^q' when not. Both sides
carry the same truncation n + m <= maxtem, so they agree to rounding (1e-12 on O(0.2)).
"""

import math
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from closed_forms import LAMBDA0, hg_modes, overlap_tail, round_overlaps

from modesim.api import load
from modesim.detectors import segmented
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "large_signal.kat"
FC = 0.1
Z0 = FC * (1 + 1 / math.sqrt(2))
W0 = math.sqrt(Z0 * LAMBDA0 / math.pi)
RW_NOBIAS = math.sqrt(math.log(2) / 2)
GAMMA = {"BPDr": -2 / math.e, "BPDp": -math.log(2), "QPD": -2 / math.pi}
K00_BPDR = 1 - 2 / math.e  # <00|BPD|00> for r = w/sqrt2
# (output, geometry, beam radius at the diode, Gouy phase x, y in degrees from the waist)
DIODES = {
    "BPDr0.mm": (segmented.BPDGeometry(rw=1 / math.sqrt(2)), W0, 0, 0),
    "BPDp0.mm": (segmented.BPDGeometry(rw=RW_NOBIAS), W0, 0, 0),
    "BPDr45.mm": (segmented.BPDGeometry(rw=1 / math.sqrt(2)), W0 * math.sqrt(2), 45, 45),
    "BPDp45.mm": (segmented.BPDGeometry(rw=RW_NOBIAS), W0 * math.sqrt(2), 45, 45),
    "QPD45.pringle": (segmented.QPDGeometry(angle=45), W0 * math.sqrt(2), 315, 225),
    "QPD0.pringle": (segmented.QPDGeometry(angle=45), W0, 450, 360),
}


@cache
def simulation(maxtem):
    return Simulation(load(LAYOUT), maxtem=maxtem)


def run(maxtem=20, **overrides):
    return simulation(maxtem).evaluate(overrides)


def mismatched_q(waist_size, waist_location):
    """q' of the carrier at the waist plane of the reference q = i z0."""
    w0c = W0 * (1 + waist_size)
    return complex(2 * Z0 * waist_location, math.pi * w0c**2 / LAMBDA0)


def closed_form(waist_size, waist_location, locked, maxtem):
    q = complex(0, Z0)
    qp = mismatched_q(waist_size, waist_location)
    c = round_overlaps(qp, q, maxtem)
    modes = hg_modes(maxtem)
    factor = np.conj(c[0]) if locked else np.exp(1j * math.atan2(qp.real, qp.imag))
    out = {}
    for name, (geometry, w, gx, gy) in DIODES.items():
        beat = segmented.beat_matrices(geometry, w, w, modes).matrix(name.split(".")[1])
        gouy = np.exp(1j * np.deg2rad([n * gx + m * gy for n, m in modes]))
        out[name] = float((factor * (beat[0] @ (c * gouy))).imag)
    return out


@pytest.mark.parametrize("maxtem", [8, 20])
@pytest.mark.parametrize("locked", [1, 0])
@pytest.mark.parametrize(
    ("size", "location"), [(0.4, 0.0), (-0.4, 0.0), (0.0, 0.5), (0.0, -0.5), (0.25, -0.3)]
)
@pytest.mark.slow
def test_signals_equal_the_matrix_element_sums(maxtem, locked, size, location):
    r = run(maxtem, waist_size=size, waist_location=location, locked=locked)
    expected = closed_form(size, location, locked, maxtem)
    for name, value in expected.items():
        assert abs(r[name] - value) < 1e-12, name


def slope(name, variable, locked, h=1e-4):
    """dI/dvariable at 0, fourth-order central difference: error ~h^4 I^(5) ~ 1e-16, and
    rounding ~1e-17/h = 1e-13."""

    def f(x):
        return run(8, locked=locked, **{variable: x})[name]

    return (8 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12 * h)


@pytest.mark.slow
@pytest.mark.parametrize("locked", [1, 0])
@pytest.mark.parametrize("diode", ["BPDr", "BPDp", "QPD"])
def test_small_signal_slopes_follow_eq_I(diode, locked):
    """I = P Gamma Im(gamma eps), gamma = gamma0 e^{2 i phi}, eps = size - i location: at
    45 deg dI/dsize = gamma0 and no location response; at 0 deg dI/dlocation = -gamma0 and
    no size response. Unlocked, the BPD with r = w/sqrt2 also sees the HG00 overlap's phase
    -Im eps through <00|BPD|00> = 1 - 2/e (see large_signal.kat)."""
    suffix = "pringle" if diode == "QPD" else "mm"
    g0 = GAMMA[diode]
    bias = K00_BPDR if (diode == "BPDr" and not locked) else 0.0
    assert slope(f"{diode}45.{suffix}", "waist_size", locked) == pytest.approx(g0, abs=1e-10)
    assert slope(f"{diode}45.{suffix}", "waist_location", locked) == pytest.approx(bias, abs=1e-10)
    assert slope(f"{diode}0.{suffix}", "waist_size", locked) == pytest.approx(0.0, abs=1e-10)
    assert slope(f"{diode}0.{suffix}", "waist_location", locked) == pytest.approx(
        -g0 + bias, abs=1e-10
    )


def test_unlocked_bpd_location_gain_is_minus_one():
    """gamma_B - <00|BPD|00> = -2/e - (1 - 2/e) = -1: the caption's 'green trace'."""
    assert slope("BPDr0.mm", "waist_location", 0) == pytest.approx(1.0, abs=1e-10)


@pytest.mark.slow
@pytest.mark.parametrize(("size", "location"), [(0.4, 0.0), (-0.4, 0.0), (0.0, 0.5)])
def test_convergence_with_maxtem(size, location):
    """|I(N) - I(30)| is bounded by what the modes beyond N (and 30) can carry: a diode
    weight has |w| <= 1, so |<00|PD|nm>| <= 1 and the neglected part of the sum is at most
    sum over n + m > N of |c_n c_m| (closed form). The bound is safe, not tight (a factor
    50-100 here: the diode weights average the far modes down)."""
    q = complex(0, Z0)
    qp = mismatched_q(size, location)
    ref = run(30, waist_size=size, waist_location=location)
    tail30 = overlap_tail(qp, q, 30)
    for maxtem in (10, 20):
        r = run(maxtem, waist_size=size, waist_location=location)
        bound = overlap_tail(qp, q, maxtem) + tail30
        for name in DIODES:
            assert abs(r[name] - ref[name]) <= bound, (maxtem, name)
    # and at maxtem 20 the curves are converged to the plotting accuracy (3e-5)
    r20 = run(20, waist_size=size, waist_location=location)
    assert max(abs(r20[n] - ref[n]) for n in DIODES) < 3e-5


def test_numbers_quoted_in_the_configs():
    big = run(20, waist_size=0.4)
    assert [round(big[n], 4) for n in ("QPD45.pringle", "BPDp45.mm", "BPDr45.mm")] == [
        -0.1817,
        -0.1931,
        -0.2095,
    ]
    small = run(20, waist_size=-0.4)
    assert [round(small[n], 4) for n in ("QPD45.pringle", "BPDp45.mm", "BPDr45.mm")] == [
        0.2254,
        0.2329,
        0.2581,
    ]
    far = run(20, waist_location=0.5)
    assert [round(far[n], 4) for n in ("QPD0.pringle", "BPDp0.mm", "BPDr0.mm")] == [
        0.2020,
        0.1640,
        0.1870,
    ]
