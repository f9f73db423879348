"""Plots of results (needs the ``plot`` extra: matplotlib).

:func:`plot_result` draws the outputs of a 1-D sweep as lines against the axis
(outputs with the same units share a panel) and those of a 2-D sweep as images with a
colour bar (one panel each), with axes labelled by parameter and units. Complex
outputs are reduced to a real ``part``: ``re``, ``im``, ``abs`` (default for complex)
or ``deg`` (the argument in degrees). Figures are built with matplotlib's
object-oriented API (no pyplot state) unless a figure is passed in.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from modesim.errors import ModesimError, did_you_mean
from modesim.results import Result
from modesim.results.axes import Axis

PARTS = ("re", "im", "abs", "deg")

INSTALL_HINT = "install the plot extra: pip install 'modesim[plot]' (or: pip install matplotlib)"


def require_matplotlib() -> Any:
    """The ``matplotlib`` module, or a ModesimError saying how to install it."""
    try:
        import matplotlib
    except ImportError:
        raise ModesimError.at(
            "plotting needs matplotlib, which is not installed", suggestion=INSTALL_HINT
        ) from None
    return matplotlib


def select(result: Result, names: Sequence[str] | None) -> list[str]:
    """Output names to plot: all when ``names`` is empty, else each given output, or
    every output of a given detector."""
    if not names:
        return list(result.outputs)
    detectors: dict[str, list[str]] = {}
    for n, info in result.info.items():
        detectors.setdefault(info.detector, []).append(n)
    chosen: list[str] = []
    for name in names:
        found = [name] if name in result.outputs else detectors.get(name)
        if not found:
            raise ModesimError.at(
                f"no output named '{name}' in this result",
                suggestion=did_you_mean(name, [*result.outputs, *detectors])
                or f"outputs are: {', '.join(result.outputs)}",
            )
        chosen.extend(n for n in found if n not in chosen)
    return chosen


def real_part(values: np.ndarray, part: str) -> np.ndarray:
    """``values`` reduced to real numbers: ``re``, ``im``, ``abs`` or ``deg``
    (argument in degrees, in (-180, 180])."""
    if part == "re":
        return np.real(values)
    if part == "im":
        return np.imag(values)
    if part == "abs":
        return np.abs(values)
    if part == "deg":
        return np.angle(values, deg=True)
    raise ModesimError.at(
        f"unknown part '{part}'", suggestion=did_you_mean(part, PARTS) or "re, im, abs or deg"
    )


def _part_for(result: Result, name: str, part: str | None) -> str:
    if part is not None:
        return part
    return "abs" if result.info[name].is_complex else "re"


def _label(result: Result, name: str, part: str) -> tuple[str, str]:
    """(quantity label, units) for output ``name`` shown as ``part``."""
    info = result.info[name]
    units = "deg" if part == "deg" else info.units
    if part == "re":
        label = f"Re {name}" if info.is_complex else name
    elif part == "im":
        label = f"Im {name}"
    elif part == "abs":
        label = f"|{name}|"
    else:
        label = f"arg {name}"
    return label, units


def _with_units(label: str, units: str) -> str:
    return f"{label} [{units}]" if units else label


def axis_label(axis: Axis) -> str:
    """``name [units]`` (with the parameter when the dimension is named otherwise)."""
    label = axis.name if axis.name == axis.param else f"{axis.name} ({axis.param})"
    if axis.zipped:
        label += " + " + ", ".join(m.param for m in axis.members[1:])
    return _with_units(label, axis.units)


def plot_result(
    result: Result,
    outputs: Sequence[str] | None = None,
    part: str | None = None,
    figure: Any = None,
) -> Any:
    """Draw ``outputs`` (default: all) of ``result`` into ``figure`` (default: a new
    ``matplotlib.figure.Figure``) and return the figure. ``part`` is one of re, im,
    abs, deg (default: re for real outputs, abs for complex ones)."""
    require_matplotlib()
    if part is not None and part not in PARTS:
        real_part(np.zeros(1), part)  # raises the unknown-part error
    names = select(result, outputs)
    ndim = len(result.shape)
    if ndim == 0:
        raise ModesimError.at(
            "this result is a single point (noxaxis): there is nothing to plot against",
            suggestion="print its values with 'modesim show FILE', or sweep a parameter",
        )
    if ndim > 2:
        raise ModesimError.at(
            f"this result has {ndim} axes; plots show 1-D and 2-D sweeps",
            suggestion="read it in Python (modesim.open_result) and slice it",
        )
    if figure is None:
        from matplotlib.figure import Figure

        figure = Figure(layout="constrained")
    if ndim == 1:
        _lines(figure, result, names, part)
    else:
        _images(figure, result, names, part)
    title = Path(result.meta.layout_path).name if result.meta.layout_path else ""
    if title:
        figure.suptitle(title)
    return figure


def _lines(fig: Any, result: Result, names: list[str], part: str | None) -> None:
    axis = result.axes[0]
    groups: dict[str, list[tuple[str, str, str]]] = {}
    for name in names:
        p = _part_for(result, name, part)
        label, units = _label(result, name, p)
        groups.setdefault(units, []).append((name, p, label))
    panels = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (units, members) in zip(panels, groups.items(), strict=True):
        for name, p, label in members:
            y = real_part(result.outputs[name], p)
            if y.ndim == 1:
                ax.plot(axis.values, y, label=label)
            else:
                flat = y.reshape(y.shape[0], -1)
                for k in range(flat.shape[1]):
                    ax.plot(axis.values, flat[:, k], label=f"{label}[{k}]")
        if len(members) == 1:
            ax.set_ylabel(_with_units(members[0][2], units))
        else:
            ax.set_ylabel(f"[{units}]" if units else "")
        if axis.scale == "log":
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
        if len(members) > 1 or members[0][0] != members[0][2]:
            ax.legend(fontsize="small")
    panels[-1].set_xlabel(axis_label(axis))


def _images(fig: Any, result: Result, names: list[str], part: str | None) -> None:
    rows_axis, cols_axis = result.axes
    for name in names:
        if result.info[name].shape:
            raise ModesimError.at(
                f"output '{name}' has {result.info[name].shape} values per point; a 2-D sweep "
                "image needs one",
                suggestion="plot other outputs, or slice it in Python",
            )
    ncols = 1 if len(names) == 1 else 2
    nrows = -(-len(names) // ncols)
    panels = fig.subplots(nrows, ncols, squeeze=False).reshape(-1)
    for ax, name in zip(panels, names, strict=False):
        p = _part_for(result, name, part)
        label, units = _label(result, name, p)
        data = real_part(result.outputs[name], p)
        mesh = ax.pcolormesh(cols_axis.values, rows_axis.values, data, shading="nearest")
        fig.colorbar(mesh, ax=ax, label=_with_units(label, units))
        ax.set_xlabel(axis_label(cols_axis))
        ax.set_ylabel(axis_label(rows_axis))
        if cols_axis.scale == "log":
            ax.set_xscale("log")
        if rows_axis.scale == "log":
            ax.set_yscale("log")
    for ax in panels[len(names) :]:
        ax.set_visible(False)
