"""The isolator's scattering against closed forms (the FINESSE 3.0.2 cross-check is
tests/vs_finesse/test_isolator_vs_finesse.py, on the same layout)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from modesim import api

LAYOUT = Path(__file__).parents[1] / "vs_finesse" / "layouts" / "isolated_cavity.kat"


def test_backward_power_is_suppressed_by_s_decibels():
    """Closed forms: P(ISO.p1.o) = 10^(-S/10) P(ITM.p1.o), the isolator being the only
    element on the way back; the forward pass keeps the power; the backward field is
    -10^(-S/20) times the field arriving at p2 (FINESSE 3.0.2's sign)."""
    text = LAYOUT.read_text()
    text += "fd Fin ISO.p2.i f=0\n"
    for s_db in (0.0, 3.0, 20.0, 60.0):
        out = api.parse(text.replace("S=20", f"S={s_db}")).run(maxtem=2)
        back, refl = float(out["Pback"]), float(out["Prefl"])
        assert back == pytest.approx(10 ** (-s_db / 10) * refl, rel=1e-12)
        np.testing.assert_allclose(float(out["Pfwd"]), float(out["Pin"]), rtol=1e-12)
        np.testing.assert_allclose(
            out["Fback"], -(10 ** (-s_db / 20)) * out["Fin"], rtol=1e-12, atol=1e-15
        )
