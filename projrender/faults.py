"""Fault injection for tests: stop a render at an exact point, through one hook.

``PROJRENDER_FAULT`` names one fault; unset (always, outside tests) nothing
happens. Production code calls ``hook(event, n)`` at the two points where a
test may stop it:

``kill-at:K``          the process that wrote frame K SIGKILLs itself right
                       after (event "written", n = K);
``interrupt-after:N``  the render sends itself SIGINT (its process group when
                       it leads one, as Ctrl-C does) once N frames rendered by
                       this run are done (event "finished", n = N).
"""

from __future__ import annotations

import os
import signal

ENV = "PROJRENDER_FAULT"
#: The events production code reports, and the fault each one can trigger.
FAULTS = {"written": "kill-at", "finished": "interrupt-after"}


def _asked(fault: str, n: int) -> bool:
    name, _, value = os.environ.get(ENV, "").partition(":")
    return name == fault and value.strip().isdigit() and int(value) == n


def hook(event: str, n: int) -> None:
    """Report ``event`` ("written" frame n, or n frames "finished"); acts
    only when ``PROJRENDER_FAULT`` asks for exactly this."""
    if not _asked(FAULTS[event], n):
        return
    if event == "written":
        os.kill(os.getpid(), signal.SIGKILL)
    elif os.getpgrp() == os.getpid():
        os.killpg(os.getpgrp(), signal.SIGINT)
    else:
        os.kill(os.getpid(), signal.SIGINT)
