"""Detector-level beat matrices: the paper's matrix elements, output weights and symmetries of
qpd / bpd / split pds (modesim.detectors.segmented), and the agreement with FINESSE 3's
xsplit/ysplit pdtypes.

Sign conventions checked here (paper appendix):
  LG01 = (HG20 + HG02)/sqrt2, HG11 rotated 45 deg = (HG20 - HG02)/sqrt2;
  BPD = mm output (+1 inside r, -1 on the ring): gamma_B = <00|BPD|LG01| = -2/e (r = w/sqrt2);
  QPD = pringle output of an angle=45 qpd = sign(x^2 - y^2) (+1 on the x-axis lobes):
  gamma_Q = <00|QPD|HG11rot45> = +2/pi.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from modesim.detectors.registry import geometry_for, geometry_from_params
from modesim.detectors.segmented import (
    BPDGeometry,
    QPDGeometry,
    SplitGeometry,
    beat_cache_info,
    beat_matrices,
    beat_matrices_for_beam,
    detector_layout,
    segment_beats,
)
from modesim.detectors.segments import disc_matrix
from modesim.errors import ModesimError, SourcePos
from modesim.model.core import Detector, frozen_map
from modesim.optics.hermite import hermite_functions

TOL = 1e-13
W = 1.3e-3  # beam radius (m) of the round-beam checks
MODES = [(n - m, m) for n in range(9) for m in range(n + 1)]
IDX = {nm: i for i, nm in enumerate(MODES)}


def vec(**amps):
    """Amplitude vector from keyword entries like hg20=..., hg02=..."""
    a = np.zeros(len(MODES), dtype=complex)
    for name, v in amps.items():
        a[IDX[(int(name[2]), int(name[3]))]] = v
    return a


E00 = vec(hg00=1.0)
LG01 = vec(hg20=1 / math.sqrt(2), hg02=1 / math.sqrt(2))
HG11_ROT45 = vec(hg20=1 / math.sqrt(2), hg02=-1 / math.sqrt(2))


def element(k, left, right):
    return complex(left.conj() @ k @ right)


# ----------------------------------------------------------------------------- paper numbers
def test_bpd_fundamental_and_gamma_for_r_at_the_lg01_node():
    """r = w/sqrt2: <00|BPD|00> = 1 - 2/e, gamma_B = <00|BPD|LG01> = -2/e."""
    k = beat_matrices(BPDGeometry(r=W / math.sqrt(2)), W, W, MODES).matrix("mm")
    assert k[IDX[0, 0], IDX[0, 0]] == pytest.approx(1 - 2 / math.e, abs=TOL)
    assert element(k, E00, LG01) == pytest.approx(-2 / math.e, abs=TOL)


def test_bpd_without_length_coupling():
    """r = w sqrt(ln2 / 2) (also via rw): <00|BPD|00> = 0, gamma_B = -ln 2."""
    rw = math.sqrt(math.log(2) / 2)
    for geom in (BPDGeometry(r=rw * W), BPDGeometry(rw=rw)):
        k = beat_matrices(geom, W, W, MODES).matrix("mm")
        assert k[IDX[0, 0], IDX[0, 0]] == pytest.approx(0.0, abs=TOL)
        assert element(k, E00, LG01) == pytest.approx(-math.log(2), abs=TOL)


def test_qpd_gamma_and_no_length_coupling():
    """angle=45 pringle: <00|QPD|00> = 0, gamma_Q = <00|QPD|HG11rot45> = +2/pi, and the
    QPD does not see LG01 (nor the BPD the rotated HG11)."""
    k = beat_matrices(QPDGeometry(angle=45.0), W, W, MODES).matrix("pringle")
    assert k[IDX[0, 0], IDX[0, 0]] == pytest.approx(0.0, abs=TOL)
    assert element(k, E00, HG11_ROT45) == pytest.approx(2 / math.pi, abs=TOL)
    assert element(k, E00, LG01) == pytest.approx(0.0, abs=TOL)
    kb = beat_matrices(BPDGeometry(r=W / math.sqrt(2)), W, W, MODES).matrix("mm")
    assert element(kb, E00, HG11_ROT45) == pytest.approx(0.0, abs=TOL)


def test_split_detector_tilt_element():
    """<00|sign x|10> = sqrt(2/pi) (xsplit), <00|sign y|01> likewise (ysplit)."""
    kx = beat_matrices(SplitGeometry("x"), W, 0.6 * W, MODES).matrix("split")
    ky = beat_matrices(SplitGeometry("y"), W, 0.6 * W, MODES).matrix("split")
    assert kx[IDX[0, 0], IDX[1, 0]] == pytest.approx(math.sqrt(2 / math.pi), abs=TOL)
    assert ky[IDX[0, 0], IDX[0, 1]] == pytest.approx(math.sqrt(2 / math.pi), abs=TOL)
    assert kx[IDX[0, 0], IDX[0, 1]] == 0.0
    assert ky[IDX[0, 0], IDX[1, 0]] == 0.0


@pytest.mark.parametrize("phi", [0.0, 0.3, math.pi / 4, 2.0])
def test_beats_carry_the_second_order_gouy_factor(phi):
    """A detector at Gouy phase phi: a_00 = 1, a_LG01 = exp(2i phi) (a_20 = a_02 =
    exp(2i phi)/sqrt2), and the beat a_00^* K a_LG01 is gamma exp(2i phi), vectorised over
    segments and outputs by segment_beats."""
    g = np.exp(2j * phi)
    bpd = beat_matrices(BPDGeometry(r=W / math.sqrt(2)), W, W, MODES)
    qpd = beat_matrices(QPDGeometry(angle=45.0), W, W, MODES)
    s_b = segment_beats(bpd.output_matrices(), E00, g * LG01)[bpd.output_index("mm")]
    s_q = segment_beats(qpd.output_matrices(), E00, g * HG11_ROT45)[qpd.output_index("pringle")]
    assert s_b == pytest.approx(-2 / math.e * g, abs=TOL)
    assert s_q == pytest.approx(2 / math.pi * g, abs=TOL)


# ----------------------------------------------------------------------------- weights
def ref_weighted(modes, wx, wy, weight, nphi=720, nr=240):
    """int weight(x, y) u_i u_j over the plane: physical polar composite Gauss-Legendre with
    angular panels of 15 deg (so that weights piecewise constant in angle with edges at
    multiples of 45 deg are integrated without edge error)."""
    x32, w32 = np.polynomial.legendre.leggauss(32)
    nmax = int(np.max(modes))
    rmax = (math.sqrt(2 * nmax + 1) + 8) * max(wx, wy) / math.sqrt(2)
    edges = np.linspace(0, rmax, nr // 32 + 1)
    r = (0.5 * (edges[1:] + edges[:-1])[:, None] + 0.5 * np.diff(edges)[:, None] * x32).ravel()
    wr = (0.5 * np.diff(edges)[:, None] * w32).ravel() * r
    pe = np.linspace(0, 2 * math.pi, 8 * math.ceil(nphi / 256) + 1)  # edges every 15 deg
    p = (0.5 * (pe[1:] + pe[:-1])[:, None] + 0.5 * np.diff(pe)[:, None] * x32).ravel()
    wp = (0.5 * np.diff(pe)[:, None] * w32).ravel()
    pp, rr = np.meshgrid(p, r, indexing="ij")
    x, y = (rr * np.cos(pp)).ravel(), (rr * np.sin(pp)).ravel()
    arr = np.asarray(modes)
    fx = hermite_functions(int(arr[:, 0].max()), math.sqrt(2) * x / wx)
    fy = hermite_functions(int(arr[:, 1].max()), math.sqrt(2) * y / wy)
    f = fx[arr[:, 0]] * fy[arr[:, 1]] * (2 / math.sqrt(wx * wy) / math.sqrt(2))
    w = np.outer(wp, wr).ravel() * weight(x, y)
    return (f * w) @ f.T


@pytest.mark.slow
def test_pringle_at_45_degrees_is_sign_x2_minus_y2():
    """The angle=45 qpd pringle weight is exactly sign(x^2 - y^2) (astigmatic beam)."""
    modes = [(n - m, m) for n in range(13) for m in range(n + 1)]
    wx, wy = 1.0e-3, 1.7e-3
    k = beat_matrices(QPDGeometry(angle=45.0), wx, wy, modes).matrix("pringle")
    ref = ref_weighted(modes, wx, wy, lambda x, y: np.sign(x * x - y * y))
    assert np.abs(k - ref).max() < TOL


@pytest.mark.slow
def test_qpd_output_weights():
    """pitch = sign(y'), yaw = sign(x'), pringle = -sign(x' y'), sum = 1 at angle 0."""
    modes = [(n - m, m) for n in range(11) for m in range(n + 1)]
    wx, wy = 1.0e-3, 1.4e-3
    b = beat_matrices(QPDGeometry(), wx, wy, modes)
    for name, weight in [
        ("pitch", lambda x, y: np.sign(y)),
        ("yaw", lambda x, y: np.sign(x)),
        ("pringle", lambda x, y: -np.sign(x * y)),
        ("sum", lambda x, y: np.ones_like(x)),
        ("seg2", lambda x, y: (x < 0) & (y > 0)),
    ]:
        assert np.abs(b.matrix(name) - ref_weighted(modes, wx, wy, weight)).max() < TOL, name


def test_bpd_outputs_combine_center_and_ring():
    """mm = center - outer, sum = center + outer = identity (radius = inf), the auto radius
    is rw sqrt(wx wy), and the ring segments are seg1..segK."""
    modes = [(n - m, m) for n in range(15) for m in range(n + 1)]
    wx, wy = 0.8e-3, 1.25e-3
    geom = BPDGeometry(rw=0.6, outer=4, angle=10.0)
    b = beat_matrices(geom, wx, wy, modes)
    assert b.segment_names == ("seg0", "seg1", "seg2", "seg3", "seg4")
    center = disc_matrix(modes, wx, wy, 0.6 * math.sqrt(wx * wy))
    assert np.abs(b.matrix("center") - center).max() < TOL
    assert np.abs(b.matrix("sum") - np.eye(len(modes))).max() < TOL
    assert np.abs(b.matrix("mm") - (2 * center - np.eye(len(modes)))).max() < TOL
    ring = sum(b.matrix(f"seg{k}") for k in range(1, 5))
    assert np.abs(b.matrix("outer") - ring).max() < TOL


def test_finite_radius_detectors_sum_to_the_disc():
    modes = [(n - m, m) for n in range(15) for m in range(n + 1)]
    wx, wy, radius = 1.0e-3, 1.3e-3, 1.6e-3
    disc = disc_matrix(modes, wx, wy, radius)
    q = beat_matrices(QPDGeometry(angle=20.0, radius=radius), wx, wy, modes)
    b = beat_matrices(BPDGeometry(r=0.7e-3, outer=3, radius=radius), wx, wy, modes)
    assert np.abs(q.matrix("sum") - disc).max() < TOL
    assert np.abs(b.matrix("sum") - disc).max() < TOL


def test_bpd_ring_vanishes_when_the_active_radius_is_inside_the_centre():
    modes = MODES
    b = beat_matrices(BPDGeometry(r=1.0e-3, radius=0.8e-3), W, W, modes)
    assert not b.matrix("outer").any()
    assert np.array_equal(b.matrix("center"), disc_matrix(modes, W, W, 0.8e-3))


# ----------------------------------------------------------------------------- symmetries
@pytest.mark.parametrize(
    "geom",
    [
        QPDGeometry(),
        QPDGeometry(angle=45.0),
        QPDGeometry(angle=30.0, gap=0.1e-3, radius=2e-3),
        BPDGeometry(),
        BPDGeometry(outer=5, angle=17.0, radius=3e-3),
        BPDGeometry(outer=2),
        SplitGeometry("y"),
    ],
)
def test_matrices_are_real_symmetric_and_round_beam_symmetries_hold(geom):
    """Hermitian (real symmetric); for a centred round beam pitch and yaw of HG00 vanish and
    the pringle has no HG00-HG00 term."""
    b = beat_matrices(geom, W, W, MODES)
    for k in b.output_matrices():
        assert k.dtype == np.float64
        assert np.array_equal(k, k.T)
    for name in ("pitch", "yaw", "pringle", "split"):
        if name in b.output_names:
            assert abs(b.matrix(name)[0, 0]) < TOL, name


def test_qpd_pitch_and_yaw_of_centred_hg00_vanish_for_astigmatic_beams():
    """Point symmetry: |u00|^2 is even, sign(x'), sign(y') are odd, for any angle and gap."""
    b = beat_matrices(QPDGeometry(angle=23.0, gap=0.2e-3, radius=2e-3), W, 1.9 * W, MODES)
    assert abs(b.matrix("pitch")[0, 0]) < TOL
    assert abs(b.matrix("yaw")[0, 0]) < TOL


@pytest.mark.parametrize(
    "geom", [QPDGeometry(), QPDGeometry(angle=10.0, gap=0.1e-3), BPDGeometry(outer=3)]
)
def test_pitch_and_yaw_signs_follow_beam_displacement(geom):
    """A beam displaced towards +y (HG00 + eps HG01, eps > 0) gives pitch > 0 and yaw ~ 0;
    towards +x (HG10) gives yaw > 0."""
    b = beat_matrices(geom, W, W, MODES)
    up = segment_beats(b.output_matrices(), E00 + 0.01 * vec(hg01=1.0)).real
    right = segment_beats(b.output_matrices(), E00 + 0.01 * vec(hg10=1.0)).real
    pitch, yaw = b.output_index("pitch"), b.output_index("yaw")
    assert up[pitch] > 1e-3
    assert right[yaw] > 1e-3
    if isinstance(geom, QPDGeometry) and geom.angle == 0.0:
        assert abs(up[yaw]) < TOL
        assert abs(right[pitch]) < TOL


def test_output_names_are_known_before_any_beam():
    assert detector_layout(QPDGeometry()).output_names == (
        "seg1", "seg2", "seg3", "seg4", "sum", "pitch", "yaw", "pringle",
    )  # fmt: skip
    layout = detector_layout(BPDGeometry(outer=2))
    assert layout.output_names == (
        "seg0", "seg1", "seg2", "center", "outer", "mm", "sum", "pitch", "yaw",
    )  # fmt: skip
    assert layout.primary is None
    split = detector_layout(SplitGeometry("y"))
    assert split.primary == "split"
    assert split.weights[split.output_names.index("split")].tolist() == [1.0, -1.0]


def test_bpd_pitch_yaw_weights_are_sin_cos_of_segment_centres():
    b = beat_matrices(BPDGeometry(outer=3, angle=0.0), W, W, MODES)
    pitch = b.weights[b.output_index("pitch")]
    yaw = b.weights[b.output_index("yaw")]
    assert np.allclose(pitch, [0, math.sqrt(3) / 2, 0, -math.sqrt(3) / 2], atol=1e-15)
    assert np.allclose(yaw, [0, 0.5, -1, 0.5], atol=1e-15)
    assert pitch[2] == 0.0


# ----------------------------------------------------------------------------- cache, beams
def test_unchanged_beam_hits_the_cache():
    geom = QPDGeometry(angle=45.0, gap=1e-5)
    first = beat_matrices(geom, W, 1.1 * W, MODES)
    hits = beat_cache_info().hits
    again = beat_matrices(QPDGeometry(angle=45.0, gap=1e-5), W, 1.1 * W, list(MODES))
    assert again is first
    assert beat_cache_info().hits == hits + 1
    other = beat_matrices(geom, W, 1.2 * W, MODES)
    assert other is not first
    with pytest.raises(ValueError):
        first.segments[0, 0, 0] = 1.0


def test_beam_parameters_enter_through_the_beam_radius_only():
    lam = 1064e-9
    zr = 0.4
    w0 = math.sqrt(lam * zr / math.pi)
    geom = BPDGeometry()
    a = beat_matrices_for_beam(geom, complex(0.3, zr), complex(-0.3, zr), lam, MODES)
    w = w0 * math.sqrt(1 + (0.3 / zr) ** 2)
    b = beat_matrices(geom, w, w, MODES)
    assert np.abs(a.segments - b.segments).max() < TOL


# ----------------------------------------------------------------------------- user input
POS = SourcePos("layout.kat", 7, 1, 7, 20)


@pytest.mark.parametrize(
    ("kind", "params", "match"),
    [
        ("qpd", {"gap": -1e-5}, "gap"),
        ("qpd", {"radius": 0.0}, "radius"),
        ("qpd", {"gap": 2e-3, "radius": 1e-3}, "no active area"),
        ("qpd", {"angle": "up"}, "must be a number"),
        ("bpd", {"r": -1e-3}, "centre radius"),
        ("bpd", {"rw": 0.0}, "rw"),
        ("bpd", {"outer": 2.5}, "outer"),
        ("bpd", {"outer": 0}, "outer"),
        ("bpd", {"angle": math.inf}, "angle"),
        ("pd1", {"pdtype": "xspilt"}, "unknown pdtype"),
    ],
)
def test_invalid_geometry_is_a_user_error_with_position(kind, params, match):
    with pytest.raises(ModesimError, match=match) as info:
        geometry_from_params(kind, params, POS)
    diag = info.value.diagnostics[0]
    assert diag.pos == POS
    assert diag.suggestion


def test_pdtype_suggestion_and_geometry_from_detector():
    with pytest.raises(ModesimError) as info:
        geometry_from_params("pd", {"pdtype": "ysplti"}, POS)
    assert "ysplit" in info.value.diagnostics[0].suggestion
    assert geometry_from_params("pd2", {"pdtype": "XSPLIT"}) == SplitGeometry("x")
    assert geometry_from_params("pd", {"pdtype": None}) is None
    det = Detector("q1", "qpd", "m1.p1.o", frozen_map({"angle": 45.0, "gap": None}), POS)
    assert geometry_for(det) == QPDGeometry(angle=45.0)
    det = Detector("b1", "bpd", "m1.p1.o", frozen_map({"outer": 4.0, "r": None}), POS)
    assert geometry_for(det) == BPDGeometry(outer=4)


# ----------------------------------------------------------------------------- FINESSE 3
def _finesse_modes(maxtem):
    return [(n - m, m) for n in range(maxtem + 1) for m in range(n + 1)]


@pytest.mark.slow
@pytest.mark.finesse
def test_split_matrices_equal_finesse_pdtype_tables():
    """FINESSE 3's XSPLIT/YSPLIT tables (orders to 40) are our sign(x)/sign(y) matrices."""
    pytest.importorskip("finesse")
    from finesse.detectors import pdtypes

    modes = _finesse_modes(40)
    index = {nm: i for i, nm in enumerate(modes)}
    for axis, table in (("x", pdtypes.XSPLIT), ("y", pdtypes.YSPLIT)):
        ref = pdtypes.construct_segment_beat_matrix(index, table)
        k = beat_matrices(SplitGeometry(axis), 1.0, 1.7, modes).matrix("split")
        # The FINESSE table is printed with 15 significant digits.
        assert np.abs(ref - k).max() < 1e-14


@pytest.mark.finesse
def test_xsplit_pd_value_matches_finesse_run():
    """FINESSE's pd with pdtype=xsplit reads sqrt(2/pi) 2 Re(a00^* a10): x > 0 is positive."""
    finesse = pytest.importorskip("finesse")
    model = finesse.Model()
    model.parse(
        """
        l l1 P=1
        s s1 l1.p1 n1.p1 L=1
        nothing n1
        gauss g1 l1.p1.o w0=1m z=0
        modes(maxtem=1)
        tem(l1, 0, 0, 1, 0)
        tem(l1, 1, 0, 0.25, 30)
        pd px n1.p1.i pdtype=xsplit
        ad a00 n1.p1.i f=0 n=0 m=0
        ad a10 n1.p1.i f=0 n=1 m=0
        """
    )
    out = model.run()
    modes = _finesse_modes(1)
    a = np.array([out["a00"], out["a10"], 0.0])
    k = beat_matrices(SplitGeometry("x"), 1e-3, 1e-3, modes).matrix("split")
    assert float(np.real(a.conj() @ k @ a)) == pytest.approx(float(out["px"]), abs=1e-12)
