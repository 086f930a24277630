"""Command-line interface: parse, call one library function, map exceptions to exit codes.

Exit codes: 0 success, 2 bad input (with file:line:col for YAML), 1 failed or interrupted run.
Heavy modules (pinocchio, matplotlib, dask) are imported inside the commands that need
them, so that `fcctl --help` and `fcctl validate` answer quickly.

Every command takes -q/--quiet (errors only) and -v/--verbose (what it read and wrote, and
how long it took); simulate, validate, design-sensor, sweep and compare take --json: the
result as one JSON document on stdout, the human text on stderr. Progress displays go to
stderr, and only when it is a terminal.
"""

from __future__ import annotations

import contextlib
import sys
import warnings
from collections.abc import Callable
from enum import StrEnum
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn, TextIO, TypeVar

import typer

from fcctl.errors import ConfigError, FcctlError, RunInterrupted, SimulationError

if TYPE_CHECKING:
    from fcctl.config import LoadedExperiment
    from fcctl.config.models import ExperimentConfig
    from fcctl.logs.live import LiveServer

app = typer.Typer(
    name="fcctl",
    help="Explicit force control of position-controlled robots with a compliant sensor.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)

T = TypeVar("T")


class Output:
    """Where a command's text goes: results on stdout (stderr with --json, whose document
    owns stdout), notes on stderr, details only with --verbose, nothing but errors with
    --quiet."""

    def __init__(self, *, quiet: bool = False, verbose: bool = False, json: bool = False):
        if quiet and verbose:
            _fail(2, "error: give either --quiet or --verbose, not both")
        self.quiet, self.verbose, self.json = quiet, verbose, json

    def say(self, text: str, *, nl: bool = True) -> None:
        """The command's human-readable result."""
        if not self.quiet:
            typer.echo(text, err=self.json, nl=nl)

    def note(self, text: str) -> None:
        """What the command is doing (stderr)."""
        if not self.quiet:
            typer.echo(text, err=True)

    def detail(self, text: str) -> None:
        """Only with --verbose (stderr)."""
        if self.verbose:
            typer.echo(text, err=True)

    def document(self, data: Any) -> None:
        """With --json: the result as JSON on stdout."""
        if self.json:
            import json

            typer.echo(json.dumps(data, indent=2, allow_nan=False, default=str))

    @property
    def progress(self) -> bool | None:
        """Whether to show progress displays: never with --quiet, else when stderr is a
        terminal."""
        return False if self.quiet else None


#: The output of the command being run (one command per process; tests run them in turn).
_out = Output()


class StageChoice(StrEnum):
    """Values of `fcctl simulate --stage`."""

    none = "none"
    s42 = "4.2"
    s43 = "4.3"
    s44 = "4.4"
    all = "all"


def _print_version(value: bool) -> None:
    """`fcctl --version`: fcctl's version, the plant engine in use and why, Pinocchio's and
    numpy's versions."""
    if not value:
        return
    import numpy
    import pinocchio

    from fcctl import __version__
    from fcctl.compiled import engine_status

    engine, reason = engine_status()
    typer.echo(f"fcctl {__version__}")
    typer.echo(f"plant engine: {engine} ({reason})")
    typer.echo(f"pinocchio {pinocchio.__version__}, numpy {numpy.__version__}")
    raise typer.Exit()


def _show_kernel_warnings_plainly() -> None:
    """The library warns (once per process) when it runs the Python plant for want of the
    compiled kernels; on the command line that is one line on stderr, not a warning's
    file:line report."""
    show = warnings.showwarning

    def plain(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: TextIO | None = None,
        line: str | None = None,
    ) -> None:
        if category.__name__ == "KernelsMissingWarning":  # fcctl.compiled, not imported here
            typer.echo(f"warning: {message}", err=True)
        else:
            show(message, category, filename, lineno, file, line)

    warnings.showwarning = plain


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            callback=_print_version,
            is_eager=True,
            help="Print fcctl's version, the plant engine in use and the libraries' versions.",
        ),
    ] = False,
) -> None:
    """Explicit force control of position-controlled robots with a compliant sensor."""
    _show_kernel_warnings_plainly()


QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="Print nothing but errors (no progress display).")
]
VerboseOption = Annotated[
    bool, typer.Option("--verbose", "-v", help="Also print what was read and written, and times.")
]
JsonOption = Annotated[
    bool,
    typer.Option(
        "--json", help="Print the result as JSON on stdout (the human text goes to stderr)."
    ),
]


def _output(quiet: bool, verbose: bool, json: bool = False) -> Output:
    """The command's output settings, also used by `guarded` for its error document."""
    global _out
    _out = Output(quiet=quiet, verbose=verbose, json=json)
    return _out


SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override a config field, e.g. --set controller.stage=4.2 (repeatable; YAML values).",
        metavar="PATH=VALUE",
    ),
]
#: --workers of the commands that run many runs (sweep, compare).
WorkersOption = Annotated[
    int | None, typer.Option(min=1, help="Local worker processes; default: all cores.")
]
#: --overwrite of the commands that write a directory (simulate, sweep, compare).
OverwriteOption = Annotated[
    bool,
    typer.Option(
        "--overwrite", help="Replace the contents of an existing --out (a sweep starts again)."
    ),
]


def _exit(code: int, message: str) -> NoReturn:
    """End the command with `message` on stderr; with --json the result document, if any,
    has been printed already."""
    typer.echo(message, err=True)
    raise typer.Exit(code)


def _fail(code: int, message: str, problems: list[str] | None = None) -> NoReturn:
    """End the command with an error: the message, and with --json the error document."""
    _out.document({"status": "error", "exit_code": code, "errors": problems or [message]})
    _exit(code, message)


def guarded(action: Callable[[], T]) -> T:
    """Run `action`, turning fcctl's exceptions into messages and exit codes (and, with
    --json, an error document on stdout)."""
    try:
        return action()
    except ConfigError as exc:
        problems = [str(p) for p in exc.problems]
        _fail(2, "\n".join(f"error: {p}" for p in problems), problems)
    except (SimulationError, RunInterrupted) as exc:
        _fail(1, f"run failed: {exc}", [str(exc)])
    except FcctlError as exc:
        _fail(1, f"error: {exc}", [str(exc)])


def _check_out(path: Path, option: str = "--out", **kwargs: bool) -> None:
    """Refuse an output directory that cannot be written (exit 2, one line), before any work:
    `fcctl.directories.check_output`, the one check every command that writes makes."""
    from fcctl.directories import check_output

    guarded(lambda: check_output(path, option, **kwargs))


@app.command()
def validate(
    config: Annotated[
        Path | None,
        typer.Argument(help="Experiment YAML; default: the paper's point-surface experiment."),
    ] = None,
    set_: SetOption = None,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Validate an experiment config and print it fully resolved (every default written out).

    CONFIG is a file, or a shipped config by name from any directory (`fcctl configs` lists
    them): configs/paper/form_fit.yaml, paper/form_fit or form_fit.
    """
    from fcctl.config import load_experiment, resolved_yaml

    out = _output(quiet, verbose, json)
    loaded = guarded(lambda: load_experiment(config, set_ or []))
    out.detail(f"read {loaded.source}")
    out.say(resolved_yaml(loaded.config), nl=False)
    out.document(
        {
            "status": "valid",
            "source": loaded.source,
            "config": loaded.config.model_dump(mode="json"),
        }
    )


def _load_stage(
    config: Path | None, overrides: list[str], stage: str, label: str
) -> LoadedExperiment:
    """The experiment with `controller.stage = stage`; problems of the stage are located at
    the command-line option that set it (`label`), not at an internal override."""
    from fcctl.config import load_experiment
    from fcctl.errors import Location

    override = f"controller.stage={stage}"
    try:
        return load_experiment(config, [*overrides, override])
    except ConfigError as exc:
        raise exc.moved({f"--set {override}": Location(label)}) from None


def _default_out(name: str) -> Path:
    import time

    return Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"


@app.command()
def simulate(
    config: Annotated[
        Path | None,
        typer.Argument(
            help="Experiment YAML; default: the paper's point-surface experiment "
            "(Fig. 9/10), shipped inside the package."
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Run directory; default runs/NAME-TIME.")
    ] = None,
    set_: SetOption = None,
    stage: Annotated[
        StageChoice | None,
        typer.Option(
            help="Compensation stage (paper §4.2-§4.4), or all: the four stages in one run "
            "directory; default: the config's controller.stage."
        ),
    ] = None,
    overwrite: OverwriteOption = False,
    plot: Annotated[
        bool,
        typer.Option(
            "--plot",
            help="At the end, write the paper-style figures into the run directory, as "
            "`fcctl plot` does (also after a failed stage: what was logged).",
        ),
    ] = False,
    live: Annotated[
        bool,
        typer.Option(
            "--live",
            help="Also serve the run while it runs on a Foxglove WebSocket server (the log's "
            "topics and messages, paced to real time x --speed); see docs/live.md.",
        ),
    ] = False,
    speed: Annotated[
        float | None,
        typer.Option(
            "--speed",
            help="With --live: simulated seconds per real second (> 0); default 1.",
            metavar="X",
        ),
    ] = None,
    live_address: Annotated[
        str | None,
        typer.Option(
            "--live-address",
            help="With --live: where to serve, HOST:PORT; default 127.0.0.1:8765 "
            "(port 0: any free port).",
            metavar="HOST:PORT",
        ),
    ] = None,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Simulate an experiment: closed loop, MCAP logs and summary.json in the run directory.

    CONFIG is a file, or a shipped config by name from any directory (`fcctl configs` lists
    them), e.g. configs/paper/form_fit.yaml or examples/full_contact.
    """
    from fcctl.config import STAGES, load_experiment
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.experiment.report import stage_lines
    from fcctl.experiment.run_dir import simulate as run
    from fcctl.progress import StageProgress

    out_ = _output(quiet, verbose, json)
    _check_live_options(live, speed, live_address)
    overrides = list(set_ or [])
    if stage is None:
        loaded = guarded(lambda: load_experiment(config, overrides))
    elif stage is StageChoice.all:  # every stage must be possible with this sensor
        for name in STAGES:
            loaded = guarded(partial(_load_stage, config, overrides, name, f"--stage all ({name})"))
        loaded = guarded(lambda: load_experiment(config, overrides))
    else:
        loaded = guarded(partial(_load_stage, config, overrides, stage.value, f"--stage {stage}"))
    stages = list(STAGES) if stage is StageChoice.all else [loaded.config.controller.stage]
    target = out if out is not None else _default_out(loaded.config.name)
    _check_out(target, fresh=True, overwrite=overwrite)
    out_.detail(f"read {loaded.source}; stages {', '.join(stages)}; writing {target}")
    with contextlib.ExitStack() as stack:
        server = _live_server(stack, live, live_address, loaded.config, out_)
        flag = stack.enter_context(stop_on_signals())
        progress = stack.enter_context(StageProgress(enabled=out_.progress))
        observe = None
        if server is not None:
            from fcctl.experiment.live import LiveRun

            observe = LiveRun(server, 1.0 if speed is None else speed, stages, flag)
        result = guarded(
            lambda: run(
                loaded,
                target,
                stages,
                should_stop=flag,
                overwrite=overwrite,
                on_progress=progress,
                observe=observe,
            )
        )
    for name, metrics in result.summary["stages"].items():
        out_.say("\n".join(stage_lines(name, metrics)))
        timing = metrics.get("timing", {})
        out_.detail(
            f"stage {name}: {timing.get('wall_s', 0.0):.2f} s wall clock, controller cycle "
            f"{timing.get('controller_cycle_median_us') or 0.0:.1f} µs (median)"
        )
    out_.say(f"run directory: {result.directory}  (status: {result.summary['status']})")
    figures: list[Path] = []
    if plot:
        if result.error is None:
            figures = _plot(result.directory, out_)
        else:  # plot what was logged; the failed run decides the exit code
            with contextlib.suppress(typer.Exit):
                figures = _plot(result.directory, out_, allow_incomplete=True)
    out_.document(_directory_document(result.summary, result.directory, figures))
    if result.error is not None:
        _exit(1, f"run failed: {result.error}")


def _check_live_options(live: bool, speed: float | None, address: str | None) -> None:
    """Refuse --speed and --live-address without --live, and bad values of them (exit 2,
    before any work)."""
    from fcctl.errors import ConfigError

    def check() -> None:
        for option, value in (("--speed", speed), ("--live-address", address)):
            if value is not None and not live:
                raise ConfigError.single(
                    str(value), "is for --live only; add --live or leave it out", path=option
                )
        if live:
            from fcctl.logs.live import check_speed, parse_address

            if speed is not None:
                check_speed(speed)
            if address is not None:
                parse_address(address)

    guarded(check)


def _live_server(
    stack: contextlib.ExitStack,
    live: bool,
    address: str | None,
    config: ExperimentConfig,
    out: Output,
) -> LiveServer | None:
    """With --live: the started Foxglove WebSocket server (stopped when `stack` closes), its
    address said on stderr; a port in use ends the command (exit 2) before anything is
    written."""
    if not live:
        return None
    from fcctl.config.record import record_groups
    from fcctl.logs.live import DEFAULT_HOST, DEFAULT_PORT, LiveServer, log_topics, parse_address

    host, port = parse_address(address) if address is not None else (DEFAULT_HOST, DEFAULT_PORT)
    topics = log_topics(record_groups(config))
    server = guarded(lambda: LiveServer(host, port, f"fcctl {config.name}", topics))
    stack.callback(server.close)
    out.note(f"live: {server.url} (open it in Foxglove: Open connection → Foxglove WebSocket)")
    return server


def _directory_document(summary: dict[str, Any], directory: Path, figures: list[Path]) -> dict:
    """--json of a command that wrote a directory: its summary.json, where, and the figures."""
    return {**summary, "directory": str(directory), "figures": [str(f) for f in figures]}


def _plot(directory: Path, out: Output, *, allow_incomplete: bool = False) -> list[Path]:
    """Write the figures of a directory (`fcctl plot`); a run killed hard is recovered first,
    and one that is not complete is refused (exit 1) unless `allow_incomplete`, which draws it
    with a note in each figure and on stderr."""
    from fcctl.directories import plot_directory
    from fcctl.plots.files import on_figure_saved
    from fcctl.progress import CountProgress

    notes: list[str] = []
    if directory.is_dir():  # the figures are written into it (else: plot says what it is)
        _check_out(directory, "RUN", busy_ok=True)
        _recover(directory, out)
    with (
        CountProgress(f"plot {directory.name}", None, "figures", enabled=out.progress) as bar,
        on_figure_saved(bar.figure),
    ):
        written = guarded(
            lambda: plot_directory(
                directory, allow_incomplete=allow_incomplete, on_incomplete=notes.extend
            )
        )
    out.say("\n".join(f"wrote {path}" for path in written))
    if notes:
        out.note(f"note: {directory}: incomplete run: {'; '.join(notes)}")
    return written


def _recover(directory: Path, out: Output) -> None:
    """Recover a run directory whose process was killed hard (`fcctl recover`), saying so."""
    from fcctl.directories import is_run_directory, recover_run
    from fcctl.files import held

    if not is_run_directory(directory) or held(directory):
        return  # nothing to recover (plot says what the directory is, or that it is running)
    recovery = guarded(lambda: recover_run(directory))
    if recovery.message:
        out.note(f"recovered {directory}: {recovery.message}")


@app.command("plot")
def plot_command(
    run_dir: Annotated[
        Path,
        typer.Argument(
            help="Run directory written by `fcctl simulate` (or a sweep or comparison directory).",
        ),
    ],
    allow_incomplete: Annotated[
        bool,
        typer.Option(
            "--allow-incomplete",
            help="Draw a run that is not complete (a stage failed, interrupted, killed or not "
            "run): what is there, with a note in each figure. Without it such a run exits 1.",
        ),
    ] = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Write the paper-style figures of a run from its logs alone, as PNG and PDF.

    fig09_x, fig10_beta (point_surface) or fig11_x, fig12_beta (form_fit), else NAME_x, NAME_beta.

    Plus a figure of δ and the contact force: fig09_10_, fig11_12_ or NAME_delta_force.

    A run whose process was killed hard is recovered first, as `fcctl recover` does. A run
    that is not complete names its missing or unfinished stages and exits 1, unless
    --allow-incomplete.
    """
    _plot(run_dir, _output(quiet, verbose), allow_incomplete=allow_incomplete)


@app.command("recover")
def recover_command(
    run_dir: Annotated[
        Path, typer.Argument(help="Run directory whose `fcctl simulate` was killed hard.")
    ],
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Recover a run whose process was killed hard (SIGKILL, out of memory, power loss).

    The stage it was in is recorded in summary.json as killed, with the run; a stage log it
    was writing becomes RUN/<stage>.killed/ (a rosbag2 directory of every message up to the
    last whole chunk). A run that completed, failed or was interrupted is left as it is.
    `fcctl plot` does the same on its own first.
    """
    from fcctl.directories import recover_run

    out = _output(quiet, verbose)
    if run_dir.is_dir():
        _check_out(run_dir, "RUN")
    recovery = guarded(lambda: recover_run(run_dir))
    out.say(f"{run_dir}: {recovery.message or 'nothing to recover (its process was not killed)'}")


@app.command("animate")
def animate_command(
    run_dir: Annotated[Path, typer.Argument(help="Run directory written by `fcctl simulate`.")],
    out: Annotated[
        Path, typer.Option("--out", "-o", help="The animation: a .gif, or a .mp4 (needs ffmpeg).")
    ],
    stage: Annotated[
        str | None,
        typer.Option(
            help="The stage to animate (none, 4.2, 4.3, 4.4); default: the last complete one."
        ),
    ] = None,
    fps: Annotated[float, typer.Option(help="Frames per second (at most 120).")] = 15.0,
    exaggerate: Annotated[
        float, typer.Option(help="Factor K of the sensor deflection shown by the tool copy.")
    ] = 100.0,
    allow_incomplete: Annotated[
        bool,
        typer.Option(
            "--allow-incomplete",
            help="Animate a stage of a run that is not complete (a stage failed, interrupted, "
            "killed or not run). Without it such a run exits 1, as with `fcctl plot`.",
        ),
    ] = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Write a 3D animation of one stage of a run from its log: the arm, the tool, a copy of
    the tool turned by K times the sensor deflection, the contact force, the surface, with the
    time and δ in a corner (docs/animate.md).
    """
    import time

    from fcctl.plots.animate import animate_run

    output = _output(quiet, verbose)
    _check_animation_out(out)
    start = time.perf_counter()
    animation = guarded(
        lambda: animate_run(
            run_dir,
            out,
            stage=stage,
            fps=fps,
            factor=exaggerate,
            allow_incomplete=allow_incomplete,
        )
    )
    width, height = animation.size
    output.say(
        f"wrote {animation.path} (stage {animation.stage}, {animation.frames} frames, "
        f"{width} x {height})"
    )
    output.detail(f"animated in {time.perf_counter() - start:.2f} s")
    if animation.incomplete:
        output.note(f"note: {run_dir}: incomplete run: {'; '.join(animation.incomplete)}")


def _check_animation_out(out: Path) -> None:
    """Refuse an --out that cannot become the animation file (exit 2, one line), before any
    work: a directory, an unknown suffix, an MP4 without encoder, or a place where no file can
    be written (`fcctl.directories.check_output` on the file's directory)."""
    import os

    from fcctl.plots.animate import check_encoder

    if os.path.isdir(out):  # os.path: False for a name too long to look up (refused below)
        _fail(2, f"error: {out}: --out: is a directory; name a .gif or .mp4 file")
    guarded(lambda: check_encoder(out))
    _check_out(out.parent if os.path.lexists(out) else out, "--out", busy_ok=True)


@app.command("design-sensor")
def design_sensor(
    spec: Annotated[
        Path,
        typer.Argument(
            help="Design spec (YAML), e.g. configs/sensors/large_scale_2x3.yaml (shipped "
            "configs by name from any directory)."
        ),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            "-o",
            help="Output directory: sensor.yaml (use as `sensor: {design: ...}`) and layout.png.",
        ),
    ],
    overwrite: Annotated[
        bool,
        typer.Option(
            "--overwrite",
            help="Write into a non-empty --out, replacing a previous design's files there.",
        ),
    ] = False,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Design a large compliant sensor from measurement units and external springs (paper §5)."""
    from fcctl.plots.sensor import write_layout_figure
    from fcctl.sensor_design import write_sensor_design
    from fcctl.sensor_design.files import sensor_file_data

    output = _output(quiet, verbose, json)
    _check_out(out, fresh=True, overwrite=overwrite)
    written = guarded(lambda: write_sensor_design(spec, out))
    figure_file = guarded(lambda: write_layout_figure(written.design, out))
    output.say(written.table)
    output.say(f"\nwrote {written.sensor_file} and {figure_file}")
    output.document(
        {
            "status": "designed",
            "sensor_file": str(written.sensor_file),
            "figure": str(figure_file),
            "design": sensor_file_data(written.design),
        }
    )


@app.command()
def bench(
    runs: Annotated[int, typer.Option(min=1, help="Repetitions; medians are reported.")] = 5,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Benchmark the 12 s point-surface experiment: simulation, logs, controller cycle."""
    from fcctl.bench import run_benchmarks

    out = _output(quiet, verbose)
    result = guarded(lambda: run_benchmarks(runs))
    out.say("\n".join(result.lines()))


@app.command()
def sweep(
    spec: Annotated[
        Path, typer.Argument(help="Sweep spec (YAML), e.g. configs/sweeps/drift_vs_friction.yaml.")
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            "-o",
            help="Sweep directory. Run the same command again to finish an interrupted sweep: "
            "only runs not yet recorded are done.",
        ),
    ],
    workers: WorkersOption = None,
    scheduler: Annotated[
        str | None,
        typer.Option(
            help="Run on an existing Dask cluster instead, e.g. tcp://HOST:8786 (its scheduler)."
        ),
    ] = None,
    scheduler_timeout: Annotated[
        float | None,
        typer.Option(
            min=0.1,
            max=600.0,
            help="Seconds to reach the --scheduler before giving up (exit 2); default 2.",
        ),
    ] = None,
    set_: SetOption = None,
    retry_failed: Annotated[
        bool,
        typer.Option(
            "--retry-failed",
            help="Run the runs recorded as failed (in the simulation) again.",
        ),
    ] = False,
    overwrite: OverwriteOption = False,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Run a parameter study: every run of a sweep spec, results in DIR/results.csv and .parquet.

    Exit code 0 when every run is recorded (failed runs are results too, listed at the end),
    1 when the sweep was interrupted (a signal, a lost Dask scheduler or worker: its runs stay
    pending for the same command to finish), 2 on a bad spec, directory or scheduler address.
    """
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.progress import SweepBar
    from fcctl.sweeps import DaskExecutor, Executor, LocalExecutor, load_sweep, run_sweep

    output = _output(quiet, verbose, json)
    if workers is not None and scheduler is not None:
        _fail(2, "error: give either --workers (local processes) or --scheduler (Dask), not both")
    executor: Executor = (
        LocalExecutor(workers)
        if scheduler is None
        else DaskExecutor(scheduler)
        if scheduler_timeout is None
        else DaskExecutor(scheduler, timeout=scheduler_timeout)
    )
    if scheduler is not None:
        _quiet_dask_logging(verbose)
        _connect(executor)  # first: a bad address is known within the timeout
    try:
        loaded = guarded(lambda: load_sweep(spec, set_ or []))
        _check_out(out)  # a non-empty one may hold this sweep, to resume
        output.note(f"sweep {loaded.spec.name}: {len(loaded.runs)} runs on {executor.description}")
        with (
            stop_on_signals() as flag,
            SweepBar(loaded.spec.name, enabled=output.progress) as bar,
        ):
            result = guarded(
                lambda: run_sweep(
                    loaded,
                    out,
                    executor=executor,
                    should_stop=flag,
                    on_progress=bar,
                    overwrite=overwrite,
                    retry_failed=retry_failed,
                )
            )
    finally:
        executor.close()
    if retry_failed and not result.retried:
        output.note("--retry-failed: no run was recorded as failed; nothing to retry")
    if result.skipped:
        output.say(f"{result.skipped} of {result.total} runs were already recorded")
    output.say(
        f"ran {result.ran}: {result.complete} complete, {result.failed} failed, "
        f"{result.pending} pending of {result.total}"
    )
    for index, run_id, error in result.failures[:10]:
        output.say(f"  failed run {index} ({run_id}): {error}")
    if len(result.failures) > 10:
        output.say(f"  ... and {len(result.failures) - 10} more (see the status column)")
    output.say(f"results: {result.tables[0]}, {result.tables[1]}")
    output.document(
        {
            "status": "complete" if not result.pending else "interrupted",
            "name": loaded.spec.name,
            "directory": str(result.directory),
            "total": result.total,
            "skipped": result.skipped,
            "ran": result.ran,
            "complete": result.complete,
            "failed": result.failed,
            "pending": result.pending,
            "stopped_by": result.stopped_by,
            "interrupted_by": result.interrupted_by,
            "tables": [str(t) for t in result.tables],
            "failures": [
                {"index": index, "run_id": run_id, "error": error}
                for index, run_id, error in result.failures
            ],
        }
    )
    if result.pending:
        why = (
            f"sweep interrupted by {result.stopped_by}"
            if result.stopped_by
            else f"sweep interrupted: {result.lost}"
        )
        _exit(
            1,
            f"{why}; {result.pending} of {result.total} runs pending; "
            "run the same command again to finish them",
        )


def _connect(executor: Any) -> None:
    """Reach the Dask scheduler, or end the command: a bad address is bad input (exit 2)."""
    from fcctl.sweeps.cluster import SchedulerUnreachable

    try:
        executor.connect()
    except SchedulerUnreachable as exc:
        _fail(2, f"error: --scheduler {exc}", [f"--scheduler {exc}"])


def _quiet_dask_logging(verbose: bool) -> None:
    """distributed logs to stderr on its own (a lost connection is a page of tracebacks); the
    command says what happened in one line instead. With --verbose, its warnings stay."""
    import logging

    import distributed  # noqa: F401  (configures its loggers on import; set them after)

    level = logging.WARNING if verbose else logging.CRITICAL + 1
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] == "distributed"]
    for name in ["distributed", *names]:
        logging.getLogger(name).setLevel(level)


@app.command()
def compare(
    spec: Annotated[
        Path,
        typer.Argument(
            help="Comparison spec (YAML), e.g. configs/comparisons/interface_period.yaml."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", "-o", help="Comparison directory.")],
    workers: WorkersOption = None,
    set_: SetOption = None,
    overwrite: OverwriteOption = False,
    plot: Annotated[
        bool, typer.Option("--plot", help="Write the figures too, as `fcctl plot DIR` does.")
    ] = False,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Compare variants of an experiment (over one swept axis): table and contrasts.

    Writes DIR/summary.json (the table of the metrics and, per contrast, which variant is
    better for each metric and axis value), DIR/results.csv and, with keep: runs, every run's
    directory under DIR/runs/. Exit code 0 when every run completed, 1 when one failed or the
    comparison was interrupted (a signal, a lost worker process: its runs stay pending, and
    the same command runs only those), 2 on a bad spec or directory.
    """
    from fcctl.comparisons import load_comparison, run_comparison, table_text
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.progress import CountProgress

    output = _output(quiet, verbose, json)
    loaded = guarded(lambda: load_comparison(spec, tuple(set_ or [])))
    _check_out(out)  # a non-empty one may hold this comparison, to resume
    output.note(f"comparison {loaded.spec.name}: {len(loaded.runs)} runs")
    bar = CountProgress(
        f"comparison {loaded.spec.name}", len(loaded.runs), "runs", enabled=output.progress
    )

    def report(run: object, outcome: object) -> None:
        line = f"{getattr(run, 'slug', '')}: {getattr(outcome, 'status', '')}"
        bar.step(line)
        if not bar.enabled:  # the bar shows it; without one, a line per run
            output.note(f"  {line}")

    with stop_on_signals() as flag, bar:
        result = guarded(
            lambda: run_comparison(
                loaded,
                out,
                workers=workers,
                should_stop=flag,
                overwrite=overwrite,
                on_run=report,
            )
        )
    output.say(table_text(result.summary))
    for entry in result.summary["contrasts"]:
        count = entry["count"]
        output.say(
            f"contrast {entry['name']}: {entry['a']} better {count['a']}, "
            f"{entry['b']} better {count['b']}, ties {count['tie']} (metric × axis value)"
        )
    if result.skipped:
        output.say(f"{result.skipped} of {len(loaded.runs)} runs were already recorded")
    output.say(f"comparison directory: {result.directory}  (status: {result.summary['status']})")
    figures: list[Path] = []
    if plot and result.pending:
        output.note("no figures: runs are pending (run the same command again to finish them)")
    elif plot:
        with contextlib.suppress(typer.Exit):
            figures = _plot(result.directory, output)
    output.document(_directory_document(result.summary, result.directory, figures))
    if result.pending:
        why = (
            f"comparison interrupted by {result.stopped_by}"
            if result.stopped_by
            else f"comparison interrupted: {result.lost}"
        )
        _exit(
            1,
            f"{why}; {result.pending} of {len(loaded.runs)} runs pending; "
            "run the same command again to finish them",
        )
    if result.failed:
        _exit(1, f"{result.failed} run(s) failed (see the status column)")


class RobotProtocol(StrEnum):
    """Values of `fcctl robot-sim PROTOCOL`."""

    rsi = "rsi"
    egm = "egm"


#: Robot cycles [ms] each protocol's robot side runs at: RSI's IPO_FAST and IPO modes; EGM's
#: position guidance at 250 Hz (ABB allows multiples of 4 ms).
ROBOT_CYCLES = {RobotProtocol.rsi: (4.0, 12.0), RobotProtocol.egm: (4.0, 8.0, 12.0, 16.0)}


@app.command("robot-sim")
def robot_sim_command(
    protocol: Annotated[
        RobotProtocol,
        typer.Argument(help="rsi: KUKA RSI (XML over UDP); egm: ABB EGM (protobuf over UDP)."),
    ],
    config: Annotated[
        Path | None,
        typer.Argument(
            help="Experiment YAML (cell, task duration, drive: section); default: "
            "the paper's point-surface experiment."
        ),
    ] = None,
    send_to: Annotated[
        str,
        typer.Option(
            "--send-to", help="Where fcctl drive listens, HOST:PORT.", metavar="HOST:PORT"
        ),
    ] = "",
    cycle: Annotated[
        float | None,
        typer.Option(
            "--cycle",
            help="Robot cycle in ms: RSI 4 or 12, EGM 4, 8, 12 or 16; default 4.",
            metavar="MS",
        ),
    ] = None,
    max_missed: Annotated[
        int,
        typer.Option(
            "--max-missed",
            min=0,
            help="Answers that may be missing in a row; one more stops the robot (RSI's "
            "timeout). Default 10.",
            metavar="N",
        ),
    ] = 10,
    bind: Annotated[
        str,
        typer.Option(
            "--bind", help="Where to send from, HOST:PORT (0: any free port).", metavar="HOST:PORT"
        ),
    ] = "127.0.0.1:0",
    netft: Annotated[
        str | None,
        typer.Option(
            "--netft",
            help="Also be the sensor: serve its readings as an ATI Net F/T (RDT over UDP) "
            "there, HOST:PORT, with the calibration of drive.netft.",
            metavar="HOST:PORT",
        ),
    ] = None,
    set_: SetOption = None,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Be the robot: fcctl's simulated cell as the robot side of RSI or EGM, in real time.

    For software-in-the-loop tests of fcctl drive: every robot cycle it sends the simulated
    robot's state to --send-to, waits for the answer within the cycle, moves the arm to the
    correction's target with its own interpolation and servo, and holds on a missing answer;
    more than --max-missed missing in a row stop it, as RSI's timeout does. It runs for the
    config's task.duration, at real-time priority where the system allows it. Exit 0 when the
    robot ran the whole time, 1 when it stopped or failed.
    """
    from fcctl.addresses import parse_address
    from fcctl.config import load_experiment
    from fcctl.drivers.realtime import realtime_priority
    from fcctl.errors import ConfigError
    from fcctl.experiment.robot_sides import EgmRobotSide, NetFtSensorSide, RsiRobotSide
    from fcctl.experiment.robot_sim import MonotonicClock, RobotSimulator
    from fcctl.status import COMPLETE

    out = _output(quiet, verbose, json)
    if not send_to:
        _fail(2, "error: --send-to: give where fcctl drive listens, HOST:PORT")
    drive = guarded(lambda: parse_address(send_to, "--send-to", any_port=False))
    local = guarded(lambda: parse_address(bind, "--bind"))
    sensor_at = None if netft is None else guarded(lambda: parse_address(netft, "--netft"))
    milliseconds = 4.0 if cycle is None else cycle
    if milliseconds not in ROBOT_CYCLES[protocol]:
        allowed = " or ".join(f"{c:g}" for c in ROBOT_CYCLES[protocol])
        _fail(2, f"error: {milliseconds:g}: --cycle: {protocol.value} runs at {allowed} ms")
    loaded = guarded(lambda: load_experiment(config, set_ or []))
    cfg = loaded.config

    def build() -> tuple[RobotSimulator, RsiRobotSide | EgmRobotSide, NetFtSensorSide | None]:
        try:
            sim = RobotSimulator(cfg, milliseconds / 1e3, max_missed=max_missed)
        except ValueError as exc:
            raise ConfigError.single(f"{milliseconds:g}", str(exc), path="--cycle") from None
        kin, q0 = sim.world.inner.kin, sim.world.q0
        if protocol is RobotProtocol.rsi:
            side: RsiRobotSide | EgmRobotSide = RsiRobotSide(
                cfg.drive.rsi, drive, start_joints=q0, start_pose=kin.tcp_pose(q0), bind=local
            )
        else:
            side = EgmRobotSide(cfg.drive.egm, drive, bind=local)
        sensor = None
        if sensor_at is not None:
            try:
                sensor = NetFtSensorSide(cfg.drive.netft, cfg.sensor, bind=sensor_at)
            except ConfigError:
                side.close()
                raise
        return sim, side, sensor

    sim, side, sensor = guarded(build)
    refused = realtime_priority()
    host, port = side.endpoint.address
    out.note(
        f"robot-sim {protocol.value}: from {host}:{port} to {drive[0]}:{drive[1]} every "
        f"{milliseconds:g} ms for {cfg.task.duration:g} s"
        + ("" if sensor_at is None else f"; Net F/T on {sensor_at[0]}:{sensor_at[1]}")
        + ("" if refused is None else f" (not at real-time priority: {refused})")
    )
    try:
        outcome = sim.run(side, MonotonicClock(), sensor)
    finally:
        side.close()
        if sensor is not None:
            sensor.close()
    dropped = ", ".join(f"{n} {reason}" for reason, n in sorted(side.dropped.items())) or "none"
    out.say(
        f"robot-sim {protocol.value}: {outcome.status} after {outcome.cycles} cycles; "
        f"{outcome.late} answers late or missing, {outcome.overruns} cycles begun late; "
        f"packets dropped: {dropped}"
    )
    out.document(
        {
            "status": outcome.status,
            "protocol": protocol.value,
            "cycle_ms": milliseconds,
            "cycles": outcome.cycles,
            "late": outcome.late,
            "overruns": outcome.overruns,
            "dropped": dict(side.dropped),
            "sensor_records": None if sensor is None else sensor.sent,
            "largest_step_rad": outcome.largest_step,
            "largest_velocity_change_rad_s": outcome.largest_velocity_change,
            "message": outcome.message,
            "realtime": refused is None,
        }
    )
    if outcome.status != COMPLETE:
        _exit(1, f"robot-sim: {outcome.message}")


@app.command("drive")
def drive_command(
    config: Annotated[
        Path | None,
        typer.Argument(
            help="Experiment YAML (task, controller, sensor, safety: and drive: sections); "
            "default: the paper's point-surface experiment."
        ),
    ] = None,
    robot: Annotated[
        str,
        typer.Option(
            "--robot",
            help="rsi://HOST:PORT or egm://HOST:PORT: where fcctl listens for the robot "
            "(the robot controller is configured to send there).",
            metavar="URL",
        ),
    ] = "",
    sensor: Annotated[
        str,
        typer.Option(
            "--sensor",
            help="ati-netft://IP[:PORT] (RDT over UDP), virtual (the config's sensor, tool "
            "and contact on the robot's measured pose: a virtual wall) or "
            "replay:RUN_DIR/STAGE; default virtual.",
            metavar="URL",
        ),
    ] = "virtual",
    stage: Annotated[
        str | None,
        typer.Option(
            "--stage",
            help="Compensation stage: none, 4.2, 4.3 or 4.4; default: the config's "
            "controller.stage.",
        ),
    ] = None,
    out: Annotated[
        Path | None, typer.Option("--out", "-o", help="Run directory; default runs/NAME-TIME.")
    ] = None,
    overwrite: OverwriteOption = False,
    set_: SetOption = None,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Drive a real robot: the paper's controller in real time over KUKA RSI or ABB EGM.

    The controller runs on its own 10 ms clock; a process of its own answers every robot
    packet from the newest predictive segment, through the safety supervisor (the config's
    safety: section). It waits for the robot's first packet (drive.first_packet_timeout),
    runs the config's task.duration, then ramps the robot to a hold. It writes the run
    directory of fcctl simulate, with the robot's measured state and the interface timing.
    Exit 0 when the stage completed, 1 when it failed (a limit, the robot stopped sending),
    2 on bad input. Commission with --sensor virtual first: docs/real-robots.md.
    """
    from fcctl.drivers.urls import parse_robot_url, parse_sensor_url
    from fcctl.experiment.drive import drive
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.experiment.report import stage_lines

    out_ = _output(quiet, verbose, json)
    if not robot:
        _fail(2, "error: --robot: give rsi://HOST:PORT or egm://HOST:PORT (where fcctl listens)")
    robot_url = guarded(lambda: parse_robot_url(robot))
    sensor_url = guarded(lambda: parse_sensor_url(sensor))
    overrides = list(set_ or [])
    if stage is None:
        from fcctl.config import load_experiment

        loaded = guarded(lambda: load_experiment(config, overrides))
    else:
        loaded = guarded(partial(_load_stage, config, overrides, stage, f"--stage {stage}"))
    target = out if out is not None else _default_out(loaded.config.name)
    _check_out(target, fresh=True, overwrite=overwrite)
    with stop_on_signals() as flag:
        result = guarded(
            lambda: drive(
                loaded,
                target,
                loaded.config.controller.stage,
                robot_url,
                sensor_url,
                should_stop=flag,
                overwrite=overwrite,
                say=out_.note,
            )
        )
    summary = result.summary
    for name, metrics in summary["stages"].items():
        out_.say("\n".join(stage_lines(name, metrics)))
        timing = metrics.get("drive", {})
        latency = timing.get("answer_latency_ms", {})
        if latency.get("p50") is not None:
            out_.say(
                f"stage {name}: {timing['packets_answered']} packets every "
                f"{timing['robot_cycle_ms']:g} ms answered in p50 {latency['p50']:.3f} / p99 "
                f"{latency['p99']:.3f} / p99.9 {latency['p99_9']:.3f} / max "
                f"{latency['max']:.3f} ms; {timing['answers_late']} late, "
                f"{timing['packets_missed']} missed; controller cycle p99 "
                f"{timing['controller_duration_ms']['p99']:.2f} ms, "
                f"{timing['controller_late']} late"
            )
    realtime = summary.get("drive", {}).get("realtime_refused")
    if realtime:
        out_.note(f"drive: the answering process was not at real-time priority: {realtime}")
    out_.say(f"run directory: {result.directory}  (status: {summary['status']})")
    out_.document(_directory_document(summary, result.directory, []))
    if result.error is not None:
        _exit(1, f"drive failed: {result.error}")


@app.command("configs")
def configs_command(
    kind: Annotated[
        str | None,
        typer.Option(
            help="Only this kind: experiment, sweep, comparison, sensor design, robot model."
        ),
    ] = None,
    json: JsonOption = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """List the configs shipped with fcctl, each with its kind and one-line description.

    Give a name to any command from any directory (e.g. `fcctl simulate paper/form_fit`), or
    copy one to edit with `fcctl init NAME`.
    """
    from fcctl.schema.shipped import COMMANDS, catalogue

    output = _output(quiet, verbose, json)
    kind = kind.replace("-", " ") if kind is not None else None  # sensor-design
    found = [c for c in catalogue() if kind is None or c.kind == kind]
    if not found:
        _fail(2, f"error: --kind: no shipped config of kind {kind!r}; kinds: {', '.join(COMMANDS)}")
    width = max(len(c.name) for c in found)
    for group in dict.fromkeys(c.kind for c in found):
        output.say(f"{group} ({COMMANDS[group]}):")
        for c in (c for c in found if c.kind == group):
            output.say(f"  {c.name.ljust(width)}  {c.description}")
            output.detail(f"  {''.ljust(width)}  {c.path}")
    output.document(
        {
            "configs": [
                {"name": c.name, "kind": c.kind, "description": c.description, "path": str(c.path)}
                for c in found
            ]
        }
    )


@app.command("init")
def init_command(
    name: Annotated[str, typer.Argument(help="Shipped config, e.g. paper/point_surface.")],
    directory: Annotated[
        Path, typer.Argument(help="Where to write the copy (created if missing).")
    ] = Path("."),
    resolve: Annotated[
        bool,
        typer.Option(
            "--resolve/--keep-extends",
            help="Merge the `extends` chain into the copy (one file with every value it "
            "sets), or keep `extends:` naming the shipped base.",
        ),
    ] = False,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace a file of the same name.")
    ] = False,
    quiet: QuietOption = False,
    verbose: VerboseOption = False,
) -> None:
    """Copy a shipped config into DIR to edit.

    Its references to other shipped files (base config, URDF, sensor design) become shipped
    names, which still work from there.
    """
    from fcctl.schema.copying import copy_shipped

    output = _output(quiet, verbose)
    _check_out(directory, "DIR")
    written = guarded(lambda: copy_shipped(name, directory, resolve=resolve, overwrite=overwrite))
    output.say(f"wrote {written}")


#: Allocations between two young-generation collections in a command's process (Python's
#: default is 700). Building the config models and the ROS message types allocates some 10⁵
#: long-lived objects; with the default the collector runs over the growing heap 103 times in
#: `fcctl validate` (26 ms) and 151 times in `fcctl simulate` (38 ms), with this once or twice
#: (11 and 22 ms; measured with gc.callbacks). mypy raises it the same way for its start-up.
GC_THRESHOLD = (50_000, 20, 20)


class _Stopped(BaseException):
    """SIGINT or SIGTERM outside a run (a run turns them into its stop flag): ends the
    command with one line. A BaseException, so that no `except Exception` swallows it, and
    not a KeyboardInterrupt, which Click would turn into a silent exit 130; SIGTERM's default
    action would kill the process without a word, mid-write."""

    def __init__(self, signum: int):
        import signal

        super().__init__(signal.Signals(signum).name)


def _stop(signum: int, _frame: object) -> None:
    raise _Stopped(signum)


def main() -> None:
    """Console-script entry point."""
    import gc
    import signal

    gc.set_threshold(*GC_THRESHOLD)
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _stop)
    try:
        app()
    except _Stopped as exc:
        typer.echo(f"interrupted by {exc}", err=True)
        sys.exit(1)
    finally:
        # The command is done: what it made is written and closed. Moved out of the collector's
        # reach, the process's objects are not searched for cycles again while the interpreter
        # shuts down, which took 0.2 s of a 1.6 s `fcctl plot` (the figures' artists, the
        # logs' arrays); they are freed as the interpreter frees them, atexit handlers run.
        gc.freeze()
