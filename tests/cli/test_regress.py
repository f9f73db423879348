"""`modesim regress [DIR] [--update]` on small synthetic references: the table, exit
statuses, what --update reports and rewrites, and the manifest's mistakes reported as
FILE:LINE:COL with a hint (exit 2, never a traceback)."""

import os

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from modesim.cli import main

# A plane-wave Fabry-Perot cavity swept through resonance: P_refl, the PDH signal and a
# field amplitude, all analytic (exact to rounding), so the checks below are sharp.
LAYOUT = """\
l L0 P={power}
s s0 L0.p1 EOM.p1 L=0.1
mod EOM f=9M midx=0.2
s s1 EOM.p2 ITM.p1 L=0.2
m ITM R=0.99 T=0.01
s sc ITM.p2 ETM.p1 L=1
m ETM R=0.999 T=0.001
pd P_refl ITM.p1.o
pd1 PDH ITM.p1.o f=9M phase=0
ad a_trans ETM.p2.o f=0
xaxis(ETM.phi, lin, -1, 1, 8)
"""

MANIFEST = """\
# a plane-wave cavity scan
source = "fp.kat"

[tolerances]
"*" = {{ abs = 1e-13, rel = {rel} }}   # exact values; rounding ~1e-16
"""


def regress(*args):
    return CliRunner().invoke(main, ["regress", *map(str, args)])


@pytest.fixture
def refdir(tmp_path):
    d = tmp_path / "ref"
    d.mkdir()
    (d / "fp.kat").write_text(LAYOUT.format(power=1))
    (d / "fp.toml").write_text(MANIFEST.format(rel=0))
    return d


def test_missing_expected_result_fails_and_update_creates_it(refdir):
    r = regress(refdir)
    assert r.exit_code == 1
    assert "no expected result fp.h5" in r.output and "--update" in r.output
    r = regress(refdir, "--update")
    assert r.exit_code == 0, r.output
    assert "fp: created fp.h5 (3 outputs)" in r.output
    assert (refdir / "fp.h5").is_file()


def test_table_of_a_passing_run(refdir):
    regress(refdir, "--update")
    r = regress(refdir)
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    header = lines[0].split()
    assert header[:2] == ["layout", "output"]
    for word in ("max", "abs", "dev", "rel", "tolerance", "result"):
        assert word in header
    rows = [line for line in lines if line.startswith("fp ")]
    assert [row.split()[1] for row in rows] == ["P_refl", "PDH", "a_trans"]
    assert all(row.rstrip().endswith("PASS") for row in rows)
    assert "abs 1e-13, rel 0" in rows[0]
    assert lines[-1] == "PASS: 3 outputs in 1 references"


def test_changed_physics_fails_then_update_reports_and_rewrites(refdir):
    regress(refdir, "--update")
    (refdir / "fp.kat").write_text(LAYOUT.format(power=1.001))
    r = regress(refdir)
    assert r.exit_code == 1
    rows = {line.split()[1]: line for line in r.output.splitlines() if line.startswith("fp ")}
    assert all("FAIL" in rows[name] for name in ("P_refl", "PDH", "a_trans"))
    assert r.output.splitlines()[-1].startswith("FAIL: 3 of 3 outputs in fp")
    r = regress(refdir, "--update")
    assert r.exit_code == 0
    assert "fp: the layout text changed" in r.output
    assert "fp: P_refl changed by up to" in r.output and "beyond its tolerance" in r.output
    assert "fp: rewrote fp.h5" in r.output
    assert regress(refdir).exit_code == 0


def test_change_within_tolerance_passes(refdir):
    (refdir / "fp.toml").write_text(MANIFEST.format(rel=1e-3))
    regress(refdir, "--update")
    (refdir / "fp.kat").write_text(LAYOUT.format(power=1.0001))  # 1e-4 relative
    r = regress(refdir)
    assert r.exit_code == 0, r.output


def test_update_leaves_unchanged_references_alone(refdir):
    regress(refdir, "--update")
    target = refdir / "fp.h5"
    before = target.read_bytes()
    os.utime(target, (1_000_000, 1_000_000))
    r = regress(refdir, "--update")
    assert r.exit_code == 0
    assert "fp: unchanged" in r.output
    assert "0 of 1 references rewritten" in r.output
    assert target.read_bytes() == before and target.stat().st_mtime == 1_000_000


def test_a_tampered_value_fails_exactly_that_output(refdir):
    regress(refdir, "--update")
    with h5py.File(refdir / "fp.h5", "r+") as f:
        values = f["outputs/PDH"][()]
        values[4] += 1e-12
        f["outputs/PDH"][...] = values
    r = regress(refdir)
    assert r.exit_code == 1
    rows = {line.split()[1]: line for line in r.output.splitlines() if line.startswith("fp ")}
    assert "FAIL" in rows["PDH"] and "PASS" in rows["P_refl"] and "PASS" in rows["a_trans"]
    assert "1.00e-12" in rows["PDH"]  # the max abs dev column


def test_manifest_can_reshape_the_axes_and_append_probes(refdir):
    text = """\
source = "fp.kat"
outputs = ["P_refl", "P_circ"]
append = "pd P_circ ETM.p1.i"

[[axes]]
param = "ETM.phi"
values = [0.0, 0.05]

[tolerances]
"*" = { abs = 1e-13, rel = 1e-13 }   # exact values
"""
    (refdir / "fp.toml").write_text(text)
    r = regress(refdir, "--update")
    assert r.exit_code == 0, r.output
    with h5py.File(refdir / "fp.h5") as f:
        assert sorted(f["outputs"]) == ["P_circ", "P_refl"]
        assert np.array_equal(f["axes/ETM.phi"][()], [0.0, 0.05])
    # a different grid in the manifest is a failure of the axes, not of the numbers
    (refdir / "fp.toml").write_text(text.replace("[0.0, 0.05]", "[0.0, 0.06]"))
    r = regress(refdir)
    assert r.exit_code == 1
    assert "(axes)" in r.output and "other values" in r.output


def test_a_sweep_configuration_as_source(refdir):
    cfg = refdir / "sweeps"
    cfg.mkdir()
    (cfg / "scan.toml").write_text(
        'layout = "../fp.kat"\noutputs = ["PDH"]\n\n'
        '[[axes]]\nparam = "ETM.phi"\nstart = -0.5\nstop = 0.5\nsteps = 4\n'
    )
    (refdir / "fp.toml").write_text(MANIFEST.format(rel=0).replace("fp.kat", "sweeps/scan.toml"))
    r = regress(refdir, "--update")
    assert r.exit_code == 0, r.output
    assert "(1 outputs)" in r.output
    assert regress(refdir).exit_code == 0


@pytest.mark.parametrize(
    ("manifest", "message", "where", "hint"),
    [
        (
            'source = "fp.kat"\n[tolerance]\n"*" = { abs = 0, rel = 0 }\n',
            "unknown key 'tolerance'",
            ":2:",
            "did you mean 'tolerances'?",
        ),
        (
            'source = "nope.kat"\n[tolerances]\n"*" = { abs = 0, rel = 0 }\n',
            "source 'nope.kat' not found",
            ":1:1:",
            "relative to the manifest",
        ),
        (
            'source = "fp.kat"\n[tolerances]\n"*" = { abs = 1e-12 }\n',
            "needs both abs and rel",
            ":3:1:",
            "tolerances",
        ),
        (
            'source = "fp.kat"\n[tolerances]\n"*" = { abs = -1, rel = 0 }\n',
            "abs must be >= 0",
            ":3:1:",
            None,
        ),
        ('source = "fp.kat"\n', "needs a [tolerances] table", None, "abs = 1e-12"),
        ('source = "fp.kat\n', "invalid TOML", ":1:", None),
        (
            'source = "fp.kat"\nmaxtem = -1\n[tolerances]\n"*" = { abs = 0, rel = 0 }\n',
            "maxtem must be a whole number >= 0",
            ":2:1:",
            None,
        ),
    ],
)
def test_manifest_mistakes_are_reported_with_positions(refdir, manifest, message, where, hint):
    (refdir / "fp.toml").write_text(manifest)
    r = regress(refdir)
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output
    assert message in r.output
    if where is not None:
        assert f"fp.toml{where}" in r.output
    if hint is not None:
        assert hint in r.output


def test_missing_and_misspelt_tolerances(refdir):
    (refdir / "fp.toml").write_text(
        'source = "fp.kat"\n[tolerances]\n"P_refl" = { abs = 0, rel = 0 }\n'
    )
    regress(refdir, "--update")
    r = regress(refdir)
    assert r.exit_code == 2
    assert "no tolerance for output 'PDH'" in r.output
    (refdir / "fp.toml").write_text(
        'source = "fp.kat"\n[tolerances]\n"*" = { abs = 0, rel = 0 }\n'
        '"P_reft" = { abs = 0, rel = 0 }\n'
    )
    r = regress(refdir)
    assert r.exit_code == 2
    assert "tolerance 'P_reft' names no output" in r.output
    assert "did you mean 'P_refl'?" in r.output
    assert "fp.toml:4:1" in r.output


def test_directory_problems(tmp_path):
    r = regress(tmp_path / "missing")
    assert r.exit_code == 2 and "no reference directory or manifest" in r.output
    (tmp_path / "empty").mkdir()
    r = regress(tmp_path / "empty")
    assert r.exit_code == 2 and "holds no reference manifests" in r.output


def test_a_single_manifest_can_be_given(refdir):
    regress(refdir, "--update")
    r = regress(refdir / "fp.toml")
    assert r.exit_code == 0, r.output
    assert "PASS: 3 outputs in 1 references" in r.output
