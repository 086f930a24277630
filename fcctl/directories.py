"""The directories fcctl writes, told apart by the file that marks them, and their figures.

    DIR/sweep.yaml     a sweep (`fcctl sweep`): figures by `fcctl.sweeps.plot_sweep`
    DIR/compare.yaml   a comparison (`fcctl compare`): `fcctl.comparisons.plot_comparison`
    anything else      a run (`fcctl simulate`): `fcctl.plots.plot_run`

`check_output` is the one check of an output directory every command that writes one makes
before any work (`--out` of simulate, sweep, compare and design-sensor, DIR of init, the run
directory plot writes its figures into): a file, a place inside a file, a directory that
cannot be written or a read-only file system end the command with exit code 2 and one line,
and nothing is created. `recover_run` turns what a killed run left into logs that say so
(see below).

This sits above fcctl.sweeps and fcctl.comparisons (which read their directories and call the
figure code in fcctl.plots), so that fcctl.plots never imports either of them. The sweep and
comparison packages are imported only for their kind of directory, by name, so that a run
is plotted without them.
"""

from __future__ import annotations

import errno
import importlib
import os
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from fcctl.errors import ConfigError
from fcctl.experiment.names import CONFIG, SUMMARY
from fcctl.files import held, remove_stale_temporaries
from fcctl.status import COMPLETE, FAILED, INTERRUPTED, KILLED, RUNNING

if TYPE_CHECKING:
    from fcctl.logs.recovery import PartialLog

#: Longest file name (one path component) most file systems allow, in bytes (NAME_MAX).
NAME_MAX = 255

#: A directory holding this file is a sweep, not a run.
SWEEP_FILE = "sweep.yaml"
#: A directory holding this file is a comparison (`fcctl compare`).
COMPARE_FILE = "compare.yaml"

#: Per kind of directory: the file that marks it, what it is, and the module and function
#: that write its figures.
PLOTTERS = (
    (SWEEP_FILE, "sweep", "fcctl.sweeps", "plot_sweep"),
    (COMPARE_FILE, "comparison", "fcctl.comparisons", "plot_comparison"),
)


def plot_directory(
    path: Path,
    *,
    allow_incomplete: bool = True,
    on_incomplete: Callable[[tuple[str, ...]], None] | None = None,
) -> list[Path]:
    """Write the figures of a run, sweep or comparison directory; returns the files written.

    A run killed hard is recovered first (`recover_run`; not one still in progress). A run
    that is not complete (`fcctl.plots.RunLogs.incomplete`) is drawn as far as it goes, each
    figure saying what is missing, and `on_incomplete` is called with those notes; without
    `allow_incomplete` it is refused instead (`fcctl plot` without --allow-incomplete).

    Raises:
        ConfigError: see `fcctl.plots.plot_run`; for a sweep or comparison, also when its
            plots are not available in this installation.
        IncompleteRunError: a run that is not complete (without `allow_incomplete`), or
            one with no stage log at all; nothing is written.
        FcctlError: the sweep's or comparison's own errors (`fcctl.plots.sweep.PlotError`).
    """
    path = Path(path)
    for marker, kind, module, function in PLOTTERS:
        if (path / marker).is_file():
            return _plotter(path, marker, kind, module, function)(path)
    from fcctl.plots import write_run_figures
    from fcctl.plots.run import read_run, require_complete

    if is_run_directory(path) and not held(path):  # one in progress is drawn as it is
        recover_run(path)
    run = read_run(path)
    if not allow_incomplete:
        require_complete(run, "drawn", "draw")
    written = write_run_figures(run)
    if run.incomplete and on_incomplete is not None:
        on_incomplete(run.incomplete)
    return written


def is_run_directory(path: Path) -> bool:
    """Whether `path` looks like a run directory: a summary.json, and not a sweep's or a
    comparison's."""
    path = Path(path)
    return (path / SUMMARY).is_file() and not any((path / m).is_file() for m, *_ in PLOTTERS)


def _plotter(
    path: Path, marker: str, kind: str, module_name: str, function: str
) -> Callable[[Path], list[Path]]:
    """`module_name.function`, imported only for a directory of its kind."""
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise  # a broken dependency inside the package is a bug, not bad input
        module = None
    plotter = getattr(module, function, None)
    if plotter is None:
        raise ConfigError.single(
            str(path),
            f"is a {kind} directory ({marker}) but {kind} plots are not available in this "
            f"installation (no {module_name}.{function})",
        )
    return cast(Callable[[Path], list[Path]], plotter)


def check_output(
    path: Path,
    option: str = "--out",
    *,
    fresh: bool = False,
    overwrite: bool = False,
    busy_ok: bool = False,
) -> None:
    """Check that `path` can be written as a command's output directory, creating nothing.

    Each problem is refused here, before any work, as ``PATH: OPTION: what``: a path that is
    a file or lies inside one, a name longer than the file system allows, a directory (or the
    nearest existing one above a new `path`) on a read-only file system or in which no file
    can be created (tried with a probe file, removed at once: permission bits alone do not
    stop root), and a directory another fcctl process is writing (`fcctl.files.held`).

    Args:
        path: the output directory, existing or to be created.
        option: the command-line option or argument that named it, for the message.
        fresh: the command writes into an empty directory only: an existing non-empty one
            is refused unless `overwrite`.
        overwrite: the user asked to replace what is there.
        busy_ok: a directory another process is writing is acceptable (plot draws what is
            there).

    Raises:
        ConfigError: the first problem found.
    """
    path = Path(path)

    def refuse(message: str) -> ConfigError:
        return ConfigError.single(str(path), message, path=option)

    for part in path.parts:
        if part != "/" and len(os.fsencode(part)) > NAME_MAX:
            raise refuse(
                f"the name {part[:24]!r}... is {len(os.fsencode(part))} bytes long; file "
                f"systems allow at most {NAME_MAX} bytes per name"
            )
    if "\x00" in str(path):
        raise refuse("holds a null byte")
    existing = path
    while not _exists(existing, refuse) and existing.parent != existing:
        existing = existing.parent
    if not existing.is_dir():
        if existing == path:
            raise refuse("exists and is not a directory")
        raise refuse(f"lies inside {existing}, which is not a directory")
    if existing == path:
        if not busy_ok and held(path):
            raise refuse(
                "is being written by another fcctl process; wait for it to end or choose "
                f"another {option}"
            )
        if fresh and not overwrite and any(path.iterdir()):
            raise refuse(f"exists and is not empty; choose another {option} or pass --overwrite")
    _check_writable(existing, refuse)


def _exists(path: Path, refuse: Callable[[str], ConfigError]) -> bool:
    """Whether `path` exists (a dangling symbolic link counts); a place that cannot even be
    looked at (no search permission on the way) is refused."""
    try:
        os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        return False
    except OSError as exc:
        raise refuse(f"cannot be reached: {exc.strerror} ({path})") from None
    return True


def _check_writable(directory: Path, refuse: Callable[[str], ConfigError]) -> None:
    """Refuse a directory on a read-only file system or in which no file can be created."""
    where = "" if directory == Path(".") else f" ({directory})"
    try:
        read_only = bool(os.statvfs(directory).f_flag & os.ST_RDONLY)
    except OSError:
        read_only = False
    if read_only:
        raise refuse(f"is on a read-only file system{where}")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise refuse(f"cannot be written: no permission to create files in {directory}")
    try:
        fd, probe = tempfile.mkstemp(prefix=".fcctl-probe-", dir=directory)
    except OSError as exc:
        reason = "read-only file system" if exc.errno == errno.EROFS else exc.strerror
        raise refuse(
            f"cannot be written: no file can be created in {directory} ({reason})"
        ) from None
    os.close(fd)
    os.unlink(probe)


@dataclass(frozen=True)
class Recovery:
    """What `recover_run` found and did.

    Attributes:
        directory: the run directory.
        stage: the stage recorded as killed; None when there was nothing to recover.
        log: the recovered log ``<stage>.killed/``; None when nothing of the stage was
            left to recover (killed during its simulation: a stage is logged when it ends).
        messages: messages recovered into `log`.
        last_time: log time of the last recovered message [s].
        message: what was done (for a killed stage what summary.json now says about it:
            its ``message`` and the run's ``error``); empty when there was nothing to do.
    """

    directory: Path
    stage: str | None = None
    log: Path | None = None
    messages: int = 0
    last_time: float | None = None
    message: str = ""


def recover_run(run_dir: Path) -> Recovery:
    """Make a run whose process was killed hard say so, and keep what it logged.

    A run killed by SIGKILL (or out of memory, or a power loss) leaves summary.json saying
    ``running``, possibly a stage log half written (`fcctl.logs.recovery`) and temporary
    files. Here, once its process is gone: the half-written log, if any, becomes the bag
    ``<stage>.killed/`` (its whole chunks, `fcctl.logs.recovery.recover_bag`), the stage is
    recorded in summary.json as ``killed`` (its ``log``, ``simulated_time_s`` up to where the
    log goes, ``message``), the run's ``status`` becomes ``killed`` with that ``error``, and the
    temporary files are removed. A run that is complete, failed, interrupted, or recovered
    already is left as it is; so is one still being written.

    Raises:
        ConfigError: not a run directory, or a run another process is still writing.
        LogError: the half-written log cannot be read or its recovery cannot be written.
    """
    from fcctl.plots.run import read_summary

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        reason = "is not a directory" if run_dir.exists() else "no such run directory"
        raise ConfigError.single(str(run_dir), reason)
    for marker, kind, *_ in PLOTTERS:
        if (run_dir / marker).is_file():
            raise ConfigError.single(
                str(run_dir),
                f"is a {kind} directory ({marker}), not a run: run the same fcctl command "
                "again to finish it",
            )
    summary = read_summary(run_dir)
    if summary.get("status") != RUNNING:
        return Recovery(run_dir)
    from fcctl.experiment.run_dir import write_json  # the simulation's modules: only to recover
    from fcctl.logs.recovery import partial_logs  # the log writer's too

    if held(run_dir):
        raise ConfigError.single(
            str(run_dir),
            "is being written by a running fcctl process; recover it after that has ended",
        )
    listed = summary.setdefault("stages", {})
    planned = [s for s in summary.get("planned_stages") or [] if isinstance(s, str)]
    partials = partial_logs(run_dir)
    if planned and not partials and all(s in listed for s in planned):
        # Killed after its last stage was recorded, before the summary said so: complete.
        summary["status"] = COMPLETE
        write_json(run_dir / SUMMARY, summary)
        remove_stale_temporaries(run_dir)
        return Recovery(
            run_dir,
            message="killed after every stage was recorded: summary.json now says complete",
        )
    stage = _killed_stage(run_dir, planned, listed, partials)
    recovery = _recover_stage(run_dir, stage, partials)
    listed[stage] = {
        "status": KILLED,
        "message": recovery.message,
        "simulated_time_s": recovery.last_time,
        "log": recovery.log.name if recovery.log is not None else None,
    }
    summary["status"] = KILLED
    summary["error"] = recovery.message
    write_json(run_dir / SUMMARY, summary)
    for leftover in partials:  # recovered, or nothing in them was readable
        shutil.rmtree(leftover.staging, ignore_errors=True)
    remove_stale_temporaries(run_dir)
    return recovery


def _killed_stage(
    run_dir: Path, planned: list[str], listed: dict[str, Any], partials: list[PartialLog]
) -> str:
    """The stage the run was in when it was killed: the one whose log was being written,
    else the first planned stage the summary does not list, else (a run written before
    fcctl recorded its planned stages) its config's controller.stage."""
    if partials:
        return _stage_of(partials[0].name)
    stage = next((s for s in planned if s not in listed), None)
    if stage is None:
        stage = _config_value(run_dir, ("controller", "stage"))
    return str(stage) if stage is not None else "unknown"


def _stage_of(log_name: str) -> str:
    """The stage of a log name: ``4.4.failed`` → ``4.4`` (`run_dir.log_name`)."""
    for status in (FAILED, INTERRUPTED, KILLED):
        if log_name.endswith(f".{status}"):
            return log_name.removesuffix(f".{status}")
    return log_name


def _recover_stage(run_dir: Path, stage: str, partials: list[PartialLog]) -> Recovery:
    """Recover the killed stage's half-written log, if it left one, into <stage>.killed/."""
    from fcctl.logs.recovery import recover_bag

    partial = next((p for p in partials if _stage_of(p.name) == stage), None)
    if partial is None:
        for name in (stage, f"{stage}.{FAILED}", f"{stage}.{INTERRUPTED}"):
            if (run_dir / name / "metadata.yaml").is_file():
                # Killed between writing the stage's log and recording it: the log is whole.
                return Recovery(
                    run_dir,
                    stage,
                    run_dir / name,
                    message=f"stage {stage} killed after its log {name}/ was written, before "
                    "its metrics were recorded",
                )
    else:
        # A recovery killed before it recorded what it wrote starts again from the partial.
        shutil.rmtree(run_dir / f"{stage}.{KILLED}", ignore_errors=True)
        recovered = recover_bag(
            partial,
            run_dir,
            f"{stage}.{KILLED}",
            stage=stage,
            message="killed while its log was written; recovered from its whole chunks",
            plant_decimation=_config_value(run_dir, ("logging", "plant_decimation")),
        )
        if recovered.path is not None and recovered.last_time is not None:
            t = recovered.last_time
            return Recovery(
                run_dir,
                stage,
                recovered.path,
                recovered.count,
                t,
                f"stage {stage} killed while its log was written; the log is recovered up "
                f"to t = {t:.4f} s ({recovered.count} messages, {recovered.path.name}/)",
            )
    if partial is not None:
        return Recovery(
            run_dir,
            stage,
            message=f"stage {stage} killed while its log was written, before any part of it "
            "was whole: nothing of it to recover",
        )
    return Recovery(
        run_dir,
        stage,
        message=f"stage {stage} killed during its simulation; nothing of it was logged "
        "(a stage's log is written when the stage ends)",
    )


def _config_value(run_dir: Path, keys: tuple[str, ...]) -> Any:
    """A value of the run's resolved config.yaml, or None if it cannot be read."""
    from ruamel.yaml import YAML, YAMLError

    try:
        value: Any = YAML(typ="safe").load((run_dir / CONFIG).read_text(encoding="utf-8"))
        for key in keys:
            value = value[key]
    except (OSError, YAMLError, UnicodeDecodeError, KeyError, TypeError):
        return None
    return value
