"""The progress bar: drawn with an ETA on a terminal once a run lasts about a second,
never into a pipe, never for quick runs."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from modesim.sweep.progress import ProgressBar, format_duration

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


class Clock:
    def __init__(self) -> None:
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def test_bar_waits_for_the_delay_then_shows_count_percentage_and_eta():
    clock = Clock()
    out = io.StringIO()
    bar = ProgressBar(out, label="sweep", enabled=True, delay=1.0, interval=0.0, clock=clock)
    bar(0, 100)
    clock.t = 0.5
    bar(10, 100)
    assert out.getvalue() == ""  # quick so far: nothing drawn
    clock.t = 2.0
    bar(40, 100)
    text = out.getvalue()
    assert text.startswith("\rsweep [")
    assert " 40/100  40%" in text and "0:02 elapsed" in text
    # 40 points in 2 s -> the remaining 60 take 3 s
    assert "ETA 0:03" in text
    bar.close()
    assert out.getvalue().endswith("\n")


def test_eta_counts_only_points_computed_in_this_run():
    clock = Clock()
    out = io.StringIO()
    bar = ProgressBar(out, enabled=True, delay=0.0, interval=0.0, clock=clock)
    bar(50, 100)  # resumed with 50 points already in the file
    clock.t = 10.0
    bar(60, 100)
    # 10 new points in 10 s -> 40 left take 40 s
    assert "ETA 0:40" in bar.line()


def test_quick_runs_and_non_terminals_print_nothing():
    clock = Clock()
    out = io.StringIO()
    bar = ProgressBar(out, enabled=True, delay=1.0, clock=clock)
    bar(0, 10)
    clock.t = 0.3
    bar(10, 10)
    bar.close()
    assert out.getvalue() == ""
    pipe = io.StringIO()  # isatty() is False
    bar = ProgressBar(pipe, delay=0.0, clock=clock)
    assert not bar.enabled
    clock.t = 5.0
    bar(5, 10)
    bar.close()
    assert pipe.getvalue() == ""


def test_durations_format_as_minutes_and_hours():
    assert format_duration(0) == "0:00"
    assert format_duration(75.4) == "1:15"
    assert format_duration(3725) == "1:02:05"


SCRIPT = textwrap.dedent(
    """
    import sys
    from sweep_doubles import make_job, standard_axes
    from modesim.sweep.engine import evaluate
    from modesim.sweep.progress import ProgressBar

    if __name__ == "__main__":
        bar = ProgressBar(sys.stderr, label="sweep", interval=0.0)
        evaluate(make_job(standard_axes(), chunk_size=1, delay=0.08), progress=bar)
        bar.close()
        print("finished")
    """
)


def _run_script(tmp_path: Path, use_pty: bool, on_terminal=None) -> str:
    script = tmp_path / "progress_script.py"
    script.write_text(SCRIPT)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(HERE), str(ROOT)]))
    cmd = [sys.executable, str(script)]
    if not use_pty:
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
        assert proc.returncode == 0, proc.stderr
        assert "finished" in proc.stdout
        return proc.stderr
    text, proc = on_terminal(cmd, timeout=60, env=env, stdout=subprocess.PIPE)
    assert proc.wait(timeout=60) == 0
    return text


@pytest.mark.slow
def test_bar_appears_on_a_terminal(tmp_path, on_terminal):
    text = _run_script(tmp_path, use_pty=True, on_terminal=on_terminal)
    assert "\rsweep [" in text
    assert "ETA" in text
    assert "20/20 100%" in text


@pytest.mark.slow
def test_bar_stays_out_of_pipes(tmp_path):
    assert _run_script(tmp_path, use_pty=False) == ""
