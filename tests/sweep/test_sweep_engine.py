"""The sweep engine: every grid point evaluated once, stored in its place; checkpoints
that are valid result files; resume without recomputation; identical numbers with 1
and 2 worker processes. Uses the analytic test double of sweep_doubles.py."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sweep_doubles import AnalyticRecipe, axis, expected, make_job, standard_axes

from modesim.errors import ModesimError
from modesim.results import read_result, write_result
from modesim.sweep.engine import evaluate, run_job
from modesim.sweep.executors import InProcessExecutor, LocalProcessExecutor, WorkerError


def _grid_expected(result):
    x = result.axes[0].values[:, None]
    y = result.axes[1].values[None, :]
    return expected(x, y, 0.5)


def test_every_point_holds_the_closed_form_at_its_grid_position():
    result = evaluate(make_job(standard_axes(), chunk_size=3))
    assert result.shape == (5, 4)
    want = _grid_expected(result)
    for name in ("P", "S.I", "S.Q", "F"):
        np.testing.assert_array_equal(result[name], want[name])
    assert result["F"].shape == (5, 4, 3)
    assert result["S.I"].dtype == np.complex128 and result["P"].dtype == np.float64
    # n1.qx changes with a.x (outer axis) only but still varies: kept on the grid
    np.testing.assert_array_equal(
        result.trace["n1"]["qx"], np.broadcast_to(want["trace/n1/qx"], (5, 4))
    )
    # n1.qy is the same everywhere: stored once, as a scalar
    assert result.trace["n1"]["qy"].shape == ()
    assert result.trace["n1"]["qy"][()] == 0.3 + 0.2j
    assert result.complete


def test_single_point_gives_scalars():
    result = evaluate(make_job((), chunk_size=8))
    assert result.shape == ()
    want = expected(1.0, 2.0, 0.5)
    assert result["P"].shape == () and result["P"][()] == want["P"]
    assert result["F"].shape == (3,)
    np.testing.assert_array_equal(result["F"], want["F"])


def test_zipped_parameters_move_together(tmp_path):
    from modesim.results import Axis, AxisParam

    zipped = Axis("xy", (AxisParam("a.x", [0.0, 1.0, 2.0]), AxisParam("b.y", [5.0, 6.0, 7.0])))
    result = evaluate(make_job((zipped,), chunk_size=2))
    # P = x**2 + y with x and y taking their i-th values together
    np.testing.assert_array_equal(
        result["P"], np.array([0.0, 1.0, 4.0]) + np.array([5.0, 6.0, 7.0])
    )


def test_points_kept_are_filtered_by_output_or_detector_name():
    job = make_job(standard_axes())
    from dataclasses import replace

    result = evaluate(replace(job, keep=("S", "P")))
    assert result.names == ("P", "S.I", "S.Q")
    with pytest.raises(ModesimError, match=r"did you mean 'S\.Q'"):
        evaluate(replace(job, keep=("S.q",)))


def test_progress_reports_every_chunk():
    calls = []
    evaluate(make_job(standard_axes(), chunk_size=6), progress=lambda d, t: calls.append((d, t)))
    assert calls == [(0, 20), (6, 20), (12, 20), (18, 20), (20, 20)]


@pytest.mark.slow
def test_checkpoints_are_complete_valid_files(tmp_path):
    out = tmp_path / "sweep.h5"
    seen = []

    def sink(result):
        write_result(result, out, overwrite=True)
        back = read_result(out)
        seen.append(back.sweep.points_done)
        done = back.sweep.done
        want = _grid_expected(back)
        np.testing.assert_array_equal(back["P"][done], want["P"][done])
        assert np.all(np.isnan(back["P"][~done]))

    evaluate(
        make_job(standard_axes(), chunk_size=3),
        checkpoint=sink,
        checkpoint_interval=0.0,
        with_state=True,
    )
    # the first checkpoint is an empty, valid file; then one per chunk of 3 points
    assert seen == [0, 3, 6, 9, 12, 15, 18, 20]


def test_failure_mid_sweep_saves_the_finished_chunks(tmp_path):
    out = tmp_path / "sweep.h5"
    job = make_job(standard_axes(), chunk_size=4, fail_on_call=3)
    with pytest.raises(RuntimeError, match="on purpose"):
        run_job(job, out, checkpoint_interval=3600.0)
    back = read_result(out)
    assert back.sweep.points_done == 8 and not back.complete
    assert back.sweep.done.reshape(-1)[:8].all()


@pytest.mark.slow
def test_resume_computes_only_missing_points_and_matches_uninterrupted(tmp_path):
    log = tmp_path / "points.jsonl"
    reference = evaluate(make_job(standard_axes(), chunk_size=4))
    out = tmp_path / "sweep.h5"
    with pytest.raises(RuntimeError):
        run_job(make_job(standard_axes(), chunk_size=4, fail_on_call=4, log_path=str(log)), out)
    first = [json.loads(s) for s in log.read_text().splitlines()]
    assert len(first) == 12
    log.unlink()
    resumed = run_job(make_job(standard_axes(), chunk_size=4, log_path=str(log)), out, resume=True)
    second = [json.loads(s) for s in log.read_text().splitlines()]
    assert len(second) == 8  # only the 8 points not done
    assert not {json.dumps(p, sort_keys=True) for p in first} & {
        json.dumps(p, sort_keys=True) for p in second
    }
    back = read_result(out)
    assert back.complete and resumed.complete
    for name in reference.names:
        np.testing.assert_array_equal(back[name], reference[name])
        np.testing.assert_array_equal(resumed[name], reference[name])
    for node in reference.trace:
        for plane in ("qx", "qy"):
            np.testing.assert_array_equal(back.trace[node][plane], reference.trace[node][plane])


@pytest.mark.slow
def test_existing_file_is_neither_overwritten_nor_resumed_without_asking(tmp_path):
    out = tmp_path / "sweep.h5"
    run_job(make_job(standard_axes()), out)
    before = out.read_bytes()
    with pytest.raises(ModesimError, match="already exists") as err:
        run_job(make_job(standard_axes()), out)
    assert "--resume" in err.value.format() and "--force" in err.value.format()
    assert out.read_bytes() == before
    # a complete file resumes to itself, recomputing nothing
    log = tmp_path / "log"
    run_job(make_job(standard_axes(), log_path=str(log)), out, resume=True)
    assert not log.exists()
    run_job(make_job(standard_axes()), out, force=True)
    assert read_result(out).complete


def test_resume_refuses_a_file_from_another_sweep(tmp_path):
    out = tmp_path / "sweep.h5"
    with pytest.raises(RuntimeError):
        run_job(make_job(standard_axes(), fail_on_call=2), out)
    other_axes = (axis("a.x", np.linspace(-1.0, 1.0, 6)), standard_axes()[1])
    with pytest.raises(ModesimError, match="different sweep"):
        run_job(make_job(other_axes), out, resume=True)
    with pytest.raises(ModesimError, match="different sweep"):
        run_job(make_job(standard_axes(), chunk_size=5), out, resume=True)


@pytest.mark.slow
def test_two_worker_processes_give_the_same_bits_as_one():
    job = make_job(standard_axes(), chunk_size=3)
    one = evaluate(job, InProcessExecutor())
    two = evaluate(job, LocalProcessExecutor(2))
    for name in one.names:
        assert one[name].tobytes() == two[name].tobytes()
    for node in one.trace:
        for plane in ("qx", "qy"):
            assert one.trace[node][plane].tobytes() == two.trace[node][plane].tobytes()


@pytest.mark.slow
def test_worker_errors_come_back_as_errors():
    job = make_job(standard_axes())
    from dataclasses import replace

    with pytest.raises(ModesimError, match="layout is broken"):
        evaluate(replace(job, recipe=AnalyticRecipe(fail_on_build=True)), LocalProcessExecutor(2))
    with pytest.raises(WorkerError, match="on purpose"):
        evaluate(replace(job, recipe=AnalyticRecipe(fail_on_call=2)), LocalProcessExecutor(2))
