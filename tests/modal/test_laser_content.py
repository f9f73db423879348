"""Laser mode content set with tem(...) (docs/conventions.md section 4)."""

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

LAYOUT = """
l L0 P=2 phase=20
{tem}
s s0 L0.p1 D.p1 L=0
nothing D
gauss g L0.p1.o w0=1m z=0
fd F D.p1.i f=0
pd P D.p1.i
"""


def amplitudes(tem: str, maxtem: int):
    sim = Simulation(parse(LAYOUT.format(tem=tem)), maxtem=maxtem)
    out = sim.evaluate()
    return {tuple(m): a for m, a in zip(sim.modes.tolist(), out["F"], strict=True)}, out["P"]


def test_relative_powers_and_phases():
    """factor is a relative power, the total is P; phases add to the laser's phase (at a
    waist the laser's own Gouy factor is 1)."""
    tem = "tem(L0, 1, 0, 2, 30)\ntem(L0, 0, 1, 3, 45)\ntem(L0, 1, 1, 4, 60)"
    a, p = amplitudes(tem, 2)
    assert p == pytest.approx(2.0, rel=1e-14)
    for nm, c, ph in (((0, 0), 1, 0), ((1, 0), 2, 30), ((0, 1), 3, 45), ((1, 1), 4, 60)):
        assert abs(a[nm]) == pytest.approx(np.sqrt(2 * c / 10), rel=1e-14)
        assert np.angle(a[nm], deg=True) == pytest.approx(20 + ph, abs=1e-12)


def test_pure_lg01_injection():
    """LG01 = (HG20 + HG02)/sqrt2 needs HG00's default content switched off."""
    a, p = amplitudes("tem(L0, 0, 0, 0)\ntem(L0, 2, 0, 1)\ntem(L0, 0, 2, 1)", 2)
    assert abs(a[(0, 0)]) == 0.0
    assert a[(2, 0)] == pytest.approx(a[(0, 2)], rel=1e-15)
    assert p == pytest.approx(2.0, rel=1e-14)


def test_content_in_unmodelled_modes_is_dropped_with_a_warning():
    """As FINESSE 3: P is shared among the modelled modes only."""
    with pytest.warns(UserWarning, match="HG40 is not modelled"):
        a, p = amplitudes("tem(L0, 4, 0, 1)\ntem(L0, 1, 1, 2)", 2)
    assert p == pytest.approx(2.0, rel=1e-14)
    assert abs(a[(0, 0)]) ** 2 == pytest.approx(2 / 3, rel=1e-14)
