"""modesim: Hermite-Gauss modal simulation of laser interferometers.

Layout text -> parser -> model (component graph) -> beam trace -> modal solve
-> detectors -> results. See README.md for the layout language.
"""

__version__ = "0.1.0"
