"""Figures: drawn with matplotlib's object API on the headless Agg canvas (no pyplot: no
global figure registry, nothing to close, safe off the main thread), saved atomically.

Layout: constrained (labels never clipped or overlapping, at the cost of a second draw
pass) unless the figure fixes its own margins (`fixed_grid`: the run figures, drawn
after every optimisation, where that pass was half their cost).

matplotlib is imported when a figure is made, so the jobs can name the figure
functions (orchestrator.report.drawing sends them to its workers) without importing it."""

import re
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from ..io.atomic import atomic_file

if TYPE_CHECKING:
    from matplotlib.figure import Figure

DPI = 110
PNG_COMPRESSION = 3
"""zlib level of the PNGs: 3 encodes the run's channel figure in 0.054 s against 0.088 s at
Pillow's default 6, for a file 6 % larger (lossless either way)."""


def blank_figure(width: float, height: float, layout: Literal["constrained"] | None = "constrained") -> "Figure":
    """A figure (inches) on an Agg canvas, without axes; layout None: the caller places the
    axes (fixed_grid)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=DPI, layout=layout)
    FigureCanvasAgg(figure)
    return figure


def new_figure(width: float, height: float, **subplots):
    """(figure, axes): a blank_figure and figure.subplots(**subplots)."""
    figure = blank_figure(width, height)
    return figure, figure.subplots(**subplots)


def fixed_grid(figure: "Figure", rows: int, columns: int, *, left: float, right: float, top: float,
               bottom: float, row_gap: float, column_gap: float):
    """A rows x columns GridSpec with fixed margins and gaps, all in inches (the figure's
    size is fixed, so these hold whatever the data: no layout pass)."""
    width, height = figure.get_size_inches()
    cell_height = (height - top - bottom - (rows - 1) * row_gap) / rows
    cell_width = (width - left - right - (columns - 1) * column_gap) / columns
    return figure.add_gridspec(rows, columns, left=left / width, right=1 - right / width,
                               top=1 - top / height, bottom=bottom / height,
                               hspace=row_gap / cell_height, wspace=column_gap / cell_width)


POINTS_PER_COLUMN = 2
"""Decimation: a line keeps at most this many points per pixel column of its panel (the
lowest and the highest of the samples that column covers, in time order)."""


def pixel_columns(axis) -> int:
    """The pixel columns across `axis` (its width on the saved PNG)."""
    figure = axis.get_figure()
    return max(1, int(axis.get_position().width * figure.get_figwidth() * figure.dpi))


def decimated(times, values, columns: int):
    """(times, values) with at most POINTS_PER_COLUMN points per pixel column: the samples
    cut into `columns` runs of consecutive samples (a uniform time grid: one column each),
    each run keeping its lowest and highest value in time order. Every peak and trough, and
    the first and last sample, survive: the line drawn is the same to the eye. Shorter
    series, and those with NaN (a failed run), are returned as they are."""
    import numpy as np

    times, values = np.asarray(times), np.asarray(values)
    n = len(values)
    if n <= POINTS_PER_COLUMN * columns or np.isnan(values).any():
        return times, values
    edges = np.linspace(0, n, columns + 1).astype(int)
    bins = np.repeat(np.arange(columns), np.diff(edges))
    order = np.lexsort((values, bins))             # by bin, then value
    lowest, highest = order[edges[:-1]], order[edges[1:] - 1]
    keep = np.unique(np.concatenate(([0, n - 1], lowest, highest)))
    return times[keep], values[keep]


SUPERSCRIPT = str.maketrans("-0123456789", "\N{SUPERSCRIPT MINUS}\N{SUPERSCRIPT ZERO}\N{SUPERSCRIPT ONE}"
                            "\N{SUPERSCRIPT TWO}\N{SUPERSCRIPT THREE}\N{SUPERSCRIPT FOUR}"
                            "\N{SUPERSCRIPT FIVE}\N{SUPERSCRIPT SIX}\N{SUPERSCRIPT SEVEN}"
                            "\N{SUPERSCRIPT EIGHT}\N{SUPERSCRIPT NINE}")
_MATHTEXT_LABEL = re.compile(r"\$\\mathdefault\{(.*)\}\$")
_POWER = re.compile(r"\^\{(-?\d+)\}")


def unicode_label(mathtext: str) -> str:
    """A log tick label as matplotlib writes it ('$\\mathdefault{5\\times10^{-3}}$') in
    plain Unicode ('5×10⁻³'); any other text as it is."""
    match = _MATHTEXT_LABEL.fullmatch(mathtext)
    if match is None:
        return mathtext
    body = match.group(1).replace("\\times", "\N{MULTIPLICATION SIGN}")
    return _POWER.sub(lambda power: power.group(1).translate(SUPERSCRIPT), body)


def log_scale(axis, which: str = "y") -> None:
    """Put the `which` axis ("x" or "y") on a log scale whose tick labels are plain Unicode
    text: matplotlib's own choice of labels (decades, and the minor ticks' on a span of
    less than about a decade), without mathtext, whose parser, built on a process's first
    formula, took 0.03-0.15 s of a command (docs/performance.md)."""
    from matplotlib.ticker import LogFormatterSciNotation

    class UnicodeLogFormatter(LogFormatterSciNotation):
        def __call__(self, x, pos=None):
            return unicode_label(super().__call__(x, pos))

    getattr(axis, f"set_{which}scale")("log")
    scaled = getattr(axis, f"{which}axis")
    scaled.set_major_formatter(UnicodeLogFormatter())
    scaled.set_minor_formatter(UnicodeLogFormatter(labelOnlyBase=False))


def figure_title(scenario: str, run: Path) -> str:
    """The first title line of every figure: the scenario's name and the run (its folder)."""
    return f"{scenario}  |  run {Path(run).name}"


def pretty_unit(unit: str) -> str:
    """'kg m^2' -> 'kg m²' for figure labels (the text reports keep the ASCII form)."""
    return unit.replace("^2", "\N{SUPERSCRIPT TWO}")


def save_figure(figure, path: Path) -> Path:
    """Save `figure` as the PNG `path` (replaced whole, never half-written)."""
    path = Path(path)
    with atomic_file(path) as partial:
        figure.savefig(partial, format="png", pil_kwargs={"compress_level": PNG_COMPRESSION})
    return path
