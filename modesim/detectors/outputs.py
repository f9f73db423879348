"""Detector dispatch: which outputs each detector of a model produces, and their
values at a solved point.

Each detector kind is handled by the module holding its physics:
:mod:`modesim.detectors.power` (pd, pd1, pd2 and the demodulation of segmented
diodes), :mod:`modesim.detectors.segmented` (qpd, bpd, pdtype=xsplit|ysplit beat
matrices) and :mod:`modesim.detectors.beam_properties` (bp, gouy, mmd, cp). This
module only names the outputs and routes the fields.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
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

    # ------------------------------------------------------------------ evaluation
    def collect(self, st: PointState) -> PointRecord:
        """What the detectors need from one solved point: the amplitudes at their
        nodes, the beams there, the point's detector parameters (a sweep may change a
        demodulation phase) and the trace-only outputs, computed at once."""
        from modesim.detectors import beam_properties

        amps: dict[str, np.ndarray] = {}
        beams: dict[str, tuple] = {}
        beam_values: dict[str, Any] = {}
        for det in st.model.detectors.values():
            if det.kind in BEAM_KINDS:
                beam_values[det.name] = beam_properties.evaluate(det, st.model, st.trace)
                continue
            if det.node not in amps:
                amps[det.node] = st.fields.at_node(det.node)
            if _is_segmented(det) and det.node not in beams:
                if st.trace is None:
                    raise ModesimError.at(
                        f"detector '{det.name}' needs the beam at {det.node}: the layout "
                        "has no gauss or cavity to trace from",
                        det.pos,
                        "add `gauss NAME NODE w0=... z=...` or a `cavity`",
                    )
                t = st.trace
                beams[det.node] = (t.qx[det.node], t.qy[det.node], t.nr[det.node])
        return PointRecord(
            st.offsets, amps, beams, dict(st.model.detectors), beam_values, st.model.lambda0
        )

    def finish(self, records: Sequence[PointRecord]) -> dict[str, np.ndarray]:
        """Every output over the points of ``records``: name -> array (P, *shape).

        The quadratic forms of the photodiodes are evaluated for all points at once,
        grouped by what they share (frequencies, demodulation, the beam at a segmented
        diode, whose beat matrices come from a cache)."""
        n = len(records)
        out: dict[str, np.ndarray] = {}
        for spec in self.specs():
            out[spec["name"]] = np.zeros((n, *spec.get("shape", ())), dtype=spec["dtype"])
        for name, det0 in self.model.detectors.items():
            if det0.kind in BEAM_KINDS:
                for i, rec in enumerate(records):
                    out[name][i] = rec.beam_values[name]
            elif det0.kind in ("ad", "fd"):
                for i, rec in enumerate(records):
                    out[name][i] = self._amplitude(rec.detectors[name], rec)
            else:
                self._photodiode(det0, records, out)
        return out

    def evaluate(self, st: PointState) -> dict[str, Any]:
        """Every output value at the solved point ``st``."""
        values = self.finish([self.collect(st)])
        return {k: (v[0].item() if v[0].ndim == 0 else v[0]) for k, v in values.items()}

    def _amplitude(self, det: Detector, rec: PointRecord) -> Any:
        a_all = rec.amps[det.node]
        fi = _frequency_index(rec.offsets, float(det.params["f"]))
        a = a_all[fi] if fi is not None else np.zeros(len(self.modes), complex)
        if det.kind == "fd":
            return a
        if det.params.get("n") is None:
            # FINESSE 3: the root of the summed power, with the phase of the summed field.
            return np.sqrt(np.sum(np.abs(a) ** 2)) * np.exp(1j * np.angle(np.sum(a)))
        return a[self._mode_index[(int(det.params["n"]), int(det.params["m"]))]]

    def _photodiode(self, det0: Detector, records: Sequence[PointRecord], out) -> None:
        """pd/pd1/pd2 (plain or split), qpd and bpd over all points, in groups."""
        from modesim.detectors import segmented

        segmented_kind = _is_segmented(det0)
        groups: dict[tuple, list[int]] = {}
        for i, rec in enumerate(records):
            det = rec.detectors[det0.name]
            key = (rec.offsets.tobytes(), _demod(det))
            if segmented_kind:
                key += (rec.beams[det.node], segmented.geometry_for(det), rec.lambda0)
            groups.setdefault(key, []).append(i)
        for key, idx in groups.items():
            first = records[idx[0]]
            det = first.detectors[det0.name]
            demod = key[1]
            amps = np.stack([records[i].amps[det.node] for i in idx])  # (P, F, N)
            if not segmented_kind:
                values = power.photodiode_output(amps, first.offsets, None, demod)
                out[det0.name][idx] = values
                continue
            qx, qy, nr = first.beams[det.node]
            bm = segmented.beat_matrices_for_beam(
                segmented.geometry_for(det), qx, qy, first.lambda0, self.modes, nr
            )
            # Per segment first (S of them), then the fixed output combinations.
            ka = np.einsum("sij,pfj->psfi", bm.segments, amps)
            g_seg = np.einsum("pki,psli->pskl", amps.conj(), ka)
            g_out = np.einsum("os,pskl->pokl", bm.weights, g_seg)
            values = power.output_from_gram(g_out, first.offsets, demod)  # (P, O)
            if det0.kind in ("pd", "pd1", "pd2"):
                out[det0.name][idx] = values[:, bm.output_names.index(bm.primary)]
            else:
                for o, name in enumerate(bm.output_names):
                    out[f"{det0.name}.{name}"][idx] = values[:, o]


@dataclass(frozen=True)
class PointRecord:
    """The detector inputs of one solved point (see :meth:`DetectorSet.collect`)."""

    offsets: np.ndarray
    amps: Mapping[str, np.ndarray]
    beams: Mapping[str, tuple[complex, complex, float]]
    detectors: Mapping[str, Detector]
    beam_values: Mapping[str, Any]
    lambda0: float


def _is_segmented(det: Detector) -> bool:
    return det.kind in ("qpd", "bpd") or det.params.get("pdtype") not in (None, "single")


def _frequency_index(offsets: np.ndarray, f: float) -> int | None:
    from modesim.modal.frequencies import FREQ_TOL

    d = np.abs(offsets - f)
    i = int(np.argmin(d))
    return i if d[i] <= FREQ_TOL else None
