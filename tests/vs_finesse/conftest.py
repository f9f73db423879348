"""Machinery for the FINESSE 3 cross-checks.

Everything here runs one KatScript layout in FINESSE 3 and in modesim and collects the
outputs by detector name. Tests get the helpers through the ``xcheck`` fixture, which
skips the test when FINESSE 3 is not importable::

    @pytest.mark.finesse
    def test_something(xcheck):
        text = xcheck.layout_text("misaligned_cavity")
        fin = xcheck.run_finesse(text, maxtem=6)
        ms = xcheck.run_modesim(text, maxtem=6)
        xcheck.assert_outputs_match(ms, fin)

FINESSE is only ever *run* here (it is AGPL; none of its code is used). Tests in this
directory are marked ``finesse`` automatically (``pytest -m "not finesse"`` deselects
them).

Known FINESSE 3.0.2 behaviour the helpers work around (see docs/conventions.md,
section "FINESSE 3.0.2 pitfalls"):

- an ``xaxis`` over a ``gauss`` parameter retraces the beam but keeps the fields of the
  first point, so :func:`run_finesse_points` emulates such a sweep with one fresh model
  per point;
- every FINESSE reference is computed on a fresh ``Model``, never on one that has
  already been run.
"""

from __future__ import annotations

import functools
import re
import types
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pytest

LAYOUTS = Path(__file__).parent / "layouts"

#: Relative tolerance of every modesim-vs-FINESSE comparison.
RTOL = 1e-9

#: Units of the detector outputs that are compared, by FINESSE detector class name.
_UNITS = {
    "PowerDetector": "W",
    "PowerDetectorDemod1": "W",
    "PowerDetectorDemod2": "W",
    "AmplitudeDetector": "sqrt(W)",
    "FieldDetector": "sqrt(W)",
}


def layout_text(name: str) -> str:
    """The text of ``tests/vs_finesse/layouts/<name>.kat``."""
    return (LAYOUTS / f"{name}.kat").read_text()


def finesse_module():
    """The ``finesse`` package, or skip the calling test when it is not importable."""
    return pytest.importorskip("finesse")


@dataclass(frozen=True)
class Outputs:
    """Detector outputs of one run, by detector name.

    ``values[name]`` is a numpy array: a 0-d array for a single point, shape (points,)
    or (points, modes) for a 1-D sweep. ``units[name]`` is 'W' or 'sqrt(W)' for the
    detectors that are compared (empty for modesim runs: units come from FINESSE).
    ``power`` is the total laser power of the layout (W), the field scale.
    """

    values: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    axes: tuple[np.ndarray, ...] = ()
    power: float = 1.0

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]


def _frozen(a) -> np.ndarray:
    arr = np.array(a)
    arr.setflags(write=False)
    return arr


# ------------------------------------------------------------------------ layouts
_DECL = re.compile(r"^(\s*)(\S+)(\s+)(\S+)(.*)$")


def set_parameter(text: str, element: str, param: str, value: float | str) -> str:
    """``text`` with ``param=value`` set on the declaration line of ``element``.

    The declaration is the line whose second token is ``element`` (``gauss gin ...``,
    ``m ITM ...``). An existing ``param=...`` token is replaced, otherwise the pair is
    appended. Works for FINESSE and modesim alike, which is how a sweep that FINESSE
    cannot do is emulated point by point.
    """
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = _DECL.match(line)
        if m is None or m.group(4) != element or line.lstrip().startswith("#"):
            continue
        pair = f"{param}={value if isinstance(value, str) else repr(float(value))}"
        pattern = re.compile(rf"(?<=\s){re.escape(param)}=\S+")
        found = pattern.search(line)
        if found:
            lines[i] = line[: found.start()] + pair + line[found.end() :]
        else:
            lines[i] = f"{line} {pair}"
        return "\n".join(lines) + "\n"
    raise KeyError(f"no declaration of {element!r} in the layout")


def lin_points(start: float, stop: float, steps: int) -> np.ndarray:
    """The points of ``xaxis(..., lin, start, stop, steps)``: steps + 1 of them."""
    return np.linspace(start, stop, steps + 1)


# ----------------------------------------------------------------------- FINESSE
def _finesse_detector_outputs(model, sol) -> tuple[dict, dict]:
    values, units = {}, {}
    for det in model.detectors:
        values[det.name] = _frozen(sol[det.name])
        units[det.name] = _UNITS.get(type(det).__name__, "")
    return values, units


@functools.cache
def _finesse_run(text: str, maxtem: int | None, analysis: str | None) -> Outputs:
    finesse = finesse_module()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = finesse.Model()
        model.parse(text)
        if maxtem is not None:
            model.modes(maxtem=maxtem)
        power = float(
            sum(float(las.P.value) for las in model.get_elements_of_type(finesse.components.Laser))
        )
        sol = model.run(analysis) if analysis else model.run()
        values, units = _finesse_detector_outputs(model, sol)
        axes = ()
        if analysis:
            axes = (_frozen(sol.x1),)
    return Outputs(MappingProxyType(values), MappingProxyType(units), axes, power)


def run_finesse(text: str, maxtem: int | None = None, analysis: str | None = None) -> Outputs:
    """Run ``text`` in FINESSE 3 on a fresh Model: ``modes(maxtem=maxtem)`` unless
    ``maxtem`` is None, then ``analysis`` (e.g. ``"xaxis(ETM.phi, lin, 0, 1, 10)"``) or
    the layout's own analysis. Cached on the arguments (FINESSE is deterministic)."""
    return _finesse_run(text, maxtem, analysis)


def run_finesse_points(
    text: str, element: str, param: str, values: Sequence[float], maxtem: int | None
) -> Outputs:
    """A sweep of ``element.param`` over ``values`` done as one fresh FINESSE run per
    point (the layout text rewritten by :func:`set_parameter`), stacked like an
    ``xaxis`` result: needed for ``gauss`` parameters, which FINESSE 3.0.2 cannot sweep."""
    runs = [run_finesse(set_parameter(text, element, param, v), maxtem) for v in values]
    stacked = {k: _frozen(np.stack([r.values[k] for r in runs])) for k in runs[0].values}
    return Outputs(
        MappingProxyType(stacked), runs[0].units, (_frozen(np.asarray(values)),), runs[0].power
    )


# ----------------------------------------------------------------------- modesim
def run_modesim(text: str, maxtem: int | None = None) -> Outputs:
    """Run ``text`` in modesim: ``modesim.api.parse(text).run(maxtem=maxtem)``, every
    detector output as a numpy array by name."""
    return run_modesim_repeated(text, maxtem, times=1)[0]


def run_modesim_repeated(text: str, maxtem: int | None = None, times: int = 2) -> list[Outputs]:
    """Parse ``text`` once and run that same modesim Model ``times`` times."""
    from modesim import api

    model = api.parse(text)
    names = _detector_names(text)
    runs = []
    for _ in range(times):
        result = model.run(maxtem=maxtem)
        values = {name: _frozen(np.asarray(result[name])) for name in names}
        axes = tuple(_frozen(np.asarray(axis.values)) for axis in result.axes)
        runs.append(Outputs(MappingProxyType(values), MappingProxyType({}), axes))
    return runs


_DETECTOR_KINDS = ("pd", "pd1", "pd2", "ad", "fd", "bp", "gouy", "mmd", "cp")


def _detector_names(text: str) -> list[str]:
    """Names of the detectors declared in a layout (first token a detector kind)."""
    names = []
    for line in text.splitlines():
        tokens = line.split("#", 1)[0].split()
        if len(tokens) >= 2 and tokens[0] in _DETECTOR_KINDS:
            names.append(tokens[1])
    return names


# -------------------------------------------------------------------- comparison
def absolute_floor(unit: str, power: float, rtol: float = RTOL) -> float:
    """The absolute tolerance under which two outputs count as equal.

    Both codes solve for fields of size ~sqrt(P) (P the total laser power; cavity
    gains only make fields larger, where the relative tolerance governs), with rounding
    errors ~1e-15 times the largest field. An output that is zero by symmetry (e.g. the
    PDH I signal on resonance, HG11 of a round mismatched beam) is therefore compared
    to ``rtol`` times the field scale: rtol * P for powers and demodulated signals (W),
    rtol * sqrt(P) for amplitudes (sqrt(W)).
    """
    if unit == "W":
        return rtol * power
    if unit == "sqrt(W)":
        return rtol * np.sqrt(power)
    raise ValueError(f"no field scale for unit {unit!r}")


def assert_outputs_match(
    actual: Outputs,
    expected: Outputs,
    names: Sequence[str] | None = None,
    rtol: float = RTOL,
) -> None:
    """Every compared output of ``actual`` (modesim) equals ``expected`` (FINESSE) to
    ``rtol`` relative, with the absolute floor of :func:`absolute_floor`. Shapes must
    agree exactly; complex outputs are compared as complex numbers."""
    names = [n for n in (names or expected.values) if expected.units.get(n)]
    assert names, "nothing to compare"
    failures = []
    for name in names:
        exp = np.asarray(expected.values[name])
        act = np.asarray(actual.values[name])
        if act.shape != exp.shape:
            failures.append(f"{name}: shape {act.shape} != FINESSE {exp.shape}")
            continue
        if np.iscomplexobj(exp) and not np.iscomplexobj(act) and np.any(exp.imag != 0):
            failures.append(f"{name}: real output, FINESSE gives complex values")
            continue
        atol = absolute_floor(expected.units[name], expected.power, rtol)
        err = np.abs(act - exp)
        bound = atol + rtol * np.abs(exp)
        if not np.all(err <= bound):
            k = int(np.argmax(err - bound))
            failures.append(
                f"{name}: max excess at flat index {k}: modesim {act.ravel()[k]!r} vs "
                f"FINESSE {exp.ravel()[k]!r} (|diff| {err.ravel()[k]:.3e}, allowed "
                f"{bound.ravel()[k]:.3e})"
            )
    assert not failures, "outputs differ from FINESSE 3:\n  " + "\n  ".join(failures)


# ---------------------------------------------------------------------- fixtures
def pytest_collection_modifyitems(config, items):
    """Mark every test collected from this directory ``finesse`` and ``slow`` (the
    cross-checks run in the full suite, not in the fast loop)."""
    here = Path(__file__).parent
    for item in items:
        if here in Path(str(item.fspath)).parents:
            item.add_marker(pytest.mark.finesse)
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def finesse():
    """The ``finesse`` package (the test is skipped when it is not importable)."""
    return finesse_module()


@pytest.fixture(scope="session")
def xcheck(finesse):
    """The cross-check helpers of this module (skips without FINESSE 3)."""
    return types.SimpleNamespace(
        finesse=finesse,
        layout_text=layout_text,
        set_parameter=set_parameter,
        lin_points=lin_points,
        run_finesse=run_finesse,
        run_finesse_points=run_finesse_points,
        run_modesim=run_modesim,
        run_modesim_repeated=run_modesim_repeated,
        assert_outputs_match=assert_outputs_match,
        absolute_floor=absolute_floor,
        rtol=RTOL,
    )
