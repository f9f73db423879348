"""Optical frequency bookkeeping: the carrier(s) and every modulation sideband.

Frequencies are offsets f (Hz) from the default optical frequency f0 = c / lambda0,
as in FINESSE 3. The plan is the set of every laser offset combined with every
modulator's sidebands: f_laser + sum_j k_j fm_j with |k_j| <= order_j, merged where
two combinations fall on the same frequency. A modulator then couples each planned
frequency f to f + k fm whenever that frequency is also in the plan (a sideband of a
sideband beyond the declared order is dropped, as in FINESSE 3).

Modulator amplitudes (docs/conventions.md section 5, verified against FINESSE 3):
pm, order N: a(f + k fm) = J_k(midx) exp(i k (phase + 90 deg)) a(f), k = -N..N;
am (order 1): a(f) = (1 - midx/2) a, a(f +- fm) = (midx/4) exp(+-i phase) a.
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.special import jv

from modesim.errors import ModesimError
from modesim.model.core import Component, Model

#: Two frequency combinations closer than this (Hz) are the same frequency.
FREQ_TOL = 1e-6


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


def _modulators(model: Model) -> list[Component]:
    return [c for c in model.components.values() if c.kind == "modulator"]


def plan_frequencies(model: Model) -> FrequencyPlan:
    """Build the frequency plan of ``model`` (see module docstring)."""
    lasers = [c for c in model.components.values() if c.kind == "laser"]
    mods = _modulators(model)
    combos: list[tuple[float, tuple[str, tuple[int, ...]]]] = []
    ranges = [range(-int(m.params["order"]), int(m.params["order"]) + 1) for m in mods]
    for las in lasers:
        f_l = float(las.params["f"])
        for ks in itertools.product(*ranges):
            f = f_l + sum(k * float(m.params["f"]) for k, m in zip(ks, mods, strict=True))
            combos.append((f, (las.name, ks)))
    values = sorted({round(f / FREQ_TOL) * FREQ_TOL for f, _ in combos})
    offsets = np.array(values, dtype=float)
    # Merge values that are within tolerance of each other.
    if len(offsets) > 1:
        keep = np.concatenate([[True], np.diff(offsets) > FREQ_TOL])
        offsets = offsets[keep]

    def idx(f: float) -> int | None:
        i = int(np.argmin(np.abs(offsets - f)))
        return i if abs(offsets[i] - f) <= FREQ_TOL else None

    laser_index = {las.name: idx(float(las.params["f"])) for las in lasers}
    links = []
    for m in mods:
        order = int(m.params["order"])
        fm = float(m.params["f"])
        for src, f in enumerate(offsets):
            for k in range(-order, order + 1):
                dst = idx(f + k * fm)
                if dst is not None:
                    links.append(ModulatorLink(m.name, k, src, dst))
    return FrequencyPlan(offsets, laser_index, tuple(links))


def modulator_coefficients(mod: Component) -> dict[int, complex]:
    """Amplitude factor of sideband order k for modulator ``mod`` (see module doc)."""
    midx = float(mod.params["midx"])
    order = int(mod.params["order"])
    phase = np.deg2rad(float(mod.params["phase"]))
    kind = str(mod.params["mod_type"]).lower()
    if kind == "pm":
        ks = np.arange(-order, order + 1)
        amps = jv(ks, midx) * np.exp(1j * ks * (phase + np.pi / 2))
        return {int(k): complex(a) for k, a in zip(ks, amps, strict=True)}
    if kind == "am":
        if order != 1:
            raise ModesimError.at(
                f"modulator '{mod.name}': amplitude modulation supports order=1 only",
                mod.pos,
                "set order=1 or use mod_type=pm",
            )
        return {
            0: complex(1 - midx / 2),
            1: complex(midx / 4 * np.exp(1j * phase)),
            -1: complex(midx / 4 * np.exp(-1j * phase)),
        }
    raise ModesimError.at(
        f"modulator '{mod.name}': unknown mod_type '{kind}'", mod.pos, "use pm or am"
    )
