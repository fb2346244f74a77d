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
