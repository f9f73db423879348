"""The graph trace: sources, trace order, symmetric and asymmetric modes, basis changes,
per-direction Gouy phases and the trace errors."""

from __future__ import annotations

import dataclasses
import math

import pytest
import trace_layouts as tl

from modesim.errors import ModesimError
from modesim.optics import abcd
from modesim.optics.gaussian import mismatch, q_from_w0_z
from modesim.trace.tracer import trace_beam, trace_order

LAM = 1064e-9
RTOL = 1e-12


def fp_with_gauss(symmetric=True, gauss_priority=0.0):
    q = q_from_w0_z(0.8e-3, -0.4, LAM)
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "ITM.p1", 0.6),
            tl.mirror("ITM", R=0.99, T=0.01, Rc=-2.5),
            tl.space("sc", "ITM.p2", "ETM.p1", 1.0),
            tl.mirror("ETM", R=0.999, T=0.001, Rc=2.5),
        ],
        gausses=[tl.gauss("gin", "L0.p1.o", q, priority=gauss_priority)],
        cavities=[tl.cavity("FP", "ITM.p2.o")],
        symmetric=symmetric,
    )


def test_trace_order_priority_then_name():
    m = tl.build(
        [tl.laser("L0"), tl.space("s", "L0.p1", "n.p1", 1.0), tl.nothing("n")],
        gausses=[
            tl.gauss("zeta", "L0.p1.o", 1j),
            tl.gauss("alpha", "n.p1.i", 1j, priority=-1),
            tl.gauss("beta", "n.p2.o", 1j, priority=3),
        ],
    )
    assert trace_order(m) == ("beta", "zeta", "alpha")


def test_gauss_only_line_matches_closed_form():
    """laser -> 1 m -> lens f -> 2 m: q at every node from the ABCD law, and the
    backward nodes carry -conj(q) (symmetric trace)."""
    q0 = q_from_w0_z(0.5e-3, 0.0, LAM)
    f = 0.8
    m = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "f1.p1", 1.0),
            tl.lens("f1", f),
            tl.space("s1", "f1.p2", "end.p1", 2.0),
            tl.nothing("end"),
        ],
        gausses=[tl.gauss("g0", "L0.p1.o", q0)],
    )
    t = trace_beam(m)
    q1 = q0 + 1.0
    q2 = 1 / (1 / q1 - 1 / f)
    q3 = q2 + 2.0
    for node, q in (("L0.p1.o", q0), ("f1.p1.i", q1), ("f1.p2.o", q2), ("end.p1.i", q3)):
        assert t.qx[node] == pytest.approx(q, rel=RTOL)
        assert t.qy[node] == pytest.approx(q, rel=RTOL)
        back = node[:-1] + ("i" if node.endswith("o") else "o")
        assert t.qx[back] == pytest.approx(-q.conjugate(), rel=RTOL)
    assert set(t.source.values()) == {"g0"}
    assert t.mismatched() == ()


def test_symmetric_cavity_and_gauss_sources():
    """Symmetric mode: the cavity sets its round trip and ETM's far side; the gauss sets
    the input side including ITM.p1.o (reversed), as FINESSE 3 plants it."""
    t = trace_beam(fp_with_gauss())
    assert t.order == ("FP", "gin")
    for n in ("ITM.p2.o", "ETM.p1.i", "ETM.p1.o", "ITM.p2.i", "ETM.p2.o", "ETM.p2.i"):
        assert t.source[n] == "FP"
    for n in ("L0.p1.o", "L0.p1.i", "ITM.p1.i", "ITM.p1.o"):
        assert t.source[n] == "gin"
    assert t.qx["ITM.p1.o"] == pytest.approx(-t.qx["ITM.p1.i"].conjugate(), rel=RTOL)
    # The gauss meets the eigenmode at ITM: basis changes where the gauss enters the
    # cavity, where the cavity leaks out, and in the reflection off ITM's convex back.
    changed = {(b.edge.source, b.edge.target) for b in t.mismatched()}
    assert changed == {
        ("ITM.p1.i", "ITM.p2.o"),
        ("ITM.p2.i", "ITM.p1.o"),
        ("ITM.p1.i", "ITM.p1.o"),
    }


def test_asymmetric_mode_keeps_gauss_forward_and_eigenmode_backward():
    """The forward input beam keeps the gauss basis; the cavity and the beam it sends
    back towards the laser carry the eigenmode (transmitted out through ITM)."""
    t = trace_beam(fp_with_gauss(symmetric=False))
    cav = t.cavities["FP"]
    assert t.source["ITM.p1.i"] == "gin"
    assert t.source["ITM.p1.o"] == "FP"
    assert t.source["L0.p1.i"] == "FP"
    e = t.network.edge("ITM.p2.i", "ITM.p1.o")
    q_back = abcd.propagate_q(e.abcd_x, -cav.q_x.conjugate())
    assert t.qx["ITM.p1.o"] == pytest.approx(q_back, rel=RTOL)
    assert t.qx["ITM.p2.i"] == pytest.approx(-cav.q_x.conjugate(), rel=RTOL)
    # Not the reverse of the forward beam any more:
    assert abs(t.qx["L0.p1.i"] + t.qx["L0.p1.o"].conjugate()) > 1e-3
    changed = {(b.edge.source, b.edge.target) for b in t.mismatched()}
    assert ("ITM.p1.i", "ITM.p2.o") in changed  # gauss -> eigenmode into the cavity
    assert ("ITM.p1.i", "ITM.p1.o") in changed  # gauss reflected -> eigenmode basis
    assert ("ITM.p2.i", "ITM.p1.o") not in changed  # leakage is already in its basis


def test_backward_beam_gets_its_own_gouy_phase_in_asymmetric_mode():
    """Space s0: forward Gouy phase from the gauss beam, backward from the cavity's
    leaked beam, each arctan(z2/zR) - arctan(z1/zR) of its own q (paper eq. 6)."""
    t = trace_beam(fp_with_gauss(symmetric=False))
    fwd = t.space_gouy[("L0.p1.o", "ITM.p1.i")][0]
    bwd = t.space_gouy[("ITM.p1.o", "L0.p1.i")][0]
    qf, qb = t.qx["L0.p1.o"], t.qx["ITM.p1.o"]
    L = 0.6
    assert fwd == pytest.approx(
        math.atan((qf.real + L) / qf.imag) - math.atan(qf.real / qf.imag), rel=RTOL
    )
    assert bwd == pytest.approx(
        math.atan((qb.real + L) / qb.imag) - math.atan(qb.real / qb.imag), rel=RTOL
    )
    assert abs(fwd - bwd) > 1e-3
    sym = trace_beam(fp_with_gauss())
    f2 = sym.space_gouy[("L0.p1.o", "ITM.p1.i")]
    b2 = sym.space_gouy[("ITM.p1.o", "L0.p1.i")]
    assert f2 == pytest.approx(b2, rel=RTOL)


def test_higher_priority_gauss_reflects_its_own_beam_in_asymmetric_mode():
    t = trace_beam(fp_with_gauss(symmetric=False, gauss_priority=1.0))
    assert t.order == ("gin", "FP")
    assert t.source["ITM.p1.o"] == "gin"
    assert t.source["ITM.p2.o"] == "FP"  # the round trip always carries the eigenmode


def test_asymmetric_gauss_without_reflection_back():
    """A gauss in mid-line whose opposite node no beam reaches: the backward tree starts
    from -conj(q) there (FINESSE 3.0.2 raises a KeyError)."""
    q = q_from_w0_z(1e-3, 0.0, LAM)
    m = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "f1.p1", 1.0),
            tl.lens("f1", 2.0),
            tl.space("s1", "f1.p2", "n1.p1", 1.0),
            tl.nothing("n1"),
        ],
        gausses=[tl.gauss("g1", "f1.p2.o", q)],
        symmetric=False,
    )
    t = trace_beam(m)
    assert t.qx["f1.p2.i"] == pytest.approx(-q.conjugate(), rel=RTOL)
    assert t.qx["L0.p1.i"] == pytest.approx(1 / (1 / (-q.conjugate()) - 0.5) + 1.0, rel=RTOL)


def test_basis_change_reports_the_propagated_q():
    t = trace_beam(fp_with_gauss())
    b = t.basis_change(t.network.edge("ITM.p1.i", "ITM.p2.o"))
    e = b.edge
    assert b.qx_prop == pytest.approx(abcd.propagate_q(e.abcd_x, t.qx["ITM.p1.i"]), rel=RTOL)
    assert b.qx_out == t.qx["ITM.p2.o"] == t.cavities["FP"].q_x
    assert b.mismatch_x == pytest.approx(mismatch(b.qx_prop, b.qx_out), rel=RTOL)


def test_trace_errors():
    base = fp_with_gauss()
    inside = dataclasses.replace(
        base, gauss=tl.frozen_map({"gbad": tl.gauss("gbad", "ETM.p1.i", 1j)})
    )
    with pytest.raises(ModesimError, match="inside a cavity"):
        trace_beam(inside)
    two = tl.build(
        [tl.laser("L0"), tl.space("s", "L0.p1", "n.p1", 1.0), tl.nothing("n")],
        gausses=[tl.gauss("a", "L0.p1.o", 1j), tl.gauss("b", "n.p1.i", 2j)],
    )
    with pytest.raises(ModesimError, match="other end of a space"):
        trace_beam(two)
    nothing_to_trace = dataclasses.replace(base, gauss=tl.frozen_map(), cavities=tl.frozen_map())
    with pytest.raises(ModesimError, match="no gauss and no cavity"):
        trace_beam(nothing_to_trace)
    island = tl.build(
        [tl.laser("L0"), tl.space("s", "L0.p1", "n.p1", 1.0), tl.nothing("n"), tl.nothing("far")],
        gausses=[tl.gauss("a", "L0.p1.o", 1j)],
    )
    with pytest.raises(ModesimError, match=r"cannot reach these nodes: far\.p1"):
        trace_beam(island)
    tir = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "bs.p1", 1.0, nr=1.5),
            tl.beamsplitter("bs", alpha=60.0),
            tl.space("s1", "bs.p3", "n.p1", 1.0),
            tl.nothing("n"),
        ],
        gausses=[tl.gauss("a", "L0.p1.o", 1j)],
    )
    with pytest.raises(ModesimError, match="total internal reflection"):
        trace_beam(tir)
