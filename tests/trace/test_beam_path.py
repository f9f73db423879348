"""Rows of the traced beam along a path (the form of Table 1 of the paper)."""

from __future__ import annotations

import math

import pytest
import trace_layouts as tl

from modesim.errors import ModesimError
from modesim.optics.gaussian import q_from_w0_z
from modesim.trace.path import beam_along_path, path_nodes
from modesim.trace.tracer import trace_beam

LAM = 1064e-9
RTOL = 1e-12


def telescope():
    q0 = q_from_w0_z(0.3e-3, 0.0, LAM)
    f1, f2 = 0.1, 0.3
    m = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "A.p1", f1),
            tl.lens("A", f1),
            tl.space("s1", "A.p2", "B.p1", f1 + f2),
            tl.lens("B", f2),
            tl.space("s2", "B.p2", "end.p1", f2),
            tl.nothing("end"),
        ],
        gausses=[tl.gauss("g0", "L0.p1.o", q0)],
    )
    return m, q0, f1, f2


def test_main_path_rows_of_a_4f_telescope():
    """From the laser: rows at L0, A, B, end; z accumulates the lengths; Gouy phase pi/2
    at B... (2f system) and pi at the end; the waist is magnified f2/f1."""
    m, q0, f1, f2 = telescope()
    t = trace_beam(m)
    rows = beam_along_path(t, path_nodes(m, t))
    assert [r.name for r in rows] == ["L0", "A", "B", "end"]
    assert [r.node for r in rows] == ["L0.p1.o", "A.p1.i", "B.p1.i", "end.p1.i"]
    assert rows[-1].z == pytest.approx(2 * (f1 + f2), rel=RTOL)
    zr = q0.imag
    assert rows[1].gouy_x == pytest.approx(math.degrees(math.atan(f1 / zr)), rel=RTOL)
    assert rows[-1].gouy_x == pytest.approx(180.0, rel=RTOL)
    assert rows[-1].gouy_y == pytest.approx(180.0, rel=RTOL)
    w0 = math.sqrt(LAM * zr / math.pi)
    assert rows[-1].wx == pytest.approx(w0 * f2 / f1, rel=RTOL)
    assert rows[0].rcx == math.inf
    js = rows[1].as_json()
    assert set(js) == {"name", "node", "z", "wx", "wy", "gouy_x", "gouy_y", "qx", "qy"}
    assert js["qx"] == [rows[1].qx.real, rows[1].qx.imag]


def test_path_between_given_nodes_goes_backwards_too():
    m, _, f1, f2 = telescope()
    t = trace_beam(m)
    rows = beam_along_path(t, path_nodes(m, t, "end.p1.o", "L0.p1.i"), include_end=True)
    assert [r.node for r in rows] == ["end.p1.o", "B.p2.i", "A.p2.i", "L0.p1.i"]
    assert rows[-1].gouy_x == pytest.approx(180.0, rel=RTOL)
    assert rows[-1].wx == pytest.approx(rows[0].wx * f1 / f2, rel=RTOL)


def test_main_path_goes_through_mirrors():
    m = tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "M.p1", 1.0),
            tl.mirror("M"),
            tl.space("s1", "M.p2", "n.p1", 1.0),
            tl.nothing("n"),
        ],
        gausses=[tl.gauss("g", "L0.p1.o", 1j)],
    )
    t = trace_beam(m)
    assert path_nodes(m, t) == ["L0.p1.o", "M.p1.i", "M.p2.o", "n.p1.i", "n.p2.o"]


def test_path_errors():
    m, *_ = telescope()
    t = trace_beam(m)
    with pytest.raises(ModesimError, match=r"no optical node 'A\.p9\.i'") as exc:
        path_nodes(m, t, "A.p9.i")
    assert exc.value.diagnostics[0].suggestion
    with pytest.raises(ModesimError, match=r"no optical path from A\.p2\.o to A\.p1\.i"):
        path_nodes(m, t, "A.p2.o", "A.p1.i")
    assert path_nodes(m, t, "A.p2", "end.p1")[0] == "A.p2.o"
