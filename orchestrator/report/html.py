"""report.html: one self-contained page per run (no external files: the figures inline as
base64 PNG), rendered with Jinja2 (autoescaped) from orchestrator/report/templates/.

Formatting only: every number comes in computed, as result.json holds it. Generic over the
design's parameter names and tolerant of keys it does not know (they stay in result.json).
"""

import base64
import math
from pathlib import Path

from rv6dof.frames import STATE_NAMES

from ..io.atomic import write_atomic
from .text import inertia_ratio
from .units import UNITS, j_unit

TEMPLATES = Path(__file__).resolve().parent / "templates"
FIGURE_CAPTIONS = {
    "channels.png": "every weighted channel, largest share of J first, with each design minus the target",
    "flight.png": "altitude and speed, with each design minus the target",
    "J_history.png": "J per SLSQP iteration",
    "motor.png": "the candidate's motor: thrust, propellant, axial specific force",
    "J_surface.png": "the performance surface J (log levels), the constraints and the optimum",
    "cut_ratio.png": "J along constant Ixx / (I - m x_cm^2)",
    "cut_I_max.png": "J along I = I_max",
    "J_histogram.png": "J over the samples",
    "epsilon_histogram.png": "SMM epsilon over the samples",
    "epsilon_channels_histogram.png": "SMM epsilon of each weighted channel over the samples",
}


def _number(value, fmt: str = "{:.5g}") -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float) and not math.isfinite(value):
        return "failed" if math.isnan(value) else str(value)
    return fmt.format(value)


def _percent(value) -> str:
    return "n/a" if value is None else f"{100 * value:.3g} %"


def _parameter_format(name: str) -> str:
    return "{:+.4f}" if name in ("x_cm", "propellant_station") else "{:.4f}"


def design_rows(columns: dict[str, dict], scores: dict[str, tuple]) -> dict:
    """Table 3: the parameters every column has (in first-seen order), the inertia ratio,
    J and epsilon; a column without a value shows it blank."""
    names = list(dict.fromkeys(k for design in columns.values() for k in design))
    rows = [{"label": f"{n} ({UNITS[n]})" if n in UNITS else n,
             "cells": [_number(d.get(n), _parameter_format(n)) if n in d else "" for d in columns.values()]}
            for n in names]
    if all({"m", "x_cm", "Ixx", "I"} <= set(d) for d in columns.values()):
        rows.append({"label": "Ixx/(I - m x_cm^2)",
                     "cells": [_number(inertia_ratio(d), "{:.4f}") for d in columns.values()]})
    rows.append({"label": "J", "cells": [_number(scores[c][0]) if c in scores else "" for c in columns]})
    rows.append({"label": "epsilon (SMM)",
                 "cells": [_number(scores[c][1], "{:.4g}") if c in scores else "" for c in columns]})
    return {"columns": list(columns), "rows": rows}


def channel_rows(summary: dict, weights, shares: dict) -> list[dict]:
    """Weighted channels, largest share first (shares: orchestrator.matching.residuals.shares_by_name)."""
    J, eps = summary.get("J_channels") or {}, summary.get("epsilon_channels") or {}
    weight = dict(zip(STATE_NAMES, weights, strict=True))
    return [{"name": n, "unit": UNITS[n], "weight": f"{weight[n]:g}", "J": _number(J.get(n)),
             "share": _percent(share), "epsilon": _number(eps.get(n), "{:.4g}")}
            for n, share in shares.items()]


def _similarity(summary: dict) -> dict | None:
    s = summary.get("similarity")
    if not s:
        return None
    return {"rules": [{"parameter": r["parameter"], "value": _number(r["value"], "{:+.5f}"),
                       "reason": r["reason"]} for r in s.get("rules", [])],
            "ratios": [{"equation": r["equation"], "median": _number(r["median"], "{:.4g}"),
                        "low": _number(r["low"], "{:.4g}"), "high": _number(r["high"], "{:.4g}"),
                        "state": "matched" if r["matched"] else "UNMATCHED",
                        "description": r["description"]} for r in s.get("ratios", [])]}


def _identifiability(summary: dict, text: str) -> dict | None:
    s = summary.get("identifiability")
    if not s:
        return None
    if "skipped" in s:
        return {"skipped": s["skipped"]}
    parameters = [{"name": p, "unit": UNITS.get(p, ""), "crlb": _number(s["crlb"][p], "{:.3g}"),
                   "crlb_scaled": _percent(s["crlb_scaled"][p]),
                   "change": _percent(s["relative_change_over_range"][p])} for p in s["free"]]
    return {"skipped": None, "parameters": parameters,
            "eigenvalues": ", ".join(_number(e, "{:.3g}") for e in s["eigenvalues"]),
            "condition": _number(s["condition_number"], "{:.3g}"), "text": text}


def _figures(folder: Path, names) -> list[dict]:
    """Each figure of `names` present in `folder`, inlined; an entry is a file name (its caption
    from FIGURE_CAPTIONS) or (file name, caption)."""
    named = [entry if isinstance(entry, tuple) else (entry, FIGURE_CAPTIONS.get(entry, entry)) for entry in names]
    return [{"name": name, "caption": caption, "data": base64.b64encode((folder / name).read_bytes()).decode("ascii")}
            for name, caption in named if (folder / name).is_file()]


def _environment():
    from jinja2 import Environment, FileSystemLoader, StrictUndefined, select_autoescape

    return Environment(loader=FileSystemLoader(TEMPLATES), autoescape=select_autoescape(["j2", "html"]),
                       undefined=StrictUndefined, keep_trailing_newline=True)


def render_report(*, command: str, scenario: str, run: str, facts: list[tuple[str, str]], designs: dict,
                  channels: list[dict], scored: str, weights, summary: dict, identifiability_text: str = "",
                  texts=(), figures=()) -> str:
    """The page's HTML text."""
    return _environment().get_template("report.html.j2").render(
        command=command, scenario=scenario, run=run, facts=facts, designs=designs, channels=channels,
        scored=scored, j_unit=j_unit(weights), similarity=_similarity(summary),
        identifiability=_identifiability(summary, identifiability_text), texts=list(texts),
        figures=list(figures))


def write_report(folder: Path, *, figure_names, **content) -> Path:
    """FOLDER/report.html (replaced atomically) with the figures of `figure_names` inlined."""
    folder = Path(folder)
    html = render_report(figures=_figures(folder, figure_names), **content)
    return write_atomic(folder / "report.html", html)


def _facts(summary: dict, extra: list[tuple[str, str]]) -> list[tuple[str, str]]:
    versions = summary.get("versions", {})
    facts = [("status", f"{summary.get('status', '')} ({summary.get('message') or 'ok'})"), *extra,
             ("FMU", f"{summary.get('fmu_kind', '')}: {summary.get('fmu', '')} "
                     f"(sha256 {summary.get('fmu_sha256', '')})"),
             ("scenario file", f"{summary.get('config', '')} (sha256 {summary.get('config_sha256', '')})"),
             ("versions", ", ".join(f"{k} {v}" for k, v in versions.items()))]
    return [(label, value) for label, value in facts if value]


def _texts(summary: dict, weights) -> list[dict]:
    from types import SimpleNamespace

    from .identifiability import passes_report, robust_report
    from .text import local_optima_table, thrust_comparison_table

    texts = []
    if len(summary.get("local_optima", [])) > 1:
        texts.append({"title": "Local optima", "text": local_optima_table(
            [SimpleNamespace(**o) for o in summary["local_optima"]])})
    if "output_error" in summary:
        texts.append({"title": "Output-error passes", "text": passes_report(summary["output_error"])})
    if "robust" in summary:
        texts.append({"title": "Robust design", "text": robust_report(summary["robust"])})
    if "thrust_comparison" in summary:
        texts.append({"title": "No thrust vs thrust, the same design",
                      "text": thrust_comparison_table(summary["thrust_comparison"], weights)})
    return texts


def write_run_report(folder: Path, *, command: str, summary: dict, designs: dict[str, dict],
                     scores: dict[str, tuple], scored: str, weights, shares: dict, scenario: str,
                     run: str, facts=(), figure_names=()) -> Path:
    """report.html of a simulate or optimize run (summary: its result.json)."""
    from .identifiability import identifiability_report

    identifiability = summary.get("identifiability") or {}
    text = identifiability_report(identifiability) if identifiability and "skipped" not in identifiability else ""
    return write_report(folder, figure_names=figure_names, command=command, scenario=scenario, run=run,
                        facts=_facts(summary, list(facts)), designs=design_rows(designs, scores),
                        channels=channel_rows(summary, weights, shares), scored=scored, weights=weights,
                        summary=summary, identifiability_text=text, texts=_texts(summary, weights))


STATISTICS = ("n", "mean", "p05", "p50", "p95", "max")


def _statistics_row(label: str, stats: dict, probability: bool) -> list[str]:
    cells = [_number(stats.get(k), "{:.4g}") if stats.get("n") else "n/a" for k in STATISTICS]
    return [label, *cells, _number(stats.get("probability"), "{:.3f}") if probability else ""]


def robustness_tables(summary: dict) -> list[dict]:
    """The Monte Carlo's statistics and the nominal vs second design (robustness.json's)."""
    tolerance = summary["epsilon_tolerance"]
    rows = [_statistics_row("J", summary["J"], False), _statistics_row("epsilon", summary["epsilon"], True)]
    rows += [_statistics_row(f"epsilon {n}", s, True) for n, s in summary["epsilon_channels"].items() if s["weighted"]]
    designs = [[label, entry.get("status", ""), _number(entry.get("J")), _number(entry.get("epsilon"), "{:.4g}")]
               for label, entry in (("nominal", summary["nominal"]), ("second design", summary["second_design"]))]
    return [{"id": "statistics", "caption": f"Statistics over {summary['ok']} successful samples of "
             f"{summary['samples']}", "header": ["quantity", *STATISTICS, f"P(epsilon <= {tolerance:g})"],
             "rows": rows},
            {"id": "designs", "caption": "Nominal and second design", "header": ["design", "status", "J", "epsilon"],
             "rows": designs}]


def surface_tables(summary: dict) -> list[dict]:
    """The surface's counts, slice and best grid point (surface.json's)."""
    counts = [[k, str(summary[k])] for k in ("points", "ok", "failed", "errors", "missing")]
    tables = [{"id": "points", "caption": f"{summary['x']} x {summary['y']}, grid "
               f"{summary['grid'][0]} x {summary['grid'][1]}", "header": ["points", "count"], "rows": counts},
              {"id": "slice", "caption": "The slice (the other parameters' values)", "header": ["parameter", "value"],
               "rows": [[f"{k} ({UNITS.get(k, '')})", _number(v, "{:.6g}")] for k, v in summary["slice"].items()]}]
    best = summary.get("best_feasible_grid_point")
    if best:
        tables.append({"id": "best", "caption": "Best feasible grid point", "header": ["quantity", "value"],
                       "rows": [[k, _number(v, "{:.6g}")] for k, v in {**best["design"], "J": best["J"]}.items()]})
    return tables


def write_study_report(folder: Path, *, command: str, scenario: str, summary: dict, tables: list[dict],
                       figure_names, run: str | None = None) -> Path:
    """report.html of a surface or robustness run folder: its tables, notes and figures inline."""
    folder = Path(folder)
    facts = [("status", summary.get("status", "")), ("wall time", f"{summary.get('wall_time_s', 0.0):.1f} s"),
             ("scenario file", f"{summary.get('config', '')} (sha256 {summary.get('config_sha256', '')})"),
             ("FMU sha256", summary.get("fmu_sha256", ""))]
    notes = list(summary.get("notes", [])) + [f["words"] for f in summary.get("identifiability", {}).get("flat", [])]
    html = _environment().get_template("study.html.j2").render(
        command=command, scenario=scenario, run=run or folder.name, facts=[f for f in facts if f[1]], tables=tables,
        notes=notes, figures=_figures(folder, figure_names))
    return write_atomic(folder / "report.html", html)


def identifiability_tables(summary: dict) -> list[dict]:
    """The Cramer-Rao bounds, the cost change over each bound range and the correlations
    (identifiability.json's report)."""
    s = summary["identifiability"]
    bounds = [[f"{p} ({UNITS.get(p, '')})", _number(s["crlb"][p], "{:.3g}"), _percent(s["crlb_scaled"][p]),
               _percent(s["relative_change_over_range"][p])] for p in s["free"]]
    correlation = [[p, *(_number(v, "{:.3f}") for v in row)]
                   for p, row in zip(s["free"], s["correlation"], strict=True)]
    return [{"id": "design", "caption": "The design", "header": ["parameter", "value"],
             "rows": [[k, _number(v, "{:.6g}")] for k, v in summary["design"].items()]},
            {"id": "identifiability", "caption": "Cramer-Rao lower bounds (1 sigma)",
             "header": ["parameter", "bound", "of its bound range", "cost change over its bound range"],
             "rows": bounds},
            {"id": "correlation", "caption": "Parameter correlation (inverse Fisher matrix); eigenvalues "
             + ", ".join(_number(e, "{:.3g}") for e in s["eigenvalues"])
             + f", condition number {_number(s['condition_number'], '{:.3g}')}",
             "header": ["", *s["free"]], "rows": correlation}]
