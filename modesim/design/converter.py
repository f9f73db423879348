"""The symmetric pi/2 cylindrical-lens mode converter (paper appendix "Design of the
pi/2 mode-converter").

Two cylindrical lenses of equal focal length f, a distance d apart, with the incoming
beam's waist (radius w0, Rayleigh range z0 = pi w0^2 / lambda0) exactly midway. The
converter must (1) give Gouy phases between the lenses that differ by pi/2 between the
focusing and the non-focusing axis and (2) return to qx = qy after the second lens. The
unique symmetric solution is

    dpsi_focus = 3 pi / 4,   dpsi_other = pi / 4,
    f = z0 / (1 + 1/sqrt2),  d = sqrt2 f,

so that z0 = f (1 + 1/sqrt2), and between the lenses the focusing axis has a waist of
Rayleigh range zR_focus = (d/2) / tan(3 pi / 8) = (d/2)(sqrt2 - 1) at the midpoint. A
HG20 + HG02 pair (LG01) passing through comes out as HG20 - HG02, a 45-degree-rotated
HG11.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from modesim.constants import DEFAULT_LAMBDA0
from modesim.errors import ModesimError

__all__ = ["ModeConverter", "design_converter"]

_SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class ModeConverter:
    """A symmetric pi/2 mode converter. Lengths m; Gouy phases rad; ``axis`` is the
    focusing axis ('x': the lenses are ``alens fx=f fy=inf``)."""

    w0: float
    f: float
    d: float
    zr: float
    zr_focus: float
    lambda0: float
    axis: str = "x"

    @property
    def gouy_focus(self) -> float:
        """Gouy phase between the lenses on the focusing axis, 3 pi / 4 (rad)."""
        return 3.0 * math.pi / 4.0

    @property
    def gouy_other(self) -> float:
        """Gouy phase between the lenses on the non-focusing axis, pi / 4 (rad)."""
        return math.pi / 4.0

    @property
    def q_first_lens(self) -> complex:
        """Beam parameter arriving at the first lens (both planes): -d/2 + i z0."""
        return complex(-0.5 * self.d, self.zr)

    def layout(self, prefix: str = "CL", space: str = "sMC", gauss: str = "gMC") -> str:
        """A ready-to-paste layout snippet: two alens elements joined by a space, and a
        gauss at the first lens's input giving the waist midway between the lenses."""
        fx, fy = (repr(self.f), "inf") if self.axis == "x" else ("inf", repr(self.f))
        a, b = f"{prefix}1", f"{prefix}2"
        return "\n".join(
            [
                f"# pi/2 mode converter (focusing axis {self.axis}): w0 = {self.w0:.6g} m, "
                f"z0 = {self.zr:.6g} m, lambda0 = {self.lambda0:.6g} m",
                f"# f = z0/(1 + 1/sqrt2) = {self.f:.6g} m, d = sqrt2 f = {self.d:.6g} m; "
                "Gouy phase between the lenses 135 deg (focusing) and 45 deg (other)",
                f"alens {a} fx={fx} fy={fy}",
                f"space {space} {a}.p2 {b}.p1 L={self.d!r}",
                f"alens {b} fx={fx} fy={fy}",
                f"# the input beam: waist w0 a distance d/2 after {a} (z = -d/2, converging)",
                f"gauss {gauss} {a}.p1.i w0={self.w0!r} z={-0.5 * self.d!r}",
            ]
        )


def design_converter(
    w0: float | None = None,
    f: float | None = None,
    lambda0: float = DEFAULT_LAMBDA0,
    axis: str = "x",
) -> ModeConverter:
    """The symmetric pi/2 converter for an input waist ``w0`` (m) or a lens focal length
    ``f`` (m), exactly one of them, at wavelength ``lambda0`` (m).

    w0 given: z0 = pi w0^2 / lambda0, f = z0 / (1 + 1/sqrt2); f given: z0 = f (1 + 1/sqrt2),
    w0 = sqrt(z0 lambda0 / pi). Then d = sqrt2 f, zR_focus = (d/2)(sqrt2 - 1)."""
    if (w0 is None) == (f is None):
        raise ModesimError.at(
            "give exactly one of the input waist w0 and the focal length f",
            None,
            "e.g. `modesim design converter --w0 260e-6`",
        )
    for name, v in (("w0", w0), ("f", f), ("lambda0", lambda0)):
        if v is not None and not (math.isfinite(v) and v > 0):
            raise ModesimError.at(f"{name} must be a positive number, got {v!r}", None)
    if axis not in ("x", "y"):
        raise ModesimError.at(f"axis must be 'x' or 'y', got {axis!r}", None)
    if w0 is not None:
        z0 = math.pi * w0 * w0 / lambda0
        f = z0 / (1.0 + 1.0 / _SQRT2)
    else:
        assert f is not None  # one of w0, f was given (checked above)
        z0 = f * (1.0 + 1.0 / _SQRT2)
        w0 = math.sqrt(z0 * lambda0 / math.pi)
    d = _SQRT2 * f
    return ModeConverter(
        w0=w0, f=f, d=d, zr=z0, zr_focus=0.5 * d * (_SQRT2 - 1.0), lambda0=lambda0, axis=axis
    )
