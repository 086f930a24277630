"""What every fcctl figure shares: the paper's font sizes and a figure on an Agg canvas.

A figure is a matplotlib `Figure` with its own Agg canvas, never a pyplot figure: no global
state, nothing shown, safe in worker processes and without a display.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def paper_style() -> Any:
    """A context in which text is drawn in the paper-style font sizes [pt]."""
    import matplotlib

    return matplotlib.rc_context(
        {
            "font.size": 11.0,
            "axes.titlesize": 11.0,
            "axes.labelsize": 11.0,
            "legend.fontsize": 10.0,
            "legend.title_fontsize": 10.0,
            "xtick.labelsize": 10.0,
            "ytick.labelsize": 10.0,
        }
    )


def new_figure(
    size: tuple[float, float], *, layout: Literal["constrained"] | None = "constrained"
) -> Figure:
    """An empty figure of `size` (width, height) [in] on its own Agg canvas.

    Args:
        size: width and height [in].
        layout: matplotlib layout engine; "constrained" keeps titles and an outside legend
            inside the figure, None leaves the layout to the caller (`tight_layout`).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, layout=layout)
    FigureCanvasAgg(figure)
    return figure
