"""projrender's own golden suite: small configs covering each panel and overlay
type, compared with the references in tests/golden/<case>/ through the
projrender_golden fixture (the pytest plugin users get).

Rendering is deterministic, so these pass on a fresh machine. The thresholds
leave room for two 8-bit levels on 0.02% of the pixels: on another CPU,
Embree's SIMD paths may flip a silhouette pixel or two; a moved line or a
changed colour is far above that. Refresh after an intended change with
``pytest tests/test_golden.py --projrender-update`` and look at the diff.
"""

from pathlib import Path

import pytest

GOLDEN = Path(__file__).parent / "golden"
CASES = sorted((GOLDEN / "configs").glob("*.yaml"))
#: output folders compared per case, beyond the composed frames
EXTRA = {"views": ("panels",), "aov": ("aov",)}


@pytest.mark.projrender(fail=2 / 255, failpercent=0.02)
@pytest.mark.parametrize("config", CASES, ids=[c.stem for c in CASES])
def test_golden(projrender_golden, config):
    report = projrender_golden(config, GOLDEN / config.stem, folders=("frames",) + EXTRA.get(config.stem, ()))
    assert len(report.results) >= 1
