"""Command-line interface: parse, call one library function, map exceptions to exit codes.

Exit codes: 0 success, 2 bad input (with file:line:col for YAML), 1 failed or interrupted run.
Heavy modules (pinocchio, matplotlib, filterpy) are imported inside the commands that need
them, so that `fcctl --help` and `fcctl validate` answer quickly.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, NoReturn, TypeVar

import typer

from fcctl.errors import ConfigError, FcctlError, RunInterrupted, SimulationError

app = typer.Typer(
    name="fcctl",
    help="Explicit force control of position-controlled robots with a compliant sensor.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

T = TypeVar("T")


@app.callback()
def _root() -> None:
    """Explicit force control of position-controlled robots with a compliant sensor."""


SetOption = Annotated[
    list[str] | None,
    typer.Option(
        "--set",
        help="Override a config field, e.g. --set controller.stage=4.2 (repeatable; YAML values).",
        metavar="PATH=VALUE",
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
        str | None,
        typer.Option(
            help="Compensation stage: none, 4.2, 4.3, 4.4, or all (one run, four "
            "stages); default: the config's controller.stage."
        ),
    ] = None,
    overwrite: Annotated[
        bool, typer.Option("--overwrite", help="Replace the contents of an existing --out.")
    ] = False,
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
    if stage is not None and stage != "all":
        overrides.append(f"controller.stage={stage}")
    loaded = guarded(lambda: load_experiment(config, overrides))
    stages = list(STAGES) if stage == "all" else [loaded.config.controller.stage]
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
    from fcctl.plots import plot_directory

    written = guarded(lambda: plot_directory(directory))
    typer.echo("\n".join(f"wrote {path}" for path in written))


@app.command("plot")
def plot_command(
    run_dir: Annotated[
        Path,
        typer.Argument(
            help="Run directory written by `fcctl simulate` (or a sweep directory).",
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
    from fcctl.sensor_design import write_sensor_design

    written = guarded(lambda: write_sensor_design(spec, out))
    typer.echo(written.table)
    typer.echo(f"\nwrote {written.sensor_file} and {written.figure_file}")


@app.command()
def bench(
    runs: Annotated[int, typer.Option(min=1, help="Repetitions; medians are reported.")] = 5,
) -> None:
    """Benchmark the 12 s point-surface experiment: simulation, logs, controller cycle."""
    from fcctl.bench import run_benchmarks

    result = guarded(lambda: run_benchmarks(runs))
    typer.echo("\n".join(result.lines()))


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except KeyboardInterrupt:  # Ctrl-C outside a run (a run handles its own signals)
        typer.echo("interrupted", err=True)
        sys.exit(1)
