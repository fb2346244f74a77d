"""Every example config validates, and renders its first and last frames."""

import copy

import numpy as np
import pytest

from conftest import ROOT
from projrender.pipeline import jobs, renderer
from projrender.schema.yamlfile import read_yaml

CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_example_config_renders(path, tmp_path):
    raw = copy.deepcopy(read_yaml(path))
    raw["image"] = dict(raw.get("image", {}), width=160, height=90)  # small and quick
    job = jobs.job_from_dict(raw, tmp_path, base_dir=path.parent, source=str(path))
    for k in (0, len(job.frames) - 1):
        frame = renderer.render_frame(job, k)
        assert np.isfinite(frame.image).all() and frame.image.max() > 0.1
        for name, panel in frame.panels.items():
            assert panel.shape == (90, 160, 3), name
