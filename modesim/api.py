"""Public entry points: layout text or file -> :class:`~modesim.model.core.Model`;
result files -> :class:`~modesim.results.Result` (:func:`open_result`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from modesim.errors import ModesimError
from modesim.model import core

if TYPE_CHECKING:
    from modesim.results import Result


@dataclass(frozen=True)
class Model(core.Model):
    """The model the public API hands out: :class:`modesim.model.core.Model` (immutable;
    ``with_overrides`` returns another of this class) plus :meth:`run`."""

    def run(
        self,
        maxtem: int | None = None,
        overrides: Mapping[str, Any] | None = None,
        progress: Any = None,
    ) -> Result:
        """Run the layout's analysis (noxaxis, xaxis, x2axis, x3axis) and return a
        :class:`modesim.results.Result`: numpy arrays by output name (``result['P']``),
        the axes, and ``to_hdf5(path)``. ``maxtem`` overrides ``modes(...)``;
        ``overrides`` are applied first (see :meth:`with_overrides`)."""
        from modesim.runner import run_model

        return run_model(self, maxtem=maxtem, overrides=overrides, progress=progress)


def parse(text: str, filename: str = "<string>") -> Model:
    """Parse and build a layout given as text.

    Raises :class:`~modesim.errors.ModesimError` listing every syntax or
    validation problem, each with ``filename:line:col`` and a suggestion.
    """
    from modesim.model.build import model_from_text

    built = model_from_text(text, filename)
    return Model(**{f.name: getattr(built, f.name) for f in fields(built)})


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
