"""Rendering in this process: the next frames render while a writer thread
encodes and writes the ones before (the writers release the GIL)."""

from __future__ import annotations

import collections
import resource
from concurrent.futures import Future, ThreadPoolExecutor

from .. import faults
from ..pipeline.jobs import Job
from ..pipeline.renderer import Frame, render_frame
from ..pipeline.write import write_frame

#: Frames rendered and waiting for the writer, at most: a slow write (a
#: busy disk, a PNG that compresses badly) does not stall the tracer, and
#: memory stays bounded (a 1080p frame's buffers are about 100 MB).
WRITE_AHEAD = 3


def run_here(job: Job, todo: list[int], timings: dict, finished) -> int:
    """In this process: the next frames render while the writer thread
    encodes and writes the ones before (the writers release the GIL); the
    renderer waits only when WRITE_AHEAD frames are queued."""
    def write(frame: Frame) -> dict:
        record = write_frame(job, frame, timings)
        faults.hook("written", frame.index)
        return record

    pending: collections.deque[Future] = collections.deque()
    with ThreadPoolExecutor(1) as writer:
        for k in todo:
            frame = render_frame(job, k, timings)
            pending.append(writer.submit(write, frame))
            while len(pending) > WRITE_AHEAD or (pending and pending[0].done()):
                finished(pending.popleft().result())  # in frame order
        while pending:
            finished(pending.popleft().result())
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
