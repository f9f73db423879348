"""Demodulation of segmented photodiodes against the time-domain definition."""

from pathlib import Path

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[2]


def test_split_pd2_is_the_time_average():
    """The complex pd2 output is Z = <P(t) cos(2 pi f1 t + p1) e^{-2 pi i f2 t}> (so that
    Re(Z e^{-i p2}) = <P(t) cos(2 pi f1 t + p1) cos(2 pi f2 t + p2)>), for the split
    power P(t) = sum_kl a_k^H K a_l e^{2 pi i (f_l - f_k) t} with K the sign(x) beat
    matrix; averaged over one period of the 9 MHz grid with 64 samples (exact for these
    trigonometric polynomials)."""
    text = (ROOT / "tests" / "vs_finesse" / "layouts" / "split_wfs.kat").read_text()
    sim = Simulation(parse(text), maxtem=4)
    st = sim.state()
    det = st.model.detectors["X2c"]
    amps = st.fields.at_node("D.p1.i")
    from modesim.detectors import power, registry, segmented

    node = det.node
    bm = segmented.beat_matrices_for_beam(
        registry.geometry_for(det),
        st.trace.qx[node],
        st.trace.qy[node],
        st.model.lambda0,
        sim.modes,
        st.trace.nr[node],
    )
    g = power.gram(amps, bm.matrix("split"))
    f = st.offsets
    t = np.arange(64) / 64 / 9e6
    phase = np.exp(2j * np.pi * (f[None, :, None] - f[None, None, :]) * t[:, None, None])
    p_t = np.real(np.einsum("kl,tlk->t", g, phase))
    p1 = np.deg2rad(30.0)
    z = np.mean(p_t * np.cos(2 * np.pi * 9e6 * t + p1) * np.exp(-2j * np.pi * 18e6 * t))
    out = sim.evaluate()
    assert abs(out["X2c"] - z) <= 1e-12 * np.max(np.abs(g))
    x2 = np.mean(
        p_t * np.cos(2 * np.pi * 9e6 * t + p1) * np.cos(2 * np.pi * 18e6 * t + np.deg2rad(10))
    )
    assert out["X2"] == pytest.approx(x2, abs=1e-12 * np.max(np.abs(g)))
