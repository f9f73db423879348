"""Shared CLI plumbing: turn ModesimError into ``FILE:LINE:COL`` messages and exit 2."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from typing import Any

import click

from modesim.errors import ModesimError

#: Exit status for bad user input (layout, config or arguments).
EXIT_USAGE = 2


def report_errors(func: Callable[..., Any]) -> Callable[..., Any]:
    """Decorator for click commands: print every diagnostic of a ModesimError to
    stderr (with source line and caret) and exit with status 2, never a traceback."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except ModesimError as exc:
            click.echo(exc.format(), err=True)
            n = len(exc.diagnostics)
            if n > 1:
                click.echo(f"{n} errors", err=True)
            sys.exit(EXIT_USAGE)
        except OSError as exc:
            click.echo(f"error: {exc}", err=True)
            sys.exit(EXIT_USAGE)

    return wrapper
