"""Regenerate the tables of docs/results/ (and docs/paper-notes.md) from the shipped configs.

Every table of measured numbers in these pages sits between two markers,

    <!-- results: NAME -->
    | ... the table ... |
    <!-- end results -->

and is written by this script from fresh runs of the shipped configs (their seeds make the runs
deterministic): nothing in them is typed by hand.

    python docs/results/make_results.py            # rewrite the tables in place, and the
                                                   # figures of point-surface.md
    python docs/results/make_results.py --check    # exit 1 if a committed table is off

`--check` (what CI runs) compares every number of each committed table with the fresh run's:
equal within 1 % or two units of the last digit printed, whichever is larger (the same
simulation on another machine's floating point differs in the last digits of the smallest
numbers, not in the percent), and every non-numeric cell exactly. It takes about half a minute:
the four stages of the point-surface, form-fit, both full-contact and the sensor-bias
experiments and the compliance-model comparison (12 runs).
"""

from __future__ import annotations

import argparse
import math
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import fcctl

DOCS = Path(__file__).resolve().parent.parent
STAGES = ("none", "4.2", "4.3", "4.4")
LABELS = {"none": "`none`", "4.2": "`4.2` (28)", "4.3": "`4.3` (28)+(29)", "4.4": "`4.4` (30)+(29)"}
BLOCK = re.compile(
    r"(<!-- results: (?P<name>[\w-]+) -->\n)(?P<body>.*?)(<!-- end results -->)", re.S
)
NUMBER = re.compile(r"[+−-]?\d+(?:\.\d+)?")


def signed(value: float, unit: str) -> str:
    """+63.5 mrad, −0.0006 mm: one decimal from 1 on, two significant digits below; the
    minus sign typographic, as in the prose."""
    if value == 0.0 or not math.isfinite(value):
        text = f"{value:+.1f}"
    else:
        digits = 1 if abs(value) >= 1.0 else 1 - math.floor(math.log10(abs(value)))
        text = f"{value:+.{digits}f}"
    return f"{text.replace('-', '−')} {unit}"


def force(metrics: dict[str, Any]) -> str:
    """97.1 N (−2.9 %, max 3.8 %): the mean of the last 2 s, its error, and the largest error
    over interface periods."""
    mean = metrics["normal_force_final_mean_N"]
    error = 100.0 * metrics["normal_force_final_error"]
    worst = 100.0 * metrics["normal_force_final_max_deviation_per_period"]
    return f"{mean:.1f} N ({signed(error, '%')}, max {worst:.1f} %)"


def row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def table(header: list[str], rows: list[list[str]]) -> str:
    """A markdown table."""
    lines = [row(header), "|---" * len(header) + "|", *(row(cells) for cells in rows)]
    return "\n".join(lines) + "\n"


def _cells(stage: str, m: dict[str, Any]) -> dict[str, str]:
    """Every per-stage cell the tables use, by column header."""
    aligned = m.get("alignment_time_s")
    return {
        "drift of β_d": signed(m["desired_beta_drift_mrad"], "mrad"),
        "drift of x_d": signed(m["desired_x_drift_mm"], "mm"),
        "β_d at 12 s": signed(m["desired_beta_mrad_end"], "mrad"),
        "real tcp tilt vs. free space": signed(m["real_beta_error_mrad_end"], "mrad"),
        "face aligned (1 mrad) after": "never" if aligned is None else f"{aligned:.2f} s",
        "normal force": force(m),
    }


def per_stage(metrics: dict[str, dict[str, Any]], columns: list[str], labels: bool) -> str:
    """A table with one row per stage (labelled with its equations or not) and `columns`."""
    rows = [
        [LABELS[stage] if labels else f"`{stage}`"]
        + [_cells(stage, metrics[stage])[column] for column in columns]
        for stage in STAGES
    ]
    return table(["stage", *columns], rows)


def stage_table(metrics: dict[str, dict[str, Any]]) -> str:
    """The per-stage table of point-surface.md and form-fit.md."""
    columns = ["drift of β_d", "drift of x_d", "β_d at 12 s", "real tcp tilt vs. free space"]
    return per_stage(metrics, [*columns, "normal force"], labels=True)


def full_contact_table(metrics: dict[str, dict[str, Any]]) -> str:
    columns = ["β_d at 12 s", "real tcp tilt vs. free space", "face aligned (1 mrad) after"]
    return per_stage(metrics, [*columns, "normal force"], labels=False)


def bias_table(metrics: dict[str, dict[str, Any]]) -> str:
    columns = ["drift of β_d", "drift of x_d", "real tcp tilt vs. free space", "normal force"]
    return per_stage(metrics, columns, labels=False)


COMPLIANCE_MODELS = {
    "paper": ("`paper`", "(5)–(6) with the sensor's own Cp, Cφ"),
    "tcp_diagonal": ("`tcp_diagonal` (shipped)", "(5)–(6) with per-axis compliances at the tcp"),
    "tcp_decoupled": ("`tcp_decoupled`", "translational and rotational blocks at the tcp"),
    "tcp_coupled": ("`tcp_coupled`", "the full 6×6 tcp compliance"),
}


def compliance_table(rows: list[dict[str, Any]]) -> str:
    """docs/paper-notes.md: the compliance-model comparison's column at the shipped lever."""
    lever = max(r["tool.tcp_offset.0"] for r in rows)
    by_model = {r["variant"]: r for r in rows if r["tool.tcp_offset.0"] == lever}
    cells = []
    for model, (label, what) in COMPLIANCE_MODELS.items():
        r = by_model[model]
        error = 100.0 * r["normal_force_final_error"]
        cells.append(
            [
                label,
                what,
                f"{r['normal_force_final_mean_N']:.1f} N ({signed(error, '%')})",
                signed(r["desired_beta_drift_mrad"], "mrad"),
                signed(r["desired_x_drift_mm"], "mm"),
            ]
        )
    return table(["model", "what it is", "normal force", "β drift", "x drift"], cells)


def stages_of(config: str) -> dict[str, dict[str, Any]]:
    run = fcctl.simulate(config, stage="all")
    return {stage: run[stage].metrics for stage in STAGES}


def compliance_rows() -> list[dict[str, Any]]:
    with tempfile.TemporaryDirectory() as tmp:
        return fcctl.compare("comparisons/compliance_model", Path(tmp) / "c", workers=1).rows


@dataclass(frozen=True)
class Table:
    name: str
    page: str
    make: Callable[[], str]


TABLES = (
    Table(
        "point-surface",
        "results/point-surface.md",
        lambda: stage_table(stages_of("paper/point_surface")),
    ),
    Table("form-fit", "results/form-fit.md", lambda: stage_table(stages_of("paper/form_fit"))),
    Table(
        "full-contact",
        "results/examples.md",
        lambda: full_contact_table(stages_of("examples/full_contact")),
    ),
    Table(
        "full-contact-tilted",
        "results/examples.md",
        lambda: full_contact_table(stages_of("examples/full_contact_tilted")),
    ),
    Table(
        "sensor-bias", "results/examples.md", lambda: bias_table(stages_of("examples/sensor_bias"))
    ),
    Table("compliance-model", "paper-notes.md", lambda: compliance_table(compliance_rows())),
)


def blocks(text: str) -> Iterator[re.Match[str]]:
    return BLOCK.finditer(text)


def cells_agree(committed: str, fresh: str) -> bool:
    """The same cell: every number within 1 % or two units of its last digit, the rest equal."""
    if NUMBER.sub("#", committed) != NUMBER.sub("#", fresh):
        return False
    for a, b in zip(NUMBER.findall(committed), NUMBER.findall(fresh), strict=True):
        x, y = (float(t.replace("−", "-")) for t in (a, b))
        decimals = len(a.partition(".")[2])
        if abs(x - y) > max(0.01 * abs(y), 2.0 * 10.0**-decimals):
            return False
    return True


def differences(committed: str, fresh: str) -> list[str]:
    """The rows of a committed table that do not agree with the fresh one."""
    old, new = committed.strip().splitlines(), fresh.strip().splitlines()
    if len(old) != len(new):
        return [f"{len(old)} rows committed, {len(new)} fresh"]
    out = []
    for a, b in zip(old, new, strict=True):
        ca, cb = a.split("|"), b.split("|")
        if len(ca) != len(cb) or not all(
            cells_agree(x.strip(), y.strip()) for x, y in zip(ca, cb, strict=True)
        ):
            out.append(f"  committed: {a}\n  fresh:     {b}")
    return out


#: docs/figures/ drawn by `fcctl simulate --stage all --plot` of the paper's experiment.
FIGURES = ("fig09_x.png", "fig10_beta.png")


def write_figures() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "point_surface"
        command = [sys.executable, "-m", "fcctl", "simulate", "--stage", "all", "--plot"]
        subprocess.run([*command, "--out", str(run)], check=True, capture_output=True)
        for name in FIGURES:
            shutil.copyfile(run / name, DOCS / "figures" / name)
            print(f"wrote {DOCS / 'figures' / name}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare, do not write")
    args = parser.parse_args()
    pages: dict[str, str] = {}
    failed = False
    for table in TABLES:
        path = DOCS / table.page
        text = pages.setdefault(table.page, path.read_text(encoding="utf-8"))
        match = next((m for m in blocks(text) if m["name"] == table.name), None)
        if match is None:
            print(f"{table.page}: no block <!-- results: {table.name} -->", file=sys.stderr)
            failed = True
            continue
        fresh = table.make()
        if args.check:
            if problems := differences(match["body"], fresh):
                print(f"{table.page}, table {table.name}: off from a fresh run", file=sys.stderr)
                print("\n".join(problems), file=sys.stderr)
                failed = True
            else:
                print(f"{table.page}, table {table.name}: matches a fresh run")
        else:
            pages[table.page] = text[: match.start("body")] + fresh + text[match.end("body") :]
    if not args.check:
        for page, text in pages.items():
            (DOCS / page).write_text(text, encoding="utf-8")
            print(f"wrote {DOCS / page}")
        write_figures()
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
