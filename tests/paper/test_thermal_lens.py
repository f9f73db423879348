"""Eq. LensoverlapFocal from configs/paper/thermal_lens.kat: the overlap of a beam with
itself after a thin lens, |I|^2 = 1/(1 + a^2) = 1 - a^2 + a^4/(1 + a^2) with
a = pi w^2 / (2 f lambda), against modesim's mode mismatch at the lens and the
circulating HG00 power of the cavity behind it.

Tolerance 1e-12: the beam is traced 15 Rayleigh ranges from the cavity waist to the lens,
which costs about two digits of the 1e-16 rounding of q (measured: 1.3e-13).
"""

import math
from functools import cache
from pathlib import Path

import pytest

from modesim.api import load
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "thermal_lens.kat"
LAMBDA0 = 1064e-9
W_TL = 3572e-6  # Table 1: beam radius on the thermal-lens actuator
T_IC, R_IC, R_OC = 0.01, 0.99, 0.99
P_MATCHED = T_IC / (1 - math.sqrt(R_IC * R_OC)) ** 2  # circulating power, matched, 1 W in


@cache
def simulation():
    return Simulation(load(LAYOUT))


def point(dioptres):
    return simulation().evaluate({"D": dioptres})


def a_parameter(focal_length):
    return math.pi * W_TL**2 / (2 * abs(focal_length) * LAMBDA0)


def test_lens_sits_where_the_beam_has_the_table_size():
    assert point(0.01)["w_TL"] == pytest.approx(W_TL, rel=1e-12)


@pytest.mark.parametrize("dioptres", [0.001, 0.01, 0.05, 0.1, 0.2, 0.3])
def test_overlap_after_a_thin_lens_is_one_over_one_plus_a_squared(dioptres):
    r = point(dioptres)
    a = a_parameter(1 / dioptres)
    overlap = 1 / (1 + a**2)
    assert 1 - r["MM"] == pytest.approx(overlap, abs=1e-12)
    assert r["MMy"] == pytest.approx(r["MM"], abs=1e-15)  # round beam
    assert abs(r["c00"]) ** 2 / P_MATCHED == pytest.approx(overlap, abs=1e-12)


@pytest.mark.parametrize("dioptres", [0.001, 0.003, 0.01, 0.03])
def test_eq_lens_overlap_focal_with_its_remainder(dioptres):
    """|I|^2 = 1 - a^2 + O(a^4): the remainder is a^4/(1 + a^2), between 0 and a^4."""
    a = a_parameter(1 / dioptres)
    overlap = 1 - point(dioptres)["MM"]
    remainder = overlap - (1 - a**2)
    assert remainder == pytest.approx(a**4 / (1 + a**2), abs=1e-12)
    assert 0 < remainder <= a**4


def test_the_papers_actuation_range():
    """f = -10 m at w = 3572 um leaves 22.0 % overlap, not "slightly below 10 %"; that
    needs f = -6.3 m (a = 3) at this beam size."""
    assert 1 - point(0.1)["MM"] == pytest.approx(0.2199, abs=5e-5)
    f_ten_percent = math.pi * W_TL**2 / (2 * 3 * LAMBDA0)
    assert f_ten_percent == pytest.approx(6.28, abs=0.01)
    assert 1 - point(1 / f_ten_percent)["MM"] == pytest.approx(0.1, abs=1e-12)
