"""Interrupting a real sweep process (kill -9, SIGTERM, Ctrl-C) leaves a valid result
file whose finished points are marked, and ``resume`` completes it with exactly the
numbers of an uninterrupted run, without recomputing what was saved."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from sweep_doubles import make_job, standard_axes

from modesim.errors import ModesimError
from modesim.results import read_result
from modesim.sweep.engine import evaluate, run_job

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]

SCRIPT = textwrap.dedent(
    """
    import sys
    from sweep_doubles import make_job, standard_axes
    from modesim.sweep.engine import Interrupted, run_job
    from modesim.sweep.executors import make_executor

    if __name__ == "__main__":  # worker processes (spawn) import this file again
        out, workers = sys.argv[1], int(sys.argv[2])
        job = make_job(standard_axes(), chunk_size=1, delay=0.1)
        try:
            run_job(job, out, executor=make_executor(workers), checkpoint_interval=0.0)
        except Interrupted as exc:
            sys.exit(128 + exc.signum)
        except KeyboardInterrupt:
            sys.exit(130)
    """
)


def _start(tmp_path: Path, workers: int = 1) -> tuple[subprocess.Popen, Path]:
    script = tmp_path / "sweep_script.py"
    script.write_text(SCRIPT)
    out = tmp_path / "sweep.h5"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), str(ROOT)]))
    proc = subprocess.Popen(
        [sys.executable, str(script), str(out), str(workers)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    return proc, out


def _wait_for_points(proc: subprocess.Popen, out: Path, n: int, timeout: float = 60.0) -> None:
    """Poll the sweep file until it marks at least ``n`` points done."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"sweep ended early: {proc.communicate()}")
        if out.exists():
            try:
                if read_result(out).sweep.points_done >= n:
                    return
            except ModesimError:
                pass
        time.sleep(0.02)
    proc.kill()
    raise AssertionError("sweep made no progress")


def _children(pid: int) -> list[int]:
    kids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            ppid = int(stat.rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                kids.append(int(entry.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _resume_and_compare(tmp_path: Path, out: Path) -> None:
    partial = read_result(out)
    assert partial.sweep is not None and not partial.complete
    saved = partial.sweep.points_done
    assert 0 < saved < 20
    # the saved points hold exactly their values
    reference = evaluate(make_job(standard_axes(), chunk_size=1))
    done = partial.sweep.done
    for name in reference.names:
        np.testing.assert_array_equal(partial[name][done], reference[name][done])
    log = tmp_path / "resumed.jsonl"
    run_job(make_job(standard_axes(), chunk_size=1, log_path=str(log)), out, resume=True)
    recomputed = [json.loads(s) for s in log.read_text().splitlines()]
    assert len(recomputed) == 20 - saved
    final = read_result(out)
    assert final.complete
    for name in reference.names:
        assert final[name].tobytes() == reference[name].tobytes()
    for node in reference.trace:
        for plane in ("qx", "qy"):
            assert final.trace[node][plane].tobytes() == reference.trace[node][plane].tobytes()


@pytest.mark.slow
def test_kill_9_leaves_a_valid_file_that_resumes_to_the_uninterrupted_numbers(tmp_path):
    proc, out = _start(tmp_path)
    _wait_for_points(proc, out, 3)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    _resume_and_compare(tmp_path, out)


@pytest.mark.parametrize(
    "sig, code, workers",
    [(signal.SIGTERM, 143, 1), (signal.SIGINT, 130, 1), (signal.SIGINT, 130, 2)],
)
@pytest.mark.slow
def test_sigterm_and_ctrl_c_save_progress_and_exit_with_the_signal_status(
    tmp_path, sig, code, workers
):
    proc, out = _start(tmp_path, workers)
    _wait_for_points(proc, out, 3)
    proc.send_signal(sig)
    proc.wait(timeout=20)
    assert proc.returncode == code
    # a graceful stop writes every finished chunk and leaves no temporary file
    assert not list(tmp_path.glob(".sweep.h5.*.tmp"))
    _resume_and_compare(tmp_path, out)


@pytest.mark.slow
def test_killing_a_sweep_with_workers_stops_the_workers_too(tmp_path):
    proc, out = _start(tmp_path, workers=2)
    _wait_for_points(proc, out, 3)
    workers = [pid for pid in _children(proc.pid) if _alive(pid)]
    assert len(workers) >= 2
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=10)
    deadline = time.monotonic() + 15
    while time.monotonic() < deadline and any(_alive(p) for p in workers):
        time.sleep(0.05)
    assert not any(_alive(p) for p in workers)
    _resume_and_compare(tmp_path, out)
