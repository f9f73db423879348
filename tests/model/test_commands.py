"""Commands: modes, tem, xaxis/x2axis/x3axis, noxaxis, trace_config, lambda."""

from __future__ import annotations

import pytest

from modesim.api import parse
from modesim.model.core import Analysis, ModeSelection, SweepAxis, TemSpec

BASE = "l l1\nm m1 R=0.9 T=0.1\ns s1 l1.p1 m1.p1 L=1\nvar x 2\n"


def model(extra: str):
    return parse(BASE + extra + "\n")


@pytest.mark.parametrize(
    ("cmd", "selection"),
    [
        ("", ModeSelection()),
        ("modes(off)", ModeSelection("off")),
        ("modes('off')", ModeSelection("off")),
        ("modes(maxtem=3)", ModeSelection("maxtem", 3)),
        ("modes(maxtem=x+1)", ModeSelection("maxtem", 3)),
        ("modes(even, 4)", ModeSelection("even", 4)),
        ("modes(odd, maxtem=3)", ModeSelection("odd", 3)),
        ("modes(x, 5)", ModeSelection("x", 5)),
        ("modes(modes=y, maxtem=2)", ModeSelection("y", 2)),
        ("modes([[0, 0], [1, 0], [0, 1]])", ModeSelection("list", 0, ((0, 0), (1, 0), (0, 1)))),
        ("modes(maxtem=0)", ModeSelection("maxtem", 0)),
        ("modes(maxtem=100)", ModeSelection("maxtem", 100)),
    ],
)
def test_mode_selection(cmd, selection):
    assert model(cmd).modes == selection


def test_mode_include_and_remove_as_pairs_strings_and_lists():
    sel = model("modes(maxtem=2, include=[[3, 0], '04'], remove='11')").modes
    assert sel == ModeSelection("maxtem", 2, (), ((3, 0), (0, 4)), ((1, 1),))
    sel = model("modes(even, 2, include=[5, 1])").modes
    assert sel.include == ((5, 1),)


def test_tem_laser_mode_content():
    m = model("tem(l1, 0, 0, 0.5)\ntem(l1, 1, 0, 0.5, phase=90)\ntem(laser=l1, n=2, m=x, factor=1)")
    assert m.tem == (
        TemSpec("l1", 0, 0, 0.5, 0.0),
        TemSpec("l1", 1, 0, 0.5, 90.0),
        TemSpec("l1", 2, 2, 1.0, 0.0),
    )


def test_xaxis():
    a = model("xaxis(m1.phi, lin, -10, 10, 100)").analysis
    assert a.kind == "xaxis"
    (axis,) = a.axes
    assert (axis.target, axis.scale, axis.start, axis.stop, axis.steps, axis.relative) == (
        "m1.phi", "lin", -10.0, 10.0, 100, False,
    )  # fmt: skip
    assert (axis.pos.line, axis.pos.column) == (5, 7)


def test_xaxis_on_a_var_alias_and_relative():
    a = model("xaxis(x, log, 1, 100, 10, relative=true)").analysis
    assert a.axes[0] == SweepAxis("x", "log", 1.0, 100.0, 10, True, a.axes[0].pos)
    b = model("xaxis(&x, lin, 0, 1, 1)").analysis
    assert b.axes[0].target == "x"


def test_xaxis_on_derived_and_detector_parameters():
    assert model("xaxis(m1.Rcx, lin, 1, 2, 3)").analysis.axes[0].target == "m1.Rcx"
    m = model("pd1 P1 m1.p1.o 10M 0\nxaxis(P1.phase, lin, 0, 180, 4)")
    assert m.analysis.axes[0].target == "P1.phase"


def test_x2axis_and_x3axis():
    a = model("x2axis(m1.phi, lin, 0, 1, 2, s1.L, log, 1, 10, 3)").analysis
    assert a.kind == "x2axis" and [ax.target for ax in a.axes] == ["m1.phi", "s1.L"]
    assert [ax.scale for ax in a.axes] == ["lin", "log"]
    b = model("x3axis(m1.phi, lin, 0, 1, 2, s1.L, lin, 1, 2, 3, l1.P, lin, 1, 2, 1)").analysis
    assert b.kind == "x3axis" and [ax.steps for ax in b.axes] == [2, 3, 1]


def test_noxaxis_and_default_analysis():
    assert model("").analysis == Analysis()
    assert model("noxaxis()").analysis == Analysis("noxaxis")


def test_trace_config():
    assert model("").symmetric_trace is True
    assert model("trace_config(symmetric=false)").symmetric_trace is False
    assert model("trace_config(true)").symmetric_trace is True
