"""The exception of the log writer and reader."""

from __future__ import annotations

from fcctl.errors import FcctlError


class LogError(FcctlError):
    """A log that cannot be written or read: bad record, existing target, unreadable bag."""
