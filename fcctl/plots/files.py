"""Writing figures: one place for formats, resolution and errors."""

from __future__ import annotations

import os
import pickle
import signal
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager, suppress
from contextvars import ContextVar
from pathlib import Path
from typing import Any, NoReturn

from fcctl.errors import ConfigError
from fcctl.files import replacing

FORMATS = ("png", "pdf")
PNG_DPI = 150
#: Margin around everything drawn [in] (savefig's ``pad_inches`` of ``bbox_inches="tight"``).
PAD_INCHES = 0.05

_listener: ContextVar[Callable[[Path], None] | None] = ContextVar("fcctl_figures", default=None)


@contextmanager
def on_figure_saved(listener: Callable[[Path], None]) -> Iterator[None]:
    """Within this block `listener(stem)` is called after each figure is written, e.g. for a
    progress display (the figure code itself knows nothing of it)."""
    token = _listener.set(listener)
    try:
        yield
    finally:
        _listener.reset(token)


def figure_files(stem: Path) -> list[Path]:
    """The files `save_figure` writes for `stem`, in `FORMATS` order."""
    return [stem.with_name(f"{stem.name}.{fmt}") for fmt in FORMATS]


def save_figures(figures: Sequence[tuple[Any, Path]], *, note: str | None = None) -> list[Path]:
    """`save_figure` for each (figure, stem), in two processes where the platform forks.

    Laying out and drawing a figure is most of what writing a run's figures costs, and it runs
    on one core: a forked child writes about half of them (by their number of axes, the cost
    that counts), this process the rest, with the same files and bytes as one after the
    other. The child inherits the figures, draws nothing on the screen, and reports an error
    back through a pipe (raised here as it was raised there). When this process is stopped
    (Ctrl-C, SIGTERM) or fails, it stops the child, which leaves, like this process, the files
    it finished and no half of one. Returns the files in the order of `figures`.

    Raises:
        ConfigError: a file cannot be written (the message names it).
    """
    if len(figures) < 2 or not hasattr(os, "fork"):
        return [path for figure, stem in figures for path in save_figure(figure, stem, note=note)]
    import matplotlib.backends.backend_pdf  # noqa: F401  (imported before the fork, once)

    mine, theirs = _halves(figures)
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: write its figures, report, never return into the caller
        os.close(read)
        _write_in_child(figures, theirs, note, write)
    os.close(write)
    written: dict[int, list[Path]] = {}
    try:
        for index in mine:
            figure, stem = figures[index]
            written[index] = save_figure(figure, stem, note=note)
    except BaseException:
        with suppress(ProcessLookupError):
            os.kill(pid, signal.SIGTERM)
        raise
    finally:
        with os.fdopen(read, "rb") as stream:
            report = stream.read()
        os.waitpid(pid, 0)
    outcome: tuple[str, Any] = (
        pickle.loads(report) if report else ("error", RuntimeError("the figure writer died"))
    )
    kind, detail = outcome
    if kind == "signal":  # what stopped the child stops this process, as if sent to it
        signal.raise_signal(int(detail))
    if kind == "error":
        raise detail
    for index in theirs:
        figure, stem = figures[index]
        written[index] = figure_files(stem)
        if (listener := _listener.get()) is not None:
            listener(stem)
    return [path for index in range(len(figures)) for path in written[index]]


class _ChildStopped(BaseException):
    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _child_stop(signum: int, _frame: object) -> None:
    raise _ChildStopped(signum)


def _write_in_child(
    figures: Sequence[tuple[Any, Path]], indices: Sequence[int], note: str | None, report: int
) -> NoReturn:
    """The forked writer: its figures, then ("done" | "signal" | "error", detail) pickled into
    the pipe `report`; exits without running anything of its parent's beyond this."""
    outcome: tuple[str, Any] = ("done", None)
    try:
        for signum in (signal.SIGINT, signal.SIGTERM):  # a signal ends the write cleanly
            signal.signal(signum, _child_stop)
        for index in indices:
            figure, stem = figures[index]
            save_figure(figure, stem, note=note, notify=False)
    except _ChildStopped as stopped:
        outcome = ("signal", stopped.signum)
    except BaseException as exc:  # every outcome goes back to the parent
        outcome = ("error", exc)
    try:
        data = pickle.dumps(outcome)
    except Exception:
        data = pickle.dumps(("error", RuntimeError(repr(outcome[1]))))
    try:
        os.write(report, data)
    finally:
        os._exit(0)


def _halves(figures: Sequence[tuple[Any, Path]]) -> tuple[list[int], list[int]]:
    """Indices of `figures` split in two of about the same cost (axes), greedily."""
    cost = [max(1, len(figure.axes)) for figure, _ in figures]
    halves: tuple[list[int], list[int]] = ([], [])
    load = [0, 0]
    for index in sorted(range(len(figures)), key=lambda i: -cost[i]):
        side = 0 if load[0] <= load[1] else 1
        halves[side].append(index)
        load[side] += cost[index]
    return sorted(halves[0]), sorted(halves[1])


def save_figure(
    figure: Any, stem: Path, *, note: str | None = None, notify: bool = True
) -> list[Path]:
    """Write `figure` as `stem.png` and `stem.pdf`; returns the files, PNG first.

    Each file is written next to its place and renamed into it, so that a figure whose
    writing is stopped (Ctrl-C, a full disk) leaves the previous file or none, never half of
    one. The PDF carries no creation date, so the same logs give the same file. A `note` (what
    the figure lacks, e.g. an incomplete run) goes into the files' metadata too: the PNG's
    Description, the PDF's Subject.

    The figure is laid out once, for both files (`laid_out`), instead of twice per file: the
    PNG is pixel for pixel the one ``savefig(bbox_inches="tight")`` writes, the PDF the same
    vector drawing with its axes within 0.6 pt of where the PDF renderer's own layout puts
    them (tests/plots/test_saving.py).

    Args:
        notify: tell the `on_figure_saved` listener (a forked writer leaves that to its
            parent).

    Raises:
        ConfigError: a file cannot be written (the message names it).
    """
    written = []
    with laid_out(figure) as bbox:
        for fmt, path in zip(FORMATS, figure_files(stem), strict=True):
            try:
                with replacing(path) as tmp:  # a figure stopped mid-write leaves no half a file
                    figure.savefig(
                        tmp,
                        format=fmt,
                        dpi=PNG_DPI,
                        bbox_inches=bbox,
                        metadata=_metadata(fmt, note),
                    )
            except OSError as exc:
                raise ConfigError.single(str(path), f"cannot write the figure: {exc}") from None
            written.append(path)
    if notify and (listener := _listener.get()) is not None:
        listener(stem)
    return written


@contextmanager
def laid_out(figure: Any) -> Iterator[Any]:
    """Within this block `figure` is laid out for `PNG_DPI` and its layout engine is off; yields
    the area to save [in]: everything drawn, with `PAD_INCHES` around it.

    matplotlib's savefig with ``bbox_inches="tight"`` draws a figure twice per file (once to
    run its layout engine, constrained layout, and to measure what is drawn, once to write
    it), each draw recomputing every text's extent. Here the layout runs once, with the
    renderer of the PNG, and each file is drawn once with the layout kept. The figure's dpi
    and layout engine are restored afterwards.
    """
    engine, dpi = figure.get_layout_engine(), figure.dpi
    figure.set_dpi(PNG_DPI)
    try:
        figure.draw_without_rendering()  # the layout engine runs here, at the PNG's dpi
        figure.set_layout_engine(None)  # so that savefig neither redraws nor lays out again
        yield figure.get_tightbbox(figure.canvas.get_renderer()).padded(PAD_INCHES)
    finally:
        figure.set_layout_engine(engine)
        figure.set_dpi(dpi)


def _metadata(fmt: str, note: str | None) -> dict[str, Any] | None:
    if fmt == "pdf":
        return {"CreationDate": None, **({"Subject": note} if note else {})}
    return {"Description": note} if note else None
