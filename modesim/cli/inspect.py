"""``modesim check``, ``modesim trace`` and ``modesim design converter``.

check  LAYOUT                      parse, build and trace; print a summary (exit 0), or
                                   every problem as FILE:LINE:COL with a caret (exit 2).
trace  LAYOUT [--from N] [--to N] [--json]
                                   the beam along a path, one row per component passed.
design converter (--w0 W | --f F) [--lambda0 L] [--axis x|y]
                                   the paper's symmetric pi/2 mode converter.
"""

from __future__ import annotations

import json
import math

import click

from modesim.cli import main
from modesim.cli.common import QUANTITY, report_errors
from modesim.constants import DEFAULT_LAMBDA0
from modesim.design.converter import design_converter
from modesim.errors import ModesimError
from modesim.model.core import Model
from modesim.trace.network import build_network
from modesim.trace.path import beam_along_path, path_nodes
from modesim.trace.tracer import BeamTrace, trace_beam


def load_layout(path: str) -> Model:
    """Parse and build the layout file at ``path`` (ModesimError on bad input)."""
    from modesim import api

    return api.load(path)


def _traced(path: str) -> tuple[Model, BeamTrace]:
    model = load_layout(path)
    try:
        return model, trace_beam(model)
    except ModesimError as exc:
        # Attach the layout text so that the carets can be drawn.
        raise ModesimError(exc.diagnostics, exc.source or model.source_text) from None


def _fmt_len(x: float) -> str:
    return "inf" if math.isinf(x) else f"{x:.6g}"


def _head(model: Model, n_nodes: int) -> list[str]:
    comps = [c for c in model.components.values() if not c.type.is_space]
    spaces = [c for c in model.components.values() if c.type.is_space]
    return [
        f"{model.source_file}: OK",
        f"  elements: {len(comps)} components, {len(spaces)} spaces, "
        f"{len(model.detectors)} detectors",
        f"  optical nodes: {n_nodes}",
    ]


def plane_wave_summary(model: Model) -> str:
    """What ``modesim check`` prints for a layout without a gauss or a cavity: it runs as
    a plane wave (HG00 only), so there is no beam to trace."""
    lines = _head(model, len(build_network(model).nodes))
    lines.append(
        "  plane wave: no gauss and no cavity, so no beam trace (HG00 only); add a gauss "
        "or a cavity for beam sizes, Gouy phases and higher-order modes"
    )
    return "\n".join(lines)


def summary(model: Model, trace: BeamTrace) -> str:
    """The text printed by ``modesim check``."""
    lines = _head(model, len(trace.nodes))
    lines.append(f"  trace ({'symmetric' if trace.symmetric else 'asymmetric'}), in order:")
    for name in trace.order:
        n_nodes = sum(1 for s in trace.source.values() if s == name)
        if name in model.cavities:
            c = model.cavities[name]
            lines.append(
                f"    cavity {name} at {trace.cavities[name].source} "
                f"(priority {c.priority:g}): sets {n_nodes} nodes"
            )
        else:
            g = model.gauss[name]
            lines.append(
                f"    gauss {name} at {g.node} (priority {g.priority:g}): sets {n_nodes} nodes"
            )
    for name, cp in trace.cavities.items():
        lines += [
            f"  cavity {name}: round trip {cp.length:.6g} m, FSR {cp.fsr:.6g} Hz, "
            f"finesse {cp.finesse:.6g}, loss {cp.loss:.6g}",
            f"    round-trip Gouy phase x {cp.gouy_x:.6g} deg, y {cp.gouy_y:.6g} deg; "
            f"mode separation x {cp.modesep_x:.6g} Hz, y {cp.modesep_y:.6g} Hz",
            f"    waist w0 x {cp.w0_x:.6g} m, y {cp.w0_y:.6g} m, located "
            f"x {-cp.waist_z_x:.6g} m, y {-cp.waist_z_y:.6g} m after {cp.source}",
            f"    g x {cp.g_x:.6g}, y {cp.g_y:.6g}: {'stable' if cp.stable else 'UNSTABLE'}",
        ]
    changes = trace.mismatched()
    if changes:
        lines.append("  beam basis changes (mode mismatch |dq|^2/|q - q'*|^2):")
        for b in changes:
            lines.append(
                f"    {b.edge.source} -> {b.edge.target}: x {b.mismatch_x:.4g}, "
                f"y {b.mismatch_y:.4g}"
            )
    else:
        lines.append("  no beam basis changes: the layout is mode matched everywhere")
    return "\n".join(lines)


@main.command("check")
@click.argument("layout", type=click.Path(dir_okay=False))
@report_errors
def check(layout: str) -> None:
    """Parse, build and trace LAYOUT; print a short summary."""
    model = load_layout(layout)
    if not model.gauss and not model.cavities:
        click.echo(plane_wave_summary(model))
        return
    model, trace = _traced(layout)
    click.echo(summary(model, trace))


def _complex(q: complex) -> str:
    return f"{q.real:.6g}{q.imag:+.6g}j"


@main.command("trace")
@click.argument("layout", type=click.Path(dir_okay=False))
@click.option("--from", "start", metavar="NODE", help="Start node (default: first laser).")
@click.option("--to", "end", metavar="NODE", help="End node (default: straight on).")
@click.option("--json", "as_json", is_flag=True, help="Print the rows as a JSON list.")
@report_errors
def trace_cmd(layout: str, start: str | None, end: str | None, as_json: bool) -> None:
    """The traced beam along a path of LAYOUT, one row per component passed."""
    model, trace = _traced(layout)
    rows = beam_along_path(trace, path_nodes(model, trace, start, end), include_end=end is not None)
    if as_json:
        click.echo(json.dumps([r.as_json() for r in rows], indent=1))
        return
    head = (
        f"{'name':<10} {'node':<14} {'z [m]':>9} {'wx [um]':>9} {'wy [um]':>9} "
        f"{'gouy_x':>8} {'gouy_y':>8} {'Rcx [m]':>10} {'Rcy [m]':>10}  qx, qy [m]"
    )
    click.echo(head)
    for r in rows:
        click.echo(
            f"{r.name:<10} {r.node:<14} {r.z:9.4f} {r.wx * 1e6:9.1f} {r.wy * 1e6:9.1f} "
            f"{r.gouy_x:8.2f} {r.gouy_y:8.2f} {_fmt_len(r.rcx):>10} {_fmt_len(r.rcy):>10}  "
            f"{_complex(r.qx)}, {_complex(r.qy)}"
        )


@main.group("design")
def design() -> None:
    """Design helpers."""


@design.command("converter")
@click.option("--w0", type=QUANTITY, help="Waist radius of the input beam (m; 240u).")
@click.option("--f", "focal", type=QUANTITY, help="Focal length of the cylindrical lenses (m).")
@click.option(
    "--lambda0", type=QUANTITY, default=DEFAULT_LAMBDA0, show_default=True, help="Wavelength (m)."
)
@click.option(
    "--axis",
    type=click.Choice(["x", "y"]),
    default="x",
    show_default=True,
    help="Focusing axis of the cylindrical lenses.",
)
@report_errors
def converter(w0: float | None, focal: float | None, lambda0: float, axis: str) -> None:
    """The paper's symmetric pi/2 mode converter from --w0 or --f."""
    mc = design_converter(w0=w0, f=focal, lambda0=lambda0, axis=axis)
    click.echo(f"pi/2 mode converter (lambda0 = {mc.lambda0:.6g} m, focusing axis {mc.axis})")
    click.echo(f"  input waist w0         = {mc.w0:.6g} m (midway between the lenses)")
    click.echo(f"  Rayleigh range zR      = {mc.zr:.6g} m")
    click.echo(f"  focal length f         = {mc.f:.6g} m  (= zR / (1 + 1/sqrt2))")
    click.echo(f"  lens spacing d         = {mc.d:.6g} m  (= sqrt2 f)")
    click.echo(f"  Gouy phase, focusing   = 3pi/4 = {math.degrees(mc.gouy_focus):.6g} deg")
    click.echo(f"  Gouy phase, other axis = pi/4  = {math.degrees(mc.gouy_other):.6g} deg")
    click.echo("layout snippet:")
    click.echo(mc.layout())
