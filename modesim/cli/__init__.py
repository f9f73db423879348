"""The ``modesim`` command line: a thin layer over the library.

Each family of subcommands lives in its own module and registers itself on
:data:`main`; the shared error handling is in :mod:`modesim.cli.common`.
"""

from __future__ import annotations

import importlib

import click

from modesim import __version__


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="modesim")
def main() -> None:
    """modesim: Hermite-Gauss modal simulation of laser interferometers."""


# Subcommand modules register their commands on ``main`` when imported.
for _mod in ("inspect", "runs", "regress"):
    try:
        importlib.import_module(f"modesim.cli.{_mod}")
    except ModuleNotFoundError as exc:  # a family not yet present in this tree
        if exc.name != f"modesim.cli.{_mod}":
            raise
