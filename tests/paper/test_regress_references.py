"""`modesim regress configs/reference` guards the paper's numbers: every reference passes,
every layout and sweep configuration of configs/paper has one, and a tampered reference
fails."""

import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from modesim.cli import main
from modesim.regress import find_manifests, load_reference

ROOT = Path(__file__).resolve().parents[2]
PAPER = ROOT / "configs" / "paper"
REFERENCE = ROOT / "configs" / "reference"


def regress(*args):
    return CliRunner().invoke(main, ["regress", *map(str, args)])


@pytest.mark.slow
@pytest.mark.slow  # reruns the references: several seconds
def test_every_reference_passes():
    r = regress(REFERENCE)
    assert r.exit_code == 0, r.output
    n = len(find_manifests(REFERENCE))
    assert f"in {n} references" in r.output.splitlines()[-1]
    assert "FAIL" not in r.output


def test_every_paper_layout_and_config_has_a_reference():
    refs = [load_reference(m) for m in find_manifests(REFERENCE)]
    sources = {ref.source.resolve() for ref in refs}
    layouts = {Path(ref.config.layout_path).resolve() for ref in refs}
    for path in sorted(PAPER.glob("*.toml")):
        assert path.resolve() in sources, f"{path.name} has no reference"
    for path in sorted(PAPER.glob("*.kat")):
        assert path.resolve() in sources | layouts, f"{path.name} has no reference"
    for ref in refs:
        assert ref.expected.is_file(), f"{ref.name}: expected result missing"


@pytest.mark.slow
@pytest.mark.slow  # reruns the references: several seconds
def test_a_tampered_reference_fails(tmp_path):
    shutil.copytree(PAPER, tmp_path / "paper")
    shutil.copytree(REFERENCE, tmp_path / "reference")
    target = tmp_path / "reference" / "large_signal_size.h5"
    with h5py.File(target, "r+") as f:
        data = f["outputs/QPD45.pringle"]
        values = data[()]
        values[3] *= 1 + 1e-9  # 2e-10 W: far below the physics, far above the 1e-12 tolerance
        data[...] = values
    r = regress(tmp_path / "reference")
    assert r.exit_code == 1, r.output
    failing = [line for line in r.output.splitlines() if "FAIL" in line and "large_signal" in line]
    assert any("QPD45.pringle" in line for line in failing), r.output
    rows = [line for line in r.output.splitlines() if line.startswith("large_signal_size ")]
    assert sum("PASS" in line for line in rows) == 2  # the other two outputs still pass
    assert r.output.splitlines()[-1].startswith("FAIL: 1 of ")


@pytest.mark.slow
@pytest.mark.slow  # reruns the references: several seconds
def test_update_restores_a_tampered_reference(tmp_path):
    shutil.copytree(PAPER, tmp_path / "paper")
    shutil.copytree(REFERENCE, tmp_path / "reference")
    # The stored references were computed on another machine: this one's BLAS and
    # numpy round differently (about 1e-19 absolute, 1e-13 relative), which --update
    # reports as "changed ... (within tolerance)". Refresh the copy here first, so
    # that "unchanged" below means untouched by the tampering.
    refresh = regress(tmp_path / "reference", "--update")
    assert refresh.exit_code == 0, refresh.output
    assert "beyond its tolerance" not in refresh.output
    target = tmp_path / "reference" / "thermal_lens.h5"
    with h5py.File(target) as f:
        refreshed = f["outputs/MM"][()]
    with h5py.File(target, "r+") as f:
        f["outputs/MM"][0] = 0.5
    r = regress(tmp_path / "reference", "--update")
    assert r.exit_code == 0, r.output
    assert "thermal_lens: MM changed by up to" in r.output
    assert "beyond its tolerance" in r.output
    assert "mode_converter: unchanged" in r.output
    with h5py.File(target) as f:
        assert np.array_equal(f["outputs/MM"][()], refreshed)
    assert regress(tmp_path / "reference").exit_code == 0
