"""modesim: Hermite-Gauss modal simulation of laser interferometers.

Layout text -> parser -> model (component graph) -> beam trace -> modal solve
-> detectors -> results. See README.md for the layout language.

    >>> import modesim
    >>> model = modesim.parse(text)          # or modesim.load("layout.kat")
    >>> result = model.run(maxtem=10)        # result["P_refl"], result.axes
    >>> result.to_hdf5("out.h5")
    >>> again = modesim.open_result("out.h5")
"""

from typing import Any

from modesim.version import __version__

__all__ = ["__version__", "load", "open_result", "parse"]


def __getattr__(name: str) -> Any:
    # Imported lazily so that `import modesim` stays light (the CLI configures the
    # numerical libraries before numpy is first imported).
    if name in ("parse", "load", "open_result"):
        from modesim import api

        return getattr(api, name)
    raise AttributeError(f"module 'modesim' has no attribute {name!r}")
