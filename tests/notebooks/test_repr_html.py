"""Jupyter's display of every result the API returns (issue 30, item 5): `_repr_html_` is valid
HTML (balanced tags, only the tags the display writes), its tables hold the result's numbers
as formatted (orchestrator.report.notebook.number: 6 significant digits), the run folder's
figure is inlined byte for byte and its report linked, and text from the user (an experiment's
name, a folder's name) is escaped: it shows as text and makes no tag."""

import base64
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

import trajmatch
from orchestrator.report.notebook import number
from tests.conftest import ROOT, shipped_scenario

MODELS = ROOT / "models"
TAGS = {"div", "style", "p", "strong", "code", "table", "caption", "thead", "tbody", "tr", "th", "td", "img", "a",
        "ul", "li"}
"""Every tag the display writes; any other (a <b>, a <script>) came from unescaped text."""
VOID = {"img"}
HOSTILE = '<b>fl&ght "one"</b>'
"""An experiment's name: YAML takes it, and the display must show it as text."""


class Page(HTMLParser):
    """The display parsed: tags checked for nesting; tables as rows of cell texts; images, links."""

    def __init__(self, markup: str):
        super().__init__(convert_charrefs=True)
        self.open: list[str] = []
        self.tags: set[str] = set()
        self.tables: list[list[list[str]]] = []
        self.images: list[dict] = []
        self.links: list[dict] = []
        self.texts: list[str] = []
        self.feed(markup)
        self.close()
        assert not self.open, f"unclosed tags {self.open}"

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        if tag in VOID:
            self.images.append(dict(attrs))
            return
        self.open.append(tag)
        if tag == "table":
            self.tables.append([])
        elif tag == "tr":
            self.tables[-1].append([])
        elif tag in ("td", "th"):
            self.tables[-1][-1].append("")
        elif tag == "a":
            self.links.append(dict(attrs))

    def handle_endtag(self, tag):
        assert self.open and self.open[-1] == tag, f"</{tag}> closes {self.open[-1:] or 'nothing'}"
        self.open.pop()

    def handle_startendtag(self, tag, attrs):
        raise AssertionError(f"self-closed <{tag}/>")

    def handle_data(self, data):
        self.texts.append(data)
        if self.open and self.open[-1] in ("td", "th"):
            self.tables[-1][-1][-1] += data

    def rows(self) -> list[list[str]]:
        return [row for t in self.tables for row in t]


def parsed(result) -> Page:
    markup = result._repr_html_()
    page = Page(markup)
    assert page.tags <= TAGS, page.tags - TAGS
    return page


def shipped(name: str, folder: Path, replace: dict[str, str] | None = None) -> Path:
    return shipped_scenario(name, folder, replace=replace)


@pytest.fixture(scope="module")
def work(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("results")


@pytest.fixture(scope="module")
def example():
    return trajmatch.load_scenario(trajmatch.EXAMPLE_SCENARIO)


@pytest.fixture(scope="module")
def fit(work):
    """The shipped telemetry fit, its experiment renamed to HOSTILE, into a folder whose name has markup."""
    scenario = shipped("telemetry.yaml", work, {"- name: flight": f"- name: '{HOSTILE}'"})
    return trajmatch.optimise(scenario, work / 'fit <i>&"x"')


def test_an_optimisation_shows_status_J_parameters_bounds_intervals_and_fit_quality(fit):
    page = parsed(fit)
    rows = page.rows()
    assert fit.status == "converged"
    assert "converged" in page.texts
    assert ["J", number(fit.J)] in rows and ["J at the start", number(fit.J_initial)] in rows
    assert ["iterations", str(fit.iterations)] in rows and ["evaluations", str(fit.evaluations)] in rows
    assert ["parameter", "start", "optimum", "CRLB (1 sigma)", "95 % lower", "95 % upper"] in rows
    for name, value in fit.parameters.items():
        unit = {"m": "kg", "x_cm": "m", "Ixx": "kg m^2", "I": "kg m^2", "C_A_scale": "1"}[name]
        interval = fit.intervals[name]
        assert [f"{name} ({unit})", number(fit.initial_guess[name]), number(value), number(fit.crlb[name]),
                number(interval["lower"]), number(interval["upper"])] in rows
    quality = fit.summary["fit_quality"]
    assert ["chi-square", number(quality["chi_square"])] in rows
    assert ["degrees of freedom", str(quality["degrees_of_freedom"])] in rows
    e = fit.experiments[HOSTILE]
    assert [HOSTILE, "1", number(e["J"]), number(e["epsilon"], "{:.4g}"), str(MODELS / "telemetry" /
                                                                               "synthetic_flight.csv")] in rows
    channels = [row[0] for row in rows if row and re.fullmatch(r"[uvwqr] \(.*\)", row[0])]
    assert sorted(channels) == ["q (rad/s)", "r (rad/s)", "u (m/s)", "v (m/s)", "w (m/s)"]


def test_user_text_is_escaped_and_the_figure_inlined(fit):
    markup = fit._repr_html_()
    page = parsed(fit)
    assert "<b>" not in markup and "<i>" not in markup
    assert "&lt;b&gt;fl&amp;ght &quot;one&quot;&lt;/b&gt;" in markup
    assert HOSTILE in page.texts                             # shown, as text
    assert str(fit.out) in page.texts
    [image] = page.images
    assert image["src"].startswith("data:image/png;base64,")
    assert base64.b64decode(image["src"].split(",", 1)[1]) == (fit.out / "channels.png").read_bytes()
    [link] = page.links
    assert link["href"] == (fit.out / "report.html").as_uri()


def test_a_simulation_with_and_without_a_run_folder(example, work):
    run = trajmatch.simulate(example, {"x_cm": -0.1})
    page = parsed(run)
    rows = page.rows()
    assert "ok" in page.texts and ["J", number(run.J)] in rows
    assert ["x_cm (m)", number(-0.1)] in rows and ["m (kg)", number(run.design["m"])] in rows
    shares = {row[0]: row[2] for row in rows if len(row) == 4 and row[0] in ("u (m/s)", "v (m/s)", "w (m/s)")}
    total = sum(J for J in run.J_channels.values() if J > 0)
    assert shares["v (m/s)"] == f"{100 * run.J_channels['v'] / total:.3g} %"
    assert page.images == [] and page.links == [] and "no run folder (out=None)" in page.texts
    written = trajmatch.simulate(example, {"x_cm": -0.1}, out=work / "simulate")
    page = parsed(written)
    [image] = page.images
    assert base64.b64decode(image["src"].split(",", 1)[1]) == (written.out / "channels.png").read_bytes()


def test_a_simulation_of_a_file_reference_shows_its_experiment_and_fit_quality(work):
    run = trajmatch.simulate(shipped("telemetry.yaml", work))
    rows = parsed(run).rows()
    assert ["chi-square", number(run.summary["fit_quality"]["chi_square"])] in rows
    assert [row[0] for row in rows if row and row[0] == "flight"] == ["flight"]


def test_identifiability(example):
    ident = trajmatch.identify(example)
    page = parsed(ident)
    rows = page.rows()
    assert ["condition number", number(ident.condition_number, "{:.4g}")] in rows
    for name in ident.free:
        row = next(r for r in rows if r[0].startswith(f"{name} ("))
        assert row[1:3] == [number(ident.design[name]), number(ident.crlb[name])]
    assert [f for f in ident.flat] == [t for t in page.texts if t in ident.flat]


def test_surface_and_robustness(example, work):
    surf = trajmatch.surface(example, work / "surface", grid=(3, 3), cut_points=0)
    page = parsed(surf)
    rows = page.rows()
    assert ["points", "9"] in rows and ["failed", "0"] in rows and ["best J (grid)", number(surf.best["J"])] in rows
    assert base64.b64decode(page.images[0]["src"].split(",", 1)[1]) == (surf.out / "J_surface.png").read_bytes()
    mc = trajmatch.robustness(example, work / "mc", samples=4, seed=1)
    page = parsed(mc)
    rows = page.rows()
    assert ["samples", "4"] in rows and ["ok", "4"] in rows
    assert ["J", *(number(mc.J[k]) for k in ("n", "mean", "std", "min", "p05", "p50", "p95", "max"))] in rows
    assert base64.b64decode(page.images[0]["src"].split(",", 1)[1]) == (mc.out / "J_histogram.png").read_bytes()


def test_a_single_experiment_optimisation_shows_its_active_bounds(example, work):
    result = trajmatch.optimise(example, work / "example")
    rows = parsed(result).rows()
    assert ["active bounds", "; ".join(result.summary["active_bounds"])] in rows
    assert result.summary["active_bounds"] == ("x_cm = lower bound", "I_upper (upper)")   # README's example
    for name, value in result.parameters.items():
        assert [r for r in rows if r[0].startswith(f"{name} (")] == [
            [f"{name} ({'kg' if name == 'm' else 'm' if name == 'x_cm' else 'kg m^2'})",
             number(result.initial_guess[name]), number(value), number(result.crlb[name])]]


def test_several_experiments_show_each_ones_bounds(work):
    fit = trajmatch.optimise(shipped("three_entries.yaml", work), work / "three")
    rows = parsed(fit).rows()
    names = sorted(fit.experiments)
    assert names == ["entry_20", "entry_25", "entry_30"]
    assert ["parameter", "start", "optimum", "CRLB (1 sigma)", *(f"CRLB {n}" for n in names), "95 % lower",
            "95 % upper"] in rows
    row = next(r for r in rows if r[0] == "m (kg)")
    assert row[3:] == [number(fit.crlb["m"]), *(number(fit.experiments[n]["crlb"]["m"]) for n in names),
                       number(fit.intervals["m"]["lower"]), number(fit.intervals["m"]["upper"])]
    assert [r[0] for r in rows if r and r[0] in names] == names


def test_a_flight_ranking_shows_each_flights_shrink_and_bounds(fit, work):
    """The shipped telemetry's flight_design at the (HOSTILE-named) fit, with a candidate whose
    name is markup too, and one that cannot fly (pitch -89.8 deg: the nonrolling frame's singularity)."""
    scenario = shipped("telemetry.yaml", work, {"- name: flight": f"- name: '{HOSTILE}'",
                                               "    - name: repeat ": "    - name: '<i>again</i>' ",
                                               "    - name: spin\n": "    - name: low\n      initial_state: {"
                                               "flight_path_angle_deg: -87.0, angle_of_attack_deg: -2.8}\n"
                                               "    - name: spin\n"})
    ranking = trajmatch.rank_flights(scenario, fit.parameters)
    page = parsed(ranking)
    rows = page.rows()
    assert ["now", "", number(ranking.current["m"])] in rows
    for name in ranking.ranked:
        flight = ranking.flights[name]
        assert [f"{flight['rank']}. {name}", number(flight["shrink"], "{:.3g}x"), number(flight["bounds"]["m"])] in rows
    assert "<i>again</i>" in ranking.ranked
    low = next(r for r in rows if r[0] == "low")
    assert low[1] == "not flown" and "singularity" in low[2] and "low" not in ranking.ranked
