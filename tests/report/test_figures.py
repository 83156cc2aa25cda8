"""The run's figures (issue 21): every weighted channel with its residual panel, largest share
of J first; titles naming scenario and run; units on every axis; J history on integer
iterations with J's unit; labelled histograms. The figures are caught before saving and read
back from matplotlib's own objects."""

import numpy as np
import pytest

from orchestrator.matching.optimize import IterationRecord
from orchestrator.matching.residuals import by_channel, flight_views, weighted_channel_views
from orchestrator.report import plots, study_plots
from orchestrator.report.figure import decimated, pixel_columns, unicode_label
from orchestrator.report.units import j_unit
from rv6dof.frames import STATE_NAMES

WEIGHTS = (0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1)
TITLE = "example scenario  |  run r1"


@pytest.fixture
def drawn(monkeypatch):
    """The figures the plot functions hand to save_figure (not written)."""
    figures = []

    def keep(figure, path):
        figures.append(figure)
        return path

    for module in (plots, study_plots):
        monkeypatch.setattr(module, "save_figure", keep)
    return figures


def _runs():
    times = np.linspace(0.0, 2.0, 21)
    target = np.column_stack([np.sin(times + k) for k in range(11)])
    optimum = target.copy()
    optimum[:, STATE_NAMES.index("w")] += 3.0 * times       # the largest misfit
    optimum[:, STATE_NAMES.index("v")] += 1.0 * times
    optimum[:, STATE_NAMES.index("q")] += 0.01
    optimum[:, STATE_NAMES.index("X")] += 100.0             # weight 0: not a J channel
    return times, {"target": target, "optimum": optimum}


def test_channel_views_weighted_only_largest_share_first_residuals_exact():
    times, runs = _runs()
    J = np.trapezoid((runs["optimum"] - runs["target"]) ** 2, times, axis=0) * np.array(WEIGHTS)
    views = weighted_channel_views(times, runs, WEIGHTS, J, np.zeros(11))
    assert [v.name for v in views][:3] == ["w", "v", "q"]
    assert {v.name for v in views} == {"u", "v", "w", "p_bar", "q", "r"}
    assert sum(v.share for v in views) == pytest.approx(1.0, rel=1e-12)
    w = views[0]
    np.testing.assert_array_equal(w.residuals["optimum"], runs["optimum"][:, 7] - runs["target"][:, 7])
    assert "target" not in w.residuals


def test_J_unit_from_the_definition_and_the_weights():
    assert j_unit(WEIGHTS) == "m^2/s (u, v, w) + rad^2/s (p_bar, q, r)"
    assert j_unit(WEIGHTS, short=True) == "m^2/s + rad^2/s"
    assert j_unit((0, 0, 0, 0, 0, 1, 2, 1, 0, 0, 0)) == "m^2/s"
    assert j_unit((1, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0)) == "m^2 s (X) + rad^2 s (theta)"


def test_channel_figure_panels_in_share_order_with_residuals_and_units(drawn, tmp_path):
    times, runs = _runs()
    J = np.trapezoid((runs["optimum"] - runs["target"]) ** 2, times, axis=0) * np.array(WEIGHTS)
    views = weighted_channel_views(times, runs, WEIGHTS, by_channel(J), by_channel(np.full(11, 0.5)))
    plots.channel_figure(tmp_path / "c.png", views, {"target": "full weight (target)"}, TITLE, "optimum")
    figure = drawn[0]
    assert TITLE in figure.get_suptitle()
    axes = figure.axes
    assert len(axes) == 12                                    # a value and a residual panel per channel
    tops, bottoms = axes[0::2], axes[1::2]
    assert [a.get_title().split(":")[0] for a in tops] == [v.name for v in views]
    assert tops[0].get_title().startswith("w: ") and "% of J" in tops[0].get_title()
    assert tops[0].get_ylabel() == "w (m/s)" and bottoms[0].get_ylabel() == "\u0394w (m/s)"
    assert all(b.get_xlabel() == "time (s)" for b in bottoms)
    assert any(a.get_ylabel() == "q (rad/s)" for a in tops)
    residual = bottoms[0].get_lines()[0].get_ydata()
    np.testing.assert_array_equal(residual, runs["optimum"][:, 7] - runs["target"][:, 7])
    legend = [t.get_text() for t in figure.legends[0].get_texts()]
    assert legend == ["full weight (target)", "optimum"]


def test_flight_figure_altitude_in_feet_with_its_difference(drawn, tmp_path):
    times = np.linspace(0, 1, 5)
    columns = {"target": {"altitude": np.full(5, 1000.0), "speed": np.full(5, 7000.0)},
               "optimum": {"altitude": np.full(5, 1003.048), "speed": np.full(5, 6990.0)}}
    plots.flight_figure(tmp_path / "f.png", flight_views(times, columns), {}, TITLE)
    altitude, difference, speed, speed_difference = drawn[0].axes
    assert altitude.get_ylabel() == "altitude (ft)" and speed.get_ylabel() == "speed (m/s)"
    np.testing.assert_allclose(difference.get_lines()[0].get_ydata(), 10.0, rtol=1e-9)   # 3.048 m
    np.testing.assert_allclose(speed_difference.get_lines()[0].get_ydata(), -10.0)


def test_history_on_integer_iterations_with_J_and_its_unit(drawn, tmp_path):
    history = [IterationRecord("similarity", k, 10.0 ** (6 - k), {}, k, 0.0) for k in range(3)]
    plots.history_figure(tmp_path / "h.png", history, WEIGHTS, TITLE)
    axis = drawn[0].axes[0]
    drawn[0].canvas.draw()
    ticks = [t for t in axis.get_xticks() if axis.get_xlim()[0] <= t <= axis.get_xlim()[1]]
    assert ticks and all(float(t).is_integer() for t in ticks)
    assert axis.get_ylabel() == "J (m\u00b2/s + rad\u00b2/s)"
    assert TITLE in axis.get_title() and "rad\u00b2/s (p_bar, q, r)" in axis.get_title()
    assert [t.get_text() for t in axis.get_legend().get_texts()] == ["SLSQP from the similarity start"]


def test_a_log_label_s_mathtext_becomes_unicode_text():
    assert unicode_label(r"$\mathdefault{10^{-3}}$") == "10\u207b\u00b3"
    assert unicode_label(r"$\mathdefault{5\times10^{12}}$") == "5\u00d710\u00b9\u00b2"
    assert unicode_label(r"$\mathdefault{0.5}$") == "0.5"
    assert unicode_label("") == "" and unicode_label("1e6") == "1e6"


def test_log_tick_labels_are_unicode_text_as_matplotlib_chooses_them(drawn, tmp_path, monkeypatch):
    """The J history's log axis labels the ticks matplotlib's own formatter would, as plain
    text: decades over several decades, 2x10^5-style minor labels over less than one; the
    figure never calls mathtext's parser (0.1-0.2 s to build on a process's first figure)."""
    from matplotlib import mathtext

    def refuse(*args, **kwargs):
        raise AssertionError("mathtext parsed")

    monkeypatch.setattr(mathtext.MathTextParser, "parse", refuse)
    wide = [IterationRecord("similarity", k, 10.0 ** (6 - k), {}, k, 0.0) for k in range(4)]
    narrow = [IterationRecord("similarity", k, 6.0e5 - 5.0e4 * k, {}, k, 0.0) for k in range(4)]
    for history in (wide, narrow):
        plots.history_figure(tmp_path / "h.png", history, WEIGHTS, TITLE)
        drawn[-1].canvas.draw()
    labels = []
    for figure in drawn:
        axis = figure.axes[0]
        low, high = axis.get_ylim()
        labels.append([t.get_text() for t in axis.yaxis.get_majorticklabels() + axis.yaxis.get_minorticklabels()
                       if t.get_text() and low <= t.get_position()[1] <= high])
    assert labels[0] == ["10\u00b3", "10\u2074", "10\u2075", "10\u2076"]
    assert labels[1] and all(text.endswith("\u00d710\u2075") for text in labels[1])
    assert "J = \u2211" in drawn[0].axes[0].get_title()


def test_the_motor_figure_draws_long_runs_decimated_keeping_the_burn_out(drawn, tmp_path):
    """30 s at 1 kHz: each motor line at most 2 points per pixel column of the figure; the
    thrust's step at burn-out and its peak survive."""
    times = np.arange(30_000) * 1e-3
    thrust = np.where(times < 12.0, 900.0 + 50.0 * np.sin(times), 0.0)
    series = {"thrust": {"thrust": thrust}, "propellant": {"thrust": 10.0 - times / 3.0},
              "axial_specific_force": {"thrust": thrust / 100.0}}
    plots.motor_figure(tmp_path / "m.png", times, series, {}, TITLE)
    figure = drawn[0]
    columns = int(figure.get_figwidth() * figure.dpi)
    lines = [line for axis in figure.axes for line in axis.get_lines()]
    assert len(lines) == 3 and all(len(line.get_xdata()) <= 2 * columns + 2 for line in lines)
    drawn_thrust = lines[0].get_ydata()
    assert drawn_thrust.max() == thrust.max() and drawn_thrust.min() == 0.0


def test_histograms_are_labelled_and_titled(drawn, tmp_path):
    values = np.array([0.1, 0.2, np.nan, 0.3])
    study_plots.histogram_figure(tmp_path / "h.png", values, "SMM epsilon (fraction)", tolerance=0.05,
                                 title=TITLE)
    study_plots.channel_histograms_figure(tmp_path / "c.png", {"v": values, "w": values}, tolerance=0.05,
                                          title=TITLE)
    single = drawn[0].axes[0]
    assert single.get_xlabel() == "SMM epsilon (fraction)" and single.get_ylabel().startswith("samples")
    assert TITLE in single.get_title() and "3 successful samples of 4" in single.get_title()
    panels = [a for a in drawn[1].axes if a.get_visible()]
    assert [a.get_title() for a in panels] == ["epsilon v", "epsilon w"]
    assert all(a.get_xlabel() and a.get_ylabel() for a in panels)
    assert TITLE in drawn[1].get_suptitle()


def test_a_failed_design_has_no_shares_and_keeps_the_channel_order():
    times, runs = _runs()
    runs["optimum"] = runs["optimum"][:5]                     # cut short
    views = weighted_channel_views(times, runs, WEIGHTS, np.full(11, np.nan), np.full(11, np.nan))
    assert [v.name for v in views] == ["u", "v", "w", "p_bar", "q", "r"]
    assert all(v.share is None for v in views)
    assert len(views[0].residuals["optimum"]) == 5


def _texts_clear_of_other_panels(figure) -> list[str]:
    """Everything drawn inside the figure, and each panel's labels clear of the other
    panels (but the other of its pair, the value and residual panels of one channel: the
    figure's axes in pairs) and of the title and legend: the fixed margins must hold
    without a layout pass."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    inside, problems = figure.bbox, []
    loose = [text.get_window_extent(renderer) for text in [figure._suptitle] if text is not None]
    loose += [legend.get_window_extent(renderer) for legend in figure.legends]
    for k, axis in enumerate(figure.axes):
        drawn_box = axis.get_tightbbox(renderer)
        if (drawn_box.x0 < inside.x0 or drawn_box.x1 > inside.x1 or drawn_box.y0 < inside.y0
                or drawn_box.y1 > inside.y1):
            problems.append(f"panel {k} ({axis.get_ylabel()}) reaches outside the figure")
        for m, other in enumerate(figure.axes):
            if m not in (k, k ^ 1) and \
                    drawn_box.overlaps(other.get_window_extent(renderer)):
                problems.append(f"panel {k} ({axis.get_ylabel()}) over panel {m} ({other.get_ylabel()})")
        if any(drawn_box.overlaps(box) for box in loose):
            problems.append(f"panel {k} ({axis.get_ylabel()}) under the title or the legend")
    return problems


def test_channel_and_flight_figures_keep_their_labels_clear_without_a_layout_pass(drawn, tmp_path):
    """Wide tick labels (7,060 m/s, 400,000 ft, -0.0025 rad/s) and the longest names."""
    times = np.linspace(0.0, 16.0, 161)
    target = np.column_stack([np.sin(times + k) for k in range(11)])
    target[:, STATE_NAMES.index("u")] = 7000.0 + 60.0 * np.sin(times)
    target[:, STATE_NAMES.index("p_bar")] = 6.28 - 0.0025 * times / 16.0
    optimum = target * (1.0 + 1e-3 * times[:, None])
    runs = {"target": target, "guess": 0.99 * target, "optimum": optimum}
    J = np.trapezoid((optimum - target) ** 2, times, axis=0) * np.array(WEIGHTS)
    views = weighted_channel_views(times, runs, WEIGHTS, by_channel(J), by_channel(np.full(11, 0.5)))
    labels = {"target": "full weight (target)", "guess": "similarity guess", "optimum": "optimum"}
    plots.channel_figure(tmp_path / "c.png", views, labels, TITLE, "optimum")
    columns = {name: {"altitude": 121920.0 - 3000.0 * times, "speed": states[:, STATE_NAMES.index("u")]}
               for name, states in runs.items()}
    plots.flight_figure(tmp_path / "f.png", flight_views(times, columns), labels, TITLE)
    assert [_texts_clear_of_other_panels(figure) for figure in drawn] == [[], []]


def test_the_J_history_keeps_its_labels_inside_without_a_layout_pass(drawn, tmp_path):
    history = [IterationRecord(start, k, 10.0 ** (6 - k / 3), {}, k, 0.0)
               for start in ("similarity", "spread 1") for k in range(19)]
    plots.history_figure(tmp_path / "h.png", plots.history_points(history), WEIGHTS, TITLE)
    assert _texts_clear_of_other_panels(drawn[0]) == []


def test_a_long_line_is_decimated_to_its_panel_s_pixel_columns_keeping_every_peak():
    """At most 2 points per pixel column (each column's lowest and highest, in time order):
    the extremes, the first and last sample and a one-sample spike survive."""
    times = np.arange(100_000) * 1e-3
    values = np.sin(times)
    values[54_321] = 7.0                                       # a spike one sample wide
    kept_times, kept = decimated(times, values, 500)
    assert len(kept) <= 2 * 500 and np.all(np.diff(kept_times) > 0)
    assert kept.max() == 7.0 and kept.min() == values.min()
    assert (kept_times[0], kept_times[-1]) == (times[0], times[-1])
    assert set(kept_times) <= set(times)                        # samples, never made up
    short = np.sin(times[:900])
    assert decimated(times[:900], short, 500)[1] is short       # under 2 per column: as it is
    short[3] = np.nan                                           # a failed run: as it is
    assert len(decimated(times, np.r_[short, values[900:]], 500)[1]) == len(times)


def test_the_channel_figure_draws_long_runs_decimated_with_few_artists(drawn, tmp_path):
    """A 30 s run at 1 kHz: each line at most 2 points per pixel column; no tick, hence no
    text, on the value panels' time axes (their grid is one collection)."""
    times = np.linspace(0.0, 30.0, 30_001)
    target = np.column_stack([np.sin(times + k) for k in range(11)])
    runs = {"target": target, "optimum": target * 1.01}
    J = np.trapezoid((runs["optimum"] - target) ** 2, times, axis=0) * np.array(WEIGHTS)
    views = weighted_channel_views(times, runs, WEIGHTS, by_channel(J), by_channel(np.full(11, 0.5)))
    plots.channel_figure(tmp_path / "c.png", views, {}, TITLE, "optimum")
    figure = drawn[0]
    figure.canvas.draw()
    columns = pixel_columns(figure.axes[0])
    assert all(len(line.get_xdata()) <= 2 * columns for axis in figure.axes for line in axis.get_lines())
    tops, bottoms = figure.axes[0::2], figure.axes[1::2]
    assert all(len(axis.get_xticks()) == 0 for axis in tops) and all(len(axis.get_xticks()) for axis in bottoms)
    assert all(axis.get_xlim() == (0.0, 30.0) for axis in figure.axes)
    texts = sum(len(axis.get_xticklabels()) + len(axis.get_yticklabels()) for axis in figure.axes)
    assert texts < 120                                          # 436 texts in all before
