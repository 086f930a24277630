"""Writing figures: one place for formats, resolution and errors."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import Any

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


def save_figure(figure: Any, stem: Path, *, note: str | None = None) -> list[Path]:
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

    Raises:
        ConfigError: a file cannot be written (the message names it).
    """
    written = []
    with laid_out(figure) as bbox:
        for fmt in FORMATS:
            path = stem.with_name(f"{stem.name}.{fmt}")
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
    if (listener := _listener.get()) is not None:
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
