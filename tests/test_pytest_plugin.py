"""The pytest plugin, exercised with pytester: passing, failing, updating."""

import textwrap

CONFIG = textwrap.dedent("""\
    name: lesson
    image: {width: 64, height: 36}
    scene:
      objects:
        - {shape: sphere, radius: 1.0, color: [0.9, 0.5, 0.3]}
    cameras:
      primary: {eye: [0, 0, 5], fov_y: 40, near: 1, far: 20}
    sweep: {frames: 2, vary: {cameras.primary.O: [0.0, 1.0]}}
    overlay: {labels: false}
    """)

TEST = textwrap.dedent("""\
    import pytest

    def test_lesson(projrender_golden):
        projrender_golden("lesson.yaml", "golden/lesson")

    @pytest.mark.projrender(failpercent=100)
    def test_lesson_loose(projrender_golden):
        projrender_golden("lesson.yaml", "golden/lesson")

    def test_first_frame_only(projrender_golden):
        projrender_golden("lesson.yaml", "golden/first", frames="0:1")
    """)

CUT = textwrap.dedent("""\
    def test_cut(projrender_golden):
        projrender_golden("lesson.yaml", "golden/lesson", frames="0:1")
    """)


def test_plugin_passes_fails_and_updates(pytester):
    pytester.makefile(".yaml", lesson=CONFIG)
    pytester.makepyfile(test_lesson=TEST)
    # no references yet: every test fails, naming the missing references
    r = pytester.runpytest()
    r.assert_outcomes(failed=3)
    r.stdout.fnmatch_lines(["*FAIL frames/frame_0000.png: missing reference*"])
    # --projrender-update writes them and passes
    r = pytester.runpytest("--projrender-update")
    r.assert_outcomes(passed=3)
    assert (pytester.path / "golden/lesson/frames/frame_0001.png").is_file()
    assert sorted(p.name for p in (pytester.path / "golden/first/frames").iterdir()) == ["frame_0000.png"]
    r = pytester.runpytest()
    r.assert_outcomes(passed=3)
    # change the scene: the strict test fails with a report; the loose one passes
    pytester.makefile(".yaml", lesson=CONFIG.replace("[0.9, 0.5, 0.3]", "[0.3, 0.5, 0.9]"))
    r = pytester.runpytest("--projrender-report", "report")
    r.assert_outcomes(failed=2, passed=1)
    r.stdout.fnmatch_lines(["*FAIL frames/frame_0000.png: * pixels * differ by more than*",
                            "*report: *index.html*", "*--projrender-update*"])
    assert (pytester.path / "report" / "test_lesson" / "index.html").is_file()
    # accept the change: only the failing references are rewritten, and the
    # terminal summary says which without -s
    r = pytester.runpytest("--projrender-update")
    r.assert_outcomes(passed=3)
    r.stdout.fnmatch_lines(["*projrender references updated*", "test_lesson.py::test_lesson:",
                            "  updated: *golden/lesson/frames/frame_0000.png*"])
    r = pytester.runpytest()
    r.assert_outcomes(passed=3)
    # cut the sweep to one frame: the update removes the reference of the frame that went
    pytester.makepyfile(test_cut=CUT)
    r = pytester.runpytest("test_cut.py")
    r.assert_outcomes(failed=1)
    r.stdout.fnmatch_lines(["*FAIL frames/frame_0001.png: missing result*"])
    r = pytester.runpytest("test_cut.py", "--projrender-update")
    r.assert_outcomes(passed=1)
    r.stdout.fnmatch_lines(["  removed: *golden/lesson/frames/frame_0001.png*"])
    assert sorted(p.name for p in (pytester.path / "golden/lesson/frames").iterdir()) == ["frame_0000.png"]
    r = pytester.runpytest("test_cut.py")
    r.assert_outcomes(passed=1)


# Relative paths: the README's layout (configs/ at the project's root, the
# test in tests/) and paths relative to the test file, wherever pytest starts.
ROOTED = textwrap.dedent("""\
    def test_rooted(projrender_golden):
        projrender_golden("configs/lesson.yaml", "tests/golden/lesson", frames="0:1")
    """)

BESIDE = textwrap.dedent("""\
    def test_beside(projrender_golden):
        projrender_golden("lesson.yaml", "golden/lesson", frames="0:1")
    """)


def write(root, files):
    """Write ``files`` (relative path: text) under ``root``."""
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def updated_then_passes(pytester, monkeypatch, reference: str, wheres) -> None:
    """``pytest --projrender-update`` started in tests/ writes ``reference``'s
    first frame; then pytest started in each of ``wheres`` passes against it."""
    monkeypatch.chdir(pytester.path / "tests")
    pytester.runpytest("--projrender-update").assert_outcomes(passed=1)
    assert (pytester.path / reference / "frames/frame_0000.png").is_file()
    for where in wheres:
        monkeypatch.chdir(pytester.path / where)
        pytester.runpytest(str(pytester.path / "tests")).assert_outcomes(passed=1)


def test_paths_start_at_the_rootdir_wherever_pytest_starts(pytester, monkeypatch):
    """The README's example: a project with a configuration file (here an
    empty pyproject.toml) has its rootdir at its root, and the test finds
    configs/ there when pytest is started in tests/ or in a folder below."""
    write(pytester.path, {"pyproject.toml": "", "configs/lesson.yaml": CONFIG, "tests/test_rooted.py": ROOTED,
                          "tests/deeper/.keep": ""})
    updated_then_passes(pytester, monkeypatch, "tests/golden/lesson", ("tests", "tests/deeper", "."))


def test_without_a_configuration_file_paths_start_at_the_test_file(pytester, monkeypatch):
    """No configuration file: pytest's rootdir is where it was started, so
    paths start at the test file's folder instead; today `pytest` started
    in tests/ (or at the root) fails with "cannot read config"."""
    write(pytester.path, {"tests/figures/lesson.yaml": CONFIG, "tests/figures/test_beside.py": BESIDE})
    updated_then_passes(pytester, monkeypatch, "tests/figures/golden/lesson", ("tests", "tests/figures", "."))
    # a path that is not there says where relative paths start, and why
    write(pytester.path, {"tests/figures/test_rooted.py": ROOTED})
    r = pytester.runpytest(str(pytester.path / "tests/figures/test_rooted.py"))
    r.assert_outcomes(failed=1)
    r.stdout.fnmatch_lines(["*tests/figures/configs/lesson.yaml: cannot read config (no such file; relative paths "
                            "start at *tests/figures, the test file's folder: pytest found no configuration file*"])


def test_the_projrender_root_ini_option(pytester, monkeypatch):
    """``projrender_root`` (relative to the ini file) is where relative
    paths start, whatever the rootdir and the working folder."""
    write(pytester.path, {"pytest.ini": "[pytest]\nprojrender_root = assets\n", "assets/lesson.yaml": CONFIG,
                          "tests/test_beside.py": BESIDE})
    monkeypatch.chdir(pytester.path / "tests")
    pytester.runpytest("--projrender-update").assert_outcomes(passed=1)
    assert (pytester.path / "assets/golden/lesson/frames/frame_0000.png").is_file()
    monkeypatch.chdir(pytester.path)
    pytester.runpytest().assert_outcomes(passed=1)
    # -o overrides it (relative to the ini file's folder too)
    write(pytester.path, {"elsewhere/lesson.yaml": CONFIG})
    r = pytester.runpytest("-o", "projrender_root=elsewhere", "--projrender-update")
    r.assert_outcomes(passed=1)
    r.stdout.fnmatch_lines(["  added: *elsewhere/golden/lesson/frames/frame_0000.png*"])


PARALLEL = textwrap.dedent("""\
    def test_one(projrender_golden):
        projrender_golden("lesson.yaml", "golden/one", frames="0:1")

    def test_two(projrender_golden):
        projrender_golden("lesson.yaml", "golden/two")
    """)


def test_the_update_summary_under_xdist(pytester):
    """With pytest-xdist the tests run in worker processes; the reference
    changes still reach the controller's terminal summary."""
    pytester.makefile(".yaml", lesson=CONFIG)
    pytester.makepyfile(test_parallel=PARALLEL)
    r = pytester.runpytest("-p", "xdist", "-n", "2", "--projrender-update")
    r.assert_outcomes(passed=2)
    r.stdout.fnmatch_lines(["*2 workers*", "*projrender references updated*",
                            "test_parallel.py::test_one:",
                            "  added: *golden/one/frames/frame_0000.png (missing reference)",
                            "test_parallel.py::test_two:",
                            "  added: *golden/two/frames/frame_0000.png (missing reference)",
                            "  added: *golden/two/frames/frame_0001.png (missing reference)"])
