"""Detector dispatch: which outputs each detector of a model produces, and their
values at a solved point.

Each detector kind is handled by the module holding its physics:
:mod:`modesim.detectors.power` (pd, pd1, pd2 and the demodulation of segmented
diodes), :mod:`modesim.detectors.segmented` (qpd, bpd, pdtype=xsplit|ysplit beat
matrices) and :mod:`modesim.detectors.beam_properties` (bp, gouy, mmd, cp). This
module only names the outputs and routes the fields.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from modesim.detectors import power
from modesim.errors import Diagnostic, ModesimError
from modesim.model.core import Detector, Model

if TYPE_CHECKING:
    from modesim.simulation import PointState

FIELD_KINDS = ("pd", "pd1", "pd2", "ad", "fd", "qpd", "bpd")
BEAM_KINDS = ("bp", "gouy", "mmd", "cp")


def _demod(det: Detector) -> tuple[tuple[float, float | None], ...]:
    p = det.params
    if det.kind == "pd1":
        return ((float(p["f"]), None if p.get("phase") is None else float(p["phase"])),)
    if det.kind == "pd2":
        return (
            (float(p["f1"]), float(p["phase1"])),
            (float(p["f2"]), None if p.get("phase2") is None else float(p["phase2"])),
        )
    if det.kind in ("qpd", "bpd") and p.get("f") is not None:
        return ((float(p["f"]), None if p.get("phase") is None else float(p["phase"])),)
    return ()


def _is_complex(det: Detector) -> bool:
    d = _demod(det)
    return bool(d) and d[-1][1] is None


class DetectorSet:
    """The detectors of a model, their output specs and their evaluation."""

    def __init__(self, model: Model, modes: np.ndarray) -> None:
        self.model = model
        self.modes = modes
        self._mode_index = {(int(n), int(m)): i for i, (n, m) in enumerate(modes)}
        problems = []
        for det in model.detectors.values():
            if det.kind == "ad" and det.params.get("n") is not None:
                key = (int(det.params["n"]), int(det.params["m"]))
                if key not in self._mode_index:
                    problems.append(
                        Diagnostic(
                            f"detector '{det.name}': mode HG{key[0]}{key[1]} is not in the "
                            f"modelled mode set",
                            det.pos,
                            f"raise maxtem to at least {sum(key)} or include the mode in "
                            "modes(...)",
                        )
                    )
        if problems:
            raise ModesimError(problems, model.source_text)

    @property
    def needs_trace(self) -> bool:
        return any(
            d.kind in BEAM_KINDS or d.kind in ("qpd", "bpd") or d.params.get("pdtype")
            for d in self.model.detectors.values()
        )

    def nodes(self) -> tuple[str, ...]:
        """Detector nodes whose beam parameters are recorded with the results."""
        seen: dict[str, None] = {}
        for d in self.model.detectors.values():
            if d.node and d.kind in (*FIELD_KINDS, "bp"):
                seen[d.node] = None
        return tuple(seen)

    def _segmented_names(self, det: Detector) -> tuple[str, ...]:
        from modesim.detectors import segmented

        return segmented.detector_layout(segmented.geometry_for(det)).output_names

    def specs(self) -> Iterator[dict[str, Any]]:
        """OutputSpec fields of every output, in declaration order."""
        for det in self.model.detectors.values():
            attrs: dict[str, Any] = {}
            for k in ("f", "phase", "f1", "phase1", "f2", "phase2", "n", "m", "pdtype"):
                v = det.params.get(k)
                if v is not None:
                    attrs[k] = v
            base = dict(detector=det.name, kind=det.kind, node=det.node, attrs=attrs)
            if det.kind in ("pd", "pd1", "pd2"):
                dtype = "complex128" if _is_complex(det) else "float64"
                yield dict(name=det.name, units="W", dtype=dtype, **base)
            elif det.kind == "ad":
                yield dict(name=det.name, units="sqrt(W)", dtype="complex128", **base)
            elif det.kind == "fd":
                attrs["modes"] = [[int(n), int(m)] for n, m in self.modes]
                yield dict(
                    name=det.name,
                    units="sqrt(W)",
                    dtype="complex128",
                    shape=(len(self.modes),),
                    **base,
                )
            elif det.kind in ("qpd", "bpd"):
                dtype = "complex128" if _is_complex(det) else "float64"
                for out in self._segmented_names(det):
                    yield dict(name=f"{det.name}.{out}", units="W", dtype=dtype, **base)
            elif det.kind in BEAM_KINDS:
                from modesim.detectors import beam_properties

                units, dtype = beam_properties.output_units(det)
                is_abcd = det.kind == "cp" and str(det.params.get("prop", "")).lower() == "abcd"
                shape = (2, 2) if is_abcd else ()
                yield dict(name=det.name, units=units, dtype=dtype, shape=shape, **base)
            else:  # pragma: no cover - the registry admits no other kind
                raise ModesimError.at(f"detector kind '{det.kind}' is not supported", det.pos)

    def _segmented_grams(
        self, det: Detector, st: PointState, amps: np.ndarray
    ) -> dict[str, np.ndarray]:
        """Gram matrices G_o[k, l] = a(f_k)^H K_o a(f_l) of every output o of a segmented
        detector (qpd, bpd, pdtype=xsplit|ysplit), from the beat matrices of the beam at
        its node (cached while that beam is unchanged)."""
        from modesim.detectors import segmented

        if st.trace is None:
            raise ModesimError.at(
                f"detector '{det.name}' needs the beam at {det.node}: the layout has no "
                "gauss or cavity to trace from",
                det.pos,
                "add `gauss NAME NODE w0=... z=...` or a `cavity`",
            )
        geometry = segmented.geometry_for(det)
        node = det.node
        bm = segmented.beat_matrices_for_beam(
            geometry,
            st.trace.qx[node],
            st.trace.qy[node],
            st.model.lambda0,
            self.modes,
            st.trace.nr[node],
        )
        # Per segment first (S of them), then the fixed output combinations.
        ka = np.einsum("sij,fj->sfi", bm.segments, amps)
        g_seg = np.einsum("ki,sli->skl", amps.conj(), ka)
        g_out = np.tensordot(bm.weights, g_seg, axes=1)
        return dict(zip(bm.output_names, g_out, strict=True))

    def evaluate(self, st: PointState) -> dict[str, Any]:
        """Every output value at the solved point ``st``."""
        out: dict[str, Any] = {}
        offsets = st.offsets
        for det in st.model.detectors.values():
            if det.kind in BEAM_KINDS:
                from modesim.detectors import beam_properties

                out[det.name] = beam_properties.evaluate(det, st.model, st.trace)
                continue
            amps = st.fields.at_node(det.node)
            if det.kind == "ad":
                fi = _frequency_index(offsets, float(det.params["f"]))
                a = amps[fi] if fi is not None else np.zeros(len(self.modes), complex)
                if det.params.get("n") is None:
                    total = np.sum(a)
                    mag = np.sqrt(np.sum(np.abs(a) ** 2))
                    out[det.name] = complex(mag * np.exp(1j * np.angle(total)))
                else:
                    key = (int(det.params["n"]), int(det.params["m"]))
                    out[det.name] = complex(a[self._mode_index[key]])
            elif det.kind == "fd":
                fi = _frequency_index(offsets, float(det.params["f"]))
                out[det.name] = (
                    amps[fi].copy() if fi is not None else np.zeros(len(self.modes), complex)
                )
            elif det.kind in ("pd", "pd1", "pd2"):
                if det.params.get("pdtype") in (None, "single"):
                    out[det.name] = power.photodiode_output(amps, offsets, None, _demod(det))
                else:
                    grams = self._segmented_grams(det, st, amps)
                    out[det.name] = power.output_from_gram(grams["split"], offsets, _demod(det))
            elif det.kind in ("qpd", "bpd"):
                grams = self._segmented_grams(det, st, amps)
                for name, g in grams.items():
                    out[f"{det.name}.{name}"] = power.output_from_gram(g, offsets, _demod(det))
        return out


def _frequency_index(offsets: np.ndarray, f: float) -> int | None:
    from modesim.modal.frequencies import FREQ_TOL

    d = np.abs(offsets - f)
    i = int(np.argmin(d))
    return i if d[i] <= FREQ_TOL else None
