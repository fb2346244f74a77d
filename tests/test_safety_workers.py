"""A worker process whose parent is gone ends silently: whether its pipe ends
cleanly (EOFError), is reset (the parent was killed with a reply unread:
ConnectionResetError) or is broken on a send (BrokenPipeError), it exits with
EXIT_ORPHANED and prints nothing."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from projrender.batch.processes import EXIT_ORPHANED

#: A parent that starts one real worker, lets it render frame 0 and then
#: leaves the way a kill -9 does: its end of the pipe closed with the
#: worker's reply unread (so the worker's next read is reset), or closed
#: before the frame is sent back (so the worker's send breaks).
PARENT = textwrap.dedent("""
    import multiprocessing, os, sys, time
    sys.path.insert(0, sys.argv[3])
    from conftest import scene_dict
    from projrender.batch.processes import JobSpec, _worker_main
    from projrender.pipeline.jobs import job_from_dict

    if __name__ == "__main__":
        how, out = sys.argv[1], sys.argv[2]
        job = job_from_dict(scene_dict(width=16, height=12), out)
        ctx = multiprocessing.get_context("spawn")
        mine, theirs = ctx.Pipe()
        worker = ctx.Process(target=_worker_main, args=(theirs, JobSpec.of(job, 1), os.getpid()))
        worker.start()
        theirs.close()
        if how == "reset":
            mine.send(0)
            assert mine.poll(120), "no reply"  # the reply is there, unread
        elif how == "broken":
            mine.send(0)
        mine.close()
        worker.join(120)
        print(worker.exitcode)
""")


@pytest.mark.parametrize("how", ["eof", "reset", "broken"])
def test_a_worker_whose_pipe_breaks_exits_silently(tmp_path, how):
    script = tmp_path / "parent.py"
    script.write_text(PARENT)
    r = subprocess.run([sys.executable, str(script), how, str(tmp_path / "out"), str(Path(__file__).parent)], capture_output=True, text=True,
                       timeout=180)
    assert r.stderr == "", r.stderr
    assert r.stdout.strip() == str(EXIT_ORPHANED)
