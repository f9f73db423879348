"""Public entry points: layout text or file -> :class:`~modesim.model.core.Model`;
result files -> :class:`~modesim.results.Result` (:func:`open_result`)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from modesim.errors import ModesimError
from modesim.model.core import Model

if TYPE_CHECKING:
    from modesim.results import Result


def parse(text: str, filename: str = "<string>") -> Model:
    """Parse and build a layout given as text.

    Raises :class:`~modesim.errors.ModesimError` listing every syntax or
    validation problem, each with ``filename:line:col`` and a suggestion.
    """
    from modesim.language.parser import parse_script
    from modesim.model.build import build_model

    script = parse_script(text, filename)
    return build_model(script, text, filename)


def load(path: str | Path) -> Model:
    """Read, parse and build the layout file at ``path``.

    A file that cannot be read is reported as a ModesimError (not an OSError),
    so that the CLI prints it like any other input problem.
    """
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ModesimError.at(
            f"layout file '{p}' not found",
            None,
            "check the path (relative paths start from the current directory)",
        ) from None
    except IsADirectoryError:
        raise ModesimError.at(f"'{p}' is a directory, not a layout file") from None
    except UnicodeDecodeError as exc:
        raise ModesimError.at(
            f"'{p}' is not a UTF-8 text file ({exc.reason} at byte {exc.start})"
        ) from None
    except OSError as exc:
        raise ModesimError.at(f"cannot read '{p}': {exc.strerror}") from None
    return parse(text, str(path))


def open_result(path: str | Path) -> Result:
    """Read a result file written by ``modesim run`` / ``modesim sweep`` or
    ``Result.to_hdf5`` (schema ``modesim-result``, version 1)."""
    from modesim.results import read_result

    return read_result(path)
