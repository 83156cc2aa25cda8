"""Jupyter's display of the API's results (their `_repr_html_`, docs/api.md "In a notebook"):
a compact table of the status, J, the parameters with their Cramer-Rao bounds, the fit quality,
each experiment and channel, and the run folder's figure inline (base64 PNG) with a link to its
report.html.

Formatting only: every number comes in computed, as the result holds it. Every text (a message,
an experiment's or a file's name, a path) goes through html.escape, in cells and attributes.
The result objects are read by their fields (orchestrator.api), not imported: api sits above.
"""

import base64
import html
import math
from collections.abc import Iterable, Mapping
from pathlib import Path

from .units import UNITS

MAX_INLINE_BYTES = 4_000_000
"""A figure larger than this is linked, not inlined (a notebook carries its outputs)."""
FIGURES = {"SimulationResult": ("channels.png",), "OptimisationResult": ("channels.png",),
           "SurfaceResult": ("J_surface.png",),
           "RobustnessResult": ("J_histogram.png",)}
"""The figure each result shows from its run folder (the first there), as report.html names them
(an IdentifiabilityResult has no folder field: identify's out holds no figure)."""
STYLE = ("<style>.trajmatch-result table{border-collapse:collapse;margin:0.3em 0}"
         ".trajmatch-result th,.trajmatch-result td{border:1px solid #ccc;padding:0.1em 0.5em;text-align:left}"
         ".trajmatch-result caption{text-align:left}</style>")
"""One style sheet per display, its rules scoped to the result's <div>."""


def text(value) -> str:
    """Any value as HTML-escaped text (quotes too: safe in an attribute)."""
    return html.escape(str(value), quote=True)


def number(value, fmt: str = "{:.6g}") -> str:
    """A number as text: 'n/a' for None, 'nan'/'inf' as such, else `fmt`."""
    if value is None:
        return "n/a"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, int) and fmt == "{:.6g}":       # counts: every digit
        return str(value)
    return fmt.format(value)


def label(name: str) -> str:
    """'name (unit)' for the parameters and channels whose unit the reports know."""
    unit = UNITS.get(name)
    return f"{name} ({unit})" if unit else name


def table(header: Iterable[str], rows: Iterable[Iterable], caption: str = "") -> str:
    """A <table> of plain-text cells (each escaped here): a header row, then the rows."""
    head = "".join(f"<th>{text(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{text(c)}</td>" for c in row) + "</tr>" for row in rows)
    title = f"<caption>{text(caption)}</caption>" if caption else ""
    return f"<table>{title}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def facts(pairs: Iterable[tuple[str, object]]) -> str:
    """A two-column table of (what, value) without a header."""
    rows = "".join(f"<tr><th>{text(k)}</th><td>{text(v)}</td></tr>" for k, v in pairs)
    return f"<table><tbody>{rows}</tbody></table>"


def _heading(kind: str, status: str, message: str) -> str:
    tail = f": {text(message)}" if message else ""
    return f"<p><strong>{text(kind)}</strong> <code>{text(status)}</code>{tail}</p>"


def _folder(kind: str, out: Path | None) -> str:
    """The run folder's figure inline (the first of FIGURES[kind] there) and a link to its report."""
    if out is None:
        return "<p>no run folder (out=None)</p>"
    out = Path(out)
    parts = []
    for name in FIGURES[kind]:
        figure = out / name
        if figure.is_file() and figure.stat().st_size <= MAX_INLINE_BYTES:
            data = base64.b64encode(figure.read_bytes()).decode("ascii")
            parts.append(f'<img alt="{text(name)}" style="max-width:100%" src="data:image/png;base64,{data}">')
            break
    report = out / "report.html"
    if report.is_file():
        parts.append(f'<p><a href="{text(report.as_uri())}" target="_blank">report.html</a> in '
                     f"<code>{text(out)}</code></p>")
    else:
        parts.append(f"<p>run folder <code>{text(out)}</code></p>")
    return "".join(parts)


def _channels(J_channels: Mapping, epsilon_channels: Mapping) -> str:
    """The channels with a part of J (the weighted ones), largest part first, with its share."""
    parts = {name: J for name, J in J_channels.items() if isinstance(J, (int, float)) and J > 0}
    total = sum(parts.values())
    rows = [(label(name), number(J), f"{100 * J / total:.3g} %", number(epsilon_channels.get(name), "{:.4g}"))
            for name, J in sorted(parts.items(), key=lambda item: -item[1])]
    if not rows:
        return ""
    return table(("channel", "J_i", "share of J", "epsilon_i"), rows, "channels with a part of J")


def _experiments(experiments: Mapping) -> str:
    if not experiments:
        return ""
    rows = [(name, number(e.get("weight")), number(e.get("J")), number(e.get("epsilon"), "{:.4g}"),
             e.get("reference", "")) for name, e in experiments.items()]
    return table(("experiment", "weight", "J", "epsilon", "reference"), rows, "experiments")


def _fit_quality(quality: Mapping | None) -> str:
    if not quality:
        return ""
    rows = [("chi-square", number(quality.get("chi_square"))),
            ("samples", number(quality.get("samples"))),
            ("degrees of freedom", number(quality.get("degrees_of_freedom"))),
            ("per degree of freedom", f"{number(quality.get('per_degree_of_freedom'), '{:.4g}')} (the stated "
                                      f"noise alone: 1 +- {number(quality.get('expected_spread'), '{:.2g}')})")]
    warning = f"<p>{text(quality['warning'])}</p>" if quality.get("warning") else ""
    return "<p>fit quality</p>" + facts(rows) + warning


def _parameters(columns: Mapping[str, Mapping], names: Iterable[str]) -> str:
    """Parameters down, columns (design -> {name: value}) across; a missing value blank."""
    rows = [(label(name), *(number(values.get(name)) if name in values else "" for values in columns.values()))
            for name in names]
    return table(("parameter", *columns), rows)


def simulation_html(result) -> str:
    """A SimulationResult: ok or failed, J, epsilon, the design, the experiments, the channels."""
    s = result.summary
    status = "ok" if result.ok else "failed"
    parts = [_heading("SimulationResult", status, result.message),
             facts((("J", number(result.J)), ("epsilon (SMM)", number(result.epsilon, "{:.4g}")))),
             _parameters({"design": result.design}, result.design),
             _fit_quality(s.get("fit_quality")),
             _experiments(s.get("experiments") or {}),
             _channels(result.J_channels, result.epsilon_channels),
             _folder("SimulationResult", result.out)]
    return _wrap(parts)


def optimisation_html(result) -> str:
    """An OptimisationResult: status, J from the start to the optimum, each parameter's start,
    optimum, 1-sigma Cramer-Rao bound and 95 % interval (result.intervals), the active bounds,
    the fit quality, the experiments (with their own bounds) and the channels."""
    s = result.summary
    columns: dict[str, Mapping] = {"start": result.initial_guess, "optimum": result.parameters}
    if result.crlb:
        columns["CRLB (1 sigma)"] = result.crlb
    for name, e in result.experiments.items():
        if e.get("crlb") and len(result.experiments) > 1:
            columns[f"CRLB {name}"] = e["crlb"]
    for side in ("lower", "upper"):
        if result.intervals:
            columns[f"95 % {side}"] = {name: i[side] for name, i in result.intervals.items()}
    active = s.get("active_bounds") or ()
    parts = [_heading("OptimisationResult", result.status, result.message),
             facts((("J", number(result.J)), ("J at the start", number(result.J_initial)),
                    ("epsilon (SMM)", number(result.epsilon, "{:.4g}")),
                    ("iterations", number(result.iterations)), ("evaluations", number(result.evaluations)),
                    ("active bounds", "; ".join(str(a) for a in active) or "none"))),
             _parameters(columns, result.parameters),
             _fit_quality(s.get("fit_quality")),
             _experiments(result.experiments),
             _channels(result.J_channels, result.epsilon_channels),
             _folder("OptimisationResult", result.out)]
    return _wrap(parts)


def identifiability_html(result) -> str:
    """An IdentifiabilityResult: the free parameters at the design with their 1-sigma bounds,
    the condition number, the Fisher matrix's eigenvalues and the flat directions."""
    s = result.summary
    rows = [(label(name), number(result.design.get(name)), number(result.crlb.get(name)),
             number(_relative(result.crlb.get(name), result.design.get(name)), "{:.3g} %"))
            for name in result.free]
    parts = [_heading("IdentifiabilityResult", s.get("status", ""), s.get("message", "")),
             facts((("condition number", number(result.condition_number, "{:.4g}")),
                    ("eigenvalues", ", ".join(number(v, "{:.4g}") for v in result.eigenvalues)))),
             table(("parameter", "design", "CRLB (1 sigma)", "CRLB / |design|"), rows),
             ("<p>flat directions:</p><ul>" + "".join(f"<li>{text(f)}</li>" for f in result.flat) + "</ul>"
              if result.flat else "<p>no flat direction</p>")]
    return _wrap(parts)


def flight_ranking_html(result) -> str:
    """A FlightRanking: the chosen parameters' bounds now, then each candidate flight's with it
    added and its shrink, best first; a flight not flown with why."""
    s = result.summary
    rows = [("now", "", *(number(result.current.get(p)) for p in result.parameters))]
    for name, flight in result.flights.items():
        if "rank" in flight:
            rows.append((f"{flight['rank']}. {name}", number(flight["shrink"], "{:.3g}x"),
                         *(number(flight["bounds"].get(p)) for p in result.parameters)))
        else:
            rows.append((name, "not flown", text(flight.get("unavailable", "")),
                         *([""] * (len(result.parameters) - 1))))
    parts = [_heading("FlightRanking", s.get("status", ""), s.get("message", "")),
             facts((("criterion", f"{result.criterion}-optimal"), ("like", s.get("like", "")),
                    ("trajectories", number(s.get("trajectories"))))),
             table(("flight", "shrink", *(f"CRLB {label(p)}" for p in result.parameters)), rows)]
    return _wrap(parts)


def _relative(bound, value):
    if bound is None or not value:
        return None
    return 100 * bound / abs(value)


def surface_html(result) -> str:
    """A SurfaceResult: the points flown, the slice, the best feasible grid point."""
    s = result.summary
    best = result.best
    parts = [_heading("SurfaceResult", s.get("status", ""), ""),
             facts((("axes", f"{s.get('x', '')} x {s.get('y', '')}"),
                    ("points", number(result.points)), ("ok", number(result.ok)), ("failed", number(result.failed)),
                    ("slice", ", ".join(f"{k} = {number(v)}" for k, v in result.slice.items()) or "none"),
                    ("best J (grid)", number(best["J"]) if best else "n/a"))),
             _parameters({"best grid point": best["design"]}, best["design"]) if best else "",
             _folder("SurfaceResult", result.out)]
    return _wrap(parts)


STATISTICS = ("n", "mean", "std", "min", "p05", "p50", "p95", "max")


def robustness_html(result) -> str:
    """A RobustnessResult: the samples flown and the statistics of J and epsilon."""
    s = result.summary
    rows = [(what, *(number(stats.get(k)) for k in STATISTICS)) for what, stats in
            (("J", result.J), ("epsilon (SMM)", result.epsilon))]
    probability = result.epsilon.get("probability")
    tolerance = s.get("epsilon_tolerance")
    parts = [_heading("RobustnessResult", s.get("status", ""), ""),
             facts((("samples", number(result.samples)), ("ok", number(result.ok)),
                    ("failed", number(result.failed)),
                    (f"P(epsilon <= {number(tolerance)})", number(probability, "{:.4g}")))),
             table(("", *STATISTICS), rows),
             _folder("RobustnessResult", result.out)]
    return _wrap(parts)


def _wrap(parts: Iterable[str]) -> str:
    return '<div class="trajmatch-result">' + STYLE + "".join(parts) + "</div>"
