"""Writing figures: one place for formats, resolution and errors."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fcctl.errors import ConfigError

FORMATS = ("png", "pdf")
PNG_DPI = 150


def save_figure(figure: Any, stem: Path) -> list[Path]:
    """Write `figure` as `stem.png` and `stem.pdf`; returns the files, PNG first.

    The PDF carries no creation date, so the same logs give the same file.

    Raises:
        ConfigError: a file cannot be written (the message names it).
    """
    written = []
    for fmt in FORMATS:
        path = stem.with_name(f"{stem.name}.{fmt}")
        try:
            figure.savefig(
                path,
                format=fmt,
                dpi=PNG_DPI,
                bbox_inches="tight",
                pad_inches=0.05,
                metadata={"CreationDate": None} if fmt == "pdf" else None,
            )
        except OSError as exc:
            raise ConfigError.single(str(path), f"cannot write the figure: {exc}") from None
        written.append(path)
    return written
