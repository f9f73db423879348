"""The modal solver against FINESSE 3 (issue 3; issue 4's pdtype=xsplit/ysplit).

Each test runs the same KatScript layout (tests/vs_finesse/layouts/) in FINESSE 3 and in
modesim and compares every pd, pd1, pd2, ad and fd output by detector name to 1e-9
relative, with an absolute floor of 1e-9 times the field scale (see
conftest.absolute_floor), at maxtem 2, 6, 10 and 20. The FINESSE numbers these tests
rely on, and the conventions they settle, are recorded in docs/conventions.md
("Verified against FINESSE 3.0.2").

Where FINESSE 3.0.2 is wrong the tests show it and check modesim against the right
answer instead:

- a sweep of a ``gauss`` parameter keeps the fields of its first point, so the waist
  sweeps are compared with one fresh FINESSE run per point;
- a ``nothing`` ignores the change of basis across it, so modesim's ``nothing`` is
  compared with FINESSE's ``lens f=inf`` (which does apply the mode-mismatch coupling);
- with asymmetric tracing a backward beam gets the forward beam's Gouy phase, so
  modesim is checked against the Gouy phase of its own traced backward beam.

All tests skip when FINESSE is not importable (the ``xcheck`` fixture).
"""

from __future__ import annotations

import numpy as np
import pytest

pytestmark = pytest.mark.finesse

MAXTEMS = [2, 6, 10, 20]

# the input waist of mismatched_cavity_eom.kat is swept around the cavity's own waist
# (w0 = 0.3892 mm at the ITM, i.e. 0.5 m downstream of the gauss node EOM.p2.o)
W0_SWEEP = (0.26e-3, 0.56e-3, 2)
Z_SWEEP = (-0.85, -0.15, 2)


def _sweep_line(target: str, start: float, stop: float, steps: int) -> str:
    return f"\nxaxis({target}, lin, {start!r}, {stop!r}, {steps})\n"


def _check_sweep_axis(ms, values) -> None:
    assert len(ms.axes) == 1
    np.testing.assert_allclose(ms.axes[0], values, rtol=1e-15, atol=0)


# --------------------------------------------------------- (a) mismatched cavity
@pytest.mark.parametrize("maxtem", MAXTEMS)
@pytest.mark.parametrize(
    ("param", "sweep"), [("w0", W0_SWEEP), ("z", Z_SWEEP)], ids=["waist_size", "waist_position"]
)
def test_mismatched_cavity_with_eom_gauss_sweep(xcheck, maxtem, param, sweep):
    """Laser, 9 MHz EOM, near-hemispherical cavity, mismatched input beam: reflected
    and transmitted power, PDH I/Q (and complex), HG00/20/02/11 at the carrier and both
    sidebands in reflection and behind the mismatched ITM, over a sweep of the input
    waist size or position. modesim sweeps the gauss with ``xaxis``; FINESSE, whose
    3.0.2 gauss sweeps keep stale fields, is run afresh at every point. Running the
    same modesim Model twice must give bit-identical results."""
    text = xcheck.layout_text("mismatched_cavity_eom")
    values = xcheck.lin_points(*sweep)
    fin = xcheck.run_finesse_points(text, "gin", param, values, maxtem)

    ms, again = xcheck.run_modesim_repeated(
        text + _sweep_line(f"gin.{param}", *sweep), maxtem=maxtem, times=2
    )
    for name, value in ms.values.items():
        np.testing.assert_array_equal(again.values[name], value, err_msg=name)

    _check_sweep_axis(ms, values)
    xcheck.assert_outputs_match(ms, fin)


@pytest.mark.parametrize("maxtem", [2, 10])
def test_mismatched_cavity_single_points_equal_sweep_points(xcheck, maxtem):
    """A modesim gauss sweep equals separate modesim runs at each point (the re-solve
    FINESSE 3.0.2 misses), and both equal FINESSE's separate runs."""
    text = xcheck.layout_text("mismatched_cavity_eom")
    values = xcheck.lin_points(*W0_SWEEP)
    ms = xcheck.run_modesim(text + _sweep_line("gin.w0", *W0_SWEEP), maxtem=maxtem)
    for k, w0 in enumerate(values):
        single_text = xcheck.set_parameter(text, "gin", "w0", w0)
        single = xcheck.run_modesim(single_text, maxtem=maxtem)
        fin = xcheck.run_finesse(single_text, maxtem=maxtem)
        xcheck.assert_outputs_match(single, fin)
        for name, value in single.values.items():
            np.testing.assert_allclose(ms.values[name][k], value, rtol=1e-13, atol=1e-15)


def test_finesse_302_gauss_sweep_repeats_its_first_point(xcheck):
    """Show the FINESSE 3.0.2 pitfall the sweeps above avoid: its xaxis over a gauss
    waist returns the first point's outputs at every point, while fresh runs (and
    modesim's sweep) change."""
    if xcheck.finesse.__version__ != "3.0.2":
        pytest.skip("documents FINESSE 3.0.2 behaviour")
    text = xcheck.layout_text("mismatched_cavity_eom")
    values = xcheck.lin_points(*W0_SWEEP)
    stale = xcheck.run_finesse(
        text,
        maxtem=2,
        analysis=f"xaxis(gin.w0x, lin, {W0_SWEEP[0]!r}, {W0_SWEEP[1]!r}, {W0_SWEEP[2]})",
    )
    fresh = xcheck.run_finesse_points(text, "gin", "w0", values, maxtem=2)
    assert np.all(stale["Prefl"] == stale["Prefl"][0])
    assert stale["Prefl"][0] == fresh["Prefl"][0]
    assert np.ptp(fresh["Prefl"]) > 1e-3
    ms = xcheck.run_modesim(text + _sweep_line("gin.w0", *W0_SWEEP), maxtem=2)
    xcheck.assert_outputs_match(ms, fresh)


# ---------------------------------------------------------- (b) misaligned cavity
@pytest.mark.parametrize("maxtem", MAXTEMS)
def test_misaligned_cavity_end_mirror_tilt_sweep(xcheck, maxtem):
    """Cavity with a tilted ETM (xbeta swept 0..2 urad) and a pitched ITM: reflected,
    transmitted and circulating power, HG10/01/11/20 amplitudes in reflection, inside
    and in transmission, and the full reflected mode vector (fd). FINESSE's own xaxis
    is used: misalignment sweeps re-solve correctly in 3.0.2."""
    text = xcheck.layout_text("misaligned_cavity")
    analysis = "xaxis(ETM.xbeta, lin, 0, 2e-6, 2)"
    fin = xcheck.run_finesse(text, maxtem=maxtem, analysis=analysis)
    ms = xcheck.run_modesim(text + "\n" + analysis + "\n", maxtem=maxtem)
    _check_sweep_axis(ms, fin.axes[0])
    xcheck.assert_outputs_match(ms, fin)


# ------------------------------------------------ (c) cylindrical-lens telescope
@pytest.mark.parametrize("maxtem", MAXTEMS)
def test_cylindrical_lens_mode_converter(xcheck, maxtem):
    """The paper's pi/2 converter (alens pair) with LG01 + HG10 + HG01 injected by
    ``tem``, then a change of basis at a weak lens: every amplitude before and after,
    and the full mode vectors."""
    text = xcheck.layout_text("cylindrical_telescope")
    fin = xcheck.run_finesse(text, maxtem=maxtem)
    ms = xcheck.run_modesim(text, maxtem=maxtem)
    xcheck.assert_outputs_match(ms, fin)


@pytest.mark.parametrize("maxtem", [2, 20])
def test_cylindrical_lens_focal_length_sweep(xcheck, maxtem):
    """Sweeping the second lens's fx retraces the beam and re-solves (FINESSE 3.0.2
    does this right for lenses)."""
    text = xcheck.layout_text("cylindrical_telescope")
    analysis = "xaxis(AL2.fx, lin, 0.09, 0.11, 2)"
    fin = xcheck.run_finesse(text, maxtem=maxtem, analysis=analysis)
    ms = xcheck.run_modesim(text + "\n" + analysis + "\n", maxtem=maxtem)
    _check_sweep_axis(ms, fin.axes[0])
    xcheck.assert_outputs_match(ms, fin)


@pytest.mark.parametrize("maxtem", [6])
def test_nothing_applies_the_mismatch_coupling(xcheck, maxtem):
    """A change of basis at a ``nothing`` couples the modes like at any component.
    FINESSE 3.0.2's ``nothing`` fills an identity matrix whatever the bases (every
    amplitude keeps its magnitude, total power 1 at any maxtem), so modesim's
    ``nothing D`` is compared with FINESSE's ``lens D f=inf`` (same ABCD, coupling
    applied)."""
    text = xcheck.layout_text("cylindrical_telescope")
    with_nothing = text.replace("lens D f=2", "nothing D")
    with_flat_lens = text.replace("lens D f=2", "lens D f=inf")
    assert with_nothing != text and with_flat_lens != text

    fin_nothing = xcheck.run_finesse(with_nothing, maxtem=maxtem)
    fin_lens = xcheck.run_finesse(with_flat_lens, maxtem=maxtem)
    # the FINESSE 3.0.2 defect: no coupling at the nothing
    np.testing.assert_allclose(np.abs(fin_nothing["Fe"]), np.abs(fin_nothing["Fd"]), rtol=1e-12)
    # ... whereas the coupling moves power between orders (|HG40| changes by 0.24 here)
    assert np.max(np.abs(np.abs(fin_lens["Fe"]) - np.abs(fin_lens["Fd"]))) > 0.1

    ms = xcheck.run_modesim(with_nothing, maxtem=maxtem)
    xcheck.assert_outputs_match(ms, fin_lens)


# --------------------------------------------------- (d) plane-wave Fabry-Perot
@pytest.mark.parametrize(("maxtem", "steps"), [(None, 240), (2, 12), (6, 12), (10, 6), (20, 2)])
def test_fabry_perot_tuning_sweep(xcheck, maxtem, steps):
    """Lossy Fabry-Perot with a 37.5 MHz EOM (order 2) swept over ETM.phi: reflected,
    transmitted and circulating power, pd1 and pd2 in reflection, carrier and sideband
    amplitudes. Plane wave (maxtem None), and with modes on, where the beam is the
    cavity eigenmode and no HOM is excited (the same numbers)."""
    text = xcheck.layout_text("plane_wave_fabry_perot")
    analysis = f"xaxis(ETM.phi, lin, -30, 150, {steps})"
    fin = xcheck.run_finesse(text, maxtem=maxtem, analysis=analysis)
    ms = xcheck.run_modesim(text + "\n" + analysis + "\n", maxtem=maxtem)
    _check_sweep_axis(ms, fin.axes[0])
    xcheck.assert_outputs_match(ms, fin)


# ----------------------------------------------- (e) split photodiodes (issue 4)
@pytest.mark.parametrize("maxtem", MAXTEMS)
def test_split_photodiodes_on_misaligned_reflection(xcheck, maxtem):
    """Wavefront sensing with ``pdtype=xsplit`` / ``ysplit`` on pd, pd1 (I, Q and
    complex) and pd2, 0.7 m down the reflection of a cavity with tilted mirrors, picked
    off by a tilted beamsplitter."""
    text = xcheck.layout_text("split_wfs")
    fin = xcheck.run_finesse(text, maxtem=maxtem)
    ms = xcheck.run_modesim(text, maxtem=maxtem)
    # the split signals are not trivially zero here
    for name in ("Px", "Py", "Xi", "Xq", "Yi"):
        assert abs(fin[name]) > 1e-5 * fin.power, name
    single = [n for n in fin.values if n not in ("X2", "X2c")]
    xcheck.assert_outputs_match(ms, fin, names=single)
    # FINESSE 3.0.2 conjugates the complex output of a *split* pd2 (its plain pd2 agrees
    # with the time average, docs/conventions.md section 6): modesim's split pd2 is the
    # time average (test_split_pd2_is_the_time_average), FINESSE's its conjugate.
    z_ms, z_fin = complex(ms["X2c"]), complex(fin["X2c"])
    assert abs(z_fin - z_ms.conjugate()) <= 1e-9 * abs(z_ms) + 1e-15
    assert abs(z_fin - z_ms) > 1e-3 * abs(z_ms)


# ------------------------------------- backward beams with asymmetric tracing
BACKWARD_LAYOUT = """
l L0 P=1
s s0 L0.p1 ITM.p1 L=0.5
m ITM R=0.99 T=0.01 Rc=inf
s sc ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001 Rc=2
cav FP ITM.p2.o
gauss gin L0.p1.o w0=0.62m z=-0.45
modes(maxtem=4)
bp qf ITM.p1.i q x
bp qa ITM.p1.o q x
bp qb L0.p1.i q x
ad a00 ITM.p1.o f=0 n=0 m=0
ad a20 ITM.p1.o f=0 n=2 m=0
ad b00 L0.p1.i f=0 n=0 m=0
ad b20 L0.p1.i f=0 n=2 m=0
"""


def _gouy(q: complex) -> float:
    """Local Gouy phase arctan(Re q / Im q) (rad)."""
    return float(np.arctan2(np.real(q), np.imag(q)))


def _backward_gouy_error(out) -> float:
    """HG20's phase advance relative to HG00 over s0 (backward), minus 2 dpsi of the
    backward beam's own q at the two ends (rad, wrapped)."""
    ratio = (out["b20"] / out["b00"]) / (out["a20"] / out["a00"])
    expected = 2 * (_gouy(complex(out["qb"])) - _gouy(complex(out["qa"])))
    return float(np.angle(np.exp(1j * (np.angle(ratio) - expected))))


def test_backward_beam_gets_its_own_gouy_phase(xcheck):
    """With asymmetric tracing the beam reflected by a cavity travels back along s0 in
    its own basis and must acquire that basis's Gouy phase: exp(2i dpsi_back) for HG20
    relative to HG00. FINESSE 3.0.2 applies the forward beam's Gouy phase (1.64 deg off
    here); modesim must not. With symmetric tracing (default) both agree with FINESSE."""
    finesse = xcheck.finesse
    model = finesse.Model()
    model.parse(BACKWARD_LAYOUT)
    with model.sim_trace_config_manager(symmetric=False):
        fin_asym = model.run()
    if finesse.__version__ == "3.0.2":
        assert abs(np.degrees(_backward_gouy_error(fin_asym))) > 1.0

    ms_sym = xcheck.run_modesim(BACKWARD_LAYOUT)
    fin_sym = xcheck.run_finesse(BACKWARD_LAYOUT)
    assert abs(_backward_gouy_error(fin_sym)) < 1e-12
    xcheck.assert_outputs_match(ms_sym, fin_sym, names=["a00", "a20", "b00", "b20"])

    ms_asym = xcheck.run_modesim("trace_config(symmetric=false)\n" + BACKWARD_LAYOUT)
    # the reflected beam really is in a basis of its own (not -conj of the input beam)
    assert abs(complex(ms_asym["qa"]) + np.conj(complex(ms_asym["qf"]))) > 1e-3
    assert abs(_backward_gouy_error(ms_asym)) < 1e-12


# ------------------------------------------ more topologies: ring cavity, Michelson
@pytest.mark.parametrize("maxtem", [2, 6])
@pytest.mark.parametrize("name", ["ring_cavity", "michelson"])
def test_other_topologies(xcheck, name, maxtem):
    """A triangular ring cavity (three beamsplitters, odd number of reflections per round
    trip, a curved and tilted mirror, EOM of order 2) and a Michelson with misaligned
    curved end mirrors, an astigmatic input beam, a lens and a split diode."""
    text = xcheck.layout_text(name)
    fin = xcheck.run_finesse(text, maxtem=maxtem)
    ms = xcheck.run_modesim(text, maxtem=maxtem)
    xcheck.assert_outputs_match(ms, fin)
