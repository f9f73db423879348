"""The paper's symmetric pi/2 mode converter: design formulas and the traced layout
(Delta psi_x - Delta psi_y = 90 deg between the lenses, qx = qy after the second lens)."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "trace"))

import trace_layouts as tl

from modesim.design import design_converter
from modesim.errors import ModesimError
from modesim.trace.tracer import trace_beam

RTOL = 1e-12


def test_design_relations_from_w0_and_from_f():
    mc = design_converter(w0=260e-6, lambda0=1064e-9)
    z0 = math.pi * 260e-6**2 / 1064e-9
    assert mc.zr == pytest.approx(z0, rel=RTOL)
    assert mc.f == pytest.approx(z0 / (1 + 1 / math.sqrt(2)), rel=RTOL)
    assert mc.d == pytest.approx(math.sqrt(2) * mc.f, rel=RTOL)
    back = design_converter(f=mc.f, lambda0=1064e-9)
    assert back.w0 == pytest.approx(260e-6, rel=RTOL)
    # tan(dpsi_x/2) tan(dpsi_y/2) = (d/2 zRx)(d/2 zRy) = 1
    assert (mc.d / (2 * mc.zr_focus)) * (mc.d / (2 * mc.zr)) == pytest.approx(1.0, rel=RTOL)
    assert mc.gouy_focus - mc.gouy_other == pytest.approx(math.pi / 2, rel=RTOL)


def test_paper_example_f_100mm():
    """Fig. ALLmodeconversions: f = 0.1 m, w0 = (f lambda (1 + 1/sqrt2)/pi)^(1/2)."""
    mc = design_converter(f=0.1)
    assert mc.w0 == pytest.approx(math.sqrt(0.1 * 1064e-9 * (1 + 2**-0.5) / math.pi), rel=RTOL)
    assert mc.d == pytest.approx(0.1414213562373095, rel=RTOL)


@pytest.mark.parametrize("axis", ["x", "y"])
def test_traced_converter_gives_90_degrees_and_equal_q(axis):
    mc = design_converter(w0=300e-6, axis=axis)
    fx, fy = (mc.f, math.inf) if axis == "x" else (math.inf, mc.f)
    m = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "CL1.p1", 0.25),
            tl.alens("CL1", fx, fy),
            tl.space("sMC", "CL1.p2", "CL2.p1", mc.d),
            tl.alens("CL2", fx, fy),
            tl.space("s2", "CL2.p2", "QPD.p1", 0.4),
            tl.nothing("QPD"),
        ],
        gausses=[tl.gauss("gMC", "CL1.p1.i", mc.q_first_lens)],
    )
    t = trace_beam(m)
    gx, gy = t.space_gouy[("CL1.p2.o", "CL2.p1.i")]
    focus, other = (gx, gy) if axis == "x" else (gy, gx)
    assert focus == pytest.approx(3 * math.pi / 4, rel=RTOL)
    assert other == pytest.approx(math.pi / 4, rel=RTOL)
    assert math.degrees(focus - other) == pytest.approx(90.0, rel=RTOL)
    for node in ("CL2.p2.o", "QPD.p1.i"):
        assert t.qx[node] == pytest.approx(t.qy[node], rel=RTOL)
    # ... and the beam after the converter is the input beam continued.
    assert t.qx["CL2.p2.o"] == pytest.approx(mc.q_first_lens + mc.d, rel=RTOL)


def test_layout_snippet_parses_and_traces():
    api = pytest.importorskip("modesim.api")
    mc = design_converter(f=0.1)
    text = "l L0 P=1\ns s0 L0.p1 CL1.p1 L=0.2\n" + mc.layout() + "\n"
    text += "s s2 CL2.p2 out.p1 L=0.3\nnothing out\n"
    t = trace_beam(api.parse(text))
    gx, gy = t.space_gouy[("CL1.p2.o", "CL2.p1.i")]
    assert math.degrees(gx - gy) == pytest.approx(90.0, rel=RTOL)
    assert t.qx["out.p1.i"] == pytest.approx(t.qy["out.p1.i"], rel=RTOL)


def test_bad_design_arguments():
    with pytest.raises(ModesimError, match="exactly one"):
        design_converter()
    with pytest.raises(ModesimError, match="exactly one"):
        design_converter(w0=1e-4, f=0.1)
    with pytest.raises(ModesimError, match="positive"):
        design_converter(f=-0.1)
