"""One loaded config for ``projrender serve``: its scene and tracer built
once, the sweep's choices pinned, and a state rendered on demand.

A state's picture is ``render_config`` of the state's config
(``live.state``) with the loaded job's geometry and tracer (the pins make
the state's geometry the same as the loaded one's), encoded as the batch
encodes a frame: ``projrender.frame`` of the state's YAML gives the same
pixels. A draft is the same state at DRAFT_SCALE of each side (lengths
scaled alike), for the frames sent while a control is dragged.
"""

from __future__ import annotations

import threading
from typing import get_args
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..pipeline.framed import frame_observers, framed_names
from ..pipeline.jobs import Job, load_job
from ..pipeline.renderer import encode_frame, render_config
from ..pipeline.sweepplan import label_plan, plan_record, scaled_config
from ..products.explorer import RAY_KEYS
from ..schema.config import Config, validate
from ..schema.overlay import drawn_layers
from ..schema.schedule import frame_parameter
from ..schema.theme import THEMES
from . import state as live_state

#: A draft's size: this share of each side of the exact picture.
DRAFT_SCALE = 0.5


@dataclass
class Picture:
    """A rendered state: its sRGB pixels ((h, w, 3) uint8) and what the page
    needs to know of it (panel boxes, camera poses; for an exact picture the
    state's config and its sampled rays as the sidecar records them)."""

    pixels: np.ndarray
    meta: dict = field(default_factory=dict)


class Session:
    """The config at ``path`` loaded (ConfigError if it is bad), its scene
    built, its pins computed; ``render`` draws a state. Renders are
    serialised (they share the tracer's threads)."""

    def __init__(self, path: Path, threads: int | None = None):
        self.path = Path(path)
        self.job = load_job(self.path, Path("."), threads)
        self.base: Config = self.job.config
        self.raw: dict = self.job.raw
        self.pins = self._pins()
        self._lock = threading.Lock()

    def _pins(self) -> dict:
        """The sweep's choices as config keys (``live.state.state_raw``'s pins)."""
        job, base = self.job, self.base
        tolerances = [None] * len(base.scene.objects)
        for obj in job.geometry().objects:
            tolerances[obj.index] = obj.tolerance
        plan = label_plan(job, lambda c, k: render_config(job, c, k, plan=False))
        pins: dict = {"pinned": {"tessellation": tolerances, "origin": [float(x) for x in job.frame_origin],
                                 "labels": plan_record(plan)}}
        if job.ray_range is not None:  # the sweep's colour scale of the rays
            pins["overlay.rays.range"] = [float(x) for x in job.ray_range]
        if base.output.bit_depth != 8:  # a page shows 8 bits
            pins["output.bit_depth"] = 8
        return pins

    @property
    def files(self) -> list[Path]:
        """The files the config reads: itself and its meshes (what to watch)."""
        meshes = [self.job.base_dir / o.mesh for o in self.base.scene.objects if getattr(o, "mesh", None)]
        return [self.path, *meshes]

    def describe(self) -> dict:
        """What a page is built from: the swept keys (sliders), the layers,
        the cameras, the themes and layouts, the frame count."""
        sweep = self.base.sweep
        return {
            "config": str(self.path), "frames": sweep.frames,
            "swept": [{"key": key, "at": [frame_parameter(k, sweep.frames) for k in range(sweep.frames)]}
                      for key in sweep.vary],
            "layers": {name: ".".join(path) for name, path in live_state.LAYERS.items()},
            "drawn": sorted(drawn_layers(self.base.overlay)),
            "cameras": list(self.base.cameras), "panels": list(self.base.panels),
            "framed": framed_names(self.base),  # cameras that place themselves: not orbited
            "themes": list(THEMES), "layouts": list(get_args(Config.model_fields["layout"].annotation)),
            "image": [self.base.image.width, self.base.image.height],
        }

    def values(self, state) -> dict:
        """The state's values (``live.state.state_values``); ConfigError naming the entry."""
        u, given = live_state.check_state(state, self.base.sweep.vary, self.base.cameras)
        return live_state.state_values(self.base.sweep, u, given)

    def resolve(self, state) -> tuple[dict, dict, Config]:
        """(the state's values, its config mapping, it validated); ConfigError naming the entry."""
        values = self.values(state)
        raw = live_state.state_raw(self.raw, values, self.pins)
        return values, raw, validate(raw, source="state")

    def state_config(self, state) -> tuple[dict, Config]:
        """(the state's config mapping, it validated)."""
        _, raw, cfg = self.resolve(state)
        return raw, cfg

    def overrides_yaml(self, state, values: dict | None = None) -> str:
        """What the state changes of the config, as the YAML the page shows."""
        values = self.values(state) if values is None else values
        return live_state.dump_yaml(live_state.overrides(values, self.pins, self.base.sweep))

    def _job(self, raw: dict, cfg: Config) -> Job:
        """A one-frame job of the state, on the loaded scene when its objects are the loaded ones."""
        shared = cfg.scene == self.base.scene
        _, frames, framing = frame_observers(cfg, [cfg], self.job.base_dir, "state",
                                             self.job.geometry() if shared else None)
        job = Job(cfg, frames, Path("."), self.job.base_dir, "state", raw, self.job.threads, framing=framing)
        if shared:
            job.share_scene(self.job)
        return job

    def render(self, state, draft: bool = False) -> Picture:
        """The state's picture: exact (``projrender.frame`` of its config), or
        a draft at DRAFT_SCALE. ConfigError for a bad state."""
        values, raw, cfg = self.resolve(state)
        with self._lock:
            job = self._job(raw, cfg)
            cfg = job.frames[0]  # its framed observers placed
            drawn = scaled_config(cfg, DRAFT_SCALE) if draft else cfg
            frame = render_config(job, drawn, 0)
            pixels = encode_frame(frame, 8)
        panels = [{"name": name, "x": x, "y": y, "w": part.shape[1], "h": part.shape[0]}
                  for name, (x, y, part) in zip(frame.panels, frame.parts)]
        cameras = {name: {"eye": list(c.eye), "target": list(c.target), "up": list(c.up), "O": c.O}
                   for name, c in cfg.cameras.items()}
        meta = {"width": int(pixels.shape[1]), "height": int(pixels.shape[0]), "draft": draft,
                "scale": DRAFT_SCALE if draft else 1.0, "panels": panels, "cameras": cameras}
        if not draft:
            meta["config"] = raw
            meta["overrides"] = self.overrides_yaml(state, values)
            names = [o.name for o in job.geometry().objects]
            meta["rays"] = [] if frame.samples is None else [{key: r.get(key) for key in RAY_KEYS}
                                                             for r in frame.samples.records(names)]
        return Picture(pixels, meta)
