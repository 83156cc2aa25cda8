"""PNG figures of a simulate or optimize run: every weighted channel with its residual panel
(largest share of J first), altitude and speed with their differences, the J history and,
with a motor, its thrust, propellant and axial specific force.

Drawing only: the numbers come in computed (orchestrator.matching.residuals: the channel
views, shares of J and residuals; orchestrator.studies.thrust: the motor's series).
Four PNGs at most per run; each names the scenario and the run in its title. matplotlib is
imported by the functions (orchestrator.report.figure), not by this module.
"""

import math
from pathlib import Path
from typing import NamedTuple

from .figure import blank_figure, decimated, fixed_grid, log_scale, new_figure, pixel_columns, pretty_unit, save_figure
from .units import UNITS, j_unit

STYLES: dict[str, dict] = {"target": dict(color="black", lw=2.0), "guess": dict(color="tab:orange", ls="--"),
          "optimum": dict(color="tab:blue", ls="-"), "candidate": dict(color="tab:blue"),
          "nominal": dict(color="tab:green", ls="-."), "no_thrust": dict(color="tab:gray", ls=":"),
          "thrust": dict(color="tab:blue"), "thrust applied": dict(color="tab:blue"),
          "command": dict(color="tab:orange", ls="--", lw=0.8), "no thrust": dict(color="tab:gray", ls=":")}
FLIGHT_UNITS = {"altitude": ("ft", 1 / 0.3048), "speed": ("m/s", 1.0)}
"""Drawing units of the derived channels (altitude in feet, as the method's window)."""
MOTOR_PANELS = (("thrust", "thrust (N)"), ("propellant", "propellant remaining (kg)"),
                ("axial_specific_force", "axial specific force (m/s²)"))
_I = "\N{LATIN SUBSCRIPT SMALL LETTER I}"
J_DEFINITION = (f"J = \N{N-ARY SUMMATION}{_I} W{_I} \N{INTEGRAL} (x{_I} \N{MINUS SIGN} "
                f"x\N{COMBINING TILDE}{_I})\N{SUPERSCRIPT TWO} dt")
"""The method's cost, as the J history's title writes it (Unicode text: no mathtext)."""
CHANNEL_FILE, FLIGHT_FILE, HISTORY_FILE, MOTOR_FILE = "channels.png", "flight.png", "J_history.png", "motor.png"


def _share_text(view) -> str:
    if view.share is None:
        return view.name
    return f"{view.name}: {100 * view.share:.3g} % of J, \N{GREEK SMALL LETTER EPSILON} = {view.epsilon:.3g}"


def _pairs_axes(count: int):
    """(figure, [(top, bottom), ...]): two columns of `count` (values, residual) panel pairs,
    styled, without data. Fixed margins (inches): the two title lines above, the legend
    below, room for the y tick labels and label left of each column and for a pair's x
    labels and the next pair's title between rows. The time ticks are the bottom panel's
    alone (the top one's would be hidden behind it: only their grid is drawn, _time_grid)."""
    from matplotlib.ticker import MaxNLocator, NullLocator

    columns = 1 if count == 1 else 2
    rows = math.ceil(count / columns)
    figure = blank_figure(6.2 * columns, 3.4 * rows + 0.9, layout=None)
    outer = fixed_grid(figure, rows, columns, left=0.85, right=0.15, top=0.85, bottom=0.85,
                       row_gap=0.85, column_gap=0.95)
    pairs = []
    for k in range(count):
        grid = outer[k // columns, k % columns].subgridspec(2, 1, height_ratios=(2.2, 1), hspace=0.05)
        top, bottom = figure.add_subplot(grid[0]), figure.add_subplot(grid[1])
        top.xaxis.set_major_locator(NullLocator())
        top.grid(alpha=0.3, axis="y")
        bottom.grid(alpha=0.3)
        for axis in (top, bottom):
            axis.yaxis.set_major_locator(MaxNLocator(4))
        bottom.xaxis.set_major_locator(MaxNLocator(5))
        pairs.append((top, bottom))
    return figure, pairs


def _time_grid(top, bottom, start: float, end: float) -> None:
    """Both panels on [start, end] s, and the bottom panel's time grid drawn on the top one
    (one collection, where its own ticks would be as many lines and texts each)."""
    from matplotlib.collections import LineCollection

    for axis in (top, bottom):
        axis.set_xlim(start, end)
    ticks = [t for t in bottom.xaxis.get_major_locator().tick_values(start, end) if start <= t <= end]
    top.add_collection(LineCollection([[(t, 0.0), (t, 1.0)] for t in ticks], transform=top.get_xaxis_transform(),
                                      colors="#b0b0b0", linewidths=0.8, alpha=0.3, zorder=0.5),
                       autolim=False)


def _pair(top, bottom, view, unit: str, scale: float, labels: dict, title: str) -> None:
    """The channel's values (top) and each run minus the reference (bottom), decimated to
    the panel's pixel columns (figure.decimated)."""
    columns = pixel_columns(top)
    for axis, lines in ((top, view.values), (bottom, view.residuals)):
        for run, values in lines.items():
            axis.plot(*decimated(view.times[:len(values)], values * scale, columns), label=labels.get(run, run),
                      **STYLES.get(run, {}))
    _time_grid(top, bottom, float(view.times[0]), float(view.times[-1]))
    bottom.axhline(0.0, color="black", lw=0.8)
    top.set_title(title, fontsize=9, y=1.0)      # a fixed y: no search for the panel's extent
    top.set_ylabel(f"{view.name} ({pretty_unit(unit)})")
    bottom.set_ylabel(f"\N{GREEK CAPITAL LETTER DELTA}{view.name} ({pretty_unit(unit)})")
    bottom.set_xlabel("time (s)")


def _pairs_figure(path: Path, views, units: dict, labels: dict, title: str, titles) -> Path:
    """A (values, residual) panel pair per view (_pairs_axes); one legend for the figure."""
    figure, pairs = _pairs_axes(len(views))
    for (top, bottom), view, panel_title in zip(pairs, views, titles, strict=True):
        unit, scale = units[view.name]
        _pair(top, bottom, view, unit, scale, labels, panel_title)
    handles, names = pairs[0][0].get_legend_handles_labels()
    figure.legend(handles, names, loc="lower center", ncol=len(handles), fontsize=9, frameon=True)
    figure.suptitle(title, fontsize=10)
    return save_figure(figure, path)


def channel_figure(path: Path, views, labels: dict[str, str], title: str, scored: str) -> Path:
    """Every weighted channel (views: orchestrator.matching.residuals.weighted_channel_views,
    largest share of J first) with its residual panel (each design minus the target)."""
    units = {v.name: (UNITS[v.name], 1.0) for v in views}
    return _pairs_figure(path, views, units, labels,
                         f"{title}\nweighted channels, largest share of J first (shares and "
                         f"\N{GREEK SMALL LETTER EPSILON} of the {labels.get(scored, scored)}); "
                         "lower panels: design minus target", [_share_text(v) for v in views])


def samples_figure(path: Path, views, labels: dict[str, str], title: str, fitted: str) -> Path:
    """A file reference's channels (views: orchestrator.matching.residuals.sample_views): the
    measured samples used and the `fitted` run's history (top), the residual in sigma units
    with the 3 sigma lines (bottom)."""
    figure, pairs = _pairs_axes(len(views))
    line = STYLES.get(fitted, STYLES["optimum"])
    for (top, bottom), view in zip(pairs, views, strict=True):
        top.plot(*decimated(view.grid_times, view.grid_values, pixel_columns(top)), label=labels.get(fitted, fitted),
                 **line)
        top.plot(view.times, view.measured, ".", ms=2.5, color="black", label=labels.get("measured", "measured"))
        bottom.plot(view.times, view.residual, ".", ms=2.5, color=line.get("color", "tab:blue"))
        spanned = [t for t in (view.grid_times, view.times) if len(t)]
        if spanned:
            _time_grid(top, bottom, float(min(t[0] for t in spanned)), float(max(t[-1] for t in spanned)))
        bottom.axhline(0.0, color="black", lw=0.8)
        for level in (-3.0, 3.0):
            bottom.axhline(level, color="gray", lw=0.8, ls="--")
        top.set_title(f"{view.name}: chi-square {view.chi_square:.4g} over {len(view.times)} samples "
                      f"(sigma {view.sigma:.3g} {pretty_unit(view.unit)})", fontsize=9, y=1.0)
        top.set_ylabel(f"{view.name} ({pretty_unit(view.unit)})")
        bottom.set_ylabel(f"residual ({chr(0x3c3)})")
        bottom.set_xlabel("time (s)")
    handles, names = pairs[0][0].get_legend_handles_labels()
    figure.legend(handles, names, loc="lower center", ncol=len(handles), fontsize=9, frameon=True)
    figure.suptitle(f"{title}\nmeasured samples and the fitted history; lower panels: (fitted - measured) / "
                    "sigma, 3 sigma dashed", fontsize=10)
    return save_figure(figure, path)


def flight_figure(path: Path, views, labels: dict[str, str], title: str) -> Path:
    """Altitude and speed of each run, and each run minus the target below."""
    return _pairs_figure(path, views, FLIGHT_UNITS, labels,
                         f"{title}\naltitude and speed; lower panels: design minus target",
                         [v.name for v in views])


def motor_figure(path: Path, times, series: dict[str, dict], labels: dict[str, str], title: str) -> Path:
    """Thrust, propellant and axial specific force, one panel each; series[panel][line] on `times`,
    decimated to the figure's pixel columns (figure.decimated; constrained layout places the
    panels only when it draws)."""
    figure, axes = new_figure(7.5, 8.0, nrows=len(MOTOR_PANELS), sharex=True)
    columns = int(figure.get_figwidth() * figure.dpi)      # wider than any panel (placed when drawn)
    for axis, (key, ylabel) in zip(axes, MOTOR_PANELS, strict=True):
        for line, values in series[key].items():
            axis.plot(*decimated(times[:len(values)], values, columns), label=labels.get(line, line),
                      **STYLES.get(line, {}))
        axis.set_ylabel(ylabel)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    axes[-1].set_xlabel("time (s)")
    figure.suptitle(f"{title}\nthe candidate's motor", fontsize=10)
    return save_figure(figure, path)


def _start_label(start: str) -> str:
    if start == "robust":
        return "robust design from the nominal optimum (J: mean + k std over the dispersed cases)"
    return f"SLSQP from the {start} start"


class HistoryPoint(NamedTuple):
    """One iteration of the J history, as the figure needs it (plain data, so a figure
    worker unpickles it without importing the optimiser)."""

    start: str
    iteration: int
    J: float


def history_points(history) -> list[HistoryPoint]:
    """HistoryPoints of an optimisation's IterationRecords (or anything with start, iteration, J)."""
    return [HistoryPoint(str(e.start), int(e.iteration), float(e.J)) for e in history]


def history_figure(path: Path, history, weights, title: str) -> Path:
    """J (the method's, raw W) per SLSQP iteration of every start, log scale, integer ticks;
    history: HistoryPoints or IterationRecords."""
    figure, axis = _history_axes()
    starts = list(dict.fromkeys(entry.start for entry in history))
    for start in starts:
        entries = [e for e in history if e.start == start]
        axis.plot([e.iteration for e in entries], [e.J for e in entries], marker="o", label=_start_label(start))
    axis.set_xlabel("SLSQP iteration")
    axis.set_ylabel(f"J ({pretty_unit(j_unit(weights, short=True))})")
    axis.set_title(f"{title}\n{J_DEFINITION} in {pretty_unit(j_unit(weights))}", fontsize=9, y=1.0)  # fixed: no search
    if starts:
        axis.legend(fontsize=8)
    return save_figure(figure, path)


def _history_axes():
    """(figure, axis) of the J history: log J over integer iterations, without data. Fixed
    margins: the two title lines, the log tick labels."""
    from matplotlib.ticker import MaxNLocator

    figure = blank_figure(7.5, 4.6, layout=None)
    axis = figure.add_subplot(fixed_grid(figure, 1, 1, left=0.95, right=0.2, top=0.7, bottom=0.6,
                                         row_gap=0.0, column_gap=0.0)[0])
    log_scale(axis, "y")
    axis.xaxis.set_major_locator(MaxNLocator(integer=True))
    axis.grid(alpha=0.3, which="both")
    return figure, axis
