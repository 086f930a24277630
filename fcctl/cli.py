"""Command-line interface: parse, call one library function, map exceptions to exit codes.

Exit codes: 0 success, 2 bad input (with file:line:col for YAML), 1 failed or interrupted run.
Heavy modules (pinocchio, matplotlib, dask) are imported inside the commands that need
them, so that `fcctl --help` and `fcctl validate` answer quickly.
"""

from __future__ import annotations

import contextlib
import sys
import warnings
from collections.abc import Callable
from enum import StrEnum
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, NoReturn, TextIO, TypeVar

import typer

from fcctl.errors import ConfigError, FcctlError, RunInterrupted, SimulationError

if TYPE_CHECKING:
    from fcctl.config import LoadedExperiment

app = typer.Typer(
    name="fcctl",
    help="Explicit force control of position-controlled robots with a compliant sensor.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

T = TypeVar("T")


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


def _fail(code: int, message: str) -> NoReturn:
    typer.echo(message, err=True)
    raise typer.Exit(code)


def guarded(action: Callable[[], T]) -> T:
    """Run `action`, turning fcctl's exceptions into messages and exit codes."""
    try:
        return action()
    except ConfigError as exc:
        _fail(2, "\n".join(f"error: {p}" for p in exc.problems))
    except (SimulationError, RunInterrupted) as exc:
        _fail(1, f"run failed: {exc}")
    except FcctlError as exc:
        _fail(1, f"error: {exc}")


@app.command()
def validate(
    config: Annotated[
        Path | None,
        typer.Argument(help="Experiment YAML; default: the paper's point-surface experiment."),
    ] = None,
    set_: SetOption = None,
) -> None:
    """Validate a config and print it fully resolved (every default written out)."""
    from fcctl.config import load_experiment, resolved_yaml

    loaded = guarded(lambda: load_experiment(config, set_ or []))
    typer.echo(resolved_yaml(loaded.config), nl=False)


def _load_stage(
    config: Path | None, overrides: list[str], stage: str, label: str
) -> LoadedExperiment:
    """The experiment with `controller.stage = stage`; problems of the stage are located at
    the command-line option that set it (`label`), not at an internal override."""
    from fcctl.config import load_experiment
    from fcctl.errors import Location, Problem

    override = f"controller.stage={stage}"
    try:
        return load_experiment(config, [*overrides, override])
    except ConfigError as exc:
        raise ConfigError(
            [
                Problem(Location(label), p.path, p.message)
                if p.location.source == f"--set {override}"
                else p
                for p in exc.problems
            ]
        ) from None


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
) -> None:
    """Simulate an experiment: closed loop, MCAP logs and summary.json in the run directory."""
    from fcctl.config import STAGES, load_experiment
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.experiment.report import stage_lines
    from fcctl.experiment.run_dir import simulate as run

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
    with stop_on_signals() as flag:
        result = guarded(lambda: run(loaded, target, stages, should_stop=flag, overwrite=overwrite))
    for name, metrics in result.summary["stages"].items():
        typer.echo("\n".join(stage_lines(name, metrics)))
    typer.echo(f"run directory: {result.directory}  (status: {result.summary['status']})")
    if plot:
        if result.error is None:
            _plot(result.directory)
        else:  # plot what was logged; the failed run decides the exit code
            with contextlib.suppress(typer.Exit):
                _plot(result.directory)
    if result.error is not None:
        _fail(1, f"run failed: {result.error}")


def _plot(directory: Path) -> None:
    from fcctl.directories import plot_directory

    written = guarded(lambda: plot_directory(directory))
    typer.echo("\n".join(f"wrote {path}" for path in written))


@app.command("plot")
def plot_command(
    run_dir: Annotated[
        Path,
        typer.Argument(
            help="Run directory written by `fcctl simulate` (or a sweep or comparison directory).",
        ),
    ],
) -> None:
    """Write the paper-style figures of a run from its logs alone, as PNG and PDF.

    fig09_x, fig10_beta (point_surface) or fig11_x, fig12_beta (form_fit), else NAME_x, NAME_beta.

    Plus a figure of δ and the contact force: fig09_10_, fig11_12_ or NAME_delta_force.
    """
    _plot(run_dir)


@app.command("design-sensor")
def design_sensor(
    spec: Annotated[
        Path,
        typer.Argument(help="Design spec (YAML), e.g. configs/sensors/large_scale_2x3.yaml."),
    ],
    out: Annotated[
        Path,
        typer.Option(
            "--out",
            help="Output directory: sensor.yaml (use as `sensor: {design: ...}`) and layout.png.",
        ),
    ],
) -> None:
    """Design a large compliant sensor from measurement units and external springs (paper §5)."""
    from fcctl.plots.sensor import write_layout_figure
    from fcctl.sensor_design import write_sensor_design

    written = guarded(lambda: write_sensor_design(spec, out))
    figure_file = guarded(lambda: write_layout_figure(written.design, out))
    typer.echo(written.table)
    typer.echo(f"\nwrote {written.sensor_file} and {figure_file}")


@app.command()
def bench(
    runs: Annotated[int, typer.Option(min=1, help="Repetitions; medians are reported.")] = 5,
) -> None:
    """Benchmark the 12 s point-surface experiment: simulation, logs, controller cycle."""
    from fcctl.bench import run_benchmarks

    result = guarded(lambda: run_benchmarks(runs))
    typer.echo("\n".join(result.lines()))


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
    set_: SetOption = None,
    retry_failed: Annotated[
        bool, typer.Option("--retry-failed", help="Run the runs recorded as failed again.")
    ] = False,
    overwrite: OverwriteOption = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
) -> None:
    """Run a parameter study: every run of a sweep spec, results in DIR/results.csv and .parquet.

    Exit code 0 when every run is recorded (failed runs are results too, listed at the end),
    1 when the sweep was interrupted, 2 on a bad spec or directory.
    """
    from fcctl.experiment.interrupt import stop_on_signals
    from fcctl.sweep import DaskExecutor, Executor, LocalExecutor, load_sweep, run_sweep
    from fcctl.sweep.progress import ProgressBar

    if workers is not None and scheduler is not None:
        _fail(2, "error: give either --workers (local processes) or --scheduler (Dask), not both")
    loaded = guarded(lambda: load_sweep(spec, set_ or []))
    executor: Executor = (
        DaskExecutor(scheduler) if scheduler is not None else LocalExecutor(workers)
    )
    typer.echo(
        f"sweep {loaded.spec.name}: {len(loaded.runs)} runs on {executor.description}", err=True
    )
    with (
        stop_on_signals() as flag,
        ProgressBar(loaded.spec.name, enabled=None if not quiet else False) as bar,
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
    if result.skipped:
        typer.echo(f"{result.skipped} of {result.total} runs were already recorded")
    typer.echo(
        f"ran {result.ran}: {result.complete} complete, {result.failed} failed, "
        f"{result.pending} pending of {result.total}"
    )
    for index, run_id, error in result.failures[:10]:
        typer.echo(f"  failed run {index} ({run_id}): {error}")
    if len(result.failures) > 10:
        typer.echo(f"  ... and {len(result.failures) - 10} more (see the status column)")
    typer.echo(f"results: {result.tables[0]}, {result.tables[1]}")
    if result.pending:
        reason = f"interrupted by {result.stopped_by}" if result.stopped_by else "incomplete"
        _fail(1, f"sweep {reason}: run the same command again to do the {result.pending} left")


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
) -> None:
    """Compare variants of an experiment (over one swept axis): table and contrasts.

    Writes DIR/summary.json (the table of the metrics and, per contrast, which variant is
    better for each metric and axis value), DIR/results.csv and, with keep: runs, every run's
    directory under DIR/runs/. Exit code 0 when every run completed, 1 when one failed or the
    comparison was interrupted, 2 on a bad spec.
    """
    from fcctl.compare import load_comparison, run_comparison, table_text
    from fcctl.experiment.interrupt import stop_on_signals

    loaded = guarded(lambda: load_comparison(spec, tuple(set_ or [])))
    typer.echo(f"comparison {loaded.spec.name}: {len(loaded.runs)} runs", err=True)

    def report(run: object, outcome: object) -> None:
        typer.echo(f"  {getattr(run, 'slug', '')}: {getattr(outcome, 'status', '')}", err=True)

    with stop_on_signals() as flag:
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
    typer.echo(table_text(result.summary))
    for entry in result.summary["contrasts"]:
        count = entry["count"]
        typer.echo(
            f"contrast {entry['name']}: {entry['a']} better {count['a']}, "
            f"{entry['b']} better {count['b']}, ties {count['tie']} (metric × axis value)"
        )
    typer.echo(f"comparison directory: {result.directory}  (status: {result.summary['status']})")
    if plot:
        with contextlib.suppress(typer.Exit):
            _plot(result.directory)
    if result.stopped_by is not None:
        _fail(1, f"comparison interrupted by {result.stopped_by}")
    if result.failed:
        _fail(1, f"{result.failed} run(s) failed (see the status column)")


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except KeyboardInterrupt:  # Ctrl-C outside a run (a run handles its own signals)
        typer.echo("interrupted", err=True)
        sys.exit(1)
