"""Chunks that change only scalar amplitudes are solved for all points at once
(modesim.scalar_sweep, modesim.modal.batch); every point must equal a fresh solve of
that point alone, for each kind of block: mode-diagonal cavities, a single dense cycle
(a misaligned cavity, reduced to its round trip), several coupled loops with a dense
coupling inside (a low-rank update of one factorisation), one or several varying edges,
and lasers whose power and phase change."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from modesim.api import parse
from modesim.simulation import Simulation

BENCH = Path(__file__).parents[2] / "benchmarks" / "layouts"


def _layout(name: str) -> str:
    text = (BENCH / f"{name}.kat").read_text()
    return "\n".join(line for line in text.splitlines() if not line.startswith("xaxis"))


CASES = {
    "plane-wave cavity, ETM.phi": (
        _layout("plane_wave_fp_pdh"),
        None,
        {"ETM.phi": [-3, 0, 0.01, 7]},
    ),
    "misaligned cavity, ETM.phi (one dense cycle)": (
        _layout("misaligned_cavity_maxtem10"),
        6,
        {"ETM.phi": [-0.2, 0.0, 0.003, 0.3]},
    ),
    "PRFPMI, EX.phi (coupled loops, one varying edge)": (
        _layout("prfpmi_maxtem4"),
        2,
        {"EX.phi": [-0.05, 0.0, 0.02, 0.1]},
    ),
    "PRFPMI, BS.phi (coupled loops, several varying edges)": (
        _layout("prfpmi_maxtem4"),
        2,
        {"BS.phi": [-10.0, 0.0, 3.0, 45.0]},
    ),
    "PRFPMI, EX.phi and EY.phi together": (
        _layout("prfpmi_maxtem4"),
        2,
        {"EX.phi": [-0.05, 0.0, 0.02, 0.1], "EY.phi": [0.1, 0.0, -0.02, 0.0]},
    ),
    "tuning and demodulation phase together": (
        _layout("plane_wave_fp_pdh"),
        None,
        {"ETM.phi": [-3, 0, 0.01, 7], "PDH_I.phase": [0.0, 30.0, 90.0, -45.0]},
    ),
    "demodulation phase alone (one solve)": (
        _layout("mismatched_cavity_maxtem20"),
        4,
        {"PDH_I.phase": [0.0, 30.0, 90.0, -45.0]},
    ),
    "laser power and phase": (
        _layout("mismatched_cavity_maxtem20"),
        4,
        {"L0.P": [0.5, 1.0, 2.0, 3.0], "L0.phase": [0.0, 30.0, -60.0, 90.0]},
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_batched_points_equal_fresh_solves(case):
    text, maxtem, columns = CASES[case]
    n = len(next(iter(columns.values())))
    points = [{k: v[i] for k, v in columns.items()} for i in range(n)]
    sim = Simulation(parse(text), maxtem=maxtem)
    out = sim.compute(points)
    assert sim.stats["solves"] == 1, "the chunk was not solved as one batch"
    for i, p in enumerate(points):
        ref = Simulation(parse(text), maxtem=maxtem).evaluate(p)
        # Rounding scales with the largest field in the layout (a demodulated signal of
        # 1e-7 W next to kW in the arms carries ~1e-18 W of it in any solve order).
        scale = max(float(np.max(np.abs(v))) for v in ref.values())
        for name, value in ref.items():
            np.testing.assert_allclose(
                out[name][i], value, rtol=1e-12, atol=1e-15 * scale, err_msg=f"{name} at {p}"
            )


def test_a_var_feeding_a_tuning_is_batched():
    text = _layout("plane_wave_fp_pdh").replace(
        "m ETM R=0.999 T=0.001", "var d 0\nm ETM R=0.999 T=0.001 phi=2*d"
    )
    sim = Simulation(parse(text))
    points = [{"d": v} for v in (-1.0, 0.0, 0.5)]
    out = sim.compute(points)
    assert sim.stats["solves"] == 1
    for i, p in enumerate(points):
        ref = Simulation(parse(text)).evaluate(p)
        assert out["PDH_I"][i] == pytest.approx(ref["PDH_I"], rel=1e-12, abs=1e-15)


def test_a_geometry_sweep_is_solved_point_by_point():
    text = _layout("misaligned_cavity_maxtem10")
    sim = Simulation(parse(text), maxtem=2)
    sim.compute([{"ETM.Rc": r} for r in (1.2, 1.3, 1.4)])
    assert sim.stats["solves"] == 3


@pytest.mark.slow
def test_later_chunks_reuse_the_first_chunks_reference_exactly():
    """The chunks of one sweep share the reference point's factorisations: a second
    chunk far from the first (other tunings) still equals fresh solves."""
    text = _layout("prfpmi_maxtem4")
    sim = Simulation(parse(text), maxtem=2)
    sim.compute([{"EX.phi": v} for v in (0.0, 0.01)])
    later = [{"EX.phi": v} for v in (3.0, -20.0, 90.0)]
    out = sim.compute(later)
    for i, p in enumerate(later):
        ref = Simulation(parse(text), maxtem=2).evaluate(p)
        scale = max(float(np.max(np.abs(v))) for v in ref.values())
        for name, value in ref.items():
            np.testing.assert_allclose(out[name][i], value, rtol=1e-12, atol=1e-15 * scale)
