"""The Python API end to end: ``modesim.load`` -> ``model.run`` -> ``Result`` ->
``to_hdf5`` -> ``modesim.open_result`` gives back the same numbers and metadata."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import modesim
from modesim.errors import ModesimError

LAYOUT = Path(__file__).resolve().parents[2] / "configs" / "sweeps" / "fabry_perot_readout.kat"


@pytest.mark.slow
def test_run_write_and_read_back(tmp_path):
    model = modesim.load(LAYOUT)
    result = model.run(maxtem=2, overrides={"ITM.Rc": -2.4})
    assert result.shape == (101,) and result.axes[0].param == "ETM.phi"
    assert result["PDH_I"].shape == (101,) and result["carrier00"].dtype == np.complex128
    assert result.meta.maxtem == 2 and dict(result.meta.overrides) == {"ITM.Rc": -2.4}
    assert result.meta.layout == LAYOUT.read_text()
    path = result.to_hdf5(tmp_path / "fp.h5")
    with pytest.raises(ModesimError, match="already exists"):
        result.to_hdf5(path)
    again = modesim.open_result(path)
    assert again.names == result.names and again.axes == result.axes
    for name in result.names:
        assert again[name].tobytes() == result[name].tobytes()
    assert again.meta == result.meta


@pytest.mark.slow
def test_progress_callback_sees_every_point():
    calls = []
    modesim.load(LAYOUT).run(maxtem=0, progress=lambda done, total: calls.append((done, total)))
    assert calls[0] == (0, 101) and calls[-1] == (101, 101)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
