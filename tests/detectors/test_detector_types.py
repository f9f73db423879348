"""Detectors as units: each type holds its declaration and behaviour, an incomplete type
fails when its class is created, the generic driver asks the types (and never a kind
name), and the detector modules import nothing above the model's data classes."""

from __future__ import annotations

import ast
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from modesim.api import parse
from modesim.detectors import outputs
from modesim.detectors.base import (
    NODE,
    DetectorType,
    OutputSpec,
    PointwiseDetector,
)
from modesim.detectors.registry import DETECTOR_TYPES, DETECTORS, detector_type
from modesim.elements.spec import ElementSpec, ParamSpec
from modesim.errors import ModesimError
from modesim.registry import ELEMENT_SPECS, element_spec
from modesim.simulation import Simulation

DETECTORS_DIR = Path(__file__).resolve().parents[2] / "modesim" / "detectors"

LAYOUT = """
l L0 P=2
s s0 L0.p1 M.p1 L=1
m M R=0.5 T=0.5
gauss g0 L0.p1.o w0=1m z=0
modes(maxtem=1)
pd P M.p1.i
pd Px M.p1.i pdtype=xsplit
pd1 I M.p1.i f=1M
ad a00 M.p1.i f=0 n=0 m=0
fd F M.p1.i f=0
qpd Q M.p1.i
bp w M.p1.i w
gouy G s0
"""


def _layout() -> str:
    return LAYOUT


# ----------------------------------------------------------------------------- registry
def test_every_detector_declaration_has_its_type_and_module():
    declared = [s for s in ELEMENT_SPECS if s.category == "detector"]
    assert tuple(declared) == DETECTORS
    for spec in declared:
        t = detector_type(spec.name)
        assert t.spec is spec is element_spec(spec.name)
        assert type(t).__module__.startswith("modesim.detectors.")
    assert list(DETECTOR_TYPES) == [s.name for s in DETECTORS]
    with pytest.raises(KeyError, match="no detector type 'nope'"):
        detector_type("nope")


def test_node_and_joint_parameter_checks_come_from_the_type():
    assert detector_type("pd").node({"node": "M.p1.i"}) == "M.p1.i"
    assert detector_type("bp").node({"node": "M.p1.i"}) == "M.p1.i"
    for kind in ("gouy", "mmd", "cp"):
        assert detector_type(kind).node({"node": "M.p1.i"}) is None
    gouy = detector_type("gouy")
    assert gouy.check_params({"spaces": ("s0",)}) == ()
    both = gouy.check_params({"spaces": ("s0",), "from_node": "a.p1.o", "to_node": "b.p1.i"})
    assert "not both" in both[0].message
    assert "both from_node and to_node" in gouy.check_params({"from_node": "a"})[0].message
    assert gouy.check_params({})[0].hint


# ----------------------------------------------------------------------------- checked types
def _spec(*params: ParamSpec) -> ElementSpec:
    return ElementSpec("probe", "detector", (NODE, *params))


def test_an_incomplete_detector_type_fails_when_its_class_is_created():
    with pytest.raises(TypeError, match=r"does not implement \['collect', 'field_nodes'"):

        class NoEvaluation(DetectorType):
            spec = _spec()

            def outputs(self, det, modes):
                return ()

            def needs_trace(self, det):
                return False

    with pytest.raises(TypeError, match="needs a detector ElementSpec"):

        class NoSpec(PointwiseDetector):
            def outputs(self, det, modes):
                return ()

            def needs_trace(self, det):
                return False

            def field_nodes(self, det):
                return ()

            def value(self, sample, fields):
                return 0.0

    with pytest.raises(TypeError, match="declares no 'f'"):

        class AttrNotDeclared(PointwiseDetector):
            spec = _spec()
            attr_params = ("f",)

            def outputs(self, det, modes):
                return ()

            def needs_trace(self, det):
                return False

            def field_nodes(self, det):
                return ()

            def value(self, sample, fields):
                return 0.0

    from modesim.detectors.segmented import Photodiode

    with pytest.raises(TypeError, match="declares no 'phase'"):

        class DemodNotDeclared(Photodiode):
            spec = _spec(ParamSpec("f", "real", "Hz"))
            demod_params = (("f", "phase"),)

            def geometry_of(self, params, pos):
                return None

    # A family base says it is abstract and is not checked.
    class Family(DetectorType, abstract=True):
        pass


# ----------------------------------------------------------------------------- the driver
def test_outputs_come_from_the_declarations():
    sim = Simulation(parse(_layout()))
    by_name = {o.name: o for o in sim.outputs}
    assert (by_name["P"].units, by_name["P"].dtype, by_name["P"].attrs) == ("W", "float64", {})
    assert by_name["Px"].attrs == {"pdtype": "xsplit"}
    assert (by_name["I"].dtype, by_name["I"].attrs) == ("complex128", {"f": 1e6})
    assert (by_name["a00"].units, by_name["a00"].dtype) == ("sqrt(W)", "complex128")
    assert by_name["F"].shape == (3,) and by_name["F"].attrs["modes"] == [[0, 0], [1, 0], [0, 1]]
    assert {f"Q.{o}" for o in ("seg1", "sum", "pitch", "yaw", "pringle")} <= set(by_name)
    assert (by_name["w"].units, by_name["G"].units, by_name["G"].node) == ("m", "deg", None)
    dset = sim.detectors
    assert dset.outputs == tuple(OutputSpec(**s) for s in dset.specs())
    assert dset.nodes() == ("M.p1.i",)
    assert dset.needs_trace


def test_evaluate_and_batched_finish_agree():
    sim = Simulation(parse(_layout()))
    points = [{"L0.P": p} for p in (1.0, 2.0, 3.0)]
    batch = sim.compute(points)
    for i, p in enumerate(points):
        one = sim.evaluate(p)
        for name, value in one.items():
            np.testing.assert_allclose(batch[name][i], value, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(batch["P"], [1.0, 2.0, 3.0], rtol=1e-12)


def test_a_mode_that_is_not_modelled_is_reported_by_its_type():
    text = _layout().replace("ad a00 M.p1.i f=0 n=0 m=0", "ad a30 M.p1.i f=0 n=3 m=0")
    with pytest.raises(ModesimError, match="mode HG30 is not in the modelled mode set"):
        Simulation(parse(text))


class _Scaled(PointwiseDetector):
    """A detector added in one place: twice the power at its node (a test double)."""

    spec = ElementSpec("twice", "detector", (NODE,))

    def outputs(self, det: Any, modes: np.ndarray) -> tuple[OutputSpec, ...]:
        return (self.output(det, "W"),)

    def needs_trace(self, det: Any) -> bool:
        return False

    def field_nodes(self, det: Any) -> tuple[str, ...]:
        return (det.node,)

    def value(self, sample: Any, fields: Mapping[str, np.ndarray]) -> Any:
        det = sample[0]
        return 2.0 * float(np.sum(np.abs(fields[det.node]) ** 2))


def test_the_driver_asks_the_types_only():
    """A new type plugs into the driver through the interface alone."""
    from dataclasses import replace

    model = parse(_layout())
    sim = Simulation(model)
    st = sim.state()
    det = replace(model.detectors["P"], name="P2", kind="twice")
    with_new = replace(model, detectors={**model.detectors, "P2": det})
    types: Mapping[str, DetectorType] = {**DETECTOR_TYPES, "twice": _Scaled()}
    dset = outputs.DetectorSet(with_new, sim.modes, types)
    values = dset.evaluate(replace(st, model=with_new))
    assert values["P2"] == pytest.approx(2 * values["P"], rel=1e-14)


def test_the_driver_compares_no_kind_name():
    kinds = {name for spec in DETECTORS for name in spec.names}
    tree = ast.parse((DETECTORS_DIR / "outputs.py").read_text())
    strings = {
        n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)
    }
    assert not strings & kinds


# ----------------------------------------------------------------------------- layering
#: What a module holding detector declarations may import (the element registry imports
#: them, so they sit at the bottom of the data flow).
ALLOWED = ("errors", "constants", "elements.spec", "optics", "model.core", "detectors")


def _modesim_imports(path: Path) -> list[tuple[str, int]]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names: Sequence[str] = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module]
        else:
            continue
        found += [(n, node.lineno) for n in names if n.startswith("modesim.")]
    return found


@pytest.mark.parametrize(
    "path",
    [p for p in sorted(DETECTORS_DIR.glob("*.py")) if p.name != "outputs.py"],
    ids=lambda p: p.name,
)
def test_detector_modules_import_nothing_above_the_model_classes(path):
    """Not at the top, not inside functions, not under TYPE_CHECKING."""
    bad = [
        f"{path.name}:{line}: {name}"
        for name, line in _modesim_imports(path)
        if not any(
            name[len("modesim.") :] == a or name[len("modesim.") :].startswith(a + ".")
            for a in ALLOWED
        )
    ]
    assert not bad
