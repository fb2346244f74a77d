"""A pytest plugin for golden-image tests of projrender renders.

Installed with projrender (entry point ``pytest11``), it gives tests the
``projrender_golden`` fixture::

    def test_lesson(projrender_golden):
        projrender_golden("configs/lesson.yaml", "tests/golden/lesson", frames="0:2")

which renders the config into a temporary folder and compares the chosen
output folders (``frames`` by default) with the reference folder, image by
image on decoded pixels (``projrender.compare``). Thresholds: the keyword
arguments of ``@pytest.mark.projrender(...)``, overridden by those of the call
(``fail``, ``failpercent``, ``hardfail``, ``warn``, ``warnpercent``, ``allow``).

Command-line options:

``--projrender-update``       make each reference folder equal to the render:
                              add, replace or delete the differing images
                              (never from a render with NaN or inf); the
                              changes are listed in the terminal summary,
                              no ``-s`` needed;
``--projrender-report DIR``   where failing tests write their HTML report
                              (default: inside the test's temporary folder).

Difference images and reports are written outside both the render and the
reference folders.

projrender's heavy modules are imported by the fixture, not at pytest start.
"""

from __future__ import annotations

from pathlib import Path

import pytest


def pytest_addoption(parser):
    group = parser.getgroup("projrender", "golden-image tests of projrender renders")
    group.addoption("--projrender-update", action="store_true", default=False,
                    help="make the reference folders equal to the renders (add, replace, delete images)")
    group.addoption("--projrender-report", default=None, metavar="DIR",
                    help="write the HTML report of failing comparisons under DIR")


#: The reference changes of this session, per test, for the terminal summary.
_CHANGES = pytest.StashKey[list]()


def pytest_configure(config):
    config.addinivalue_line("markers", "projrender(**thresholds): compare thresholds for projrender_golden")
    config.stash[_CHANGES] = []


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    changes = config.stash.get(_CHANGES, [])
    if changes:
        terminalreporter.section("projrender references updated")
        for test, lines in changes:
            terminalreporter.write_line(f"{test}:")
            for line in lines:
                terminalreporter.write_line(f"  {line}")


@pytest.fixture
def projrender_golden(request, tmp_path):
    """Render a config and compare it with a reference folder; fails the test
    (with a report) on any difference beyond the thresholds."""
    from projrender.apps import comparison as cmp
    from projrender.batch.selection import parse_frames
    from projrender.batch.sweep import render_sweep
    from projrender.pipeline.jobs import job_from_dict
    from projrender.schema.yamlfile import read_yaml

    update = request.config.getoption("--projrender-update")
    report_root = request.config.getoption("--projrender-report")

    def check(config, reference, *, frames: str | None = None, folders=("frames",), base_dir=None, **thresholds):
        marker = request.node.get_closest_marker("projrender")
        t = cmp.Thresholds(**{**(marker.kwargs if marker else {}), **thresholds})
        if isinstance(config, (str, Path)):
            path = Path(config)
            path = path if path.is_absolute() else Path(request.config.rootpath) / path
            raw, base, source = read_yaml(path), path.parent, str(path)
        else:
            raw, base, source = dict(config), Path(base_dir or request.path.parent), request.node.name
        reference = Path(reference)
        reference = reference if reference.is_absolute() else Path(request.config.rootpath) / reference
        out = tmp_path / "render"
        job = job_from_dict(raw, out, base, source)
        render_sweep(job, frames=parse_frames(frames, len(job.frames)) if frames else None)
        results, updated = [], []
        for folder in folders:
            rep = cmp.compare_paths(reference / folder, out / folder, t, update=update,
                                    diff_dir=tmp_path / "diff" / folder)
            results += [cmp.Result(**{**r.__dict__, "name": f"{folder}/{r.name}"}) for r in rep.results]
            updated += rep.updated
        report = cmp.Report(results, updated)
        if updated:
            request.config.stash[_CHANGES].append((request.node.nodeid, updated))
        if report.failed:
            where = Path(report_root) / request.node.name if report_root else tmp_path / "report"
            index, _ = cmp.write_report(report, where, t)
            lines = [f"{r.status.upper()} {r.name}: {r.message}" for r in results if r.failed]
            pytest.fail("golden images differ:\n  " + "\n  ".join(lines) + f"\nreport: {index}\n"
                        "(run pytest with --projrender-update to accept the new images)", pytrace=False)
        return report

    return check
