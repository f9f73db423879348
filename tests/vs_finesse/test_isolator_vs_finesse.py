"""The isolator against FINESSE 3.0.2: forward light unchanged, backward light
suppressed by S dB in power, with a cavity behind it, tuned and detuned."""

from __future__ import annotations

import pytest

LAYOUT = "isolated_cavity"


@pytest.mark.parametrize("maxtem", [1, 4])
def test_isolated_cavity_matches_finesse_tuned(xcheck, maxtem):
    text = xcheck.layout_text(LAYOUT)
    fin = xcheck.run_finesse(text, maxtem=maxtem)
    ms = xcheck.run_modesim(text, maxtem=maxtem)
    xcheck.assert_outputs_match(ms, fin)


def test_isolated_cavity_matches_finesse_over_a_detuning_sweep(xcheck):
    text = xcheck.layout_text(LAYOUT)
    sweep = "xaxis(ETM.phi, lin, -5, 5, 20)"
    fin = xcheck.run_finesse(text, maxtem=4, analysis=sweep)
    ms = xcheck.run_modesim(text + sweep + "\n", maxtem=4)
    xcheck.assert_outputs_match(ms, fin)
