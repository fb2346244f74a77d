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

Relative paths given to the fixture (the config, the reference folder,
``base_dir``) never depend on the working folder (``golden_root``): they
start at the ``projrender_root`` ini option when it is set (relative to the
configuration file that sets it), else at pytest's rootdir when the project
fixes it (a configuration file, ``setup.py`` or ``--rootdir``), else at the
requesting test file's folder.

Command-line options:

``--projrender-update``       make each reference folder equal to the render:
                              add, replace or delete the differing images
                              (never from a render with NaN or inf); the
                              changes are listed in the terminal summary,
                              no ``-s`` needed, under pytest-xdist too;
``--projrender-report DIR``   where failing tests write their HTML report
                              (default: inside the test's temporary folder;
                              relative to the folder pytest was started in).

Difference images and reports are written outside both the render and the
reference folders.

projrender's heavy modules are imported by the fixture, not at pytest start.
"""

from __future__ import annotations

from pathlib import Path

import pytest

#: The ini option giving the folder that relative paths start at.
ROOT_INI = "projrender_root"
#: The user property that carries one reference change (one line) from the
#: process that ran the test (this one, or a pytest-xdist worker) to the
#: terminal summary; JUnit XML lists it too.
UPDATED_PROPERTY = "projrender_updated"
#: The name of the terminal summary's section.
SUMMARY_TITLE = "projrender references updated"


def pytest_addoption(parser):
    group = parser.getgroup("projrender", "golden-image tests of projrender renders")
    group.addoption("--projrender-update", action="store_true", default=False,
                    help="make the reference folders equal to the renders (add, replace, delete images)")
    group.addoption("--projrender-report", default=None, metavar="DIR",
                    help="write the HTML report of failing comparisons under DIR")
    parser.addini(ROOT_INI, default="",
                  help="folder that projrender_golden's relative paths start at (relative to this file; "
                       "default: the rootdir, or the test file's folder when pytest found no configuration file)")


def pytest_configure(config):
    config.addinivalue_line("markers", "projrender(**thresholds): compare thresholds for projrender_golden")
    config.pluginmanager.register(UpdateSummary(), "projrender-update-summary")


class UpdateSummary:
    """The reference changes of the session, read from the test reports'
    ``UPDATED_PROPERTY`` user properties (the reports of pytest-xdist's
    workers reach the controller's hooks as this process's do), listed in
    the terminal summary per test."""

    def __init__(self):
        self.changes: dict[str, list[str]] = {}

    def pytest_runtest_logreport(self, report):
        # the teardown report comes last and carries every property the test added
        if report.when == "teardown":
            lines = [str(value) for name, value in report.user_properties if name == UPDATED_PROPERTY]
            if lines:
                self.changes[report.nodeid] = lines

    def pytest_terminal_summary(self, terminalreporter):
        if self.changes:
            terminalreporter.section(SUMMARY_TITLE)
            for test in sorted(self.changes):  # one order whatever ran the tests, and in what order
                terminalreporter.write_line(f"{test}:")
                for line in self.changes[test]:
                    terminalreporter.write_line(f"  {line}")


def _rootdir_is_fixed(config) -> bool:
    """Whether pytest's rootdir is the project's (a configuration file,
    ``setup.py`` or ``--rootdir`` chose it) rather than the folder pytest was
    started in, the last resort of its rules (``_pytest.config.findpaths``)."""
    inipath = config.inipath
    return bool((inipath is not None and inipath.is_file()) or config.getoption("rootdir", None)
                or (config.rootpath / "setup.py").is_file())


def golden_root(config, test_file: Path) -> tuple[Path, str]:
    """The folder where relative paths given to ``projrender_golden`` start,
    and what chose it: the ``projrender_root`` ini option (relative to the
    configuration file that sets it; to the rootdir when only ``-o`` does),
    else pytest's rootdir when the project fixes it, else the folder of the
    requesting test file. Never the working folder: the same test finds the
    same files wherever pytest is started."""
    root = config.getini(ROOT_INI)
    if root:
        inipath = config.inipath if config.inipath is not None and config.inipath.is_file() else None
        anchor = inipath.parent if inipath is not None else Path(config.rootpath)
        return anchor / root, f"{ROOT_INI} = {root} in {inipath or 'the -o option'}"
    if _rootdir_is_fixed(config):
        return Path(config.rootpath), "pytest's rootdir"
    return Path(test_file).parent, "the test file's folder: pytest found no configuration file"


@pytest.fixture
def projrender_golden(request, tmp_path):
    """Render a config and compare it with a reference folder; fails the test
    (with a report) on any difference beyond the thresholds."""
    from projrender.apps import comparison as cmp
    from projrender.batch.selection import parse_frames
    from projrender.batch.sweep import render_sweep
    from projrender.pipeline.jobs import job_from_dict
    from projrender.schema.yamlfile import read_yaml

    pytest_config = request.config
    update = pytest_config.getoption("--projrender-update")
    report_root = pytest_config.getoption("--projrender-report")
    if report_root is not None:  # an option: relative to where pytest was started, as pytest's own
        report_root = Path(pytest_config.invocation_params.dir) / report_root
    root, why = golden_root(pytest_config, request.path)

    def resolve(path) -> Path:
        path = Path(path)
        return path if path.is_absolute() else root / path

    def check(config, reference, *, frames: str | None = None, folders=("frames",), base_dir=None, **thresholds):
        marker = request.node.get_closest_marker("projrender")
        t = cmp.Thresholds(**{**(marker.kwargs if marker else {}), **thresholds})
        reference = resolve(reference)
        out = tmp_path / "render"
        if isinstance(config, (str, Path)):
            path = resolve(config)
            if not path.exists() and not Path(config).is_absolute():
                pytest.fail(f"{path}: cannot read config (no such file; relative paths start at {root}, "
                            f"{why}; see the {ROOT_INI} ini option)", pytrace=False)
            raw, base, source = read_yaml(path), path.parent, str(path)
        else:
            raw, base, source = dict(config), resolve(base_dir) if base_dir else request.path.parent, \
                request.node.name
        job = job_from_dict(raw, out, base, source)
        render_sweep(job, frames=parse_frames(frames, len(job.frames)) if frames else None)
        results, updated = [], []
        for folder in folders:
            rep = cmp.compare_paths(reference / folder, out / folder, t, update=update,
                                    diff_dir=tmp_path / "diff" / folder)
            results += [cmp.Result(**{**r.__dict__, "name": f"{folder}/{r.name}"}) for r in rep.results]
            updated += rep.updated
        report = cmp.Report(results, updated)
        request.node.user_properties.extend((UPDATED_PROPERTY, line) for line in updated)
        if report.failed:
            where = report_root / request.node.name if report_root else tmp_path / "report"
            index, _ = cmp.write_report(report, where, t)
            lines = [f"{r.status.upper()} {r.name}: {r.message}" for r in results if r.failed]
            pytest.fail("golden images differ:\n  " + "\n  ".join(lines) + f"\nreport: {index}\n"
                        "(run pytest with --projrender-update to accept the new images)", pytrace=False)
        return report

    return check
