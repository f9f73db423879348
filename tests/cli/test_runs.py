"""``modesim run``, ``sweep``, ``show`` and ``plot`` on real layouts: results as the
Python API computes them, the documented file, no overwrite without --force, no
partial file after a failure, resumable interrupted sweeps, workers that change no
bit, a progress bar only on terminals."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from click.testing import CliRunner

from modesim.api import parse
from modesim.cli import main
from modesim.cli.runs import parse_sets, parse_value
from modesim.errors import ModesimError
from modesim.results import read_result
from modesim.runner import run_model
from modesim.simulation import Simulation

CAVITY = textwrap.dedent(
    """\
    # a Fabry-Perot cavity with a mismatched input beam, scanned in tuning
    l laser P=1
    mod eom f=9M midx=0.1
    s s0 laser.p1 eom.p1 L=0.1
    s s1 eom.p2 ITM.p1 L=1
    m ITM R=0.99 T=0.01 Rc=-2.5
    s cav ITM.p2 ETM.p1 L=1
    m ETM R=0.999 T=0.001 Rc=2.5
    cav fp ITM.p2.o
    gauss g1 laser.p1.o w0=0.6m z=-0.5
    pd P_refl ITM.p1.o
    pd1 I_refl ITM.p1.o f=9M phase=0
    pd1 S_refl ITM.p1.o f=9M
    modes(maxtem=2)
    xaxis(ETM.phi, lin, -1, 1, 20)
    """
)

POINT = textwrap.dedent(
    """\
    l laser P=1
    s s1 laser.p1 M.p1 L=1
    m M R=0.5 T=0.5 xbeta=1u
    gauss g1 laser.p1.o w0=0.6m z=-0.5
    pd P_refl M.p1.o
    ad a00 M.p2.o f=0 n=0 m=0
    modes(maxtem=2)
    """
)

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A temporary working directory holding the layouts."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cavity.kat").write_text(CAVITY)
    (tmp_path / "point.kat").write_text(POINT)
    return tmp_path


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def sweep_config(path: Path, steps: int = 3, extra: str = "", chunk: int = 4) -> Path:
    path.write_text(
        textwrap.dedent(
            f"""\
            layout = "cavity.kat"
            maxtem = 2
            chunk_size = {chunk}
            outputs = ["P_refl", "S_refl"]
            {extra}
            [[axes]]
            param = "g1.w0"
            values = [0.5e-3, 0.6e-3]

            [[axes]]
            param = "ETM.phi"
            start = -0.5
            stop = 0.5
            steps = {steps}
            """
        )
    )
    return path


# ------------------------------------------------------------------------------ run
def test_run_writes_the_layout_stem_and_matches_the_simulation(work):
    res = invoke("run", "cavity.kat")
    assert res.exit_code == 0, res.output
    assert "wrote cavity.h5 (21 points)" in res.stdout
    assert res.stdout.splitlines()[0].startswith("  P_refl : ")
    result = read_result(work / "cavity.h5")
    assert result.shape == (21,) and result.names == ("P_refl", "I_refl", "S_refl")
    (axis,) = result.axes
    assert axis.param == "ETM.phi" and axis.units == "deg" and axis.scale == "lin"
    np.testing.assert_array_equal(axis.values, np.linspace(-1, 1, 21))
    sim = Simulation(parse(CAVITY, "cavity.kat"))
    direct = sim.compute([{"ETM.phi": float(v)} for v in axis.values])
    for name in result.names:
        np.testing.assert_allclose(result[name], direct[name], rtol=1e-12, atol=1e-15)
    assert result["S_refl"].dtype == np.complex128
    assert result.info["I_refl"].attrs == {"f": 9e6, "phase": 0.0}
    m = result.meta
    assert m.layout == CAVITY and m.layout_path == "cavity.kat" and m.maxtem == 2
    assert m.command.startswith("modesim run cavity.kat")
    # the beam at ITM.p1.o does not change with the tuning: stored once
    assert result.trace["ITM.p1.o"]["qx"].shape == ()


def test_run_never_overwrites_without_force(work):
    assert invoke("run", "point.kat").exit_code == 0
    before = (work / "point.h5").read_bytes()
    res = invoke("run", "point.kat")
    assert res.exit_code == 2
    assert "'point.h5' already exists" in res.stderr and "--force" in res.stderr
    assert (work / "point.h5").read_bytes() == before
    res = invoke("run", "point.kat", "--force", "-q")
    assert res.exit_code == 0 and res.stdout == ""


def test_single_point_prints_one_value_per_output(work):
    res = invoke("run", "point.kat", "-o", "p.h5")
    assert res.exit_code == 0
    result = read_result(work / "p.h5")
    assert result.shape == () and result["P_refl"].shape == ()
    assert f"  P_refl = {result['P_refl'][()]:.6g} W" in res.stdout
    assert "  a00    = " in res.stdout and "sqrt(W)" in res.stdout


def test_set_and_maxtem_are_applied_and_recorded(work):
    res = invoke(
        "run",
        "cavity.kat",
        "--set",
        "ITM.Rc=-2.4",
        "--set",
        "g1.w0=0.55m",
        "--maxtem",
        "3",
        "-o",
        "o.h5",
        "-q",
    )
    assert res.exit_code == 0, res.output
    result = read_result(work / "o.h5")
    assert dict(result.meta.overrides) == {"ITM.Rc": -2.4, "g1.w0": 0.55e-3}
    assert result.meta.maxtem == 3
    api = run_model(
        parse(CAVITY, "cavity.kat"), maxtem=3, overrides={"ITM.Rc": -2.4, "g1.w0": 0.55e-3}
    )
    for name in api.names:
        assert api[name].tobytes() == result[name].tobytes()


def test_x2axis_gives_a_two_dimensional_result(work):
    (work / "two.kat").write_text(
        POINT + "x2axis(M.phi, lin, -1, 1, 3, g1.w0, log, 0.5m, 0.7m, 2)\n"
    )
    assert invoke("run", "two.kat", "-q").exit_code == 0
    result = read_result(work / "two.h5")
    assert result.shape == (4, 3) and result["P_refl"].shape == (4, 3)
    assert result.axes[1].scale == "log" and result.axes[1].units == "m"
    # the beam at the mirror changes with g1.w0: stored over the grid
    qx = result.trace["M.p1.o"]["qx"]
    assert qx.shape == (4, 3)
    np.testing.assert_array_equal(qx[0], qx[3])  # but not with M.phi
    assert len(set(qx[0].tolist())) == 3


def test_x3axis_with_relative_axes_adds_the_nominal_values(work):
    (work / "three.kat").write_text(
        POINT + "x3axis(M.phi, lin, 0, 1, 1, M.xbeta, lin, 0, 1u, 2, g1.w0, lin, 0, 0.1m, 1, "
        "relative=true)\n"
    )
    assert invoke("run", "three.kat", "-q").exit_code == 0
    result = read_result(work / "three.h5")
    assert result.shape == (2, 3, 2)
    phi, beta, w0 = result.axes
    np.testing.assert_array_equal(beta.values, 1e-6 + np.linspace(0, 1e-6, 3))
    np.testing.assert_allclose(w0.values, [0.6e-3, 0.7e-3], rtol=1e-15)
    assert w0.members[0].relative and w0.members[0].nominal == 0.6e-3
    assert beta.units == "rad" and phi.units == "deg"


def test_bad_layout_is_reported_with_its_position_and_nothing_is_written(work):
    (work / "broken.kat").write_text("l laser P=1\nm M R=0.5 T=0.5 Rcc=2\n")
    res = invoke("run", "broken.kat")
    assert res.exit_code == 2
    assert "broken.kat:2:" in res.stderr and "Traceback" not in res.stderr
    assert not list(work.glob("*.h5"))


def test_failure_mid_run_leaves_no_partial_file(work):
    # ITM.T grows until R + T > 1: the second point of the sweep is invalid
    (work / "bad.kat").write_text(
        CAVITY.replace("xaxis(ETM.phi, lin, -1, 1, 20)", "xaxis(ITM.T, lin, 0.001, 0.5, 10)")
    )
    res = invoke("run", "bad.kat")
    assert res.exit_code == 2
    assert "bad.kat:" in res.stderr and "ITM" in res.stderr
    assert sorted(p.name for p in work.iterdir()) == ["bad.kat", "cavity.kat", "point.kat"]


def test_set_values_parse_like_layout_numbers():
    assert parse_value("1m") == 1e-3 and parse_value("9M") == 9e6
    assert parse_value("2") == 2 and parse_value("-2.5e-3") == -2.5e-3
    assert parse_value("inf") == float("inf") and parse_value("am") == "am"
    assert parse_sets(("a.b=1", "v = 2u")) == {"a.b": 1, "v": 2e-6}
    with pytest.raises(ModesimError, match="PARAM=VALUE"):
        parse_sets(("ITM.Rc",))


def test_unknown_set_target_is_a_clear_error(work):
    res = invoke("run", "cavity.kat", "--set", "ITM.Rcc=2")
    assert res.exit_code == 2 and "ITM.Rcc" in res.stderr and "Traceback" not in res.stderr


# ---------------------------------------------------------------------------- sweep
def test_two_dimensional_sweep_config(work):
    sweep_config(work / "scan.toml")
    res = invoke("sweep", "scan.toml", "-q")
    assert res.exit_code == 0, res.output
    result = read_result(work / "scan.h5")
    assert result.shape == (2, 4) and result.names == ("P_refl", "S_refl")
    assert [a.param for a in result.axes] == ["g1.w0", "ETM.phi"]
    assert result.complete and result.sweep.chunk_size == 4
    sim = Simulation(parse(CAVITY, "cavity.kat"), maxtem=2)
    points = [
        {"g1.w0": w, "ETM.phi": p} for w in (0.5e-3, 0.6e-3) for p in np.linspace(-0.5, 0.5, 4)
    ]
    direct = sim.compute(points)
    np.testing.assert_allclose(result["P_refl"].reshape(-1), direct["P_refl"], rtol=1e-12)
    with h5py.File(work / "scan.h5") as f:
        assert f.attrs["complete"] == 1 and "config" in f["sweep"].attrs


@pytest.mark.slow
def test_workers_2_equal_workers_1_bit_for_bit(work):
    sweep_config(work / "scan.toml", steps=5)
    assert invoke("sweep", "scan.toml", "-o", "one.h5", "-q").exit_code == 0
    assert invoke("sweep", "scan.toml", "-o", "two.h5", "--workers", "2", "-q").exit_code == 0
    one, two = read_result(work / "one.h5"), read_result(work / "two.h5")
    for name in one.names:
        assert one[name].tobytes() == two[name].tobytes()
    for node in one.trace:
        for plane in ("qx", "qy"):
            assert one.trace[node][plane].tobytes() == two.trace[node][plane].tobytes()


@pytest.mark.slow
def test_sweep_refuses_to_overwrite_and_to_resume_another_sweep(work):
    sweep_config(work / "scan.toml")
    assert invoke("sweep", "scan.toml", "-q").exit_code == 0
    res = invoke("sweep", "scan.toml")
    assert res.exit_code == 2 and "--resume" in res.stderr
    before = (work / "scan.h5").read_bytes()
    res = invoke("sweep", "scan.toml", "--resume")  # complete: nothing to do
    assert res.exit_code == 0 and "nothing to do" in res.stdout
    assert (work / "scan.h5").read_bytes() == before
    sweep_config(work / "scan.toml", steps=4)
    res = invoke("sweep", "scan.toml", "--resume")
    assert res.exit_code == 2 and "different sweep" in res.stderr
    res = invoke("sweep", "scan.toml", "--resume", "--force")
    assert res.exit_code == 2 and "contradict" in res.stderr
    assert invoke("sweep", "scan.toml", "--force", "-q").exit_code == 0


def test_sweep_config_errors_point_into_the_config(work):
    (work / "bad.toml").write_text(
        'layout = "cavity.kat"\n[[axes]]\nparam = "ETM.phi"\nvalue = [1]\n'
    )
    res = invoke("sweep", "bad.toml")
    assert res.exit_code == 2
    assert "bad.toml:4:1: unknown key 'value' in axis 1" in res.stderr
    assert "did you mean 'values'?" in res.stderr


def _cli(args: list[str], env: dict[str, str] | None = None, **kw) -> subprocess.Popen:
    """``modesim ARGS`` in a fresh process (from this source tree)."""
    full_env = dict(os.environ, PYTHONPATH=str(ROOT), **(env or {}))
    return subprocess.Popen(
        [sys.executable, "-c", "from modesim.cli import main; main()", *args], env=full_env, **kw
    )


@pytest.mark.slow
def test_killed_sweep_resumes_to_the_uninterrupted_numbers(work):
    # 2 x 300 points in chunks of 2, the file rewritten after every chunk: a run long
    # enough to be caught in the middle however fast the simulation is
    sweep_config(work / "scan.toml", steps=299, extra="checkpoint_interval = 0", chunk=2)
    proc = _cli(["sweep", "scan.toml"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    out = work / "scan.h5"
    _wait_for_saved_points(proc, out, 4)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    partial = read_result(out)
    assert not partial.complete and 4 <= partial.sweep.points_done < 600
    # resume (and compare) with the default checkpointing: it does not change the numbers
    sweep_config(work / "scan.toml", steps=299, chunk=2)
    res = invoke("sweep", "scan.toml", "--resume", "-q")
    assert res.exit_code == 0, res.output
    assert invoke("sweep", "scan.toml", "-o", "straight.h5", "-q").exit_code == 0
    resumed, straight = read_result(out), read_result(work / "straight.h5")
    assert resumed.complete
    for name in straight.names:
        assert resumed[name].tobytes() == straight[name].tobytes()


def _wait_for_saved_points(proc: subprocess.Popen, out: Path, n: int) -> None:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        try:
            if read_result(out).sweep.points_done >= n:
                return
        except ModesimError:
            pass
        time.sleep(0.01)
    raise AssertionError("the sweep made no progress")


@pytest.mark.slow
def test_ctrl_c_saves_the_sweep_and_says_how_to_continue(work):
    sweep_config(work / "scan.toml", steps=299, extra="checkpoint_interval = 0", chunk=2)
    proc = _cli(["sweep", "scan.toml"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    out = work / "scan.h5"
    _wait_for_saved_points(proc, out, 4)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "modesim sweep scan.toml --resume" in stderr
    assert "points are saved in scan.h5" in stderr and "Traceback" not in stderr
    assert "\r" not in stderr  # a pipe: no progress bar
    assert not read_result(out).complete


def _run_on_terminal(on_terminal, args: list[str]) -> tuple[str, str]:
    """Run the CLI with stderr on a pseudo-terminal; (terminal text, stdout)."""
    cmd = [sys.executable, "-c", "from modesim.cli import main; main()", *args]
    env = dict(os.environ, PYTHONPATH=str(ROOT), MODESIM_PROGRESS_DELAY="0")
    text, proc = on_terminal(cmd, stdout=subprocess.PIPE, env=env)
    stdout = proc.stdout.read().decode()
    assert proc.wait(timeout=120) == 0
    return text, stdout


@pytest.mark.slow
def test_progress_bar_appears_on_a_terminal(work, on_terminal):
    # the bar's delay is set to 0 so that the test does not depend on how fast it runs
    text, stdout = _run_on_terminal(on_terminal, ["run", "cavity.kat"])
    assert "\rrun [" in text and "21/21 100%" in text and "elapsed" in text
    assert "wrote cavity.h5 (21 points)" in stdout and "\r" not in stdout


@pytest.mark.slow
def test_quiet_hides_the_progress_bar_on_a_terminal(work, on_terminal):
    text, stdout = _run_on_terminal(on_terminal, ["run", "cavity.kat", "--quiet"])
    assert text == "" and stdout == ""


@pytest.mark.slow
def test_no_progress_bar_when_stderr_is_not_a_terminal(work):
    proc = _cli(
        ["run", "cavity.kat"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env={"MODESIM_PROGRESS_DELAY": "0"},
    )
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0 and stderr == b""
    assert b"wrote cavity.h5" in stdout


# ----------------------------------------------------------------------- show, plot
def test_show_prints_metadata_and_outputs(work):
    invoke("run", "cavity.kat", "-q")
    res = invoke("show", "cavity.h5")
    assert res.exit_code == 0
    assert "layout:    cavity.kat" in res.stdout
    assert "ETM.phi: 21 points lin -1 .. 1 deg" in res.stdout
    assert "I_refl  pd1 @ ITM.p1.o f=9e+06 phase=0 [float64]" in res.stdout
    res = invoke("show", "missing.h5")
    assert res.exit_code == 2 and "no such file" in res.stderr


@pytest.mark.slow
def test_plot_writes_a_figure(work):
    pytest.importorskip("matplotlib")
    invoke("run", "cavity.kat", "-q")
    res = invoke("plot", "cavity.h5", "P_refl", "S_refl", "--part", "abs", "-o", "fig.png")
    assert res.exit_code == 0, res.output
    assert (work / "fig.png").read_bytes()[:4] == b"\x89PNG"
    res = invoke("plot", "cavity.h5", "P_ref", "-o", "x.png")
    assert res.exit_code == 2 and "did you mean 'P_refl'" in res.stderr


def test_plot_without_matplotlib_says_how_to_install_it(work, monkeypatch):
    invoke("run", "cavity.kat", "-q")
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    res = invoke("plot", "cavity.h5", "-o", "fig.png")
    assert res.exit_code == 2
    assert "needs matplotlib" in res.stderr and "pip install 'modesim[plot]'" in res.stderr


@pytest.mark.slow
def test_xarray_reads_a_run_with_named_dimensions(work):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    invoke("run", "cavity.kat", "-q")
    tree = xr.open_datatree(work / "cavity.h5", engine="h5netcdf")
    try:
        ds = tree["outputs"].to_dataset()
        assert ds["P_refl"].dims == ("ETM.phi",)
        np.testing.assert_array_equal(ds["ETM.phi"].values, np.linspace(-1, 1, 21))
        assert ds["S_refl"].dtype == np.complex128
    finally:
        tree.close()
