"""Physical constants and modesim-wide defaults, in SI units (one place for each)."""

from __future__ import annotations

#: Speed of light in vacuum (m/s), exact by the SI definition.
C_LIGHT = 299792458.0

#: Planck constant (J s), exact by the SI definition.
H_PLANCK = 6.62607015e-34

#: Default reference wavelength lambda0 (m) when a layout has no ``lambda(...)``: the
#: Nd:YAG line, FINESSE 3's default.
DEFAULT_LAMBDA0 = 1064e-9

#: Two optical frequency offsets closer than this (Hz) are the same frequency.
FREQ_TOL = 1e-6
