"""A terminal progress bar with an ETA.

A :class:`ProgressBar` is a progress callback ``bar(done, total)``. It draws on its
stream only when the stream is a terminal (never into pipes or files) and only once
the work has lasted ``delay`` seconds (so that quick runs print nothing). The ETA is
the elapsed time scaled by the fraction of points left.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Protocol, TextIO


class Progress(Protocol):
    """What the sweep engine calls as points complete."""

    def __call__(self, done: int, total: int) -> None: ...


def format_duration(seconds: float) -> str:
    """``m:ss`` (or ``h:mm:ss`` beyond an hour)."""
    seconds = max(0, round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class ProgressBar:
    """``label [#######-------]  412/1000  41%  0:12 elapsed  ETA 0:17`` on ``stream``
    (stderr by default), redrawn in place at most every ``interval`` seconds.

    ``enabled=None`` draws only if ``stream.isatty()``; ``False`` never draws.
    """

    def __init__(
        self,
        stream: TextIO | None = None,
        *,
        label: str = "",
        enabled: bool | None = None,
        delay: float = 1.0,
        interval: float = 0.1,
        width: int = 30,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.label = label
        self.delay = delay
        self.interval = interval
        self.width = width
        self._clock = clock
        self._start = clock()
        self._last_draw = -float("inf")
        self._shown = False
        self._last = (0, 0)
        self._first_done: int | None = None

    def __call__(self, done: int, total: int) -> None:
        """Record that ``done`` of ``total`` points are finished; draw if due."""
        self._last = (done, total)
        if self._first_done is None:
            # Points already done when the bar starts (a resumed sweep) do not count
            # towards the rate.
            self._first_done = done
        if not self.enabled:
            return
        now = self._clock()
        if now - self._start < self.delay:
            return
        if done < total and now - self._last_draw < self.interval:
            return
        self._draw(now)

    def line(self, now: float | None = None) -> str:
        """The bar as text (without the leading carriage return)."""
        done, total = self._last
        now = self._clock() if now is None else now
        elapsed = now - self._start
        frac = done / total if total else 1.0
        fill = round(self.width * frac)
        bar = "#" * fill + "-" * (self.width - fill)
        parts = [f"{self.label} " if self.label else "", f"[{bar}]"]
        parts.append(f" {done}/{total} {100 * frac:3.0f}%  {format_duration(elapsed)} elapsed")
        new = done - (self._first_done or 0)
        if 0 < new and done < total:
            eta = elapsed / new * (total - done)
            parts.append(f"  ETA {format_duration(eta)}")
        return "".join(parts)

    def _draw(self, now: float) -> None:
        self.stream.write("\r" + self.line(now) + "\x1b[K")
        self.stream.flush()
        self._shown = True
        self._last_draw = now

    def close(self) -> None:
        """Finish the line if anything was drawn."""
        if self._shown:
            self._draw(self._clock())
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
