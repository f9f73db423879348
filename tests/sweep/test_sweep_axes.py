"""Sweep axes and grids: FINESSE 3's xaxis values (steps N -> N + 1 points, lin and
log, relative adds the nominal value), C-order points, chunks that tile the grid."""

from __future__ import annotations

import numpy as np
import pytest

from modesim.errors import ModesimError
from modesim.model.core import Analysis, Component, Model, SweepAxis
from modesim.results import Axis, AxisParam
from modesim.sweep.axes import axes_from_analysis, nominal_value, param_units, range_values
from modesim.sweep.grid import Grid, default_chunk_size


def hand_model(*axes: SweepAxis) -> Model:
    """A model built by hand (no layout program): enough for the axis machinery."""
    etm = Component("ETM", "mirror", ("p1", "p2"), {"phi": 10.0, "Rc": float("inf"), "R": 0.9})
    laser = Component("l1", "laser", ("p1",), {"P": 2.0, "f": 0.0, "phase": 0.0})
    return Model(
        components={"ETM": etm, "l1": laser},
        links=(),
        variables={"v": 0.5},
        analysis=Analysis("xaxis" if axes else "noxaxis", tuple(axes)),
    )


def test_lin_range_has_steps_plus_one_evenly_spaced_points():
    v = range_values(-10.0, 10.0, 4, "lin")
    np.testing.assert_array_equal(v, [-10.0, -5.0, 0.0, 5.0, 10.0])


def test_log_range_is_evenly_spaced_in_log10_as_finesse():
    v = range_values(1.0, 1000.0, 3, "log")
    # FINESSE 3: logspace(log10(start), log10(stop), steps + 1)
    np.testing.assert_array_equal(v, np.logspace(0.0, 3.0, 4))
    np.testing.assert_allclose(v, [1.0, 10.0, 100.0, 1000.0], rtol=1e-15)


@pytest.mark.parametrize(
    "args, message",
    [
        ((0.0, 1.0, 0, "lin"), "at least 1"),
        ((0.0, 1.0, 2.5, "lin"), "whole number"),
        ((-1.0, 1.0, 3, "log"), "> 0"),
        ((0.0, 1.0, 3, "lgo"), "did you mean 'log'"),
    ],
)
def test_bad_ranges_are_reported(args, message):
    with pytest.raises(ModesimError, match=message):
        range_values(*args)


def test_relative_axes_add_the_nominal_value_for_lin_and_log():
    # FINESSE 3.0.2 Sweep: value = nominal + axis value, for log too (checked:
    # xaxis(l1.P, log, 1, 10, 2, relative=True) with P=2 gives 3, 5.162, 12).
    model = hand_model(
        SweepAxis("ETM.phi", "lin", -1.0, 1.0, 2, relative=True),
        SweepAxis("l1.P", "log", 1.0, 10.0, 2, relative=True),
    )
    phi, power = axes_from_analysis(model)
    np.testing.assert_array_equal(phi.values, [9.0, 10.0, 11.0])
    assert phi.members[0].relative and phi.members[0].nominal == 10.0
    np.testing.assert_allclose(power.values, [3.0, 2.0 + 10**0.5, 12.0], rtol=1e-15)
    assert phi.units == "deg" and power.units == "W"


def test_noxaxis_has_no_axes_and_one_point():
    grid = Grid(axes_from_analysis(hand_model()))
    assert grid.shape == () and grid.size == 1
    assert grid.points(0, 1) == [{}]
    assert grid.chunks(8)[0].size == 1


def test_relative_sweep_of_unknown_or_infinite_parameter_is_an_error():
    model = hand_model()
    with pytest.raises(ModesimError, match=r"did you mean 'ETM\.phi'"):
        nominal_value(model, "ETM.ph")
    with pytest.raises(ModesimError, match="meaningless"):
        nominal_value(model, "ETM.Rc")
    assert nominal_value(model, "v") == 0.5
    assert param_units(model, "v") == "" and param_units(model, "ETM.Rc") == "m"


def test_points_run_in_c_order_with_zipped_parameters_together():
    grid = Grid(
        (
            Axis("a", (AxisParam("a", [1.0, 2.0]),)),
            Axis("bc", (AxisParam("b", [10.0, 20.0, 30.0]), AxisParam("c", [-1.0, -2.0, -3.0]))),
        )
    )
    assert grid.shape == (2, 3) and grid.params == ("a", "b", "c")
    pts = grid.points(0, 6)
    assert pts[0] == {"a": 1.0, "b": 10.0, "c": -1.0}
    assert pts[2] == {"a": 1.0, "b": 30.0, "c": -3.0}
    assert pts[3] == {"a": 2.0, "b": 10.0, "c": -1.0}
    assert grid.points(4, 6) == pts[4:6]
    assert all(type(v) is float for p in pts for v in p.values())


@pytest.mark.parametrize("size, chunk", [(1, 1), (20, 3), (20, 4), (7, 100)])
def test_chunks_tile_the_grid_exactly_once(size, chunk):
    grid = Grid((Axis("a", (AxisParam("a", np.arange(size)),)),))
    chunks = grid.chunks(chunk)
    covered = np.concatenate([np.arange(c.start, c.stop) for c in chunks])
    np.testing.assert_array_equal(covered, np.arange(size))
    assert [c.index for c in chunks] == list(range(len(chunks)))
    assert all(0 < c.size <= chunk for c in chunks)


def test_default_chunk_size_is_bounded():
    assert default_chunk_size(1) == 64
    assert default_chunk_size(1000) == 64
    assert default_chunk_size(2000) == 100
    assert default_chunk_size(10**7) == 512


@pytest.mark.finesse
@pytest.mark.parametrize(
    "start, stop, steps, scale",
    [(-10.0, 10.0, 4, "lin"), (1.0, 1000.0, 3, "log"), (1e-3, 2.5e-3, 7, "log"), (0, 1, 1, "lin")],
)
def test_axis_values_are_finesse_values_to_the_bit(start, stop, steps, scale):
    # (a submodule: tests/vs_finesse/ can shadow the package name as a namespace package)
    sweep = pytest.importorskip("finesse.analysis.actions.sweep")
    get_sweep_array = sweep.get_sweep_array

    expected = get_sweep_array(start, stop, steps, scale)
    assert range_values(start, stop, steps, scale).tobytes() == expected.tobytes()


@pytest.mark.finesse
def test_relative_log_axis_is_offset_as_finesse_does():
    pytest.importorskip("finesse.analysis.actions.sweep")
    import finesse

    kat = finesse.Model()
    kat.parse("l l1 P=2\npd P l1.p1.o\nxaxis(l1.P, log, 1, 10, 2, relative=True)\n")
    out = kat.run()
    model = hand_model(SweepAxis("l1.P", "log", 1.0, 10.0, 2, relative=True))
    (power,) = axes_from_analysis(model)
    # the pd reads the laser power, i.e. the swept value itself
    np.testing.assert_allclose(power.values, out["P"], rtol=1e-15)
