"""Optical frequency bookkeeping: the carrier(s) and every modulation sideband.

Frequencies are offsets f (Hz) from the default optical frequency f0 = c / lambda0,
as in FINESSE 3. The plan is the set of every laser offset combined with every
modulator's sidebands: f_laser + sum_j k_j fm_j with |k_j| <= order_j, merged where
two combinations fall on the same frequency. A modulator then couples each planned
frequency f to f + k fm whenever that frequency is also in the plan (a sideband of a
sideband beyond the declared order is dropped, as in FINESSE 3).

Lasers and modulators say what they emit and add (:mod:`modesim.components.laser`,
:mod:`modesim.components.modulator`, with the sideband amplitudes).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from modesim.constants import FREQ_TOL
from modesim.model.core import Model


@dataclass(frozen=True)
class ModulatorLink:
    """Modulator ``name`` scatters frequency index ``src`` into ``dst`` with
    sideband order ``k`` (dst = src + k fm)."""

    name: str
    k: int
    src: int
    dst: int


@dataclass(frozen=True)
class FrequencyPlan:
    """All optical frequencies of a simulation.

    ``offsets`` (Hz, from f0) in ascending order; ``lasers`` maps each laser to the
    index of its own frequency; ``links`` every modulator scattering.
    """

    offsets: np.ndarray
    lasers: Mapping[str, int]
    links: tuple[ModulatorLink, ...]

    @property
    def size(self) -> int:
        return len(self.offsets)

    def index(self, f: float) -> int | None:
        """Index of the planned frequency equal to ``f`` (within FREQ_TOL), or None."""
        d = np.abs(self.offsets - f)
        i = int(np.argmin(d)) if len(d) else -1
        return i if i >= 0 and d[i] <= FREQ_TOL else None

    def structure_key(self) -> tuple:
        """What the modal system's sparsity depends on (not the values)."""
        return (self.size, tuple(sorted(self.lasers.items())), self.links)


def plan_frequencies(model: Model) -> FrequencyPlan:
    """Build the frequency plan of ``model`` (see module docstring)."""
    emitters = model.emitters()
    mods = model.modulations()
    combos: list[float] = []
    ranges = [range(-m.order, m.order + 1) for m in mods.values()]
    fms = [m.fm for m in mods.values()]
    for em in emitters.values():
        for ks in itertools.product(*ranges):
            combos.append(em.f + sum(k * fm for k, fm in zip(ks, fms, strict=True)))
    values = sorted({round(f / FREQ_TOL) * FREQ_TOL for f in combos})
    offsets = np.array(values, dtype=float)
    # Merge values that are within tolerance of each other.
    if len(offsets) > 1:
        keep = np.concatenate([[True], np.diff(offsets) > FREQ_TOL])
        offsets = offsets[keep]

    def idx(f: float) -> int | None:
        i = int(np.argmin(np.abs(offsets - f)))
        return i if abs(offsets[i] - f) <= FREQ_TOL else None

    laser_index = {name: i for name, em in emitters.items() if (i := idx(em.f)) is not None}
    links = []
    for name, m in mods.items():
        for src, f in enumerate(offsets):
            for k in range(-m.order, m.order + 1):
                dst = idx(f + k * m.fm)
                if dst is not None:
                    links.append(ModulatorLink(name, k, src, dst))
    return FrequencyPlan(offsets, laser_index, tuple(links))
