"""What a sweep re-solves: only what a parameter change affects (issue 5 "Performance").

Simulation.stats counts the stages that actually ran; every cached result must equal a
fresh solve of the same point.
"""

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

LAYOUT = """
l L0 P=1
s s0 L0.p1 EOM.p1 L=0.1
mod EOM f=9M midx=0.3 order=1
s s1 EOM.p2 ITM.p1 L=0.5
m ITM R=0.99 T=0.01
s sc ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001 Rc=2
s sout ETM.p2 OUT.p1 L=1
lens OUT f=0.5
s s2 OUT.p2 D.p1 L=0.3
nothing D
cav FP ITM.p2.o
gauss gin EOM.p2.o w0=0.6m z=-0.3
pd1 I ITM.p1.o f=9M phase=0
ad a20 ITM.p1.o f=0 n=2 m=0
ad t20 D.p1.i f=0 n=2 m=0
"""


def fresh(overrides, maxtem=4):
    return Simulation(parse(LAYOUT), maxtem=maxtem).evaluate(overrides)


def test_demodulation_phase_sweep_is_post_processing():
    sim = Simulation(parse(LAYOUT), maxtem=4)
    phases = [0.0, 30.0, 60.0, 90.0]
    out = sim.compute([{"I.phase": p} for p in phases])
    assert sim.stats["solves"] == 1
    assert sim.stats["traces"] == 1
    for i, p in enumerate(phases):
        assert out["I"][i] == pytest.approx(fresh({"I.phase": p})["I"], rel=1e-14, abs=1e-18)


def test_parameter_after_the_cavity_does_not_refactor_it():
    sim = Simulation(parse(LAYOUT), maxtem=4)
    focal = [0.3, 0.5, 0.7, 0.9]
    out = sim.compute([{"OUT.f": f} for f in focal])
    # The cavity blocks (carrier and two sidebands) are factorised at the first point only.
    assert sim.stats["factorisations"] == 3
    assert sim.stats["solves"] == len(focal)
    for i, f in enumerate(focal):
        ref = fresh({"OUT.f": f})
        assert out["t20"][i] == pytest.approx(ref["t20"], rel=1e-13, abs=1e-16)
        assert out["I"][i] == pytest.approx(ref["I"], rel=1e-13, abs=1e-18)
    assert len({complex(v) for v in np.round(out["t20"], 12)}) == len(focal)


def test_cavity_tuning_keeps_the_trace_and_is_solved_in_one_batch():
    """A tuning changes only scalar amplitudes: one trace, one batched solve for all
    points, each equal to a fresh solve of that point."""
    sim = Simulation(parse(LAYOUT), maxtem=4)
    phis = [0.0, 0.01, 0.02, -3.0, 45.0]
    out = sim.compute([{"ETM.phi": p} for p in phis])
    assert sim.stats["traces"] == 1
    assert sim.stats["solves"] == 1
    for i, phi in enumerate(phis):
        ref = fresh({"ETM.phi": phi})
        for name in ("I", "a20", "t20"):
            assert out[name][i] == pytest.approx(ref[name], rel=1e-12, abs=1e-17)
