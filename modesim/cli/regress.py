"""``modesim regress [DIR] [--update]``: rerun the regression references and compare.

Every ``*.toml`` manifest in DIR (default ``configs/reference``; see
:mod:`modesim.regress` for the manifest format) is rerun and compared output by output
with its expected HDF5 file; a table (layout, output, max abs dev, max rel dev,
tolerance, PASS/FAIL) is printed. Exit status 0 when everything passes, 1 when any
output fails, 2 for bad input (a manifest with mistakes, a missing directory).
``--update`` reruns the references and rewrites the expected files that changed,
printing what changed.
"""

from __future__ import annotations

import sys
from typing import Any

import click

from modesim.cli import main
from modesim.cli.common import report_errors

#: Exit status when a reference fails its comparison.
EXIT_FAILED = 1


@main.command("regress")
@click.argument("directory", metavar="[DIR]", required=False, default="configs/reference")
@click.option("--update", is_flag=True, help="Rerun and rewrite the expected results.")
@report_errors
def regress_command(directory: str, update: bool) -> None:
    """Rerun the reference layouts in DIR (default configs/reference) and compare each
    output with its expected result; --update rewrites the expected results."""
    from modesim.regress import check, find_manifests, format_table, load_reference
    from modesim.regress import update as update_reference

    manifests = find_manifests(directory)
    # Load every manifest first, so that a mistake in one is reported before any run.
    refs = [load_reference(m) for m in manifests]
    if update:
        changed = 0
        for ref in refs:
            lines = update_reference(ref, command=f"modesim regress {directory} --update")
            for line in lines:
                click.echo(line)
            if lines:
                changed += 1
            else:
                click.echo(f"{ref.name}: unchanged")
        click.echo(f"{changed} of {len(refs)} references rewritten")
        return
    rows: list[Any] = []
    for ref in refs:
        rows.extend(check(ref, command=f"modesim regress {directory}"))
    click.echo(format_table(rows))
    failed = [r for r in rows if not r.passed]
    if failed:
        names = sorted({r.reference for r in failed})
        click.echo(
            f"FAIL: {len(failed)} of {len(rows)} outputs in {', '.join(names)}; if the change "
            f"is intended, run: modesim regress {directory} --update"
        )
        sys.exit(EXIT_FAILED)
    click.echo(f"PASS: {len(rows)} outputs in {len(refs)} references")
