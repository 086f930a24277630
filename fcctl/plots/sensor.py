"""Figure of a sensor design: cross-section in the spirit of the paper's Fig. 7, the view along
the main axis, the stiffness per axis (springs and units) and the use of the range.

`layout_figure` returns a matplotlib `Figure` on the Agg canvas and never shows it (no pyplot
state); `write_layout_figure` writes it as `layout.png` next to the design's `sensor.yaml`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fcctl.errors import ConfigError
from fcctl.files import replacing
from fcctl.plots.style import new_figure
from fcctl.sensor_design.model import SensorDesign
from fcctl.sensor_design.spec import AXES

if TYPE_CHECKING:
    from matplotlib.figure import Figure

_SPRING = "tab:blue"
_SPRING_2 = "tab:orange"
_UNIT = "tab:green"
_STEEL = "0.55"

#: File name of the layout figure in a design's output directory (`fcctl design-sensor`).
LAYOUT_FILE = "layout.png"
LAYOUT_DPI = 120


def write_layout_figure(design: SensorDesign, out_dir: Path) -> Path:
    """Write the layout figure of `design` as `out_dir/layout.png`; returns its path.

    Raises:
        ConfigError: the file cannot be written (the message names the directory).
    """
    path = Path(out_dir) / LAYOUT_FILE
    try:
        with replacing(path) as tmp:  # never half a file, as every figure
            layout_figure(design).savefig(tmp, format="png", dpi=LAYOUT_DPI)
    except OSError as exc:
        raise ConfigError.single(str(out_dir), f"cannot write the design: {exc}") from None
    return path


def layout_figure(design: SensorDesign) -> Figure:
    """The design as a 2×3 panel figure (lengths in mm).

    Args:
        design: a computed sensor design.

    Returns:
        A figure on an Agg canvas; save it with `figure.savefig(path)`.
    """
    figure = new_figure((15.0, 9.5))
    grid = figure.add_gridspec(2, 3, height_ratios=(1.25, 1.0))
    _cross_section(figure.add_subplot(grid[0, :2]), design)
    _axial_view(figure.add_subplot(grid[0, 2]), design)
    _stiffness_bars(figure.add_subplot(grid[1, 0]), design, slice(0, 3), "N/m")
    _stiffness_bars(figure.add_subplot(grid[1, 1]), design, slice(3, 6), "N m/rad")
    _range_use(figure.add_subplot(grid[1, 2]), design)
    figure.suptitle(
        f"Sensor design '{design.spec.name}' (paper §5, Fig. 7): "
        f"{len(design.positions)} springs, {design.spec.measurement_units.count} "
        "measurement units in series; sensor frame, main axis x",
        fontsize=13,
    )
    return figure


def _ring_of(design: SensorDesign) -> np.ndarray:
    """Ring index of each spring by its side of the moving flange: 0 for x ≤ 0, 1 for x > 0."""
    return (design.positions[:, 0] > 0.0).astype(int)


def _shared_labels(a: np.ndarray, b: np.ndarray) -> dict[tuple[float, float], str]:
    """Spring numbers by projected point (a, b) [mm]: springs behind each other share a label."""
    labels: dict[tuple[float, float], list[str]] = {}
    for i, point in enumerate(zip(np.round(a, 3), np.round(b, 3), strict=True)):
        labels.setdefault((float(point[0]), float(point[1])), []).append(str(i + 1))
    return {point: ", ".join(numbers) for point, numbers in labels.items()}


def _cross_section(ax: Any, design: SensorDesign) -> None:
    from matplotlib.patches import Rectangle

    springs = design.spec.springs
    mm = 1e3
    positions = design.positions * mm
    radius = float(np.hypot(positions[:, 1], positions[:, 2]).max())
    h = float(np.abs(positions[:, 0]).max())
    length = (springs.free_length - springs.preload) * mm  # installed length
    plate = max(2.0 * h, 0.04 * radius)
    half = 1.2 * radius
    top = -plate / 2 - length  # robot-side flange face
    flange = 0.12 * length
    ax.add_patch(
        Rectangle((-half, top - flange), 2 * half, flange, color=_STEEL, label="robot-side flange")
    )
    ax.add_patch(
        Rectangle(
            (-half, -plate / 2), 2 * half, plate, color="0.35", label="moving flange (tool side)"
        )
    )
    count = design.spec.measurement_units.count
    unit_height = length / count
    width = 0.35 * radius
    for k in range(count):
        ax.add_patch(
            Rectangle(
                (-width / 2, top + k * unit_height),
                width,
                unit_height,
                facecolor=_UNIT,
                edgecolor="k",
                alpha=0.6,
                label="measurement units (in series)" if k == 0 else None,
            )
        )
    ring = _ring_of(design)
    nut = (0.12 * radius, 0.05 * length)
    for i, (x, y, z) in enumerate(positions):
        # z right and x down put -y out of the page: springs at y > 0 are behind, drawn faint
        alpha = 1.0 if y <= 1e-9 * radius else 0.3
        direction = 1.0 if ring[i] else -1.0  # springs of ring 1 above the flange
        start = direction * max(abs(x), plate / 2)  # on the face of the moving flange
        end = start + direction * length  # the nut on the stud
        colour = (_SPRING, _SPRING_2)[ring[i]]
        ax.plot([z, z], [top, plate / 2 + length], color="k", lw=1.0, alpha=alpha, zorder=3)
        coil = np.linspace(start, end, 41)
        wiggle = 0.035 * radius * np.sin(np.linspace(0.0, 14.0 * np.pi, coil.size))
        ax.plot(z + wiggle, coil, color=colour, lw=2.0, alpha=alpha, zorder=3)
        ax.add_patch(
            Rectangle((z - nut[0] / 2, end - nut[1] / 2), *nut, color="k", alpha=alpha, zorder=3)
        )
    middle = (2 * ring - 1) * (np.maximum(np.abs(positions[:, 0]), plate / 2) + length / 2)
    for (z, x), numbers in _shared_labels(positions[:, 2], middle).items():
        ax.annotate(numbers, (z + 0.06 * radius, x), fontsize=9)
    ax.plot([], [], color=_SPRING, lw=2.0, label="springs, ring 1 (x ≤ 0)")
    if ring.any():
        ax.plot([], [], color=_SPRING_2, lw=2.0, label="springs, ring 2 (x > 0)")
    ax.plot([], [], color="k", lw=1.0, label="threaded studs with nuts (pre-stress)")
    arrow = 0.35 * radius
    ax.annotate("", (0.0, arrow), (0.0, 0.0), arrowprops={"arrowstyle": "->", "lw": 1.5})
    ax.annotate("", (arrow, 0.0), (0.0, 0.0), arrowprops={"arrowstyle": "->", "lw": 1.5})
    ax.text(0.02 * radius, arrow, "x (main axis)", va="top", fontsize=10)
    ax.text(arrow, 0.02 * radius, "z", fontsize=10)
    ax.set_xlim(-1.3 * radius, 2.6 * radius)
    ax.set_ylim(plate / 2 + 1.15 * length, top - 1.6 * flange)  # x points down, to the tool
    ax.set_aspect("equal")
    ax.set_xlabel("z [mm]")
    ax.set_ylabel("x [mm] (down, towards the tool)")
    ax.set_title(
        "cross-section: springs projected onto the xz-plane, seen along +y (y > 0 behind, "
        "faint)\n"
        f"installed spring length {length:.0f} mm"
    )
    ax.legend(loc="center right", fontsize=9, framealpha=0.9)


def _axial_view(ax: Any, design: SensorDesign) -> None:
    from matplotlib.patches import Circle, Rectangle

    mm = 1e3
    positions = design.positions * mm
    radius = float(np.hypot(positions[:, 1], positions[:, 2]).max())
    ax.add_patch(Circle((0.0, 0.0), radius, fill=False, ls="--", color="0.5"))
    unit = 0.35 * radius
    ax.add_patch(
        Rectangle((-unit / 2, -unit / 2), unit, unit, facecolor=_UNIT, alpha=0.6, edgecolor="k")
    )
    ring = _ring_of(design)
    for r_index, (colour, marker, size) in enumerate(((_SPRING, "o", 110), (_SPRING_2, "o", 260))):
        chosen = ring == r_index
        if not chosen.any():
            continue
        ax.scatter(
            positions[chosen, 1],
            positions[chosen, 2],
            s=size,
            facecolors=colour if r_index == 0 else "none",
            edgecolors=colour,
            linewidths=2.0,
            marker=marker,
            label=f"ring {r_index + 1} ({'x ≤ 0' if r_index == 0 else 'x > 0'})",
            zorder=3 - r_index,
        )
    for (y, z), numbers in _shared_labels(positions[:, 1], positions[:, 2]).items():
        ax.annotate(numbers, (y, z), (10, 8), textcoords="offset points", fontsize=9)
    arrow = 0.3 * radius
    ax.annotate("", (arrow, 0.0), (0.0, 0.0), arrowprops={"arrowstyle": "->", "lw": 1.5})
    ax.annotate("", (0.0, arrow), (0.0, 0.0), arrowprops={"arrowstyle": "->", "lw": 1.5})
    ax.text(arrow, -0.12 * radius, "y", fontsize=10)
    ax.text(0.04 * radius, arrow, "z", fontsize=10)
    ax.set_xlim(-1.35 * radius, 1.35 * radius)
    ax.set_ylim(-1.35 * radius, 1.45 * radius)
    ax.set_aspect("equal")
    ax.set_xlabel("y [mm]")
    ax.set_ylabel("z [mm]")
    ax.set_title(f"view along the main axis x (out of the page)\nsprings on r = {radius:.0f} mm")
    ax.legend(loc="upper right", fontsize=9)


def _stiffness_bars(ax: Any, design: SensorDesign, axes: slice, unit: str) -> None:
    names = AXES[axes]
    springs = np.diag(design.springs_stiffness)[axes]
    units = np.diag(design.units_stiffness)[axes]
    place = np.arange(len(names))
    ax.bar(place, springs, color=_SPRING, label="external springs")
    ax.bar(place, units, bottom=springs, color=_UNIT, label="measurement units")
    for k, total in enumerate(springs + units):
        ax.annotate(
            f"{total:.4g}",
            (place[k], total),
            (0, 3),
            textcoords="offset points",
            ha="center",
            fontsize=9,
        )
    ax.set_xticks(place, [f"K{n}{n}" for n in names])
    ax.set_ylim(0.0, 1.18 * float((springs + units).max()))
    ax.set_ylabel(f"stiffness [{unit}]")
    kind = "translational" if axes.start == 0 else "rotational"
    ax.set_title(f"{kind} stiffness at the sensor centre")
    ax.legend(loc="lower right", fontsize=9)


def _range_use(ax: Any, design: SensorDesign) -> None:
    place = np.arange(6)
    width = 0.38
    for k, case in enumerate(design.load_cases):
        ax.bar(place + (k - 0.5) * width, 100.0 * case.utilisation, width, label=case.name)
        for j, value in enumerate(100.0 * case.utilisation):
            if value >= 0.05:
                ax.annotate(
                    f"{value:.1f}",
                    (place[j] + (k - 0.5) * width, value),
                    (0, 2),
                    textcoords="offset points",
                    ha="center",
                    fontsize=8,
                )
    allowed = 100.0 * (1.0 - design.spec.task.margin)
    ax.axhline(allowed, color="tab:red", ls="--", label=f"allowed ({allowed:.0f} %)")
    ax.set_xticks(place, list(AXES))
    ax.set_ylim(0.0, 105.0)
    ax.set_ylabel("deflection / measurable range [%]")
    ax.set_title("use of the range by the static loads")
    ax.legend(loc="upper right", fontsize=9)
