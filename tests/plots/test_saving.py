"""Writing figures fast changes nothing a reader of them sees.

`save_figure` lays a figure out once for its PNG and PDF instead of letting savefig lay it out
and measure it again for every file (``bbox_inches="tight"``). Each figure of a run is
compared with the same figure written the previous way: the PNG pixel for pixel, the PDF
rendered by an independent renderer (PDFium) ink for ink, and both PDFs stay vector drawings.
The figure itself (limits, labels, legends, every sample of every line) is the one drawn from
all the logged samples. And a `fcctl plot` process no longer loads the simulation's modules.
"""

from __future__ import annotations

import dataclasses
import io
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pypdfium2 as pdfium
import pytest
from matplotlib.figure import Figure
from PIL import Image
from scipy.ndimage import binary_dilation

from fcctl.errors import ConfigError
from fcctl.plots import RunLogs, read_run, run_figures
from fcctl.plots.files import PAD_INCHES, PNG_DPI, save_figure, save_figures
from tests.plots.conftest import copy_run

#: Ink: a pixel darker than this in any channel (the background is white).
INK = 200
#: A PDF laid out with the PNG's renderer moves its axes by up to 0.55 pt (measured: 0.24-0.54
#: pt on the run figures); at 150 dpi that is about a pixel. Ink may move by this many pixels.
SHIFT_PX = 2
#: The page may differ by this much [pt] (measured: 0.08 pt with the incomplete note, whose
#: extent the two renderers measure a little differently; 0 otherwise).
PAGE_PT = 0.5
#: Fraction of ink pixels allowed farther than SHIFT_PX away (antialiased edges at the INK
#: threshold).
STRAY = 1e-3


def previous_way(figure: Figure, fmt: str) -> bytes:
    """The figure written as fcctl wrote it before: savefig with bbox_inches="tight"."""
    out = io.BytesIO()
    figure.savefig(
        out, format=fmt, dpi=PNG_DPI, bbox_inches="tight", pad_inches=PAD_INCHES, metadata=None
    )
    return out.getvalue()


def pixels(png: bytes | Path) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png) if isinstance(png, bytes) else png))


def rendered(pdf: bytes | Path) -> tuple[tuple[float, float], np.ndarray]:
    """Page size [pt] and the page rendered by PDFium at the PNG's resolution."""
    document = pdfium.PdfDocument(pdf if isinstance(pdf, bytes) else pdf.read_bytes())
    page = document[0]
    return page.get_size(), page.render(scale=PNG_DPI / 72).to_numpy()


def ink_moved_beyond(a: np.ndarray, b: np.ndarray, shift: int) -> float:
    """Fraction of the ink of `a` with no ink of `b` within `shift` pixels."""
    ink_a, ink_b = a.min(axis=-1) < INK, b.min(axis=-1) < INK
    near_b = binary_dilation(ink_b, iterations=shift)
    return float(np.count_nonzero(ink_a & ~near_b)) / max(1, np.count_nonzero(ink_a))


@pytest.fixture(scope="module")
def logs(point_surface_run: Path) -> RunLogs:
    return read_run(point_surface_run)


@pytest.fixture(params=["complete", "incomplete"])
def run(request: pytest.FixtureRequest, logs: RunLogs) -> RunLogs:
    """The run, and the run saying it is incomplete (its figures carry the red note above
    everything, which the area saved must hold)."""
    if request.param == "complete":
        return logs
    return dataclasses.replace(logs, incomplete=("stage 4.4 killed, logged up to t = 2.10 s",))


def figure_pairs(run: RunLogs) -> Iterator[tuple[str, Figure, Figure]]:
    """Each figure of `run` twice: one to write as now, one to write the previous way."""
    for (stem, figure), (_, again) in zip(run_figures(run), run_figures(run), strict=True):
        yield stem, figure, again


def test_each_png_is_the_one_savefig_tight_writes_pixel_for_pixel(
    run: RunLogs, tmp_path: Path
) -> None:
    for stem, figure, again in figure_pairs(run):
        png, _ = save_figure(figure, tmp_path / stem)
        before = pixels(previous_way(again, "png"))
        now = pixels(png)
        assert now.shape == before.shape, stem
        assert np.array_equal(now, before), f"{stem}: {np.count_nonzero(now != before)} values"


def test_each_pdf_stays_vector_and_looks_as_before(run: RunLogs, tmp_path: Path) -> None:
    for stem, figure, again in figure_pairs(run):
        _, pdf = save_figure(figure, tmp_path / stem)
        data = pdf.read_bytes()
        assert b"/Subtype /Image" not in data, f"{stem}: a raster image in the PDF"
        size_before, before = rendered(previous_way(again, "pdf"))
        size_now, now = rendered(data)
        np.testing.assert_allclose(size_now, size_before, atol=PAGE_PT)
        assert ink_moved_beyond(now, before, SHIFT_PX) < STRAY, stem
        assert ink_moved_beyond(before, now, SHIFT_PX) < STRAY, stem


def test_the_ink_comparison_sees_a_changed_legend(logs: RunLogs) -> None:
    """The PDF check can fail: the same figure with one legend entry renamed is told apart."""
    (_, figure), (_, changed) = run_figures(logs)[0], run_figures(logs)[0]
    (legend,) = changed.legends
    legend.get_texts()[0].set_text("without any compensation at all")
    pages = [rendered(previous_way(f, "pdf"))[1] for f in (figure, changed)]
    height, width = max(p.shape[0] for p in pages), max(p.shape[1] for p in pages)
    same_size = []
    for page in pages:  # white where one page is larger than the other
        blank = np.full((height, width, page.shape[2]), 255, dtype=page.dtype)
        blank[: page.shape[0], : page.shape[1]] = page
        same_size.append(blank)
    assert ink_moved_beyond(same_size[1], same_size[0], SHIFT_PX) > 5 * STRAY  # 0.016 measured


def test_saving_leaves_the_figure_showing_the_same_and_as_it_was(
    logs: RunLogs, tmp_path: Path
) -> None:
    """Limits, titles, labels, legends and every sample of every line are those of the
    figure written the previous way; the figure's layout engine and dpi are given back."""
    for stem, figure, again in figure_pairs(logs):
        engine, dpi = figure.get_layout_engine(), figure.dpi
        save_figure(figure, tmp_path / stem)
        previous_way(again, "png")
        assert figure.get_layout_engine() is engine and figure.dpi == dpi
        assert [t.get_text() for t in figure.texts] == [t.get_text() for t in again.texts]
        for legend, other in zip(figure.legends, again.legends, strict=True):
            assert [t.get_text() for t in legend.get_texts()] == [
                t.get_text() for t in other.get_texts()
            ]
            assert legend.get_title().get_text() == other.get_title().get_text()
        for axes, other in zip(figure.axes, again.axes, strict=True):
            assert axes.get_xlim() == other.get_xlim() and axes.get_ylim() == other.get_ylim()
            assert axes.get_title() == other.get_title()
            assert (axes.get_xlabel(), axes.get_ylabel()) == (
                other.get_xlabel(),
                other.get_ylabel(),
            )
            lines, others = axes.get_lines(), other.get_lines()
            assert len(lines) == len(others)
            for line, theirs in zip(lines, others, strict=True):
                assert np.array_equal(line.get_xydata(), theirs.get_xydata())


def test_each_stage_line_holds_every_logged_sample(logs: RunLogs) -> None:
    """Nothing is thinned out: each curve has one point per logged sample, so its extrema
    (the contact peaks, the sawtooth of δ) are the logs' own."""
    by_stage = {log.stage: log for log in logs.stages}
    (_, x_figure), _, (_, delta_figure) = run_figures(logs)
    for line in x_figure.axes[0].get_lines():
        if line.get_gid() in by_stage:
            assert len(line.get_xdata()) == len(by_stage[line.get_gid()].controller_time)
    upper, lower = delta_figure.axes
    for line in upper.get_lines():
        if line.get_gid() in by_stage:
            assert np.array_equal(line.get_ydata(), by_stage[line.get_gid()].delta)
    for line in lower.get_lines():
        if line.get_gid() in by_stage:
            log = by_stage[line.get_gid()]
            assert len(line.get_xdata()) == len(log.plant_time)
            assert np.max(line.get_ydata()) == np.max(log.contact_force)
            assert np.min(line.get_ydata()) == np.min(log.contact_force)


def test_plotting_a_run_does_not_load_the_simulation(
    point_surface_run: Path, tmp_path: Path
) -> None:
    """`fcctl plot RUN` loads neither the run writer, the runner nor the config models (about
    0.3 s of the process before): a run directory's names and the stages are known without
    them."""
    run = copy_run(point_surface_run, tmp_path / "run")
    code = (
        "import sys\n"
        "from fcctl.cli import main\n"
        f"sys.argv = ['fcctl', 'plot', {str(run)!r}, '-q']\n"
        "try:\n    main()\nexcept SystemExit as exc:\n    assert not exc.code, exc.code\n"
        "print(' '.join(sorted(sys.modules)))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = set(done.stdout.split())
    assert (run / "fig09_x.png").is_file()
    for module in ("fcctl.experiment.run_dir", "fcctl.experiment.runner", "fcctl.config"):
        assert module not in loaded, f"fcctl plot imports {module}"


def test_two_writers_write_the_files_one_writes(logs: RunLogs, tmp_path: Path) -> None:
    """`save_figures` (a forked writer for about half the figures) gives the same files, byte
    for byte, as `save_figure` one after the other, and returns them in the figures' order."""
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    serial.mkdir()
    parallel.mkdir()
    one = [p for stem, f in run_figures(logs) for p in save_figure(f, serial / stem)]
    two = save_figures([(f, parallel / stem) for stem, f in run_figures(logs)])
    assert [p.name for p in two] == [p.name for p in one]
    assert len(two) == 6
    for a, b in zip(one, two, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name


def test_a_figure_the_forked_writer_cannot_write_is_the_error_it_met(
    logs: RunLogs, tmp_path: Path
) -> None:
    """A file the child cannot write (its directory is gone) raises the ConfigError naming
    it in the parent, and the parent's own figures are still written whole."""
    figures = [(f, tmp_path / stem) for stem, f in run_figures(logs)]
    child_stem = figures[0][1]  # the writers split by axes: the δ/force figure (2) is mine
    figures[0] = (figures[0][0], tmp_path / "missing" / child_stem.name)
    with pytest.raises(ConfigError, match=r"missing/fig09_x\.png: cannot write the figure"):
        save_figures(figures)
    assert {p.name for p in tmp_path.glob("*.p[nd][gf]")} >= {
        "fig09_10_delta_force.png",
        "fig09_10_delta_force.pdf",
    }
