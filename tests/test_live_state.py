"""A live state as a config (``live.state``) and the pins that make one
frame render as it did in its sweep (``schema.pinned``, ``live.session``)."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import yaml

import projrender
from live_helpers import CONFIG, with_overrides, write_config
from projrender.errors import ConfigError
from projrender.live import state as live_state
from projrender.live.session import Session
from projrender.schema.config import validate


def base():
    return validate(copy.deepcopy(CONFIG))


def test_a_state_is_the_config_without_its_sweep_at_the_sliders_values():
    cfg = base()
    u, given = live_state.check_state({"u": {"cameras.primary.O": 0.25},
                                       "set": {"cameras.observer.eye": [1.0, 2.0, 3.0], "theme": "light",
                                               "overlay.rays.show": False}},
                                      cfg.sweep.vary, cfg.cameras)
    raw = live_state.state_raw(CONFIG, live_state.state_values(cfg.sweep, u, given),
                               {"pinned": {"origin": [0.0, 0.0, 0.0]}})
    expected = copy.deepcopy(CONFIG)  # written out: what the page's state means
    del expected["sweep"]
    expected["cameras"]["primary"]["O"] = 0.25  # from 0 to 1, linear: u is O
    expected["cameras"]["observer"]["eye"] = [1.0, 2.0, 3.0]
    expected["theme"] = "light"
    expected["overlay"] = {"rays": {"show": False}}
    expected["pinned"] = {"origin": [0.0, 0.0, 0.0]}
    assert raw == expected
    assert CONFIG["sweep"]["frames"] == 5 and "overlay" not in CONFIG  # the loaded mapping is not touched


def test_an_eased_sweep_gives_its_eased_value():
    data = copy.deepcopy(CONFIG)
    data["sweep"]["vary"]["cameras.primary.O"]["ease"] = "smoothstep"
    cfg = validate(data)
    raw = live_state.state_raw(data, live_state.state_values(cfg.sweep, {"cameras.primary.O": 0.25}, {}), {})
    assert raw["cameras"]["primary"]["O"] == pytest.approx(3 * 0.25 ** 2 - 2 * 0.25 ** 3, abs=1e-15)


def test_the_overrides_are_what_differs_nested_as_yaml_holds_it():
    cfg = base()
    values = live_state.state_values(cfg.sweep, {"cameras.primary.O": 0.5}, {"overlay.view_volume.show": False})
    nested = live_state.overrides(values, {"pinned": {"origin": [1.0, 2.0, 3.0]}}, cfg.sweep)
    assert nested == {"sweep": None, "cameras": {"primary": {"O": 0.5}}, "overlay": {"view_volume": {"show": False}},
                      "pinned": {"origin": [1.0, 2.0, 3.0]}}
    assert yaml.safe_load(live_state.dump_yaml(nested)) == nested


@pytest.mark.parametrize("state, message", [
    ([], "state: a mapping with 'u' and 'set'"),
    ({"v": {}}, "state.v: unknown key (state has 'u' and 'set')"),
    ({"u": {"cameras.observer.eye": 0.5}}, "state.u.cameras.observer.eye: not a swept key (swept: cameras.primary.O)"),
    ({"u": {"cameras.primary.O": "half"}}, "state.u.cameras.primary.O: a finite number, got 'half'"),
    ({"u": {"cameras.primary.O": float("nan")}}, "state.u.cameras.primary.O: a finite number, got nan"),
    ({"u": {"cameras.primary.O": -0.1}}, "state.u.cameras.primary.O: in [0, 1], got -0.1"),
    ({"set": {"limits.rays": 10 ** 12}}, "state.set.limits.rays: not a key a page may set"),
    ({"set": {"image.width": 100000}}, "state.set.image.width: not a key a page may set"),
    ({"set": {"scene.objects.0.mesh": "/etc/passwd"}}, "state.set.scene.objects.0.mesh: not a key a page may set"),
    ({"set": {"cameras.nobody.eye": [0, 0, 1]}}, "state.set.cameras.nobody.eye: not a key a page may set"),
    ({"set": {"cameras.primary.fov_y": 10}}, "state.set.cameras.primary.fov_y: not a key a page may set"),
])
def test_what_a_page_may_send_is_checked(state, message):
    cfg = base()
    with pytest.raises(ConfigError) as err:
        live_state.check_state(state, cfg.sweep.vary, cfg.cameras)
    assert str(err.value).startswith(message)


def test_a_state_at_a_sweep_frame_is_that_frame_of_the_batch(tmp_path):
    """With the pins (the sweep's tessellation, float32 origin and label
    corners), the page's picture at frame k's parameter equals frame k of
    the config (the matrix off: a lone frame has no previous frame whose
    changed entries it would highlight)."""
    data = copy.deepcopy(CONFIG)
    data["overlay"] = {"labels": {"matrix": False}}
    path = write_config(tmp_path, data)
    session = Session(path)
    for k in (1, 3):
        picture = session.render({"u": {"cameras.primary.O": k / 4}})
        assert np.array_equal(picture.pixels, np.asarray(projrender.frame(path, k)))


def test_the_pins_carry_the_float32_origin_of_the_sweep(tmp_path):
    """A sweep whose primary camera turns from the sphere to a far box: the
    float32 frame's origin is the centre of what any frame sees, which no
    single frame's cameras give. The state's YAML pins it, so frame() of it
    is the page's picture; without the pin it would not be."""
    data = copy.deepcopy(CONFIG)
    data["panels"] = ["primary"]
    data["scene"]["objects"].append({"shape": "box", "size": [1, 1, 1], "center": [300.0, 0.0, -40.0],
                                     "color": [0.2, 0.4, 0.9]})
    data["cameras"]["primary"]["far"] = 1000
    data["sweep"]["vary"] = {"cameras.primary.target": {"from": [0.0, 0.0, 0.0], "to": [300.0, 0.0, -40.0]}}
    path = write_config(tmp_path, data)
    session = Session(path)
    state = {"u": {"cameras.primary.target": 0.0}}
    picture = session.render(state)
    overrides = yaml.safe_load(session.overrides_yaml(state))
    assert np.array_equal(picture.pixels, np.asarray(projrender.frame(with_overrides(data, overrides), 0)))
    del overrides["pinned"]["origin"]
    unpinned = np.asarray(projrender.frame(with_overrides(data, overrides), 0))
    assert not np.array_equal(picture.pixels, unpinned)  # the origin matters here: the test can fail


def test_pinned_keys_are_checked():
    data = copy.deepcopy(CONFIG)
    data["pinned"] = {"tessellation": [0.01]}
    with pytest.raises(ConfigError) as err:
        validate(data)
    assert "pinned.tessellation: 1 entries for 2 scene objects; give one per object" in str(err.value)
    data["pinned"] = {"labels": {"side": {"corners": {"title": "lt"}}}}
    with pytest.raises(ConfigError) as err:
        validate(data)
    assert "pinned.labels.side: not a panel (panels: primary, observer)" in str(err.value)


def test_pinned_label_corners_are_where_the_title_is_drawn():
    """The primary panel's title pinned to the top-left, then to the
    bottom-right: the two pictures differ in those two quadrants only."""
    data = copy.deepcopy(CONFIG)
    data["panels"] = ["primary"]
    data["image"] = {"width": 320, "height": 180}
    del data["sweep"]
    frames = []
    for corner in ("lt", "rb"):
        data["pinned"] = {"labels": {"primary": {"corners": {"title": corner}}}}
        frames.append(np.asarray(projrender.frame(data, 0)).astype(int))
    changed = np.abs(frames[0] - frames[1]).max(axis=2) > 0
    h, w = changed.shape
    quadrants = {"lt": changed[:h // 2, :w // 2], "rt": changed[:h // 2, w // 2:],
                 "lb": changed[h // 2:, :w // 2], "rb": changed[h // 2:, w // 2:]}
    assert quadrants["lt"].any() and quadrants["rb"].any()
    assert not quadrants["rt"].any() and not quadrants["lb"].any()


def test_keyframes_become_a_sweep_held_at_each_keyframe(tmp_path):
    from projrender.live import saving

    session = Session(write_config(tmp_path))
    data, at = saving.sweep_from_keyframes(session, [
        {"u": {"cameras.primary.O": 0.2}},
        {"u": {"cameras.primary.O": 0.8}, "set": {"cameras.observer.eye": [1.0, 2.0, 3.0]}}], hold=2, between=1)
    assert at == [1, 4]  # the last frame of each hold
    assert data["sweep"] == {"frames": 5, "vary": {
        "cameras.primary.O": [0.2, 0.2, 0.5, 0.8, 0.8],
        "cameras.observer.eye": [[7.0, 3.0, 6.0], [7.0, 3.0, 6.0], [4.0, 2.5, 4.5], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]]}}
    assert data["pinned"] == session.pins["pinned"] and "figure" not in data
    with pytest.raises(ConfigError) as err:
        saving.sweep_from_keyframes(session, [{"set": {"overlay.rays.show": False}}, {}])
    assert str(err.value).startswith("keyframes: they differ in overlay.rays.show ('False', 'True'), which a "
                                     "sweep cannot vary")
    with pytest.raises(ConfigError) as err:
        saving.sweep_from_keyframes(session, [{"u": {"cameras.primary.O": 7}}])
    assert str(err.value) == "keyframes[0]: state.u.cameras.primary.O: in [0, 1], got 7"


def test_a_state_is_held_to_the_configs_limits(tmp_path):
    """Two panels of 240 x 135 fit limits.memory_gib; the page asking for four does not."""
    data = copy.deepcopy(CONFIG)
    data["limits"] = {"memory_gib": 0.008}  # 2 panels need about 6 MB, 4 about 12 (96 bytes a panel pixel)
    session = Session(write_config(tmp_path, data))
    session.render({})
    with pytest.raises(ConfigError) as err:
        session.render({"set": {"panels": ["primary", "observer", "primary", "observer"]}})
    assert "state: image: a frame of 4 panel(s) of 240x135 pixels needs about" in str(err.value)
    assert "limits.memory_gib: 0.008" in str(err.value)


def test_a_framed_observer_is_placed_in_a_live_state_as_frame_places_it(tmp_path):
    data = copy.deepcopy(CONFIG)
    data["cameras"]["observer"] = {"framing": "auto", "azimuth": 60, "elevation": 30}
    session = Session(write_config(tmp_path, data))
    state = {"u": {"cameras.primary.O": 0.3}}
    picture = session.render(state)
    overrides = yaml.safe_load(session.overrides_yaml(state))
    assert np.array_equal(picture.pixels, np.asarray(projrender.frame(with_overrides(data, overrides), 0)))
    assert session.describe()["framed"] == ["observer"]
