"""Beam trace against FINESSE 3: qx, qy at every node to 1e-10 (relative to |q|).

The same layouts are built as modesim Models (tests/trace/trace_layouts.py) and written
out as KatScript for FINESSE 3, so the comparison does not depend on modesim's parser.
Skipped when finesse is not importable; see the README (Running the FINESSE cross-checks).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "trace"))

import trace_layouts as tl

from modesim.trace.tracer import trace_beam

finesse = pytest.importorskip("finesse")
pytestmark = pytest.mark.finesse

RTOL = 1e-10


def _num(x: float) -> str:
    return "inf" if math.isinf(x) and x > 0 else ("-inf" if math.isinf(x) else repr(float(x)))


def _cplx(q: complex) -> str:
    return f"({q.real!r}{q.imag:+.17g}j)"


def to_kat(model) -> str:
    """KatScript for FINESSE 3 describing the same layout as ``model``."""
    lines = []
    for c in model.components.values():
        p = c.params
        if c.kind == "laser":
            lines.append(f"l {c.name} P={p['P']}")
        elif c.kind == "modulator":
            lines.append(f"mod {c.name} f={p['f']} midx={p['midx']}")
        elif c.kind == "nothing":
            lines.append(f"nothing {c.name}")
        elif c.kind == "dbs":
            lines.append(f"dbs {c.name}")
        elif c.kind == "lens":
            lines.append(f"lens {c.name} f={_num(p['f'])}")
        elif c.kind == "alens":
            lines.append(f"alens {c.name} fx={_num(p['fx'])} fy={_num(p['fy'])}")
        elif c.kind in ("mirror", "beamsplitter"):
            kw = "m" if c.kind == "mirror" else "bs"
            rc = f"[{_num(p['Rcx'])}, {_num(p['Rcy'])}]"
            extra = f" alpha={p['alpha']}" if c.kind == "beamsplitter" else ""
            lines.append(f"{kw} {c.name} R={p['R']} T={p['T']} Rc={rc}{extra}")
        elif c.kind == "space":
            lines.append(f"s {c.name} {p['portA']} {p['portB']} L={p['L']} nr={p['nr']}")
    for g in model.gauss.values():
        lines.append(
            f"gauss {g.name} {g.node} qx={_cplx(g.qx)} qy={_cplx(g.qy)} priority={g.priority}"
        )
    for cav in model.cavities.values():
        via = f" via={cav.via}" if cav.via else ""
        lines.append(f"cav {cav.name} {cav.source}{via} priority={cav.priority}")
    lines.append(f"lambda({model.lambda0})")
    return "\n".join(lines)


def finesse_trace(model):
    k = finesse.Model()
    k.parse(to_kat(model))
    t = k.beam_trace(symmetric=model.symmetric_trace)
    return {n.full_name: (complex(qx.q), complex(qy.q)) for n, (qx, qy) in t.data.items()}


def assert_same_trace(model):
    ours = trace_beam(model)
    ref = finesse_trace(model)
    assert set(ref) == set(ours.nodes)
    for node, (fx, fy) in ref.items():
        for mine, theirs, plane in ((ours.qx[node], fx, "x"), (ours.qy[node], fy, "y")):
            assert abs(mine - theirs) <= RTOL * abs(theirs), (node, plane, mine, theirs)
    return ours, ref


def q0(w0, z=0.0, lam=1064e-9, nr=1.0):
    return complex(z + 1j * math.pi * w0 * w0 * nr / lam)


# ------------------------------------------------------------------- layouts
def fabry_perot():
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "eom.p1", 0.2),
            tl.modulator("eom"),
            tl.space("s1", "eom.p2", "ITM.p1", 0.5),
            tl.mirror("ITM", R=0.99, T=0.01, Rc=-2.5),
            tl.space("sc", "ITM.p2", "ETM.p1", 1.0),
            tl.mirror("ETM", R=0.99, T=0.01, Rc=2.5),
            tl.space("s2", "ETM.p2", "out.p1", 0.3),
            tl.nothing("out"),
        ],
        cavities=[tl.cavity("FP", "ITM.p2.o")],
    )


def hemispherical_with_gauss():
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "bs1.p1", 0.3),
            tl.beamsplitter("bs1", R=0.5, T=0.5, alpha=0.0),
            tl.space("s1", "bs1.p3", "M1.p1", 0.4),
            tl.mirror("M1", R=0.9, T=0.1),
            tl.space("sc", "M1.p2", "M2.p1", 0.5, nr=1.0),
            tl.mirror("M2", R=0.999, T=0.001, Rc=1.0),
            tl.space("s2", "bs1.p2", "pd.p1", 0.2),
            tl.nothing("pd"),
        ],
        gausses=[tl.gauss("gin", "L0.p1.o", q0(4e-4, -0.5))],
        cavities=[tl.cavity("cav", "M1.p2.o")],
    )


def curved_bs_45():
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "BS.p1", 1.0),
            tl.beamsplitter("BS", R=0.5, T=0.5, alpha=45.0, Rc=(3.0, 5.0)),
            tl.space("s1", "BS.p2", "n2.p1", 0.7),
            tl.nothing("n2"),
            tl.space("s2", "BS.p3", "n3.p1", 0.9, nr=1.45),
            tl.nothing("n3"),
            tl.space("s3", "BS.p4", "n4.p1", 0.2, nr=1.45),
            tl.nothing("n4"),
        ],
        gausses=[tl.gauss("gin", "L0.p1.o", q0(1e-3, -0.3), q0(0.8e-3, 0.2))],
    )


def telescope_alens():
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "L1.p1", 0.78),
            tl.lens("L1", -0.574),
            tl.space("s1", "L1.p2", "CL1.p1", 0.5),
            tl.alens("CL1", fx=0.1, fy=math.inf),
            tl.space("s2", "CL1.p2", "CL2.p1", 0.1414),
            tl.alens("CL2", fx=0.1, fy=math.inf),
            tl.space("s3", "CL2.p2", "QPD.p1", 0.7),
            tl.nothing("QPD"),
        ],
        gausses=[tl.gauss("gin", "L0.p1.o", q0(371e-6))],
    )


def coupled_cavities(p1=0.0, p2=0.0):
    """PRM-ITM-ETM: two cavities side by side, linked by ITM transmission and a gauss
    beam from the laser that cuts the PRC's external tree."""
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "PRM.p1", 0.5),
            tl.mirror("PRM", R=0.95, T=0.05, Rc=-5.0),
            tl.space("sprc", "PRM.p2", "ITM.p1", 3.0),
            tl.mirror("ITM", R=0.99, T=0.01, Rc=-4.0),
            tl.space("sarm", "ITM.p2", "ETM.p1", 3.5),
            tl.mirror("ETM", R=0.999, T=0.001, Rc=4.0),
        ],
        gausses=[tl.gauss("gin", "L0.p1.o", q0(1e-3, -1.0))],
        cavities=[
            tl.cavity("ARM", "ITM.p2.o", priority=p1),
            tl.cavity("PRC", "PRM.p2.o", via="ITM.p1.i", priority=p2),
        ],
    )


def overlapping_cavities(pa=0.0, pb=0.0):
    """M1-M2-M3 in line: cavity A is M1-M2, cavity B is M1-M3 through M2 (via M3). The two
    round trips share M1.p2.o, M2.p1.i, M2.p1.o and M1.p2.i, so the trace order decides
    which eigenmode those nodes carry."""
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "M1.p1", 0.4),
            tl.mirror("M1", R=0.9, T=0.1),
            tl.space("s12", "M1.p2", "M2.p1", 1.0),
            tl.mirror("M2", R=0.5, T=0.5, Rc=2.0),
            tl.space("s23", "M2.p2", "M3.p1", 1.5),
            tl.mirror("M3", R=0.99, T=0.01, Rc=5.0),
        ],
        cavities=[
            tl.cavity("A", "M1.p2.o", priority=pa),
            tl.cavity("B", "M1.p2.o", via="M3.p1.i", priority=pb),
        ],
    )


def ring_cavity():
    """A triangular ring (three reflections, odd in the x plane) with a curved top mirror
    at 45 deg: astigmatic eigenmode and FINESSE 3's sign flip of the x reflections."""
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "M1.p4", 0.5),
            tl.beamsplitter("M1", R=0.99, T=0.01, alpha=22.5),
            tl.space("s12", "M1.p2", "M2.p1", 1.0),
            tl.beamsplitter("M2", R=0.999, T=0.001, alpha=45.0, Rc=4.0),
            tl.space("s23", "M2.p2", "M3.p1", 1.0),
            tl.beamsplitter("M3", R=0.99, T=0.01, alpha=22.5),
            tl.space("s31", "M3.p2", "M1.p1", 0.8),
        ],
        cavities=[tl.cavity("RING", "M1.p2.o")],
    )


LAYOUTS = {
    "fabry_perot": fabry_perot,
    "hemispherical_with_gauss": hemispherical_with_gauss,
    "curved_bs_45": curved_bs_45,
    "telescope_alens": telescope_alens,
    "coupled_cavities": coupled_cavities,
    "coupled_cavities_prc_first": lambda: coupled_cavities(0.0, 5.0),
    "overlapping_cavities": overlapping_cavities,
    "ring_cavity": ring_cavity,
    "overlapping_cavities_b_first": lambda: overlapping_cavities(0.0, 5.0),
}


@pytest.mark.parametrize("name", sorted(LAYOUTS))
def test_symmetric_trace_matches_finesse(name):
    assert_same_trace(LAYOUTS[name]())


def test_trace_order_decides_shared_cavity_nodes():
    """Swapping the priorities changes which eigenmode the shared ITM nodes carry, in
    modesim as in FINESSE 3."""
    a, _ = assert_same_trace(overlapping_cavities(0.0, 0.0))
    b, _ = assert_same_trace(overlapping_cavities(0.0, 5.0))
    assert (a.source["M2.p1.i"], b.source["M2.p1.i"]) == ("A", "B")
    assert abs(a.qx["M2.p1.i"] - b.qx["M2.p1.i"]) > 1e-3 * abs(a.qx["M2.p1.i"])


#: Layouts where modesim's asymmetric trace equals FINESSE 3's (no gauss beam whose
#: opposite node a cavity reaches first; see modesim.trace.tracer).
ASYMMETRIC_SAME = [
    "curved_bs_45",
    "fabry_perot",
    "hemispherical_with_gauss",
    "overlapping_cavities",
    "ring_cavity",
    "telescope_alens",
]


@pytest.mark.parametrize("name", ASYMMETRIC_SAME)
def test_asymmetric_trace_matches_finesse(name):
    assert_same_trace(dataclasses.replace(LAYOUTS[name](), symmetric_trace=False))


def test_asymmetric_reflected_beam_keeps_the_eigenmode_unlike_finesse():
    """The one deliberate difference: FINESSE 3.0.2 lets the gauss beam also take the
    beam the PRC sends back out through PRM; modesim keeps it in the PRC eigenmode."""
    model = dataclasses.replace(coupled_cavities(), symmetric_trace=False)
    ours = trace_beam(model)
    ref = finesse_trace(model)
    assert ours.source["PRM.p1.o"] == "PRC"
    e = ours.network.edge("PRM.p2.i", "PRM.p1.o")
    assert ours.qx["PRM.p1.o"] == pytest.approx(ours.propagate(e)[0], rel=RTOL)
    assert abs(ours.qx["PRM.p1.o"] - ref["PRM.p1.o"][0]) > 1e-3
    for node in ("L0.p1.o", "PRM.p1.i", "PRM.p2.o", "ITM.p2.o", "ETM.p1.i"):
        assert ours.qx[node] == pytest.approx(ref[node][0], rel=RTOL)


@pytest.mark.parametrize("make", [coupled_cavities, ring_cavity, overlapping_cavities])
def test_cavity_properties_match_finesse(make):
    model = make()
    ours = trace_beam(model).cavities
    k = finesse.Model()
    k.parse(to_kat(model))
    for name, cp in ours.items():
        c = k.elements[name]
        assert cp.fsr == pytest.approx(c.FSR, rel=1e-12)
        assert cp.finesse == pytest.approx(c.finesse, rel=1e-12)
        assert cp.loss == pytest.approx(c.loss, rel=1e-12)
        assert cp.g_x == pytest.approx(c.gx, rel=1e-12)
        assert cp.g_y == pytest.approx(c.gy, rel=1e-12)
        assert cp.gouy_x == pytest.approx(c.gouy_x, rel=1e-12)
        assert cp.gouy_y == pytest.approx(c.gouy_y, rel=1e-12)
        assert cp.modesep_x == pytest.approx(c.mode_separation_x, rel=1e-12)
        assert cp.w0_x == pytest.approx(c.w0x, rel=1e-10)
        assert cp.waist_z_x == pytest.approx(c.waistpos_x, rel=1e-10)
        np.testing.assert_allclose(cp.abcd_x, c.ABCDx, rtol=1e-12, atol=1e-14)


def test_trace_only_detectors_match_finesse():
    """bp, cp, gouy and mmd outputs (definitions and units) on the hemispherical cavity
    with a mismatched gauss input."""
    from modesim.detectors.beam_properties import compute
    from modesim.model.core import Detector, frozen_map

    model = hemispherical_with_gauss()
    specs = {
        "bpw": ("bp", "bs1.p3.o w x", {"node": "bs1.p3.o", "prop": "w"}),
        "bpz": ("bp", "M1.p1.i z y", {"node": "M1.p1.i", "prop": "z", "direction": "y"}),
        "bpg": ("bp", "M1.p1.i gouy x", {"node": "M1.p1.i", "prop": "gouy"}),
        "bprc": ("bp", "bs1.p3.o rc x", {"node": "bs1.p3.o", "prop": "rc"}),
        "bpdiv": ("bp", "M1.p1.i div x", {"node": "M1.p1.i", "prop": "div"}),
        "bpq": ("bp", "M2.p1.i q x", {"node": "M2.p1.i", "prop": "q"}),
        "cpf": ("cp", "cav finesse", {"cavity": "cav", "prop": "finesse"}),
        "cpg": ("cp", "cav gouy x", {"cavity": "cav", "prop": "gouy"}),
        "cpms": ("cp", "cav modesep y", {"cavity": "cav", "prop": "modesep", "direction": "y"}),
        "cpw0": ("cp", "cav w0 x", {"cavity": "cav", "prop": "w0"}),
        "cpq": ("cp", "cav q x", {"cavity": "cav", "prop": "q"}),
        "gy": (
            "gouy",
            "from_node=L0.p1.o to_node=M2.p1.i direction=x",
            {"from_node": "L0.p1.o", "to_node": "M2.p1.i"},
        ),
        "mm": (
            "mmd",
            "M1.p1.i M1.p2.o direction=x percent=true",
            {"node1": "M1.p1.i", "node2": "M1.p2.o", "percent": True},
        ),
    }
    kat = to_kat(model) + "\n" + "\n".join(f"{k} {n} {a}" for n, (k, a, _) in specs.items())
    k = finesse.Model()
    k.parse(kat)
    out = k.run("noxaxis()")
    trace = trace_beam(model)
    for name, (kind, _, params) in specs.items():
        det = Detector(name, kind, params.get("node"), frozen_map(params))
        mine = compute(trace, model, det)
        theirs = out[name]
        ref = complex(theirs) if params.get("prop") == "q" else float(np.real(theirs))
        assert mine == pytest.approx(ref, rel=1e-10), name
