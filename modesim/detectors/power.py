"""Photodiode kernels, now in :mod:`modesim.detectors.demodulation` (re-exported here)."""

from __future__ import annotations

from modesim.detectors.demodulation import (
    Demod,
    dc_power,
    demodulate,
    demodulate_twice,
    gram,
    output_from_gram,
    photodiode_output,
    with_phase,
)

__all__ = [
    "Demod",
    "dc_power",
    "demodulate",
    "demodulate_twice",
    "gram",
    "output_from_gram",
    "photodiode_output",
    "with_phase",
]
