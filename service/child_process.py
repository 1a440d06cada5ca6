"""Children that do not outlive the process that started them (Redis, `serve`'s workers)."""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
from collections.abc import Callable

_PR_SET_PDEATHSIG = 1  # from <linux/prctl.h>


def die_with_parent() -> Callable[[], None] | None:
    """A preexec_fn asking Linux to SIGTERM the child when this process dies, or None.

    PR_SET_PDEATHSIG fires when the *thread* that forked exits, so it is only armed when
    starting from the main thread: from a pool thread the child would be stopped when the pool
    retires that thread. SIGTERM rather than SIGKILL lets the child shut down cleanly (Redis
    flushes its append-only file, a worker hands back its chunk).
    """
    if not sys.platform.startswith("linux"):
        return None
    if threading.current_thread() is not threading.main_thread():
        return None
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    parent = os.getpid()

    def preexec() -> None:
        prctl(_PR_SET_PDEATHSIG, ctypes.c_ulong(signal.SIGTERM))
        # The parent may have died before prctl ran; then no signal would ever come.
        if os.getppid() != parent:
            os._exit(1)

    return preexec
