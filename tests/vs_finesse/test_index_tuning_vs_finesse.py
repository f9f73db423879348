"""Tunings of surfaces between media of different index, against FINESSE 3.0.2: the
reflection phases scale with the index of each side (and the cosine of the angle in it),
the transmission phase is their mean plus 90 degrees."""

from __future__ import annotations

import pytest


def test_tuned_surfaces_in_glass_match_finesse(xcheck):
    text = xcheck.layout_text("tuned_surfaces_in_glass")
    xcheck.assert_outputs_match(xcheck.run_modesim(text), xcheck.run_finesse(text))


@pytest.mark.parametrize("maxtem", [None, 2])
def test_tuning_sweeps_in_glass_match_finesse(xcheck, maxtem):
    text = xcheck.layout_text("tuned_surfaces_in_glass")
    if maxtem is not None:
        text += "gauss g LA.p1.o w0=0.5m z=-0.1\ngauss g2 LC.p1.o w0=0.4m z=0.1\n"
        text += "gauss g3 LB.p1.o w0=0.5m z=0\ngauss g4 LD.p1.o w0=0.3m z=0\n"
    for sweep in ("xaxis(M.phi, lin, -30, 30, 6)", "xaxis(BS.phi, lin, -30, 30, 6)"):
        fin = xcheck.run_finesse(text, maxtem=maxtem, analysis=sweep)
        ms = xcheck.run_modesim(text + sweep + "\n", maxtem=maxtem)
        xcheck.assert_outputs_match(ms, fin)
