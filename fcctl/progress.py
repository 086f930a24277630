"""Progress displays of the command line on stderr: runs of a sweep or comparison, the
simulated time of each stage, the figures written.

Presentation only: the library reports progress through callbacks (`run_sweep(on_progress=)`,
`simulate(on_progress=)`, `run_comparison(on_run=)`, `on_figure_saved`), and these displays
turn them into `rich` progress bars. Each is silent unless stderr is a terminal (or it is
enabled explicitly), so logs of scripts and CI never fill with bars.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Self

if TYPE_CHECKING:
    from fcctl.sweeps.run import SweepProgress


class Display:
    """A `rich` progress display on stderr with one bar per task; silent when not enabled."""

    def __init__(self, *, enabled: bool | None = None) -> None:
        self.enabled = sys.stderr.isatty() if enabled is None else enabled
        self._progress: Any = None

    def columns(self) -> tuple[Any, ...]:
        from rich.progress import BarColumn, TextColumn, TimeElapsedColumn

        return (
            TextColumn("{task.description}"),
            BarColumn(),
            TextColumn("{task.fields[done]}"),
            TextColumn("{task.fields[note]}"),
            TimeElapsedColumn(),
        )

    def __enter__(self) -> Self:
        if not self.enabled:
            return self
        from rich.console import Console
        from rich.progress import Progress

        self._progress = Progress(*self.columns(), console=Console(stderr=True))
        self._progress.start()
        return self

    def add(self, description: str, total: float | None = None) -> int | None:
        """A new bar; returns its task id (None when the display is silent)."""
        if self._progress is None:
            return None
        return int(self._progress.add_task(description, total=total, done="", note=""))

    def update(self, task: int | None, **fields: Any) -> None:
        if self._progress is not None and task is not None:
            self._progress.update(task, **fields)

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if self._progress is not None:
            self._progress.stop()


class StageProgress(Display):
    """`fcctl simulate`: per stage the simulated time of its duration and the rate (simulated
    seconds per wall-clock second); fed by `simulate(on_progress=...)`."""

    def __init__(self, *, enabled: bool | None = None) -> None:
        super().__init__(enabled=enabled)
        self._tasks: dict[str, tuple[int | None, float]] = {}

    def __call__(self, stage: str, simulated: float, duration: float) -> None:
        if self._progress is None:
            return
        if stage not in self._tasks:
            self._tasks[stage] = (self.add(f"stage {stage}", total=duration), time.monotonic())
        task, start = self._tasks[stage]
        wall = time.monotonic() - start
        rate = f"{simulated / wall:.1f}× real time" if wall > 0.0 and simulated > 0.0 else ""
        self.update(
            task, completed=simulated, done=f"{simulated:5.1f} / {duration:.1f} s", note=rate
        )


class CountProgress(Display):
    """A count of things done, of a total when known: `fcctl compare`'s runs, `fcctl plot`'s
    figures."""

    def __init__(self, title: str, total: int | None, unit: str, *, enabled: bool | None = None):
        super().__init__(enabled=enabled)
        self.title, self.total, self.unit = title, total, unit
        self.count = 0
        self._task: int | None = None

    def __enter__(self) -> Self:
        super().__enter__()
        self._task = self.add(self.title, total=self.total)
        return self

    def step(self, note: str = "") -> None:
        """One more done; `note` names it (the run, the figure)."""
        self.count += 1
        of = f" / {self.total}" if self.total is not None else ""
        self.update(
            self._task, completed=self.count, done=f"{self.count}{of} {self.unit}", note=note
        )

    def figure(self, stem: Path) -> None:
        """`on_figure_saved` listener."""
        self.step(stem.name)


class SweepBar(Display):
    """`fcctl sweep`: runs recorded of the total, rate, failures and the time left; fed by
    `run_sweep(on_progress=...)`."""

    def __init__(self, title: str, *, enabled: bool | None = None) -> None:
        super().__init__(enabled=enabled)
        self.title = title
        self._task: int | None = None

    def columns(self) -> tuple[Any, ...]:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        return (
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[done]}"),
            TextColumn("{task.fields[note]}"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
        )

    def __enter__(self) -> Self:
        super().__enter__()
        self._task = self.add(self.title)
        return self

    def __call__(self, state: SweepProgress) -> None:
        if self._progress is None or self._task is None:
            return
        speed = self._progress.tasks[0].speed  # runs/s over rich's recent window
        self.update(
            self._task,
            total=state.total,
            completed=state.recorded,
            done=f"{speed:.2f} runs/s" if speed else "",
            note=f"{state.failed} failed" if state.failed else "",
        )
