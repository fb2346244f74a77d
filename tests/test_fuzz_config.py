"""Bad input as a property: mutated configs either work or fail cleanly.

Hypothesis mutates small valid configs (wrong types, NaN, inf, -0, subnormal
and huge numbers, huge integers, wrong list lengths, unicode and control
characters, deep nesting, missing and unknown keys) and their YAML text
(alias bombs, stray binary bytes, duplicated lines, truncation), the names
that become path parts (the job's, a camera's, an object's) and render's
option values. For every case, ``validate`` and ``render`` (first two
frames) must either succeed or print only ``error:`` lines (click's usage
error for an option out of its range) and exit with status 2, with no
traceback, no numpy warning, nothing written when it fails, nothing ever
written outside the output folder, and in bounded time.

Profiles (tests/conftest.py): ``ci`` (the default; derandomised, so every
CI run tries the same FUZZ_EXAMPLES_CI cases, in about a minute) and ``dev``
for long local runs: ``pytest tests/test_fuzz_config.py --hypothesis-profile dev``.
"""

import copy
import math
import time

import pytest
import yaml
from click.testing import CliRunner
from hypothesis import event, given
from hypothesis import strategies as st

from conftest import tree_state
from projrender.apps import cli

#: A case that takes longer than this (validate plus two tiny frames) hangs.
CASE_SECONDS = 60.0

#: Small ceilings, so that a mutated size is refused (or rendered) quickly;
#: the limits section itself is not mutated.
LIMITS = {"memory_gib": 0.25, "frames": 500, "rays": 2000, "samples": 16}

BASES = [
    {  # a sweep of the primary camera with an observer, rays coloured by depth, a figure
        "name": "fuzz",
        "image": {"width": 24, "height": 16, "samples": 1, "seed": 0},
        "scene": {"background": [0.1, 0.1, 0.1], "ambient": 0.2, "objects": [
            {"shape": "sphere", "radius": 1.0, "center": [0, 0, 0], "color": [0.9, 0.5, 0.3]},
            {"shape": "torus", "radii": [1.0, 0.25], "center": [0, -1, 0], "rotate": [10, 0, 0]},
            {"shape": "plane", "size": [8, 8], "center": [0, -1.5, 0]}]},
        "cameras": {"primary": {"eye": [0, 0.5, 5], "target": [0, 0, 0], "fov_y": 40, "near": 0.5, "far": 30,
                                "near_scale": "focus", "O": 0.0},
                    "observer": {"eye": [6, 3, 6], "target": [0, 0, 0], "fov_y": 50, "near": 0.2, "far": 60}},
        "sweep": {"frames": 3, "vary": {"cameras.primary.O": {"from": 0.0, "to": 1.0, "ease": "smoothstep"},
                                        "cameras.observer.eye": {"from": [6, 3, 6], "to": [-6, 3, 6]}}},
        "panels": ["primary", "observer"],
        "overlay": {"rays": {"grid": [3, 2], "color_by": "depth", "colormap": "viridis", "labels": True},
                    "labels": {"titles": True, "O": True, "matrix": True}},
        "figure": {"O": [0, 1], "columns": 2, "caption": "O = {O:.2f}"},
        "output": {"aovs": ["depth"], "panels": "combined"},
        "limits": LIMITS,
    },
    {  # the ndc and depth panels, an oblique shear, far plane sampling, list-valued vary
        "name": "fuzz2",
        "image": {"width": 20, "height": 12},
        "scene": {"objects": [{"shape": "box", "size": [1, 2, 1], "center": [0, 0, -1]},
                              {"shape": "capsule", "radius": 0.3, "height": 1.2, "center": [1, 0, 0]},
                              {"shape": "cone", "radius": 0.5, "height": 1.0, "scale": [1, 2, 1]}]},
        "cameras": {"primary": {"eye": [0, 0, 6], "frustum": [-0.2, 0.3, -0.15, 0.15], "near": 0.5, "far": 20,
                                "projection": {"oblique": {"angle": 45, "factor": 0.5}}}},
        "sweep": {"frames": 2, "vary": {"cameras.primary.O": [0.0, 0.7]}},
        "panels": ["primary", "ndc", "depth"],
        "layout": "grid",
        "overlay": {"rays": {"grid": [2, 2], "sampling": "far-plane"}},
        "ndc_panel": {"eye": [3, 2, 4], "divide": 1.0},
        "depth_panel": {"format": "unorm24"},
        "limits": LIMITS,
    },
    {  # an off-axis screen camera, separate panels, SVG
        "name": "fuzz3",
        "image": {"width": 16, "height": 16},
        "scene": {"objects": [{"shape": "cylinder", "radius": 0.5, "height": 1.0}]},
        "cameras": {"primary": {"eye": [0.2, 0.1, 4], "near": 0.5, "far": 20,
                                "screen": {"lower_left": [-1, -1, 0], "lower_right": [1, -1, 0],
                                           "upper_left": [-1, 1, 0]}},
                    "side": {"eye": [5, 1, 2], "target": [0, 0, 0]}},
        "panels": ["primary", "side"],
        "output": {"panels": "separate", "vector": "svg"},
        "limits": LIMITS,
    },
]

#: Keys whose mutation would make the test about something else: where and
#: how frames run (a scheduler address connects out; workers spawn processes).
NOT_MUTATED = {"limits", "executor", "scheduler", "workers"}

NASTY = [math.nan, math.inf, -math.inf, 0.0, -0.0, 5e-324, 1e-300, 1e308, -1e308, 1e16, 2 ** 64 + 1,
         10 ** 60, -1, 0, 1, 3, 1.5, 0.999999999, True, False, None, "", "x", "sphere", "ø∂ƒ😀", "\x00\x07",
         "\u202e", "../../x", "a" * 300, [], {}, [0], [1, 2], [1, 2, 3], [1, 2, 3, 4], [math.nan] * 3,
         [1e308] * 3, {"from": 0, "to": 1}, {"show": False}, [[[[[[1]]]]]]]


#: Names that become path parts (the job's, a camera's, an object's): some
#: plain, most not (climbing out, absolute, dots, separators, NUL, spaces,
#: too long, not ASCII), and any text Hypothesis draws.
NAMES = ["observer_2", "side-view", "A+B", "x" * 64, "../../../x", "../../../../x", "../x", "", ".", "..",
         "a\x00b", "a/b",
         "a\\b", "x" * 65, "top.view", "über", "lecture 3", "-rf", "~", "$HOME", "CON"]

#: Values tried for render's options, each with whether it is in the option's
#: stated range (written out here, not asked of projrender): workers and
#: executor are kept to what runs in this process.
OPTIONS = {
    "--threads": [("1", True), ("2", True), ("1024", True), ("0", False), ("-1", False), ("1025", False),
                  ("100000", False), ("nan", False), ("1.5", False), ("x", False)],
    "--workers": [("1", True), ("0", False), ("-3", False), ("1025", False), ("2e3", False), ("", False)],
    "--frames": [("0:2", True), ("0:1", True), ("0", True), ("::2", True), ("1.5", False), ("a:b", False),
                 ("0:2:0", False), ("", False)],
    "--shard": [("1/1", True), ("1/2", True), ("2/2", True), ("0/1", False), ("2/1", False), ("1/0", False),
                ("x", False), ("1/2/3", False)],
    "--executor": [("local", True), ("ray", False), ("", False)],
}


#: Factors of a plausible numeric edit: tiny and huge, signs, near-identity.
TWEAKS = [0.0, 1e-9, 1e-3, 0.1, 0.5, 0.999999, 1.000001, 2.0, 10.0, 1e3, 1e6, -1.0, -0.5]


def _paths(node, prefix=()):
    """Every (path, value) below ``node``, in a fixed order."""
    out = []
    if isinstance(node, dict):
        for k in node:
            if prefix == () and k in NOT_MUTATED:
                continue
            out.append((prefix + (k,), node[k]))
            out.extend(_paths(node[k], prefix + (k,)))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((prefix + (i,), v))
            out.extend(_paths(v, prefix + (i,)))
    return out


def _parent(data, path):
    node = data
    for part in path[:-1]:
        node = node[part]
    return node


def _nested(depth):
    value = [1]
    for _ in range(depth):
        value = [value]
    return value


@st.composite
def mutated_configs(draw):
    """(YAML bytes, a description of the mutations) from one of BASES."""
    data = copy.deepcopy(draw(st.sampled_from(BASES)))
    notes = []
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        path, value = paths[draw(st.integers(0, len(paths) - 1))]
        parent, last = _parent(data, path), path[-1]
        op = draw(st.sampled_from(["replace", "replace", "delete", "unknown", "nest", "length", "number",
                                   "tweak", "tweak", "tweak", "name", "name", "name"]))
        if op == "name":  # a name that becomes a path part, where one can be
            name = draw(st.one_of(st.sampled_from(NAMES), st.sampled_from(NAMES), st.text(max_size=80),
                                  st.from_regex(r"[A-Za-z0-9_][A-Za-z0-9_+-]{0,20}", fullmatch=True)))
            where = draw(st.sampled_from(["job", "camera", "object"]))
            path = (where,)
            if where == "job":
                data["name"] = name
            elif where == "camera" and isinstance(data.get("cameras"), dict) and len(data["cameras"]) > 1:
                old = [k for k in data["cameras"] if k != "primary"][0]
                data["cameras"][name] = data["cameras"].pop(old)
                if isinstance(data.get("panels"), list):
                    data["panels"] = [name if p == old else p for p in data["panels"]]
            elif where == "object" and isinstance(data.get("scene"), dict) and \
                    isinstance(data["scene"].get("objects"), list) and data["scene"]["objects"] and \
                    isinstance(data["scene"]["objects"][0], dict):
                data["scene"]["objects"][0]["name"] = name
            notes.append(f"name {where} {name!r}")
            continue
        if op == "tweak" and isinstance(value, (int, float)) and not isinstance(value, bool):
            # a plausible edit (a scale or an edge value): most of these still render
            parent[last] = type(value)(value * draw(st.sampled_from(TWEAKS))) if value else draw(st.sampled_from(
                [1e-9, 1e-3, 1, 7]))
        elif op == "replace":
            parent[last] = copy.deepcopy(draw(st.sampled_from(NASTY)))
        elif op == "number":
            parent[last] = draw(st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                                          st.integers(-2 ** 70, 2 ** 70)))
        elif op == "delete":
            del parent[last]
        elif op == "unknown" and isinstance(value, dict):
            value[draw(st.sampled_from(["colour", "radious", "frame", "Ó", "1", "__class__"]))] = 1
        elif op == "nest":
            parent[last] = _nested(draw(st.integers(10, 120)))
        elif op == "length" and isinstance(value, list):
            if value and draw(st.booleans()):
                value.pop()
            else:
                value.append(copy.deepcopy(value[-1]) if value else 0)
        notes.append(f"{op} {'.'.join(map(str, path))}")
    text = yaml.safe_dump(data, allow_unicode=True, sort_keys=False).encode()
    kind = draw(st.sampled_from(["none"] * 5 + ["bomb", "bytes", "duplicate", "truncate", "anchor"]))
    lines = text.split(b"\n")
    if kind == "bomb":
        width, depth = draw(st.integers(2, 12)), draw(st.integers(2, 9))
        bomb = [b"a0: &a0 [lol, lol]"] + [b"a%d: &a%d [%s]" % (i, i, b", ".join([b"*a%d" % (i - 1)] * width))
                                          for i in range(1, depth)]
        text = b"\n".join(bomb) + b"\n" + text
    elif kind == "bytes":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.binary(min_size=1, max_size=4)) + text[at:]
    elif kind == "duplicate":
        i = draw(st.integers(0, max(0, len(lines) - 2)))
        text = b"\n".join(lines[:i + 1] + [lines[i]] + lines[i + 1:])
    elif kind == "truncate":
        text = text[:draw(st.integers(0, len(text)))]
    elif kind == "anchor":  # the same object shared through an alias: legal YAML, must behave as a copy
        text = text.replace(b"cameras:", b"cameras: &cams", 1) + b"\nextra_cameras: *cams\n"
    notes.append(f"text: {kind}")
    return text, notes


@st.composite
def render_options(draw):
    """(arguments for render, whether every value is in its range): each option given or not."""
    args, valid = [], True
    if draw(st.integers(0, 3)):  # most cases keep the defaults: the config is what they are about
        return args, valid
    for option, values in OPTIONS.items():
        if draw(st.booleans()):
            value, ok = draw(st.sampled_from(values))
            args += [option, value]
            valid = valid and ok
    return args, valid


def _check_clean(result, out_dir, notes, what, usage=False):
    """A finished command: status 0, or 2 with only error lines; never a
    traceback. ``usage``: click's own usage error is the expected form."""
    context = f"{what} after {notes}:\n{result.output[-2000:]}"
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise AssertionError(f"uncaught {type(result.exception).__name__}: {result.exception!r} in {context}") \
            from result.exception
    assert result.exit_code in (0, 2), context
    err = result.stderr
    assert "Traceback" not in err and "Warning:" not in err, context
    if usage and result.exit_code == 2 and "Error: Invalid value for '--" in err:
        assert err.startswith("Usage: "), context
        assert not out_dir.exists(), f"{what} wrote {out_dir} although it failed: {context}"
        return
    assert all(line.startswith(("error: ", "warning: ")) for line in err.splitlines()), context
    assert all(len(line) < 1000 for line in err.splitlines()), context  # messages quote, never dump
    if result.exit_code == 2:
        assert err.startswith("error: "), context
        assert not out_dir.exists(), f"{what} wrote {out_dir} although it failed: {context}"


@pytest.mark.slow
@given(case=mutated_configs(), options=render_options())
def test_mutated_configs_validate_and_render_or_fail_cleanly(tmp_path_factory, case, options):
    text, notes = case
    args, options_valid = options
    notes = notes + [f"options {args}"]
    folder = tmp_path_factory.mktemp("fuzz")
    beside = sorted(p.name for p in folder.parent.iterdir() if p != folder)
    cfg = folder / "c.yaml"
    cfg.write_bytes(text)
    out = folder / "job" / "out"
    runner = CliRunner()
    start = time.monotonic()
    checked = runner.invoke(cli.main, ["validate", str(cfg)])
    _check_clean(checked, out, notes, "validate")
    if "--frames" not in args:
        args = args + ["--frames", "0:2"]
    rendered = runner.invoke(cli.main, ["render", str(cfg), "--out", str(out), "--quiet", *args])
    _check_clean(rendered, out, notes, "render", usage=True)
    event(f"render exit status {rendered.exit_code}")  # --hypothesis-show-statistics: how many cases render
    if options_valid:
        assert (checked.exit_code == 0) == (rendered.exit_code == 0), f"validate and render disagree after {notes}"
    else:
        assert rendered.exit_code == 2, f"an option out of its range was accepted: {notes}"
    starts_at_0 = "--shard" not in args and args[args.index("--frames") + 1] in ("0:2", "0:1", "0", "::2")
    if rendered.exit_code == 0 and starts_at_0:  # a selection holding frame 0, which every sweep has
        assert any((out / "frames").glob("frame_*.png")), f"render succeeded but wrote no frame after {notes}"
    outside = {k for k in tree_state(folder) if k not in ("c.yaml", "job") and not k.startswith("job/out")}
    assert not outside, f"written outside the output folder after {notes}: {sorted(outside)[:5]}"
    assert sorted(p.name for p in folder.parent.iterdir() if p != folder) == beside, \
        f"written beside the case's folder after {notes}"
    assert time.monotonic() - start < CASE_SECONDS, f"took too long after {notes}"


@pytest.mark.parametrize("base", range(len(BASES)))
def test_the_unmutated_bases_render(tmp_path, base):
    """The fuzz starts from configs that work: otherwise every case is an error."""
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump(BASES[base]))
    r = CliRunner().invoke(cli.main, ["render", str(cfg), "--out", str(tmp_path / "out"), "--quiet"])
    assert r.exit_code == 0, r.output
