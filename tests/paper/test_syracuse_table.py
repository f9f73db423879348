"""Table 1 of the paper traced by modesim (configs/paper/syracuse_telescope.kat): the rows
that reproduce, and the numbers the layout's comments quote for the rows that do not.

The table's sizes are rounded to 1 um and its Gouy phases are truncated to whole degrees
(92.81 -> 92, 137.63 -> 137, 182.46 -> 182, 62.49 -> 62: every reproducing row fits
truncation, two of them do not fit rounding). The reflection path's Gouy phases are the
table's IC value (92 deg) plus the phase accumulated from IC.p1.o, as the authors count.
"""

import math
from functools import cache
from pathlib import Path

import pytest

from modesim.api import parse
from modesim.simulation import Simulation

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "paper" / "syracuse_telescope.kat"
PROBES = """
bp w_Lens1 Lens1.p1.i w
bp w_Lens2 Lens2.p1.i w
bp w_TL TL.p1.i w
bp w_Lens5 Lens5.p1.i w
bp w_IC IC.p1.i w
bp w_FP FP.p1.i w
bp w_OC OC.p1.i w
bp w_Lens6 Lens6.p1.i w
bp w_Lens7 Lens7.p1.i w
bp w_CL1 CL1.p1.i w
bp wy_QPD QPD.p1.i w y
bp w_BPD BPD.p1.i w
gouy g_Lens1 from_node=PMC.p2.o to_node=Lens1.p1.i
gouy g_IC from_node=PMC.p2.o to_node=IC.p1.i
gouy g_IC_FP from_node=IC.p2.o to_node=FP.p1.i
gouy g_FP_OC from_node=FP.p2.o to_node=OC.p1.i
gouy gy_Lens6 from_node=IC.p1.o to_node=Lens6.p1.i direction=y
gouy gy_Lens7 from_node=IC.p1.o to_node=Lens7.p1.i direction=y
gouy gy_CL1 from_node=IC.p1.o to_node=CL1.p1.i direction=y
gouy gx_QPD from_node=IC.p1.o to_node=QPD.p1.i direction=x
gouy gy_QPD from_node=IC.p1.o to_node=QPD.p1.i direction=y
gouy g_BPD from_node=IC.p1.o to_node=BPD.p1.i
gouy gx_CL from_node=CL1.p1.i to_node=CL2.p1.i direction=x
gouy gy_CL from_node=CL1.p1.i to_node=CL2.p1.i direction=y
mmd mm_pick pick.p1.i pick.p3.o
"""
IC_GOUY = 92  # deg, Table 1: the reflected beam's Gouy phase is counted on from here


@cache
def table():
    model = parse(LAYOUT.read_text() + PROBES, str(LAYOUT))
    r = Simulation(model).evaluate()
    return {k: (v * 1e6 if k.startswith("w") else v) for k, v in r.items()}  # sizes in um


@pytest.mark.parametrize(
    ("row", "size", "gouy"),
    [("Lens1", 803, 62), ("IC", 333, 92), ("FP", 236, 137), ("OC", 333, 182)],
)
def test_rows_that_reproduce(row, size, gouy):
    t = table()
    assert round(t[f"w_{row}"]) == size
    accumulated = {
        "Lens1": t["g_Lens1"],
        "IC": t["g_IC"],
        "FP": t["g_IC"] + t["g_IC_FP"],
        "OC": t["g_IC"] + t["g_IC_FP"] + t["g_FP_OC"],
    }[row]
    assert math.floor(accumulated) == gouy


def test_cavity_rows_are_the_eigenmode():
    t = table()
    assert t["w_FP"] == pytest.approx(236.39, abs=0.01)
    assert t["g_IC_FP"] == pytest.approx(44.83, abs=0.01)  # the table's +45 deg steps
    assert t["g_FP_OC"] == pytest.approx(t["g_IC_FP"], abs=1e-10)


def test_detector_rows_counted_from_the_ic_row():
    t = table()
    assert math.floor(IC_GOUY + t["gy_QPD"]) == 278
    assert math.floor(IC_GOUY + t["g_BPD"]) == 283
    assert IC_GOUY + t["gy_QPD"] == pytest.approx(278.6, abs=0.05)
    assert IC_GOUY + t["g_BPD"] == pytest.approx(283.1, abs=0.05)
    # the converter: x gains 90.9 deg more than y between CL1 and CL2 (table: 317 - 227)
    assert t["gx_CL"] - t["gy_CL"] == pytest.approx(90.9, abs=0.05)


def test_quoted_discrepancies():
    """The numbers syracuse_telescope.kat's comments give for the rows that do not match."""
    t = table()
    quoted_sizes = {"Lens2": 1120, "TL": 1670, "Lens5": 1819, "Lens6": 1198, "Lens7": 1044}
    for row, value in quoted_sizes.items():
        assert round(t[f"w_{row}"]) == pytest.approx(value, abs=1), row
    assert round(t["w_CL1"]) == 272  # table 260: the converter is not exactly matched
    assert round(t["wy_QPD"]) == 1114  # table 1145
    assert round(t["w_BPD"]) == 1639  # table 1714
    for name, value in (("gy_Lens6", 125.8), ("gy_Lens7", 127.8), ("gy_CL1", 199.7)):
        assert IC_GOUY + t[name] == pytest.approx(value, abs=0.05), name
    assert t["gx_QPD"] - t["gy_QPD"] == pytest.approx(110.2, abs=0.05)  # not 90
    assert t["mm_pick"] == pytest.approx(0.988, abs=5e-4)
