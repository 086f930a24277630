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

    Raises:
        ConfigError: a file cannot be written (the message names it).
    """
    written = []
    for fmt in FORMATS:
        path = stem.with_name(f"{stem.name}.{fmt}")
        try:
            with replacing(path) as tmp:  # a figure stopped mid-write leaves no half a file
                figure.savefig(
                    tmp,
                    format=fmt,
                    dpi=PNG_DPI,
                    bbox_inches="tight",
                    pad_inches=0.05,
                    metadata=_metadata(fmt, note),
                )
        except OSError as exc:
            raise ConfigError.single(str(path), f"cannot write the figure: {exc}") from None
        written.append(path)
    if (listener := _listener.get()) is not None:
        listener(stem)
    return written


def _metadata(fmt: str, note: str | None) -> dict[str, Any] | None:
    if fmt == "pdf":
        return {"CreationDate": None, **({"Subject": note} if note else {})}
    return {"Description": note} if note else None
