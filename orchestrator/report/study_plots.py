"""PNG plots of the long commands: the performance surface and its cuts (docs/method.md, Figs.
4-6) and the Monte Carlo histograms. Drawing only: every array comes in computed
(orchestrator.studies.surface, orchestrator.studies.robustness). Each PNG replaces its file
atomically, so a run folder never holds half an image.

The histograms are laid out with fixed margins (`_fixed_margins`, in inches, sized for
their titles, labels and legend) instead of the constrained layout, which costs a draw
pass of its own per figure.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.ticker import LogLocator

from .figure import log_scale, new_figure, pretty_unit, save_figure
from .units import UNITS


def _label(name: str) -> str:
    return f"{name} ({pretty_unit(UNITS[name])})" if name in UNITS else name


def _fixed_margins(figure, *, left: float, right: float, top: float, bottom: float, rows: int = 1,
                   columns: int = 1, wgap: float = 0.0, hgap: float = 0.0) -> None:
    """Place the axes grid with fixed margins and gaps (inches) instead of a layout pass."""
    width, height = figure.get_size_inches()
    axis_width = (width - left - right - (columns - 1) * wgap) / columns
    axis_height = (height - top - bottom - (rows - 1) * hgap) / rows
    figure.set_layout_engine("none")
    grid = figure.axes[0].get_subplotspec().get_gridspec()
    grid.update(left=left / width, right=1 - right / width, top=1 - top / height, bottom=bottom / height,
                wspace=wgap / axis_width, hspace=hgap / axis_height)
    for axis in figure.axes:
        axis.set_position(axis.get_subplotspec().get_position(figure))


def _slice_text(slice_: dict) -> str:
    return ", ".join(f"{k} = {v:.5g}" for k, v in slice_.items())


def surface_figure(path: Path, arrays, x: str, y: str, lines, optimum: dict | None, slice_: dict,
                   notes=(), *, title: str = "", j_unit: str = "") -> Path:
    """Filled contours of J (log levels) over (x, y); constraint lines, failures, optimum (Fig. 4).
    title: the scenario and run (orchestrator.report.figure.figure_title); j_unit: J's unit."""
    figure, axis = new_figure(7.5, 6.0)
    X, Y = np.meshgrid(arrays.x_values, arrays.y_values)
    J = np.ma.masked_invalid(arrays.J)
    positive = J.compressed()[J.compressed() > 0]
    if positive.size >= 2 and positive.max() > positive.min():
        levels = np.geomspace(positive.min(), positive.max(), 25)
        filled = axis.contourf(X, Y, J, levels=levels, norm=LogNorm(), cmap="viridis")
        axis.contour(X, Y, J, levels=levels[::3], colors="white", linewidths=0.4, alpha=0.6)
        figure.colorbar(filled, ax=axis, label=f"J ({pretty_unit(j_unit)}, log scale)" if j_unit
                        else "J (log scale)", format="%.4g")
    elif positive.size:
        axis.scatter(X[~J.mask], Y[~J.mask], c=J.compressed(), cmap="viridis", s=25)
    infeasible = ~arrays.feasible
    if infeasible.any():
        axis.scatter(X[infeasible], Y[infeasible], s=6, color="0.55", label="outside the constraints")
    if arrays.failed.any():
        axis.scatter(X[arrays.failed], Y[arrays.failed], marker="x", color="red", s=30,
                     label="simulation failed")
    for (label, xs, ys), style in zip(lines, ("--", ":", "-.", (0, (5, 1, 1, 1))), strict=False):
        axis.plot(xs, ys, color="black", lw=1.8, ls=style, label=label, zorder=4)
    if optimum:
        axis.plot(optimum[x], optimum[y], marker="*", ms=16, color="orange", mec="black",
                  ls="none", label="optimum", zorder=5)
    for values, set_limits in ((arrays.x_values, axis.set_xlim), (arrays.y_values, axis.set_ylim)):
        pad = 0.02 * (values[-1] - values[0])      # boundaries on the box's edge stay visible
        set_limits(values[0] - pad, values[-1] + pad)
    axis.set_xlabel(_label(x))
    axis.set_ylabel(_label(y))
    axis.set_title(f"{title}\nperformance surface J at {_slice_text(slice_)}".strip(), fontsize=9)
    axis.legend(loc="lower right", fontsize=8, framealpha=0.85)
    if notes:
        figure.supxlabel("; ".join(notes), fontsize=6.5, color="0.3")
    return save_figure(figure, path)


def cut_figure(path: Path, cut: dict, kind: str, along: str, optimum: dict | None, ratio, ratio_source,
               slice_: dict, *, title: str = "", j_unit: str = "") -> Path:
    """J along a cut: constant Ixx / I_cm (Fig. 5) or I = I_max (Fig. 6)."""
    figure, axis = new_figure(7.5, 4.6)
    values, J = cut[along], cut["J"]
    log_scale(axis, "y")
    axis.plot(values, J, marker="o", ms=3, color="tab:blue", label="J")
    outside = ~cut["feasible"]
    if outside.any():
        axis.plot(values[outside], J[outside], ls="none", marker="o", ms=5, mfc="none",
                      color="0.5", label="outside the constraints")
    if optimum:
        axis.axvline(optimum[along], color="orange", lw=1.5, label=f"optimum {along}")
    axis.set_xlabel(_label(along))
    axis.set_ylabel(f"J ({pretty_unit(j_unit)})" if j_unit else "J")
    if kind == "ratio":
        cut_title = f"cut at Ixx / (I - m x_cm²) = {ratio:.4g} (the {ratio_source}'s)"
    else:
        cut_title = f"cut along I = I_max = {cut['I'][0]:.5g} kg m²"
    axis.set_title(f"{title}\n{cut_title}\n{_slice_text(slice_)}".strip(), fontsize=9)
    axis.grid(alpha=0.3, which="both")
    axis.legend(fontsize=8)
    return save_figure(figure, path)


def histogram_figure(path: Path, values: np.ndarray, xlabel: str, *, marks: dict | None = None,
                     tolerance: float | None = None, log: bool = False, bins: int = 30,
                     title: str = "") -> Path:
    """Histogram of one quantity over the successful samples; marks: label -> value."""
    figure, axis = new_figure(7.5, 4.6)
    _histogram(axis, values, log, bins, include=[tolerance, *(marks or {}).values()])
    if tolerance is not None:
        axis.axvline(tolerance, color="red", lw=1.5, ls="--", label=f"tolerance {tolerance:g}")
    for (label, value), color in zip((marks or {}).items(), ("black", "tab:orange", "tab:green"), strict=False):
        if np.isfinite(value):
            axis.axvline(value, color=color, lw=1.5, label=label)
    axis.set_xlabel(pretty_unit(xlabel))
    axis.set_ylabel("samples (count per bin)")
    axis.set_title(f"{title}\n{_sample_text(values)}".strip(), fontsize=9)
    axis.grid(alpha=0.3)
    if axis.get_legend_handles_labels()[0]:
        axis.legend(fontsize=8)
    _fixed_margins(figure, left=0.75, right=0.35, top=0.6, bottom=0.55)
    return save_figure(figure, path)


@dataclass(frozen=True)
class Binned:
    """A histogram made elsewhere (orchestrator.studies.statistics: fixed log10 bins), drawn
    as it is: counts per bin, the bins' edges, the values counted and the samples of the run."""

    counts: np.ndarray
    edges: np.ndarray
    n: int
    samples: int


def _sample_text(values) -> str:
    if isinstance(values, Binned):
        return f"{values.n} successful samples of {values.samples}"
    finite = int(np.isfinite(np.asarray(values, dtype=float)).sum())
    return f"{finite} successful samples of {len(values)}"


def channel_histograms_figure(path: Path, channels: dict, *, tolerance: float,
                              marks: dict | None = None, title: str = "") -> Path:
    """SMM epsilon per channel (name -> values), one panel each, tolerance marked."""
    names = list(channels)
    columns = 3
    rows = max(1, -(-len(names) // columns))
    figure, axes = new_figure(11, 3.2 * rows + 1.0, nrows=rows, ncols=columns, squeeze=False)
    for axis, name in zip(axes.flat, names, strict=False):
        marked = ((marks or {}).get(name) or {})
        _histogram(axis, channels[name], True, 25, include=[tolerance, *marked.values()])
        axis.axvline(tolerance, color="red", lw=1.2, ls="--", label=f"tolerance {tolerance:g}")
        for (label, value), color in zip(marked.items(), ("black", "tab:orange"), strict=False):
            if np.isfinite(value):
                axis.axvline(value, color=color, lw=1.2, label=label)
        axis.set_title(f"epsilon {name}", fontsize=9)
        axis.set_xlabel(f"SMM epsilon of {name} (fraction of max |{name}| of the target)", fontsize=8)
        axis.set_ylabel("samples (count per bin)", fontsize=8)
        axis.grid(alpha=0.3)
    for axis in list(axes.flat)[len(names):]:
        axis.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    if handles:
        figure.legend(handles, labels, loc="lower center", ncol=len(handles), fontsize=8,
                      bbox_to_anchor=(0.5, 0.0))
    first = next(iter(channels.values()), np.empty(0))
    figure.suptitle(f"{title}\nSMM epsilon per weighted channel; {_sample_text(first)}".strip(), fontsize=10)
    _fixed_margins(figure, left=0.6, right=0.35, top=0.75, bottom=0.85, rows=rows, columns=columns,
                   wgap=0.65, hgap=0.8)
    return save_figure(figure, path)


def _histogram(axis, values, log: bool, bins: int, include=()) -> None:
    """Bins over the data; on a log axis when all positive and spread; x range also covers `include`."""
    if isinstance(values, Binned):
        if values.counts.size == 0:
            axis.text(0.5, 0.5, "no successful samples", ha="center", transform=axis.transAxes)
            return
        merge = -(-values.counts.size // bins)          # about `bins` bins over the populated range
        counts = np.add.reduceat(values.counts, np.arange(0, values.counts.size, merge))
        edges = np.append(values.edges[:-1:merge], values.edges[-1])
        low, high = edges[0], edges[-1]
        logarithmic = log
    else:
        values = np.asarray(values, dtype=float)
        values = values[np.isfinite(values)]
        if values.size == 0:
            axis.text(0.5, 0.5, "no successful samples", ha="center", transform=axis.transAxes)
            return
        low, high = values.min(), values.max()
        logarithmic = log and low > 0 and high > low
        counts, edges = np.histogram(values, bins=np.geomspace(low, high, bins + 1) if logarithmic else bins)
    axis.stairs(counts, edges, fill=True, color="tab:blue", alpha=0.8)   # one artist, not a bar per bin
    if logarithmic:
        log_scale(axis, "x")
        axis.xaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))    # minor ticks at 2 and 5: fewer to draw
        extra = [v for v in include if v is not None and np.isfinite(v) and v > 0]
        axis.set_xlim(min([low, *extra]) / 1.3, max([high, *extra]) * 1.3)
