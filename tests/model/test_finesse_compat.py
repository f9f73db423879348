"""The same layouts built by modesim and by FINESSE 3 give the same parameter
values, connections, automatic space names and gauss beam parameters
(skipped without finesse)."""

from __future__ import annotations

import math

import pytest

from modesim.api import parse

finesse = pytest.importorskip("finesse")
# A directory tests/vs_finesse on sys.path can pose as the package: require the real one.
pytest.importorskip("finesse.components")
pytestmark = [pytest.mark.finesse, pytest.mark.slow]

LAYOUTS = {
    "fabry-perot": """
        var Lc 3994.5
        l l1 P=2 f=1M phase=30
        mod eom 9.1M 0.2 order=1 mod_type=am
        mod eom2 45M 0.1 3
        m ITM T=0.014 L=37.5u Rc=-1934 phi=10
        m ETM T=5u R=1-ETM.T-ETM.L L=30u Rc=[2245, 2300] xbeta=1u
        link(l1, 1.5, eom, eom2, 2, ITM)
        s cav ITM.p2 ETM.p1 L=Lc
        lambda(1550n)
        gauss g1 ITM.p1.i w0=12m z=-1.5
        cav arm ITM.p2
    """,
    "telescope": """
        l laser
        lens f1 0.5
        lens f2 f=0.25
        alens cl1 fx=0.1
        alens cl2 0.2 fy=0.3
        m pick R=0.5 L=0.1
        link(laser, 1, f1, 0.75, f2, 0.3, cl1, 0.2, cl2, 0.1, pick)
        gauss g0 laser.p1.o w=1m Rc=-10
        gauss g2 f2.p1.i w0x=0.5m zx=0.1 w0y=0.7m zy=-0.2
    """,
    "beamsplitter": """
        l l1
        bs BS 0.5 0.45 0.05 15 45 [3, 4]
        m MX R=1 T=0
        m MY 0.99 0.01
        s sx BS.p3 MX.p1 L=2 nr=1.45
        s sy BS.p2 MY.p1 L=2.5
        link(l1, BS.p1)
        gauss g1 BS.p3.o zr=2 z=0.3
        gauss g2 MX.p1.i q=0.5+3j
        nothing n1
        dbs d1
        link(MY.p2, n1, d1)
    """,
}


def _build(text: str):
    ours = parse(text)
    theirs = finesse.Model()
    theirs.parse(text)
    return ours, theirs


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_component_parameters_match(name):
    ours, theirs = _build(LAYOUTS[name])
    assert ours.lambda0 == theirs.lambda0
    keys = {
        "laser": ("P", "f", "phase"),
        "modulator": ("f", "midx", "order", "phase"),
        "mirror": ("R", "T", "L", "phi", "Rcx", "Rcy", "xbeta", "ybeta"),
        "beamsplitter": ("R", "T", "L", "phi", "alpha", "Rcx", "Rcy", "xbeta", "ybeta"),
        "lens": ("f",),
        "alens": ("fx", "fy"),
        "space": ("L", "nr"),
    }
    for comp in ours.components.values():
        el = theirs.elements[comp.name]
        for key in keys.get(comp.kind, ()):
            mine, ref = comp.params[key], getattr(el, key).eval()
            assert mine == pytest.approx(float(ref), rel=1e-15, abs=1e-18), (comp.name, key)
        if comp.kind == "modulator":
            assert comp.params["mod_type"] == el.mod_type.value.name


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_connections_and_link_space_names_match(name):
    ours, theirs = _build(LAYOUTS[name])
    theirs_links = {
        s.name: (
            (s.portA.component.name, s.portA.name),
            (s.portB.component.name, s.portB.name),
        )
        for s in theirs.spaces
    }
    assert {lk.space: (lk.a, lk.b) for lk in ours.links} == theirs_links


@pytest.mark.parametrize("name", list(LAYOUTS))
def test_gauss_beam_parameters_match(name):
    ours, theirs = _build(LAYOUTS[name])
    assert ours.gauss, "layout without gauss"
    for g in ours.gauss.values():
        ref = theirs.elements[g.name]
        assert g.node == ref.node.full_name
        for mine, q in ((g.qx, ref.qx.q), (g.qy, ref.qy.q)):
            assert abs(mine - complex(q)) <= 1e-15 * abs(q)


def test_cavity_source_matches():
    ours, theirs = _build(LAYOUTS["fabry-perot"])
    assert ours.cavities["arm"].source == theirs.elements["arm"].source.full_name


def test_rc_completion_is_consistent_with_finesse_sign_convention():
    ours, theirs = _build(LAYOUTS["fabry-perot"])
    assert ours.components["ITM"].params["Rc"] == float(theirs.ITM.Rcx.value) == -1934
    assert math.isclose(ours.components["ETM"].params["R"], float(theirs.ETM.R.eval()))
