"""The explorer: a static page that scrubs a render on disk and toggles its overlays.

``write_explorer(out_dir)`` reads ``out_dir/manifest.json`` and writes
``out_dir/explorer/``: ``index.html``, ``explorer.js``, ``explorer.css``,
``data.js`` (the numbers: O, u, P(O), the sampled rays, the layers), a copy
of every frame and, per layer and frame, a patch: the pixels of the frame
rendered with that overlay off that differ from the frame, as a cropped
RGBA PNG (alpha 255 where they differ, 0 elsewhere) with its offset. The
page draws the frame and, over it, the patch of each layer switched off:
one layer off is exact; several off is the union of their patches (see
docs/explorer.md). Everything is loaded by <script src> and <img src>, so
the folder works from file:// and from any static server.
"""

from __future__ import annotations

import copy
import json
import os
import shutil
from pathlib import Path

import numpy as np

from ..drawing.arrange import panel_origins
from ..drawing.labelboxes import changed_entries
from ..errors import ConfigError
from ..pipeline.jobs import Job, job_from_dict
from ..pipeline.records import DIGEST_KEY
from ..pipeline.renderer import encode_frame, render_config, text_layouts, trace_views
from ..output import manifest
from ..output.atomic import write_text
from ..output.folder import inside, output_lock
from ..output.images import decode_problem, read_attributes, read_image, write_png
from ..output.staging import remove_stale_staging, staged_folder
from ..schema import overlay
from ..schema.config import Config
from ..schema.schedule import frame_parameter, set_path
from . import layermix

EXPLORER_DIR = "explorer"
ASSETS = Path(__file__).with_name("explorer_assets")
#: The page's static files, copied as they are.
STATIC_FILES = ("explorer.js", "explorer.css")

#: Layer name -> the overlay setting (a path into config_data) that draws it
#: (the schema's layers and the opt-in overlays), in the page's order: the
#: first on top when patches overlap. The title block ("labels") carries O too.
LAYERS = {name: ("overlay", *path) for name, path in overlay.TOGGLES.items()}
#: What data.js begins with (the numbers follow as JSON).
DATA_PREFIX = "window.PROJRENDER_EXPLORER = "
#: Ray record keys the page shows (the sidecar's, see README "Outputs").
RAY_KEYS = ("pixel", "ndc", "hit", "distance", "depth", "object")


def present_layers(config_data: dict) -> list[str]:
    """The layers a render has, in LAYERS' order: each overlay it drew
    (``schema.overlay.drawn_layers``: markers and probes only with the rays,
    probes only with far-plane sampling, titles and matrix only with labels
    shown)."""
    drawn = overlay.drawn_layers(Config.model_validate(config_data).overlay)
    return [name for name in LAYERS if name in drawn]


def config_without(config_data: dict, *layers: str) -> dict:
    """config_data with the overlay setting of each of ``layers`` off (a deep copy)."""
    data = copy.deepcopy(config_data)
    for layer in layers:
        set_path(data, ".".join(LAYERS[layer]), False)
    return data


def _read_manifest(out_dir: Path) -> dict:
    """The manifest of the complete render in ``out_dir`` (``manifest.check``
    of a complete one), else ConfigError."""
    path = out_dir / manifest.MANIFEST
    if not path.is_file():
        raise ConfigError(f"{out_dir}: no {manifest.MANIFEST} (render the config first)")
    return manifest.check(path, complete=True)


def check_inputs(out_dir: Path, m: dict) -> tuple[Config, dict[int, list]]:
    """Everything the page is built from, checked before anything is written:
    the config, and each frame (a file of ours inside the folder, whole, of
    this render) and sidecar (JSON with a list of rays). Returns the config
    and each frame's rays (RAY_KEYS); ConfigError naming the file and why."""
    try:
        cfg = Config.model_validate(m["config_data"])
    except ValueError as exc:
        detail = str(exc).splitlines()[1] if len(str(exc).splitlines()) > 1 else str(exc)
        raise ConfigError(f"{out_dir / manifest.MANIFEST}: config_data: not a valid config ({detail}); "
                          f"render again") from None
    rays = {}
    for e in m["frames"]:
        frame = inside(out_dir, e["files"]["frame"])
        head = read_attributes(frame) if frame is not None else None
        if head is None or head.get(DIGEST_KEY) != m["config_digest"]:
            why = "missing, or not a file in the folder" if frame is None else (
                decode_problem(frame) if head is None else "of another render")
            raise ConfigError(f"{out_dir}: {e['files']['frame']}: {why}; render the config again")
        rays[e["index"]] = []
        if "sidecar" in e["files"]:
            side = inside(out_dir, e["files"]["sidecar"])
            try:
                data = json.loads(side.read_text()) if side is not None else None
            except (OSError, ValueError) as exc:
                data = exc
            if not isinstance(data, dict) or not isinstance(data.get("rays"), list) or \
                    not all(isinstance(r, dict) for r in data["rays"]):
                raise ConfigError(f"{out_dir}: {e['files']['sidecar']}: not a sidecar of this render "
                                  f"(missing, unreadable, or no list of rays); render the config again")
            rays[e["index"]] = [{key: r.get(key) for key in RAY_KEYS} for r in data["rays"]]
    return cfg, rays


def _base_dir(manifest: dict) -> Path:
    """The folder mesh paths in config_data are relative to: the source config's."""
    source = manifest.get("config") or ""
    if source.startswith("<") or not source:
        return Path(".")
    return Path(source).parent


def patch(full: np.ndarray, off: np.ndarray) -> tuple[np.ndarray, tuple[int, int]] | None:
    """The pixels of ``off`` (H, W, 3) that differ from ``full`` (H, W, 3), cropped to their
    bounding box, as (h, w, 4) RGBA (alpha max where they differ, 0 and RGB 0 elsewhere),
    with the box's (x, y); None if the two are equal."""
    differ = np.any(off != full, axis=2)
    if not differ.any():
        return None
    rows, cols = np.flatnonzero(differ.any(axis=1)), np.flatnonzero(differ.any(axis=0))
    y0, y1, x0, x1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    mask = differ[y0:y1, x0:x1]
    top = np.iinfo(off.dtype).max
    rgba = np.zeros((y1 - y0, x1 - x0, 4), off.dtype)
    rgba[..., :3] = np.where(mask[..., None], off[y0:y1, x0:x1], 0)
    rgba[..., 3] = np.where(mask, top, 0)
    return rgba, (int(x0), int(y0))


def _copy(src: Path, dst: Path) -> None:
    """``src`` at ``dst`` (a new name in a fresh folder): a hard link, else a copy."""
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)  # the same bytes, no second copy on disk
    except OSError:
        shutil.copyfile(src, dst)


def _panel_cells(cfg: Config) -> dict:
    """Panel name -> [x, y, w, h] of its cell in the frame (the row/column/grid layout)."""
    w, h = cfg.image.width, cfg.image.height
    origins, _ = panel_origins(len(cfg.panels), cfg.layout, (h, w))
    return {n: [x, y, w, h] for n, (x, y) in zip(cfg.panels, origins)}


class _Variants:
    """The render's frames with any set of its layers off (a bit mask over
    ``layers``), one job per set (sharing the render's scene and plan), the
    text of each laid out as ``render_config`` lays it out."""

    def __init__(self, data: dict, layers: list[str], full: Job, base: Path, source: str, threads: int | None):
        self.data, self.layers, self.full, self.args = data, layers, full, (base, source, threads)
        self.jobs: dict[int, Job] = {}

    def job(self, hidden: int) -> Job:
        if hidden == 0:
            return self.full
        if hidden not in self.jobs:
            names = [name for i, name in enumerate(self.layers) if hidden >> i & 1]
            base, source, threads = self.args
            self.jobs[hidden] = job_from_dict(config_without(self.data, *names), None, base, source, threads,
                                              scene_of=self.full)
        return self.jobs[hidden]

    def frame(self, k: int, views: dict):
        """A function of a hidden set giving its frame k (encoded as the frames
        are), for ``layermix``. The text's layouts are made once for each
        overlay they are laid out for (those differ only in the opt-in layers)."""
        layouts: list[tuple] = []  # (OverlayConfig.for_layout(), its layouts)

        def render(hidden: int) -> np.ndarray:
            job = self.job(hidden)
            cfg, previous = job.frames[k], job.frames[k - 1] if k else None
            target = cfg.overlay.for_layout()
            given = next((found for overlay_for, found in layouts if overlay_for == target), None)
            if given is None:
                given = text_layouts(job, cfg, k, previous, views=views)
                layouts.append((target, given))
            rendered = render_config(job, cfg, k, previous, views=views, given=given)
            return encode_frame(rendered, job.config.output.bit_depth)
        return render


def _write_png(root: Path, rel: str, pixels: np.ndarray, unassociated: bool = True) -> None:
    write_png(root / rel, pixels, {"oiio:UnassociatedAlpha": 1} if unassociated else {})


def explorer_data(out_dir: Path, root: Path, manifest: dict, cfg: Config, rays: dict[int, list],
                  threads: int | None = None, scene_of: Job | None = None) -> dict:
    """Write the frames, the layer patches and the fixes (``layermix``)
    under ``root`` (the explorer being built); return what data.js holds.
    ``rays``: each frame's, from check_inputs. ``scene_of``: the render's
    job, whose scene (the same geometry) the layers reuse instead of
    building their own."""
    data = manifest["config_data"]
    layers = present_layers(data)
    n = len(layers)
    base = _base_dir(manifest)
    source = manifest.get("config", "")
    job = scene_of  # the render's job: its scene, and its label plan, which the layers keep
    if job is None and layers:
        job = job_from_dict(data, None, base, source, threads)
    variants = _Variants(data, layers, job, base, source, threads) if layers else None
    paired = [i for i, name in enumerate(layers) if name in layermix.PAIRED]
    parents = {i: layers.index(overlay.DRAWN_WITH[name]) for i, name in enumerate(layers)
               if overlay.DRAWN_WITH.get(name) in layers}  # a layer drawn only with another one
    count = int(manifest.get("frame_count") or len(manifest["frames"]))
    frames, previous, shape = [], None, None
    for e in sorted(manifest["frames"], key=lambda e: e["index"]):
        k = e["index"]
        src = out_dir / e["files"]["frame"]
        frame_file = f"frames/{src.name}"
        _copy(src, root / frame_file)
        try:
            full, _ = read_image(src)
        except OSError as exc:
            raise ConfigError(f"{exc}; render the config again") from None
        shape = full.shape
        patches, fix = {}, None
        if variants is not None:
            # the layers differ only in what is drawn over the views: trace them once (no AOVs are written here)
            views = trace_views(job, job.frames[k], aovs=())
            render = variants.frame(k, views)
            renders = {0: full, **{mask: render(mask) for mask in layermix.first_renders(n, paired, parents)}}
            g = layermix.touching(renders, n, paired, parents)
            renders.update({mask: render(mask) for mask in layermix.needed(renders, g)})
            for i, name in enumerate(layers):
                found = patch(full, renders[1 << i])
                if found is not None:
                    rgba, (x, y) = found
                    rel = f"layers/{name}/{src.name}"
                    _write_png(root, rel, rgba)
                    patches[name] = [rel, x, y, int(rgba.shape[1]), int(rgba.shape[0])]
            atlas, tiles = layermix.fixes(renders, g, n)
            if atlas is not None:
                rel = f"layers/fixes/{src.name}"
                _write_png(root, rel, atlas, unassociated=False)
                fix = {"atlas": rel, "tiles": tiles}
        primary = (e.get("cameras") or {}).get("primary") or {}
        m = np.array(primary.get("clip_from_eye", np.eye(4)), float)
        changed = changed_entries(m, previous)
        previous = m
        frames.append({"index": k, "O": e.get("O", primary.get("O")), "u": frame_parameter(k, count),
                       "file": frame_file, "matrix": m.tolist(), "changed": changed.tolist(),
                       "rays": rays[k], "patches": patches, "fixes": fix})
    return {"name": manifest.get("name", ""), "digest": manifest["config_digest"],
            "width": int(shape[1]), "height": int(shape[0]),
            "fps": float(cfg.output.fps), "layers": layers, "panels": _panel_cells(cfg), "theme": cfg.theme.name,
            "tile": layermix.TILE, "atlas_columns": layermix.ATLAS_COLUMNS, "frames": frames}


def explore(out_dir: str | Path, threads: int | None = None, wait: bool = False) -> Path:
    """``projrender explore``: write_explorer holding the folder's lock (``wait``: for another holder)."""
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise ConfigError(f"{out_dir}: not a folder; give a render's output folder")
    with output_lock(out_dir, wait=wait):
        return write_explorer(out_dir, threads)


def _css_colour(rgb) -> str:
    return "rgb(" + ",".join(str(int(round(255 * float(c)))) for c in rgb) + ")"


def write_explorer(out_dir: str | Path, threads: int | None = None, scene_of: Job | None = None) -> Path:
    """Build out_dir/explorer/ for the complete render in ``out_dir``; return index.html's path.
    ``scene_of``: the job that rendered it, if at hand (its scene is reused).
    ConfigError if out_dir holds no complete render."""
    out_dir = Path(out_dir)
    manifest = _read_manifest(out_dir)
    cfg, rays = check_inputs(out_dir, manifest)
    remove_stale_staging(out_dir)  # of a killed build
    with staged_folder(out_dir / EXPLORER_DIR) as root:  # the old page stays until the new one is whole
        data = explorer_data(out_dir, root, manifest, cfg, rays, threads, scene_of)
        write_text(root / "data.js", DATA_PREFIX + json.dumps(data, separators=(",", ":")) + ";\n")
        for name in STATIC_FILES:
            shutil.copyfile(ASSETS / name, root / name)
        theme = cfg.theme
        colours = {"bg": theme.figure_background, "fg": theme.text, "dim": theme.dim, "hi": theme.highlight}
        style = ";".join(f"--{k}:{_css_colour(v)}" for k, v in colours.items())
        html = (ASSETS / "index.html").read_text().replace("@TITLE@", data["name"]).replace("@STYLE@", style) \
            .replace("@THEME@", data["theme"])
        write_text(root / "index.html", html)
    return out_dir / EXPLORER_DIR / "index.html"


def explorer_digest(out_dir: Path) -> str | None:
    """The config digest of the render the explorer in ``out_dir`` shows (None: no explorer, or unreadable)."""
    try:
        text = (Path(out_dir) / EXPLORER_DIR / "data.js").read_text()
        return json.loads(text[len(DATA_PREFIX):].rstrip().rstrip(";")).get("digest")
    except (OSError, ValueError, AttributeError):
        return None
