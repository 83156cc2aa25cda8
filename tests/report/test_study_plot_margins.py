"""The Monte Carlo histograms drawn with fixed margins keep every label inside the figure
and clear of the neighbouring panels (no layout pass checks it for them)."""

import numpy as np
import pytest

from orchestrator.report import study_plots

TITLE = "lightweight vehicle matching the full-weight vehicle, 400,000 to 245,000 ft  |  run a-long-run-name"


@pytest.fixture
def drawn(monkeypatch):
    figures = []
    monkeypatch.setattr(study_plots, "save_figure", lambda figure, path: figures.append(figure) or path)
    return figures


def _boxes(figure):
    """What is drawn, as boxes: each panel with its drawn tick labels, labels, title and legend;
    the figure's own texts and legends."""
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    boxes = [(axis.get_title() or "panel", axis.get_tightbbox(renderer)) for axis in figure.axes
             if axis.get_visible()]
    boxes += [(t.get_text(), t.get_window_extent(renderer)) for t in figure.texts if t.get_text().strip()]
    boxes += [("legend", legend.get_window_extent(renderer)) for legend in figure.legends]
    return renderer, boxes


def _inside(figure):
    _renderer, boxes = _boxes(figure)
    width, height = figure.bbox.width, figure.bbox.height
    return [text for text, box in boxes if box.x0 < 0 or box.y0 < 0 or box.x1 > width or box.y1 > height]


def test_histograms_keep_their_labels_inside_the_figure(drawn, tmp_path):
    rng = np.random.default_rng(0)
    values = np.exp(rng.normal(14.3, 0.3, 1000))
    study_plots.histogram_figure(tmp_path / "J.png", values, "J of each sample (m²/s + rad²/s, log scale)", log=True,
                                 marks={"nominal": 1.7e6, "second design": 1.8e6}, title=TITLE)
    edge = np.geomspace(1e4, 1e6 / 1.3, 200)         # x limits (1e4 / 1.3, 1e6): a tick label on each edge
    study_plots.histogram_figure(tmp_path / "edge.png", edge, "J (log scale)", log=True, title=TITLE)
    study_plots.histogram_figure(tmp_path / "e.png", rng.uniform(1.6, 2.7, 1000), "SMM epsilon (fraction)",
                                 tolerance=0.05, marks={"nominal": 2.5}, title=TITLE)
    channels = {n: np.exp(rng.normal(-6 + k, 0.3, 1000)) for k, n in enumerate(("u", "v", "w", "p_bar", "q", "r"))}
    study_plots.channel_histograms_figure(tmp_path / "c.png", channels, tolerance=0.05,
                                          marks={n: {"nominal": float(np.median(v))} for n, v in channels.items()},
                                          title=TITLE)
    assert len(drawn) == 4
    for figure in drawn:
        assert _inside(figure) == []


def test_channel_panels_labels_do_not_reach_into_the_panel_below_or_beside(drawn, tmp_path):
    rng = np.random.default_rng(1)
    channels = {n: np.exp(rng.normal(-3, 1.0, 500)) for n in ("u", "v", "w", "p_bar", "q", "r")}
    study_plots.channel_histograms_figure(tmp_path / "c.png", channels, tolerance=0.05, title=TITLE)
    figure = drawn[0]
    renderer, _ = _boxes(figure)
    axes = [a for a in figure.axes if a.get_visible()]
    for axis in axes:
        own = axis.get_tightbbox(renderer)
        for other in axes:
            if other is not axis:
                assert not own.overlaps(other.get_window_extent(renderer)), (axis.get_title(), other.get_title())
