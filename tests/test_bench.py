"""The benchmark harness (python3 -m benchmarks.bench --quick), the tracer bench's
native C loops, and the tessellation rule's accuracy claim."""

import csv
import json
import math
import shutil
import subprocess

import numpy as np
import pytest

from benchmarks import bench, bench_tracer, harness
from projrender.output.formats import mp4 as mp4_format
from projrender.tracing.packets import PacketTracer, library

CATEGORIES = ("tessellation", "samples", "hit precision", "antialiasing", "cost growth: rays",
              "cost growth: triangles", "tracer", "png", "exr", "mp4")


@pytest.mark.slow
def test_quick_bench_writes_every_category(tmp_path, capsys):
    bench.main(["--quick", "--out", str(tmp_path)])
    assert "results in" in capsys.readouterr().out
    result = json.loads((tmp_path / "bench.json").read_text())
    for cat in CATEGORIES:
        points = result["categories"][cat]
        assert len(points) >= 3, cat
        for p in points:
            assert math.isfinite(p["time_s"]) and p["time_s"] > 0 and math.isfinite(p["error"]) and p["error"] >= 0
        assert sum(p["pareto"] for p in points) >= 1
    assert sum(p["default"] for p in result["categories"]["tessellation"]) == 1
    for chart in result["charts"]:
        assert (tmp_path / chart).stat().st_size > 10_000
    rows = list(csv.DictReader(open(tmp_path / "bench.csv")))
    assert len(rows) == sum(len(v) for v in result["categories"].values())
    assert result["throughput"]["projrender_mrays_per_s"] > 0 and "slopes" in result
    # the errors say what the methods are for: refinement beats float32, coverage beats point sampling
    hp = {p["label"]: p["error"] for p in result["categories"]["hit precision"]}
    assert hp["float32 + float64 refinement"] < hp["float32, rebased"] < hp["float32, world coordinates"]
    aa = {p["label"]: p["error"] for p in result["categories"]["antialiasing"]}
    assert aa["box-filter coverage (projrender)"] < aa["4x4 supersampling"] < aa["point sampling (aliased)"]
    spp = [p["error"] for p in result["categories"]["samples"]]
    assert spp == sorted(spp, reverse=True)
    # the tracers: packets give embreex's t exactly, the reference is its own truth, packets are the default
    tr = {p["label"]: p for p in result["categories"]["tracer"]}
    assert tr["packets"]["default"] and tr["packets"]["error"] == tr["embree"]["error"] > 0 == tr["reference"]["error"]
    assert tr["packets"]["extra"]["other_triangle"] == tr["embree"]["extra"]["other_triangle"] < 1e-3
    assert tr["packets"]["extra"]["triangles"] == 20482
    # both backends on the cost-growth chart
    assert set(result["slopes"]) == {"packets", "embree"}
    for cat in ("cost growth: rays", "cost growth: triangles"):
        assert {p["extra"]["backend"] for p in result["categories"][cat]} == {"packets", "embree"}
    # png: level 0 stores, every other level compresses a rendered frame; the default is one of them
    png = {p["label"]: p for p in result["categories"]["png"]}
    assert len(png) == 10 and sum(p["default"] for p in png.values()) == 1
    assert png["level 0"]["error"] > 5 * max(p["error"] for k, p in png.items() if k != "level 0")
    assert png["level 9"]["error"] <= png["level 1"]["error"]
    # exr: half colour zip, the default, is much smaller than float colour zip (its time is in the chart)
    exr = {p["label"]: p for p in result["categories"]["exr"]}
    assert [k for k, p in exr.items() if p["default"]] == ["half zip"]
    assert exr["half zip"]["error"] < exr["float zip"]["error"] / 3 < exr["float none"]["error"]
    # mp4: every preset decodes close to the frames; the default is the chosen one
    mp4 = {p["extra"]["preset"]: p for p in result["categories"]["mp4"]}
    assert [k for k, p in mp4.items() if p["default"]] == [mp4_format.PRESET] and len(mp4) == len(mp4_format.PRESETS)
    assert all(p["extra"]["rms_8bit"] < 8 for p in mp4.values())


def test_automatic_tessellation_keeps_the_silhouette_within_a_quarter_pixel():
    triangles = {}
    for w, h in ((320, 240), (1920, 1080)):
        cam = harness.sphere_camera(w, h)
        tracer, segments, tris = harness.sphere_tracer(None, cam)
        error = harness.silhouette_error_px(tracer, cam, 1.0)
        assert error < 0.25, (w, h, segments, error)
        assert error > 0.02  # and not far finer than needed
        triangles[w] = tris
    assert triangles[320] < triangles[1920]
    # the measure can fail: a coarse sphere is well over a quarter pixel off
    cam = harness.sphere_camera(1920, 1080)
    tracer, _, _ = harness.sphere_tracer(32, cam)
    assert harness.silhouette_error_px(tracer, cam, 1.0) > 1.0


@pytest.mark.skipif(shutil.which("gcc") is None and shutil.which("cc") is None,
                    reason="no C compiler: the bench measures no native loop either (.ci/run installs gcc)")
def test_native_work_loop_writes_the_hits_the_packets_backend_writes(tmp_path):
    """bench_tracer's "native W work" loop is packets' job done in C: its
    frame arrays (t as float64, geometry and triangle ids, misses inf and -1)
    equal the harness's from the packets backend bit for bit, at every
    native width, so the ratio against it measures what Python and numba
    cost and nothing else."""
    meshes, camera = harness.w_scene(), harness.w_camera(96, 54)
    n = camera.width * camera.height
    for width in library().native_widths:
        tracer = PacketTracer(meshes, threads=2, width=width)
        command = bench_tracer.build_native(tmp_path, tracer, camera)
        expected = harness.trace_camera(tracer, camera)
        assert (expected[1] >= 0).any() and (expected[1] < 0).any()  # hits and misses both
        subprocess.run(command + [str(width), "1", str(tmp_path / "hits.bin")], check=True, capture_output=True)
        raw = (tmp_path / "hits.bin").read_bytes()
        assert len(raw) == 16 * n
        t = np.frombuffer(raw[:8 * n], np.float64)
        geom = np.frombuffer(raw[8 * n:12 * n], np.int32)
        prim = np.frombuffer(raw[12 * n:], np.int32)
        assert np.array_equal(t, expected[0]) and np.array_equal(geom, expected[1])
        assert np.array_equal(prim, expected[2])
        tracer.close()


def test_the_kernel_mutants_are_mutmuts_operators_on_the_jitted_functions_only(tmp_path):
    from benchmarks.mutation import kernels

    source = ('import numba\n\n\n@numba.njit(cache=True)\ndef kernel(a, b):\n    """a + 2 b"""\n'
              '    return a + 2 * b\n\n\ndef plain(a):\n    return a - 1\n')
    module = tmp_path / "m.py"
    module.write_text(source)
    mutants = kernels.mutants_of(module, "m.py")
    assert {m.function for m in mutants} == {"kernel"}
    assert {(m.original, m.mutated) for m in mutants} >= {("a + 2 * b", "a - 2 * b"), ("2 * b", "2 / b"),
                                                          ("2", "3")}
    for m in mutants:
        compile(m.code, "m.py", "exec")
        changed = [i for i, (x, y) in enumerate(zip(source.splitlines(), m.code.splitlines())) if x != y]
        assert changed == [6] and m.line == 7  # the kernel's return line only: not its docstring, not plain
    assert len({m.code for m in mutants}) == len(mutants)
