"""The example sweep configurations in configs/sweeps/ load, plan against their layout
and (the small one) run to the documented shape."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from modesim.sweep.config import load_config, plan_job
from modesim.sweep.engine import evaluate

SWEEPS = Path(__file__).resolve().parents[2] / "configs" / "sweeps"
CONFIGS = sorted(SWEEPS.glob("*.toml"))


def test_there_are_example_configs():
    assert {p.name for p in CONFIGS} >= {"tuning_vs_waist.toml", "waist_location.toml"}


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_example_config_plans_against_its_layout(path):
    job = plan_job(load_config(path), command=f"modesim sweep {path.name}")
    assert job.grid.size > 1
    assert Path(job.meta.layout_path).is_file()
    assert all(a.units for a in job.grid.axes), "every example axis has units"


@pytest.mark.slow
def test_zipped_waist_example_runs_to_its_documented_shape():
    job = plan_job(load_config(SWEEPS / "waist_location.toml"), command="test")
    result = evaluate(job)
    assert result.shape == (3, 11) and result.names == ("P_refl", "PDH_I", "PDH_Q")
    waist = result.axes[1]
    assert [m.param for m in waist.members] == ["gin.z", "gin.w0"]
    np.testing.assert_allclose(waist.members[1].values, np.linspace(0.55e-3, 0.65e-3, 11))
    assert result.axes[0].units == "Hz"
    # demodulating at eom.f keeps the error signal alive at every modulation frequency
    assert np.all(np.abs(result["PDH_I"]) > 1e-3)
