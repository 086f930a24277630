"""Turn SIGINT and SIGTERM into a flag the run loop polls, so a stopped run ends cleanly.

Without this, Ctrl-C raises KeyboardInterrupt wherever the interpreter happens to be (inside
the log writer, say) and can leave a half-written log. With it, the loop stops at the next
interface cycle, the stage is marked interrupted and its log is written under a name that says
so.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from types import FrameType


class StopFlag:
    """Set by a signal handler; `__call__` returns the signal's name once set."""

    def __init__(self) -> None:
        self.signal_name: str | None = None

    def __call__(self) -> str | None:
        return self.signal_name

    def set(self, signum: int, _frame: FrameType | None = None) -> None:
        self.signal_name = signal.Signals(signum).name


@contextmanager
def stop_on_signals() -> Iterator[StopFlag]:
    """Within the block, SIGINT and SIGTERM set the yielded flag instead of killing."""
    flag = StopFlag()
    if threading.current_thread() is not threading.main_thread():
        yield flag  # signal handlers can only be installed from the main thread
        return
    previous = {s: signal.signal(s, flag.set) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield flag
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
