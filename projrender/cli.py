"""The ``projrender`` command: translates arguments, never computes.

Bad input (config, files, options) prints one message naming the key or file
and exits with status 2, without a traceback and without writing anything.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import click

from . import __version__, pipeline, projection
from .config import ConfigError

EXIT_BAD_INPUT = 2


class _Warnings(logging.Handler):
    def emit(self, record):
        click.echo(f"warning: {record.getMessage()}", err=True)


def _setup_logging(quiet: bool = False) -> None:
    log = logging.getLogger("projrender")
    log.handlers[:] = [] if quiet else [_Warnings()]
    log.setLevel(logging.WARNING)
    log.propagate = False


def _fail(message: str) -> None:
    click.echo(f"error: {message}", err=True)
    sys.exit(EXIT_BAD_INPUT)


def _load(config: Path, out: Path | None) -> pipeline.Job:
    try:
        return pipeline.load_job(config, out)
    except ConfigError as exc:
        _fail(str(exc))


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="projrender")
def main():
    """Render figures and animations that explain camera projection."""


@main.command()
@click.argument("config", type=click.Path(path_type=Path))
@click.option("--out", type=click.Path(path_type=Path), help="Output folder (default: output.dir, or outputs/<name>).")
def render(config: Path, out: Path | None):
    """Render the sweep described by CONFIG."""
    _setup_logging()
    job = _load(config, out)
    n = len(job.frames)
    if sys.stderr.isatty():
        with click.progressbar(length=n, label=f"rendering {job.config.name}", file=sys.stderr) as bar:
            summary = pipeline.render_sweep(job, progress=bar.update)
    else:
        summary = pipeline.render_sweep(job)
    click.echo(f"{summary.frames} frames in {summary.seconds:.1f} s -> {summary.out_dir} "
               f"(manifest: {summary.manifest})")


@main.command()
@click.argument("config", type=click.Path(path_type=Path))
def validate(config: Path):
    """Check CONFIG (every frame, every mesh file) without rendering."""
    _setup_logging()
    job = _load(config, None)
    geometry, _ = job.scene()
    cfg = job.config
    click.echo(f"{config}: ok ({len(job.frames)} frames, {len(cfg.cameras)} cameras, "
               f"{len(geometry.objects)} objects, {geometry.triangle_count} triangles, "
               f"{cfg.image.width}x{cfg.image.height} x {len(cfg.panels)} panels)")


def _frustum_option(ctx, param, value):
    if value is None:
        return None
    try:
        parts = [float(x) for x in value.split(",")]
    except ValueError:
        parts = []
    if len(parts) != 4:
        raise click.BadParameter("expected four numbers l,r,b,t", ctx, param)
    return parts


@main.command()
@click.option("--O", "O", type=float, default=0.0, show_default=True, help="Orthography O in [0, 1].")
@click.option("--fov-y", type=float, help="Vertical field of view, degrees (symmetric frustum).")
@click.option("--aspect", type=float, help="Width / height, with --fov-y.")
@click.option("--frustum", callback=_frustum_option, help="l,r,b,t at the near plane (asymmetric allowed).")
@click.option("--near", type=float, required=True)
@click.option("--far", type=float, required=True, help="May be inf.")
@click.option("--focus", type=float, default=1.0, show_default=True,
              help="Focus distance d (1 gives the report's blend).")
@click.option("--near-scale", type=click.Choice(projection.NEAR_SCALE_MODES), default="focus", show_default=True)
@click.option("--format", "fmt", type=click.Choice(["text", "json", "latex"]), default="text", show_default=True)
def matrix(O, fov_y, aspect, frustum, near, far, focus, near_scale, fmt):
    """Print P(O) = (1 - O) P_p / d + O P_o (clip_from_eye)."""
    if (fov_y is None) == (frustum is None):
        raise click.UsageError("give either --fov-y (with --aspect) or --frustum l,r,b,t")
    if fov_y is not None and aspect is None:
        raise click.UsageError("--fov-y needs --aspect (width / height)")
    try:
        if frustum is not None:
            fr = projection.Frustum(*frustum, near, far)
        else:
            if not aspect > 0:
                raise ValueError(f"--aspect must be > 0, got {aspect}")
            fr = projection.Frustum.from_fov(fov_y, aspect, near, far)
        m = projection.blended(fr, O, focus, near_scale)
    except ValueError as exc:
        raise click.UsageError(str(exc)) from None
    cop = projection.center_of_projection(m)
    if fmt == "json":
        click.echo(json.dumps({
            "O": O, "focus": focus, "near_scale": near_scale,
            "frustum": {"left": fr.left, "right": fr.right, "bottom": fr.bottom, "top": fr.top,
                        "near": fr.near, "far": None if fr.infinite else fr.far},
            "clip_from_eye": m.tolist(),
            "center_of_projection": None if cop is None else cop.tolist(),
        }, indent=2))
    elif fmt == "latex":
        rows = [" & ".join(_num(x) for x in row) for row in m]
        click.echo("P(O) = \\begin{bmatrix}\n" + " \\\\\n".join(rows) + "\n\\end{bmatrix}")
    else:
        click.echo(f"P(O = {O:g}), d = {focus:g}, near_scale = {near_scale}")
        for row in m:
            click.echo("  [" + "  ".join(f"{x:>12.6g}" for x in row) + " ]")
        click.echo("centre of projection (eye): " + ("at infinity" if cop is None
                                                    else "(" + ", ".join(f"{x:.6g}" for x in cop) + ")"))


def _num(x: float) -> str:
    return "0" if x == 0 else f"{x:.6g}"
