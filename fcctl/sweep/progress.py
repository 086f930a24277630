"""A progress bar for `fcctl sweep` on stderr: runs done, rate, failures and the time left.

Presentation only, used by the CLI; the library reports progress through a callback.
"""

from __future__ import annotations

import sys
from types import TracebackType
from typing import Any

from fcctl.sweep.run import SweepProgress


class ProgressBar:
    """`rich` progress bar fed by `run_sweep(on_progress=...)`; silent when not enabled."""

    def __init__(self, title: str, *, enabled: bool | None = None) -> None:
        self.title = title
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> ProgressBar:
        if not self.enabled:
            return self
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]}"),
            TextColumn("{task.fields[failed]}"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            transient=False,
        )
        self._progress.start()
        self._task = self._progress.add_task(self.title, total=None, rate="", failed="")
        return self

    def __call__(self, state: SweepProgress) -> None:
        if self._progress is None:
            return
        task = self._progress.tasks[0]
        speed = task.speed  # runs/s over rich's recent window, this invocation only
        self._progress.update(
            self._task,
            total=state.total,
            completed=state.recorded,
            rate=f"{speed:.2f} runs/s" if speed else "",
            failed=f"{state.failed} failed" if state.failed else "",
        )

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.stop()
