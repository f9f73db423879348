"""Mode sets (modesim.modal.modes): FINESSE 3 selections, order and lookup."""

from __future__ import annotations

import numpy as np
import pytest

from modesim.errors import ModesimError, SourcePos
from modesim.modal.modes import ModeIndex, all_modes, make_modes
from modesim.model.core import ModeSelection


def pairs(modes: np.ndarray) -> list[tuple[int, int]]:
    return [(int(n), int(m)) for n, m in modes]


def test_maxtem_order_is_by_order_then_n_descending():
    assert pairs(make_modes(ModeSelection("maxtem", 3))) == [
        (0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2), (3, 0), (2, 1), (1, 2), (0, 3),
    ]  # fmt: skip


@pytest.mark.parametrize("maxtem", [0, 1, 7, 40, 100])
def test_maxtem_contains_every_mode_once(maxtem):
    modes = all_modes(maxtem)
    assert modes.shape == ((maxtem + 1) * (maxtem + 2) // 2, 2)
    order = modes.sum(axis=1)
    assert order.max() == maxtem and modes.min() == 0
    assert np.all(np.diff(order) >= 0)
    # within an order n decreases by one at each step
    same = np.diff(order) == 0
    assert np.all(np.diff(modes[:, 0])[same] == -1)
    assert len({(n, m) for n, m in pairs(modes)}) == modes.shape[0]


def test_even_odd_x_y_selections():
    assert pairs(make_modes(ModeSelection("even", 4))) == [
        (0, 0), (2, 0), (0, 2), (4, 0), (2, 2), (0, 4),
    ]  # fmt: skip
    # FINESSE's "odd": n odd or zero, and m odd or zero.
    assert pairs(make_modes(ModeSelection("odd", 4))) == [
        (0, 0), (1, 0), (0, 1), (1, 1), (3, 0), (0, 3), (3, 1), (1, 3),
    ]  # fmt: skip
    assert pairs(make_modes(ModeSelection("x", 3))) == [(0, 0), (1, 0), (2, 0), (3, 0)]
    assert pairs(make_modes(ModeSelection("y", 3))) == [(0, 0), (0, 1), (0, 2), (0, 3)]


def test_off_is_plane_wave():
    assert pairs(make_modes(ModeSelection())) == [(0, 0)]


def test_explicit_list_keeps_the_given_order():
    sel = ModeSelection("list", explicit=((2, 0), (0, 0), (1, 1)))
    assert pairs(make_modes(sel)) == [(2, 0), (0, 0), (1, 1)]


def test_include_sorts_the_whole_set_as_finesse_does():
    # FINESSE 3 merges with np.unique: lexicographic (n, m) order after an include.
    sel = ModeSelection("maxtem", 2, include=((3, 1),))
    assert pairs(make_modes(sel)) == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (2, 0), (3, 1)]
    sel = ModeSelection("even", 2, include=((1, 1), (3, 0)))
    assert pairs(make_modes(sel)) == [(0, 0), (0, 2), (1, 1), (2, 0), (3, 0)]
    # already present: still sorted, no duplicate
    sel = ModeSelection("maxtem", 2, include=("11",))
    assert pairs(make_modes(sel)) == [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (2, 0)]
    sel = ModeSelection("off", include=("20",))
    assert pairs(make_modes(sel)) == [(0, 0), (2, 0)]


def test_remove_keeps_the_order_and_ignores_absent_modes():
    sel = ModeSelection("maxtem", 3, remove=((1, 1), (0, 2), (7, 7)))
    assert pairs(make_modes(sel)) == [
        (0, 0),
        (1, 0),
        (0, 1),
        (2, 0),
        (3, 0),
        (2, 1),
        (1, 2),
        (0, 3),
    ]
    sel = ModeSelection("list", explicit=((2, 0), (0, 0)), remove=((2, 0),))
    assert pairs(make_modes(sel)) == [(0, 0)]


def test_include_then_remove():
    sel = ModeSelection("x", 2, include=("02",), remove=("10",))
    assert pairs(make_modes(sel)) == [(0, 0), (0, 2), (2, 0)]


@pytest.mark.parametrize(
    "selection, fragment",
    [
        (ModeSelection("maxtem", -1), "non-negative"),
        (ModeSelection("maxtem", 2.5), "non-negative"),
        (ModeSelection("evne", 2), "unknown mode selection"),
        (ModeSelection("list", explicit=((1, 0), (1, 0))), "more than once"),
        (ModeSelection("list", explicit=()), "empty"),
        (ModeSelection("list", explicit=((1, -2),)), "negative"),
        (ModeSelection("list", explicit=((1, 0.5),)), "not an integer"),
        (ModeSelection("maxtem", 1, include=("123",)), "cannot read"),
        (ModeSelection("maxtem", 1, include=((1, 2, 3),)), "cannot read"),
        (ModeSelection("off", remove=((0, 0),)), "no modes"),
    ],
)
def test_bad_selections_raise_modesim_error_with_position(selection, fragment):
    pos = SourcePos("layout.kat", 3, 1)
    with pytest.raises(ModesimError) as info:
        make_modes(selection, pos)
    diag = info.value.diagnostics[0]
    assert fragment in diag.message
    assert diag.pos == pos
    assert diag.suggestion


def test_unknown_kind_suggests_the_closest():
    with pytest.raises(ModesimError) as info:
        make_modes(ModeSelection("evne", 2))
    assert "even" in info.value.diagnostics[0].suggestion


def test_mode_index_lookup():
    idx = ModeIndex.from_selection(ModeSelection("maxtem", 40))
    assert len(idx) == 861
    assert idx.max_n == idx.max_m == idx.max_order == 40
    assert idx.index(0, 0) == 0 and idx.index(1, 0) == 1 and idx.index(0, 1) == 2
    assert idx.index(0, 40) == 860
    np.testing.assert_array_equal(idx.indices(idx.modes), np.arange(861))
    np.testing.assert_array_equal(idx.indices([[41, 0], [3, 38], [-1, 0]]), [-1, -1, -1])
    assert (20, 20) in idx and (21, 20) not in idx and "x" not in idx
    with pytest.raises(KeyError):
        idx.index(41, 0)
    with pytest.raises(ValueError):
        idx.modes[0, 0] = 5  # read-only


def test_mode_index_of_a_sparse_list():
    idx = ModeIndex.from_modes([[2, 0], [0, 0], [0, 5]])
    assert idx.index(0, 5) == 2 and idx.index(2, 0) == 0
    assert (1, 0) not in idx
    with pytest.raises(ValueError):
        ModeIndex.from_modes([[1, 0], [1, 0]])


def test_maxtem_100_selection():
    modes = make_modes(ModeSelection("maxtem", 100))
    assert modes.shape == (5151, 2) and modes.dtype == np.int64
    idx = ModeIndex.from_modes(modes)
    np.testing.assert_array_equal(idx.indices(modes), np.arange(5151))


SELECTIONS = [
    (dict(maxtem=6), ModeSelection("maxtem", 6)),
    (dict(modes="even", maxtem=6), ModeSelection("even", 6)),
    (dict(modes="odd", maxtem=7), ModeSelection("odd", 7)),
    (dict(modes="x", maxtem=5), ModeSelection("x", 5)),
    (dict(modes="y", maxtem=5), ModeSelection("y", 5)),
    (
        dict(modes=[[3, 1], [0, 0], [1, 2]]),
        ModeSelection("list", explicit=((3, 1), (0, 0), (1, 2))),
    ),
    (
        dict(maxtem=3, include=[[5, 0], [0, 4]]),
        ModeSelection("maxtem", 3, include=((5, 0), (0, 4))),
    ),
    (dict(maxtem=4, remove=[[1, 1], [4, 0]]), ModeSelection("maxtem", 4, remove=((1, 1), (4, 0)))),
    (
        dict(modes="even", maxtem=4, include=["11"], remove=["22"]),
        ModeSelection("even", 4, include=("11",), remove=("22",)),
    ),
]


@pytest.mark.finesse
@pytest.mark.parametrize("kwargs, selection", SELECTIONS)
def test_mode_sets_equal_finesse_model_homs(kwargs, selection):
    finesse = pytest.importorskip("finesse")
    model = finesse.Model()
    model.modes(**kwargs)
    np.testing.assert_array_equal(make_modes(selection), np.asarray(model.homs, dtype=np.int64))
