"""The README's examples run as shown."""

import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import modesim
from modesim.cli import main

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _block_after(marker: str) -> str:
    tail = README.split(marker, 1)[1]
    return re.search(r"```\n(.*?)```", tail, re.S).group(1)


@pytest.mark.slow
def test_tour_layout_runs_and_gives_every_output():
    text = _block_after("A layout, in brief")
    model = modesim.parse(text, "README.md")
    result = model.run()
    names = set(result.outputs) if hasattr(result, "outputs") else set(result.keys())
    for name in ("P_refl", "PDH_I", "a20", "WFS.pringle", "WFS.pitch", "BULL.mm"):
        assert name in names
        assert np.all(np.isfinite(result[name]))
    assert result["P_refl"].shape == (41,)
    # the mismatch signal moves with the waist size
    assert np.ptp(result["BULL.mm"]) > 0


def test_error_example_is_what_check_prints(tmp_path):
    layout = tmp_path / "layout.kat"
    layout.write_text("laser L0 P=1\nspace s0 L0.p1 ITM.p1 L=1\nmiror ITM R=0.99 T=0.01\n")
    result = CliRunner().invoke(main, ["check", str(layout)])
    assert result.exit_code == 2
    shown = _block_after("then `modesim` exits with status 2").strip().splitlines()
    assert shown[0].split(": ", 1)[1] in result.output  # the message
    for line in shown[1:]:
        assert line in result.output
