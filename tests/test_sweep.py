"""The frame schedule: vary ranges, easing, lists, nested and indexed keys."""

import numpy as np
import pytest

from conftest import scene_dict
from projrender import errors
from projrender.schema import config as schema, schedule


def frames_of(vary, frames=5, **kw):
    raw = scene_dict(frames=frames, vary=vary, **kw)
    return schedule.frame_configs(raw, schema.validate(raw))


@pytest.mark.parametrize("ease,mid", [("linear", 0.5), ("smoothstep", 0.5), ("ease-in", 0.25), ("ease-out", 0.75)])
def test_easing_hits_the_endpoints_exactly(ease, mid):
    f = frames_of({"cameras.primary.O": {"from": 0.0, "to": 1.0, "ease": ease}})
    O = [c.cameras["primary"].O for c in f]
    assert O[0] == 0.0 and O[-1] == 1.0 and O[2] == pytest.approx(mid)
    assert all(a <= b for a, b in zip(O, O[1:]))  # monotonic


def test_vectors_lists_and_indexed_keys():
    f = frames_of({
        "cameras.primary.eye": {"from": [0, 0, 5], "to": [4, 0, 5]},
        "scene.objects.0.center": [[0, 0, k] for k in range(5)],
        "cameras.primary.focus": {"from": 5, "to": 10, "ease": "smoothstep"},  # absent from the YAML
    })
    np.testing.assert_allclose(f[1].cameras["primary"].eye, [1, 0, 5])
    assert f[3].scene.objects[0].center == (0, 0, 3)
    assert f[0].cameras["primary"].focus == 5 and f[-1].cameras["primary"].focus == 10
    assert f[0].sweep.frames == 5  # every frame knows its sweep


def test_single_frame_takes_the_from_value():
    f = frames_of({"cameras.primary.O": {"from": 0.25, "to": 1.0}}, frames=1)
    assert f[0].cameras["primary"].O == 0.25


def test_without_vary_every_frame_is_the_base_config():
    f = frames_of({}, frames=3)
    assert len(f) == 3 and f[0] is f[2]


@pytest.mark.parametrize("vary,expected", [
    ({"image.width": [10, 20, 30, 40, 50]}, "sweep.vary.image.width: 'image' is the same for every frame"),
    ({"cameras.primary.O": {"from": [0, 1], "to": 1}}, "from and to must have the same shape"),
    ({"scene.objects.4.center": {"from": [0, 0, 0], "to": [1, 1, 1]}}, "is not an index of scene.objects"),
    ({"cameras.primary.eye": {"from": [0, 0, 5], "to": [0, 0, 0]}}, "sweep.vary.cameras.primary.eye.to: "
                                                                    "eye/target/up: target must differ from eye"),
    ({"cameras.primary.O": {"from": 0, "to": 1, "ease": "bounce"}}, "sweep.vary.cameras.primary.O.ease"),
])
def test_bad_vary_entries(vary, expected):
    with pytest.raises(errors.ConfigError) as exc:
        frames_of(vary)
    assert expected in str(exc.value)
