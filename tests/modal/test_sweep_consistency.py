"""Consistency of repeated and swept solves, and per-direction Gouy phases.

These guard against the FINESSE 3.0.2 pitfalls recorded in docs/conventions.md
section 9: a sweep of a `gauss` parameter must re-solve the fields (3.0.2 keeps the
first point's), a backward-travelling beam in its own basis must get its own Gouy phase
(3.0.2 reuses the forward beam's), and solving the same model twice must give
identical numbers.
"""

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

CAVITY = """
l L0 P=1
s s0 L0.p1 EOM.p1 L=0.1
mod EOM f=9M midx=0.3 order=1
s s1 EOM.p2 ITM.p1 L=0.5
m ITM R=0.99 T=0.01
s sc ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001 Rc=2
cav FP ITM.p2.o
gauss gin EOM.p2.o w0=0.6m z=-0.3
pd Pr ITM.p1.o
pd1 I ITM.p1.o f=9M phase=0
ad a20 ITM.p1.o f=0 n=2 m=0
"""


def test_gauss_sweep_resolves_every_point():
    """Each sweep point equals a fresh model with the gauss set to that value."""
    sim = Simulation(parse(CAVITY), maxtem=4)
    waists = [0.5e-3, 0.6e-3, 0.7e-3]
    swept = sim.compute([{"gin.w0x": w, "gin.w0y": w} for w in waists])
    for i, w in enumerate(waists):
        fresh = Simulation(parse(CAVITY.replace("w0=0.6m", f"w0={w}")), maxtem=4).evaluate()
        for name in ("Pr", "I", "a20"):
            assert swept[name][i] == pytest.approx(fresh[name], rel=1e-13, abs=1e-16)
    assert len(set(np.round(swept["Pr"], 12))) == 3  # the points really differ


def test_solving_twice_gives_identical_numbers():
    sim = Simulation(parse(CAVITY), maxtem=6)
    pts = [{"gin.zx": z, "gin.zy": z} for z in (-0.4, -0.3, -0.2)]
    first = sim.compute(pts)
    second = sim.compute(pts)
    other = Simulation(parse(CAVITY), maxtem=6).compute(pts)
    for name in first:
        assert np.array_equal(first[name], second[name], equal_nan=True)
        assert np.array_equal(first[name], other[name], equal_nan=True)


ASYM = """
l L0 P=1
s s0 L0.p1 ITM.p1 L=0.5
m ITM R=0.99 T=0.01
s sc ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001 Rc=2
cav FP ITM.p2.o
gauss gin L0.p1.o w0=0.62m z=-0.45
{config}
fd back_start ITM.p1.o f=0
fd back_end L0.p1.i f=0
"""


def _gouy(q: complex) -> float:
    return float(np.arctan2(q.real, q.imag))


@pytest.mark.parametrize("symmetric", [True, False])
def test_backward_beam_gets_its_own_gouy_phase(symmetric):
    """Along s0 travelled backwards, HG20 advances on HG00 by 2 (psi(q2) - psi(q1)) of
    the backward beam's own q (in asymmetric mode it differs from the forward beam's)."""
    config = "" if symmetric else "trace_config(symmetric=false)"
    sim = Simulation(parse(ASYM.format(config=config)), maxtem=2)
    st = sim.state()
    q1 = st.trace.qx["ITM.p1.o"]
    q2 = st.trace.qx["L0.p1.i"]
    assert q2 == pytest.approx(q1 + 0.5, rel=1e-14)
    fwd1, fwd2 = st.trace.qx["L0.p1.o"], st.trace.qx["ITM.p1.i"]
    if not symmetric:
        # The two directions really carry different beams here.
        assert abs((_gouy(q2) - _gouy(q1)) - (_gouy(fwd2) - _gouy(fwd1))) > 1e-3
    out = sim.evaluate()
    idx = {tuple(m): i for i, m in enumerate(sim.modes)}
    r_start = out["back_start"][idx[(2, 0)]] / out["back_start"][idx[(0, 0)]]
    r_end = out["back_end"][idx[(2, 0)]] / out["back_end"][idx[(0, 0)]]
    advance = np.angle(r_end / r_start)
    expected = 2 * (_gouy(q2) - _gouy(q1))
    assert advance == pytest.approx(np.angle(np.exp(1j * expected)), abs=1e-12)
