"""The ``projrender`` command: translates arguments, never computes.

Bad input (config, files, options) prints one message naming the key or file
and exits with status 2, without a traceback and without writing anything.
"""

from __future__ import annotations

import errno
import logging
import math
import os
import sys
import time
import warnings
from pathlib import Path

import click
import numpy as np

from ..batch.assemble import assemble as assemble_folder
from ..batch.finish import figure_files
from ..errors import ConfigError, Interrupted, NonFiniteColour, WorkerDied, error_lines
from ..pipeline.jobs import load_frames
from ..pipeline.records import frame_matrices, projection_record
from ..maths import projection
from ..output.formats import ANIMATIONS
from ..output.jsonfile import dumps
from ..products.animation import gif_text_px
from ..products.explorer import explore as explore_folder
from ..products.figure import figure_description
from ..version import __version__
from .. import options
from . import api, comparison, matrixtext

EXIT_BAD_INPUT = 2
#: A render that stopped (a dead worker, a failed write): what is done stays.
EXIT_FAILED = 1
#: Stopped by SIGINT (Ctrl-C), as shells report it (128 + 2).
EXIT_INTERRUPTED = 130
#: The files shell completion offers for a config argument (and folders).
CONFIG_SUFFIXES = (".yaml", ".yml")


class _Warnings(logging.Handler):
    def emit(self, record):
        click.echo(f"warning: {record.getMessage()}", err=True)


def _setup_logging(quiet: bool = False) -> None:
    log = logging.getLogger("projrender")
    log.handlers[:] = [logging.NullHandler() if quiet else _Warnings()]  # none at all: logging's last resort prints
    log.setLevel(logging.WARNING)
    log.propagate = False


class Number(click.ParamType):
    """A real number in the range ``options.number`` checks: finite (NaN is
    refused; +inf only with ``inf``), so --fail nan cannot pass every image."""

    name = "number"

    def __init__(self, lo: float, hi: float, lo_open: bool = False, inf: bool = False):
        self.lo, self.hi, self.lo_open, self.inf = lo, hi, lo_open, inf

    def convert(self, value, param, ctx):
        try:
            number = float(value)
        except (TypeError, ValueError):
            self.fail(f"{value!r:.40} is not a number", param, ctx)
        try:
            return options.number(number, "value", self.lo, self.hi, self.lo_open, self.inf)
        except ValueError as exc:  # ConfigError, naming the range
            self.fail(str(exc).split(": ", 1)[-1], param, ctx)


def _errors(message: str) -> None:
    """Each line of ``message`` as an ``error:`` line on stderr."""
    for line in error_lines(message):
        click.echo(line, err=True)


def _fail(message: str, status: int = EXIT_BAD_INPUT) -> None:
    """Each line of ``message`` as an ``error:`` line; exit with ``status``."""
    _errors(message)
    sys.exit(status)


def _complete_config(ctx, param, incomplete: str) -> list:
    """Shell completion of a config argument: the YAML files and the folders
    whose path starts with ``incomplete`` (folders end in ``/``, hidden ones
    only after a typed dot); when no YAML file matches, the shell's own
    completion of folders."""
    from click.shell_completion import CompletionItem

    head, start = os.path.split(incomplete)
    try:
        entries = sorted(os.scandir(os.path.expanduser(head) or "."), key=lambda e: e.name)
    except OSError:
        entries = []
    shown = [e for e in entries if e.name.startswith(start) and (start.startswith(".") or not e.name.startswith("."))]
    files = [os.path.join(head, e.name) for e in shown
             if e.name.lower().endswith(CONFIG_SUFFIXES) and not e.is_dir()]
    if not files:
        return [CompletionItem(incomplete, type="dir")]
    return [CompletionItem(path) for path in files] + [CompletionItem(os.path.join(head, e.name) + "/")
                                                       for e in shown if e.is_dir()]


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, "-V", "--version", prog_name="projrender")
def main():
    """Render figures and animations that explain camera projection."""
    warnings.showwarning = _one_line_warning


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    """A Python warning (a library's, or numpy's) as one ``warning:`` line
    through the log, never the two-line form with a source excerpt."""
    logging.getLogger("projrender").warning(f"{category.__name__}: {message}")


@main.command()
@click.argument("config", type=click.Path(path_type=Path), shell_complete=_complete_config)
@click.option("--out", type=click.Path(path_type=Path), help="Output folder (default: output.dir, or outputs/<name>).")
@click.option("--frames", "frames", metavar="A:B[:S]", help="Render only these frames (a Python slice, or one frame).")
@click.option("--shard", metavar="K/N", help="Render every N-th frame starting at the K-th (K from 1), for job arrays.")
@click.option("--workers", type=click.IntRange(1, options.MAX_WORKERS),
              help="Worker processes (default: the config's workers, 1).")
@click.option("--threads", type=click.IntRange(1, options.MAX_THREADS),
              help="Tracing threads per worker (default: cores / workers).")
@click.option("--executor", type=click.Choice(options.EXECUTORS), help="Where frames run (default: the config's).")
@click.option("--scheduler", metavar="ADDRESS", help="A dask.distributed scheduler (implies --executor dask).")
@click.option("--allow-scheduler-from-config", is_flag=True,
              help="Let the config's scheduler key choose the cluster (off: only --scheduler does).")
@click.option("--force", is_flag=True, help="Render every selected frame again, done or not.")
@click.option("--figure", "figure_only", is_flag=True, help="Render only the figure sheet of the config.")
@click.option("--wait", is_flag=True, help="Wait for another render of the output folder to end.")
@click.option("--quiet", "-q", is_flag=True, help="No progress, no summary.")
def render(config, out, frames, shard, workers, threads, executor, scheduler, allow_scheduler_from_config, force,
           figure_only, wait, quiet):
    """Render the sweep described by CONFIG; frames already done are kept.

    Exit status: 0 done, 1 stopped (a dead worker, a failed write: run again
    to finish), 2 bad input, 130 interrupted."""
    _setup_logging(quiet)
    t0 = time.perf_counter()
    try:
        result = api.render(config, out, frames, workers, quiet, shard=shard, threads=threads, executor=executor,
                            scheduler=scheduler, force=force, wait=wait, figure_only=figure_only,
                            allow_scheduler_from_config=allow_scheduler_from_config)
    except KeyboardInterrupt as exc:
        message = str(exc) if isinstance(exc, Interrupted) else "interrupted; run again to finish"
        click.echo(("\n" if sys.stderr.isatty() else "") + message, err=True)
        sys.exit(EXIT_INTERRUPTED)
    except ConfigError as exc:
        _fail(str(exc))
    except (WorkerDied, NonFiniteColour, OSError) as exc:
        _fail(str(exc), EXIT_FAILED)
    if quiet:
        return
    if result.summary is None:
        click.echo(f"figure -> {result.figure} ({figure_description(result.config)}) "
                   f"in {time.perf_counter() - t0:.1f} s")
        for path in figure_files(result.figure, result.config)[1:]:
            click.echo(f"{path.name} -> {path}")
        return
    _print_summary(result)


def _print_summary(result: api.Rendered) -> None:
    """``render``'s summary: the counts and the whole time; the time of each
    step (the frames with their rate, the animations, the figure, the
    explorer); then every product, "(up to date)" when kept from before."""
    summary = result.summary
    plural = "s" if summary.threads != 1 else ""
    threads = f"{summary.threads} tracing thread{plural} per process" if summary.threads else \
        "each worker's own tracing threads"
    click.echo(f"{summary.rendered} frames rendered, {summary.skipped} already done, in {summary.seconds:.1f} s "
               f"with {threads} -> {summary.out_dir}")
    rate = summary.frames_per_second
    steps = [f"{name} {seconds:.1f} s" + ((f" ({rate:.2f} frames/s)" if rate else " (none rendered)")
                                          if name == "frames" else "")
             for name, seconds in summary.steps.items()]
    click.echo("time: " + ", ".join(steps))
    animations = {summary.out_dir / a["file"]: (fmt, a) for fmt, a in summary.animations.items()}
    for path, written in summary.products.items():
        kept = "" if written else " (up to date)"
        if path in animations:
            fmt, a = animations[path]
            preview = ""
            if fmt == "gif":
                preview = (f"; a preview: text {gif_text_px(result.config, a['width']):.0f} px high, "
                           f"use the MP4 or the frames for slides")
            click.echo(f"{fmt}: {path} ({a['width']}x{a['height']}, {a['frames']} frames, "
                       f"{a['bytes'] / 1e6:.1f} MB{preview}){kept}")
        elif path == summary.figure:
            click.echo(f"figure: {path} ({figure_description(result.config)}){kept}")
        elif path == summary.explorer:
            click.echo(f"explorer: {path}{kept}")
        elif path == summary.manifest:
            click.echo(f"manifest: {path}")
        else:  # the figure's vector files
            click.echo(f"{path.name}: {path}{kept}")


@main.command()
@click.argument("folder", type=click.Path(path_type=Path))
@click.option("--animation", help="Formats to build, e.g. mp4,gif (default: the config's output.animation).")
@click.option("--fps", type=Number(0.0, options.MAX_FPS, lo_open=True),
              help="Frames per second (default: the config's).")
@click.option("--wait", is_flag=True, help="Wait for a render of FOLDER to end.")
@click.option("--quiet", "-q", is_flag=True)
def assemble(folder, animation, fps, wait, quiet):
    """Merge FOLDER's manifest parts (shards) and build its animations from the frames on disk."""
    _setup_logging(quiet)
    formats = None
    if animation is not None:
        formats = [f.strip() for f in animation.split(",") if f.strip()]
        bad = [f for f in formats if f not in ANIMATIONS]
        if bad:
            _fail(f"--animation: {ANIMATIONS.unknown(bad[0])}")
    try:
        result = assemble_folder(folder, formats, fps, wait=wait)
    except ConfigError as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(str(exc), EXIT_FAILED)
    except KeyboardInterrupt:
        click.echo("interrupted; run again to finish", err=True)
        sys.exit(EXIT_INTERRUPTED)
    if not quiet:
        click.echo(f"{result.frames} frames -> {result.manifest}")
        seconds = result.products.seconds if result.products is not None else {}
        if seconds:
            click.echo("time: " + ", ".join(f"{name} {t:.1f} s" for name, t in seconds.items()))
        for fmt, a in result.animations.items():
            click.echo(f"{fmt}: {folder / a['file']} ({a['width']}x{a['height']}, {a['bytes'] / 1e6:.1f} MB)")
        explorer = result.products.explorer if result.products is not None else None
        if explorer is not None:
            click.echo(f"explorer: {explorer}")


@main.command()
@click.argument("folder", type=click.Path(path_type=Path))
@click.option("--threads", type=click.IntRange(1, options.MAX_THREADS), help="Tracing threads (default: all cores).")
@click.option("--wait", is_flag=True, help="Wait for a render of FOLDER to end.")
@click.option("--quiet", "-q", is_flag=True)
def explore(folder, threads, wait, quiet):
    """Build FOLDER/explorer/index.html for the complete render in FOLDER: scrub it, toggle its overlays."""
    _setup_logging(quiet)
    try:
        index = explore_folder(folder, threads, wait)
    except ConfigError as exc:
        _fail(str(exc))
    except (NonFiniteColour, OSError) as exc:
        _fail(str(exc), EXIT_FAILED)
    if not quiet:
        click.echo(f"explorer: {index}")


#: Where ``serve`` listens unless told: this machine only, a port of its own.
SERVE_HOST, SERVE_PORT = "127.0.0.1", 8765


@main.command()
@click.argument("config", type=click.Path(path_type=Path), shell_complete=_complete_config)
@click.option("--port", type=click.IntRange(0, 65535), default=SERVE_PORT, show_default=True,
              help="The port to listen on (0: any free one).")
@click.option("--host", default=SERVE_HOST, show_default=True,
              help="The address to listen on; anything but 127.0.0.1 lets other machines in (the token still "
                   "guards every request).")
@click.option("--threads", type=click.IntRange(1, options.MAX_THREADS), help="Tracing threads (default: all cores).")
def serve(config, port, host, threads):
    """Serve CONFIG live: a page that renders it on demand as its controls move.

    Prints the page's URL (with its token); re-renders when CONFIG or its
    meshes are saved; Ctrl-C stops it (exit status 130)."""
    from ..live.server import serve as serve_config

    _setup_logging()
    try:
        serve_config(config, host, port, threads, lambda url: click.echo(f"serving {config} at {url}"))
    except KeyboardInterrupt:
        click.echo("stopped", err=True)
        sys.exit(EXIT_INTERRUPTED)
    except ConfigError as exc:
        _fail(str(exc))
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            _fail(f"--port {port}: the port is in use on {host} (another server?); give another, or --port 0")
        _fail(f"--host {host} --port {port}: cannot listen there: {exc.strerror or exc}")


@main.command()
@click.argument("reference", type=click.Path(path_type=Path))
@click.argument("result", type=click.Path(path_type=Path))
@click.option("--fail", "fail_", type=Number(0.0, math.inf), default=comparison.DEFAULT_FAIL, show_default=True,
              help="A pixel fails where a channel differs by more than this.")
@click.option("--failpercent", type=Number(0.0, 100.0), default=0.0, show_default=True,
              help="Percent of failing pixels tolerated.")
@click.option("--hardfail", type=Number(0.0, math.inf, inf=True), default=float("inf"),
              help="Any pixel differing by more than this fails the image.  [default: none]")
@click.option("--warn", type=Number(0.0, math.inf), default=comparison.DEFAULT_WARN, show_default=True)
@click.option("--warnpercent", type=Number(0.0, 100.0), default=0.0, show_default=True)
@click.option("--allow", type=click.IntRange(min=0), default=0, show_default=True, help="Failing pixels tolerated.")
@click.option("--update", is_flag=True,
              help="Make REFERENCE equal to RESULT: add, replace or delete each differing reference "
                   "(never from a result with NaN or inf), printing each change.")
@click.option("--report", type=click.Path(path_type=Path),
              help="Write index.html, summary.json and difference images here (nothing is written without it).")
@click.option("--quiet", "-q", is_flag=True,
              help="Print only the failing images and, if any failed, the counts line; nothing on a pass.")
def compare(reference, result, fail_, failpercent, hardfail, warn, warnpercent, allow, update, report, quiet):
    """Compare RESULT with REFERENCE (two images, or two folders by relative path) on decoded pixels.

    Exit status: 0 pass (warnings printed), 1 fail, 2 bad usage or unreadable input."""
    t = comparison.Thresholds(fail_, failpercent, hardfail, warn, warnpercent, allow)
    if report is not None:
        try:
            comparison.check_output_folder(report, reference, result)
        except comparison.BadOutputFolder as exc:
            _fail(f"--report {report}: {exc}")
    try:
        rep = comparison.compare_paths(reference, result, t, update=update,
                                        diff_dir=report / "diff" if report else None)
    except (comparison.Unreadable, comparison.CannotUpdate) as exc:
        _fail(str(exc))
    for r in rep.results:
        if r.failed or not quiet:
            click.echo(f"{r.status.upper():4s} {r.name}: {r.message}" + (f" (diff: {r.diff})" if r.diff else ""))
    if not quiet:
        for line in rep.updated:
            click.echo(line)
    if report:
        try:
            index, _ = comparison.write_report(rep, report, t)
        except OSError as exc:
            _fail(f"--report {report}: cannot write the report ({exc})")
        if not quiet:
            click.echo(f"report: {index}")
    if rep.failed or not quiet:
        counts = ", ".join(f"{n} {s}" for s, n in sorted(rep.counts.items()))
        click.echo(f"{len(rep.results)} images: {counts}")
    sys.exit(1 if rep.failed else 0)


@main.command()
@click.argument("configs", metavar="CONFIG...", nargs=-1, required=True, type=click.Path(path_type=Path),
                shell_complete=_complete_config)
def validate(configs: tuple[Path, ...]):
    """Check each CONFIG (every frame, every mesh file) without rendering.

    Exit status: 0 every CONFIG is valid, 2 one or more is not (each problem
    an error: line naming its file; the others are still checked)."""
    _setup_logging()
    bad = False
    for config in configs:
        try:
            job = api.load(config, None)
        except ConfigError as exc:
            named = f"{config}: "  # several files: every line says which one it is about
            _errors("\n".join(line if line.startswith(named) else named + line for line in str(exc).splitlines()))
            bad = True
            continue
        geometry = job.geometry()
        cfg = job.config
        click.echo(f"{config}: ok ({len(job.frames)} frames, {len(cfg.cameras)} cameras, "
                   f"{len(geometry.objects)} objects, {geometry.triangle_count} triangles, "
                   f"{cfg.image.width}x{cfg.image.height} x {len(cfg.panels)} panels)")
    if bad:
        sys.exit(EXIT_BAD_INPUT)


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


#: What ``matrix`` says of the focus when no config gives it.
FOCUS_NOTE_DEFAULT = ("focus d = {d}, the report's blend (no --config, no --focus); render uses each camera's "
                      "focus, eye to target by default: give --focus D, or --config FILE --frame K")


@main.command()
@click.option("--config", "config", type=click.Path(path_type=Path), shell_complete=_complete_config,
              help="Print a frame's clip_from_eye as the manifest lists it (focus, near-scale, oblique, screen).")
@click.option("--frame", "frame", type=int, default=0, show_default=True, help="With --config: the frame.")
@click.option("--camera", "camera", default="primary", show_default=True, help="With --config: the camera.")
@click.option("--O", "O", type=float, help="Orthography O in [0, 1].  [default: 0]")
@click.option("--fov-y", type=float, help="Vertical field of view, degrees (symmetric frustum).")
@click.option("--aspect", type=float, help="Width / height, with --fov-y.")
@click.option("--frustum", callback=_frustum_option, help="l,r,b,t at the near plane (asymmetric allowed).")
@click.option("--near", type=float)
@click.option("--far", type=float, help="May be inf.")
@click.option("--focus", type=float, help="Focus distance d.  [default: 1, the report's blend]")
@click.option("--near-scale", type=click.Choice(projection.NEAR_SCALE_MODES), default="focus", show_default=True)
@click.option("--format", "fmt", type=click.Choice(["text", "json", "latex"]), default="text", show_default=True)
@click.option("--digits", type=click.IntRange(0, 17),
              help="Of every number printed: decimals (latex; default: entries 4) or significant digits "
                   "(text; default: entries 6); json keeps every digit.")
@click.option("--latex-env", type=click.Choice(matrixtext.LATEX_ENVS), default="display", show_default=True,
              help="display \\[ \\], inline $ $, equation or align.")
def matrix(config, frame, camera, O, fov_y, aspect, frustum, near, far, focus, near_scale, fmt, digits, latex_env):
    """Print P(O) = (1 - O) P_p / d + O P_o (clip_from_eye): a config's frame, or from the options."""
    if config is not None:
        given = [name for name, v in (("--O", O), ("--fov-y", fov_y), ("--aspect", aspect), ("--frustum", frustum),
                                      ("--near", near), ("--far", far), ("--focus", focus)) if v is not None]
        if given:
            _fail(f"--config gives the camera; do not give {', '.join(given)}")
        _matrix_of_config(config, frame, camera, fmt, digits, latex_env)
        return
    if near is None or far is None:
        _fail("give --near and --far (or --config FILE --frame K)")
    if (fov_y is None) == (frustum is None):
        _fail("give either --fov-y (with --aspect) or --frustum l,r,b,t (or --config FILE)")
    if fov_y is not None and aspect is None:
        _fail("--fov-y needs --aspect (width / height)")
    O = 0.0 if O is None else O
    given_focus = focus
    focus = 1.0 if focus is None else focus
    try:
        if frustum is not None:
            fr = projection.Frustum(*frustum, near, far)
        else:
            if not aspect > 0:
                raise ValueError(f"--aspect must be > 0, got {aspect}")
            fr = projection.Frustum.from_fov(fov_y, aspect, near, far)
        m = projection.blended(fr, O, focus, near_scale)
    except ValueError as exc:
        _fail(str(exc))
    record = {**projection_record(m, m, O, focus, near_scale), "focus_note": None,  # written by _print_matrix
              "frustum": {"left": fr.left, "right": fr.right, "bottom": fr.bottom, "top": fr.top,
                          "near": fr.near, "far": None if fr.infinite else fr.far}}

    def header(n: matrixtext.Numbers) -> str:
        return f"{matrixtext.matrix_name(O, number=n.parameter)}, d = {n(focus)}, near_scale = {near_scale}"

    def note(n: matrixtext.Numbers) -> str:
        return FOCUS_NOTE_DEFAULT.format(d=n(1.0)) if given_focus is None else f"focus d = {n(given_focus)} (--focus)"

    _print_matrix(fmt, record, header, note, "eye", digits, latex_env)


def _print_matrix(fmt: str, record: dict, header, note, space: str, digits: int | None, env: str,
                  oblique=None) -> None:
    """``matrix``'s output of a record (O, focus, clip_from_eye,
    center_of_projection in ``space``, ...): JSON (with the ``note``, all
    digits), LaTeX, or text under the ``header``; ``header`` and ``note``
    write their numbers with the ``matrixtext.Numbers`` they are given, so
    --digits reaches every number printed."""
    m = np.array(record["clip_from_eye"])
    number = matrixtext.Numbers(latex=fmt == "latex", digits=digits)
    if fmt == "json":
        click.echo(dumps(dict(record, focus_note=note(matrixtext.Numbers())), indent=2))
    elif fmt == "latex":
        click.echo(matrixtext.latex(m, record["O"], record["focus"], digits=digits, env=env, oblique=oblique,
                                    comments=[note(number)]))
    else:
        click.echo(header(number))
        click.echo(note(number))
        for line in matrixtext.text(m, number.digits):
            click.echo(line)
        cop = record["center_of_projection"]
        click.echo(f"centre of projection ({space}): " + ("at infinity" if cop is None
                                                         else "(" + ", ".join(number(x) for x in cop) + ")"))


def _matrix_of_config(config: Path, frame: int, camera: str, fmt: str, digits: int | None, env: str) -> None:
    """``matrix --config``: the manifest's record of one camera in one frame."""
    try:
        frames = load_frames(config)
    except ConfigError as exc:
        _fail(str(exc))
    if not 0 <= frame < len(frames):
        _fail(f"--frame: frame {frame} is not in the sweep of {config} (0 to {len(frames) - 1})")
    cfg = frames[frame]
    if camera not in cfg.cameras:
        _fail(f"--camera: {config} has no camera {camera!r} (cameras: {', '.join(cfg.cameras)})")
    rec = frame_matrices(cfg)[camera]
    oblique, how = matrixtext.camera_extras(cfg.cameras[camera])

    def note(n: matrixtext.Numbers) -> str:
        return f"frame {frame} of {config}, camera {camera}: focus d = {n(rec['focus'])} ({how})"

    def header(n: matrixtext.Numbers) -> str:
        return (f"clip_from_eye = {matrixtext.matrix_name(rec['O'], oblique, n.parameter)}, d = {n(rec['focus'])}, "
                f"near_scale = {rec['near_scale']}" + (f", oblique shear {n(oblique[0])} deg x {n(oblique[1])}"
                                                       if oblique else ""))

    _print_matrix(fmt, dict(rec, config=str(config), frame=frame, camera=camera), header, note, "world",
                  digits, env, oblique)
