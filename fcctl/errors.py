"""Exceptions raised by the fcctl library.

The library never prints and never exits; `fcctl.cli` maps these to messages and exit codes
(2 for bad input, 1 for a failed run), as rosbags' CLI maps its converter errors.
"""

from __future__ import annotations

import unicodedata
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


def escaped(text: str) -> str:
    """`text` with its control characters (NUL, newline, escape, ...) written as escapes
    (`\\x1b`): what a message quotes from a file or a command line cannot drive the terminal
    it is printed on."""
    return "".join(
        (ch.encode("unicode_escape").decode() if unicodedata.category(ch) == "Cc" else ch)
        for ch in text
    )


@dataclass(frozen=True)
class Location:
    """Where a value came from: a YAML file position (1-based) or a command-line override."""

    source: str
    line: int | None = None
    column: int | None = None

    def __str__(self) -> str:
        if self.line is None:
            return self.source
        return f"{self.source}:{self.line}:{self.column or 1}"


@dataclass(frozen=True)
class Problem:
    """One located problem in an input file."""

    location: Location
    path: str
    message: str

    def __str__(self) -> str:
        where = f"{self.path}: " if self.path else ""
        return escaped(f"{self.location}: {where}{self.message}")  # one line, printable


class FcctlError(Exception):
    """Base class of all errors fcctl raises on purpose."""


class ConfigError(FcctlError):
    """Bad input: a config or spec that cannot be loaded or validated (CLI exit code 2).

    Every problem carries `file:line:col` and the dotted path of the offending field.
    """

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    def __reduce__(self) -> tuple[type[ConfigError], tuple[list[Problem]]]:
        # Pickled with its problems (not its message), e.g. from a forked figure writer.
        return type(self), (self.problems,)

    @classmethod
    def single(
        cls,
        source: str,
        message: str,
        path: str = "",
        line: int | None = None,
        column: int | None = None,
    ) -> ConfigError:
        return cls([Problem(Location(source, line, column), path, message)])

    def moved(self, to: Mapping[str, Location]) -> ConfigError:
        """The same problems, those located at a source in `to` moved to its location there:
        a problem of an internal override (`--set controller.stage=4.2`) shown where the user
        gave the value (`--stage 4.2`, `stage='4.2'`, `overrides['tool.mass']`)."""
        return ConfigError(
            [
                Problem(to[p.location.source], p.path, p.message) if p.location.source in to else p
                for p in self.problems
            ]
        )


class SimulationError(FcctlError):
    """A run that failed: diverging integration, a non-finite state (CLI exit code 1).

    Attributes:
        time: simulation time [s] at which the failure was detected.
        quantity: name of the quantity that went out of bounds.
        run: the run up to the failure (an `fcctl.Run`) when `fcctl.simulate` raised it;
            None otherwise.
    """

    run: Any = None

    def __init__(self, message: str, *, time: float, quantity: str) -> None:
        self.time = time
        self.quantity = quantity
        super().__init__(f"t = {time:.4f} s: {quantity}: {message}")


class RunInterrupted(FcctlError):
    """A run stopped by SIGINT or SIGTERM before it finished (CLI exit code 1).

    Attributes:
        signal_name: the signal that stopped it.
        time: simulation time [s] at which it stopped, if a stage had started.
        run: what ran up to the signal (an `fcctl.Run`, or the results of a sweep or
            comparison) when fcctl's Python API raised it; None otherwise.
    """

    run: Any = None

    def __init__(self, signal_name: str, time: float | None = None) -> None:
        self.signal_name = signal_name
        self.time = time
        at = f" at t = {time:.4f} s" if time is not None else ""
        super().__init__(f"interrupted by {signal_name}{at}")
