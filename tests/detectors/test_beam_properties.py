"""Trace-only detectors bp, gouy, mmd and cp against closed forms."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "trace"))

import trace_layouts as tl

from modesim.constants import C_LIGHT
from modesim.detectors.beam_properties import compute, output_units
from modesim.errors import ModesimError
from modesim.model.core import Detector, frozen_map
from modesim.trace.tracer import trace_beam

LAM = 1064e-9
RTOL = 1e-12
W0, Z0 = 0.5e-3, -0.2  # gauss at the laser: waist 0.2 m ahead


def layout():
    zr = math.pi * W0**2 / LAM
    return tl.build(
        [
            tl.laser("L0"),
            tl.space("s0", "L0.p1", "ITM.p1", 0.5),
            tl.mirror("ITM", R=0.99, T=0.01, Rc=-2.0),
            tl.space("sc", "ITM.p2", "ETM.p1", 1.0),
            tl.mirror("ETM", R=0.99, T=0.01, Rc=2.0),
        ],
        gausses=[tl.gauss("gin", "L0.p1.o", complex(Z0, zr))],
        cavities=[tl.cavity("FP", "ITM.p2.o")],
    )


def det(kind, **p):
    return Detector("d", kind, p.get("node"), frozen_map(p))


@pytest.fixture(scope="module")
def traced():
    m = layout()
    return m, trace_beam(m)


def test_bp_properties(traced):
    m, t = traced
    zr = math.pi * W0**2 / LAM
    z = Z0 + 0.5  # at ITM.p1.i
    expect = {
        "w": W0 * math.sqrt(1 + (z / zr) ** 2),
        "w0": W0,
        "z": z,
        "zr": zr,
        "gouy": math.atan2(z, zr),
        "div": LAM / (math.pi * W0),
        "rc": z * (1 + (zr / z) ** 2),
        "s": 1 / (z * (1 + (zr / z) ** 2)),
    }
    for prop, v in expect.items():
        assert compute(t, m, det("bp", node="ITM.p1.i", prop=prop)) == pytest.approx(v, rel=RTOL)
    q = compute(t, m, det("bp", node="ITM.p1.i", prop="q", direction="y"))
    assert q == pytest.approx(complex(z, zr), rel=RTOL)
    assert output_units(det("bp", prop="gouy")) == ("rad", "float64")
    assert output_units(det("bp", prop="q")) == ("m", "complex128")


def test_gouy_along_a_path(traced):
    """Symmetric cavity L = 1, R = 2: from ITM to ETM the eigenmode gains
    2 arctan(L / (2 zR)) = psi_rt / 2."""
    m, t = traced
    g = compute(t, m, det("gouy", from_node="ITM.p2.o", to_node="ETM.p1.i"))
    zr = math.sqrt(1.0 * (4.0 - 1.0)) / 2
    assert g == pytest.approx(math.degrees(2 * math.atan(0.5 / zr)), rel=RTOL)
    by_space = compute(t, m, det("gouy", spaces=("sc",)))
    assert by_space == pytest.approx(g, rel=RTOL)
    both = compute(t, m, det("gouy", spaces=("s0", "sc"), direction="y"))
    zr_in = math.pi * W0**2 / LAM
    s0 = math.atan((Z0 + 0.5) / zr_in) - math.atan(Z0 / zr_in)
    assert both == pytest.approx(g + math.degrees(s0), rel=RTOL)
    assert output_units(det("gouy")) == ("deg", "float64")


def test_mmd_closed_form(traced):
    """Mismatch of the gauss beam transmitted into the cavity, |q'-qc|^2/|q'-qc*|^2."""
    m, t = traced
    qin = t.qx["ITM.p1.i"]  # ITM transmission with nr = 1 on both sides is the identity
    qc = t.cavities["FP"].q_x
    mm = abs(qin - qc) ** 2 / abs(qin - qc.conjugate()) ** 2
    assert compute(t, m, det("mmd", node1="ITM.p1.i", node2="ITM.p2.o")) == pytest.approx(
        mm, rel=1e-10
    )
    pct = compute(t, m, det("mmd", node1="ITM.p1", node2="ITM.p2", percent=True))
    assert pct == pytest.approx(100 * mm, rel=1e-10)
    assert compute(t, m, det("mmd", node1="ETM.p1.i", node2="ETM.p1.o")) == pytest.approx(
        0.0, abs=1e-15
    )
    with pytest.raises(ModesimError, match="not a coupling through a component"):
        compute(t, m, det("mmd", node1="ITM.p2.o", node2="ETM.p1.i"))


def test_cp_properties(traced):
    m, t = traced
    L, R = 1.0, 2.0
    g1 = 1 - L / R
    zr = math.sqrt(L * (2 * R - L)) / 2
    expect = {
        "fsr": C_LIGHT / (2 * L),
        "length": 2 * L,
        "loss": 1 - 0.99**2,
        "g": g1 * g1,
        "gouy": math.degrees(2 * math.acos(g1)),
        "w0": math.sqrt(LAM * zr / math.pi),
        "z": -L / 2,
        "zr": zr,
    }
    for prop, v in expect.items():
        got = compute(t, m, det("cp", cavity="FP", prop=prop))
        assert got == pytest.approx(v, rel=RTOL), prop
    assert compute(t, m, det("cp", cavity="FP", prop="q")) == pytest.approx(
        complex(-L / 2, zr), rel=RTOL
    )
    fsr = expect["fsr"]
    df = expect["gouy"] / 360 * fsr
    assert compute(t, m, det("cp", cavity="FP", prop="modesep")) == pytest.approx(df, rel=RTOL)
    assert compute(t, m, det("cp", cavity="FP", prop="abcd")).shape == (2, 2)
    with pytest.raises(ModesimError, match="unknown cavity property"):
        compute(t, m, det("cp", cavity="FP", prop="fsrr"))
    assert output_units(det("cp", prop="modesep")) == ("Hz", "float64")
