"""Text of the identifiability report, the weighting passes and the robust comparison.

Formatting only: every number comes in computed, as the plain data of result.json
(orchestrator.studies.identification.report_summary, orchestrator.jobs.optimize_job).
"""

from .units import UNITS


def _matrix(names, rows, fmt="{:>10.3g}") -> list[str]:
    """Rows and columns named; the columns widen for long names (propellant_station)."""
    widths, label = [max(10, len(n) + 2) for n in names], max(8, *(len(n) + 1 for n in names))
    lines = [f"    {'':{label}s}" + "".join(f"{n:>{w}s}" for n, w in zip(names, widths, strict=True))]
    for name, row in zip(names, rows, strict=True):
        lines.append(f"    {name:{label}s}"
                     + "".join(f"{fmt.format(v):>{w}s}" for v, w in zip(row, widths, strict=True)))
    return lines


def identifiability_report(s: dict, *, centre_reused: bool = True) -> str:
    """The report of one design (report_summary's dict)."""
    free, channels = s["free"], s["channels"]
    n = len(free)
    centre = "the optimum's own trajectory reused as the centre" if centre_reused else "plus the centre"
    lines = [f"Identifiability ({s['trajectories_flown']} extra trajectories: central differences, "
             f"step {s['step_scaled']:g} of each bound range, 2n = {2 * n}, {centre})",
             "  sensitivity: RMS over time of d(channel)/d(parameter), per bound range (share of the "
             "cost's curvature in brackets):",
             f"    {'channel':8s}" + "".join(f"{p:>20s}" for p in free)]
    for c in channels:
        row = "".join(f"{s['sensitivity_rms'][c][p]:>11.3g} ({100 * s['curvature_share'][c][p]:5.1f}%)"
                      for p in free)
        lines.append(f"    {c:8s}{row}  {UNITS[c]}")
    sources = {v["source"] for v in s["noise"].values()}
    source = ("stated in objective.noise" if sources == {"stated"} else
              "estimated from the residuals at this design (RMS of candidate - target; the mismatch is "
              "systematic, so the bounds are indicative)" if sources == {"estimated"} else
              "stated in objective.noise where given, else estimated from the residuals")
    lines.append(f"  noise sigma per sample ({source}): "
                 + ", ".join(f"{c} {v['sigma']:.3g} {UNITS[c]}" for c, v in s["noise"].items()))
    lines.append("  Fisher information (scaled parameters): eigenvalues "
                 + ", ".join(f"{e:.3g}" for e in s["eigenvalues"])
                 + f"; condition number {s['condition_number']:.3g}")
    lines.append("  parameter correlation (from the inverse Fisher matrix):")
    lines += _matrix(free, s["correlation"], "{:>10.3f}")
    lines.append("  Cramer-Rao lower bounds (1 sigma):")
    for p in free:
        lines.append(f"    {p:6s} {s['crlb'][p]:10.3g} {UNITS[p]:7s} "
                     f"({100 * s['crlb_scaled'][p]:.3g} % of its bound range)")
    lines.append("  cost change for a move over each whole bound range (Gauss-Newton, others held): "
                 + ", ".join(f"{p} {100 * s['relative_change_over_range'][p]:.3g} %" for p in free))
    lines += _flat_lines(s)
    return "\n".join(lines)


def _flat_lines(s: dict) -> list[str]:
    if not s["flat"]:
        return ["  flat: none (every parameter and direction moves the cost by >= 1 % over a bound range)"]
    lines = ["  flat (cost change < 1 % over a bound range):"]
    for f in s["flat"]:
        text = f"    {f['words']}; not determined by this trajectory"
        if f.get("similarity_rule"):
            rule = f["similarity_rule"]
            text += f"; set by the similarity rule '{rule['reason']}' ({f['parameter']} = {rule['value']:.6g})"
        elif f["parameter"]:
            text += f"; attributed to {f['parameter']} (no similarity rule sets it)"
        lines.append(text)
    fb = s.get("flat_fallback")
    if fb is None:
        return lines
    if not fb["enabled"]:
        lines.append("  flat_fallback: off: the optimiser's values stand")
    elif fb["applied"]:
        moves = ", ".join(f"{p} {v['optimum']:.6g} -> {v['value']:.6g}" for p, v in fb["parameters"].items())
        lines.append(f"  flat_fallback: {moves} (similarity value), the other parameters optimised again "
                     f"({fb['evaluations']} trajectories): cost {fb['cost_before']:.6g} -> {fb['cost_after']:.6g}")
    else:
        lines.append("  flat_fallback: on; no flat parameter has a similarity rule")
    return lines


def passes_report(s: dict) -> str:
    """Output-error passes: R per pass and its change."""
    lines = [f"output error: {s['passes']} passes, R {'converged' if s['converged'] else 'NOT converged'}"]
    for k, (change, J) in enumerate(zip(s["R_change"], s["J"], strict=True)):
        lines.append(f"  pass {k + 1}: J {J:.6g}, max relative change of R after it {change:.3g}")
    return "\n".join(lines)


def robust_report(r: dict) -> str:
    """Nominal and robust optima side by side on the check samples."""
    c = r["comparison"]
    if c is None:
        return (f"Robust design: stopped after {r['trajectories']} trajectories (status {r['status']}); "
                "the two optima were not compared")
    names = list(c["designs"])
    spread = f" + {r['k']:g} std" if r["k"] else ""
    lines = [f"Robust design: mean{spread} of the cost over "
             f"{r['samples']} dispersed cases (seed {r['seed']}, common random numbers), "
             f"{r['trajectories']} trajectories; compared on {c['samples']} fresh cases (seed {c['seed']}):",
             f"  {'':28s}" + "".join(f"{n:>16s}" for n in names)]
    nan = float("nan")
    rows = [("m (kg)", lambda d: f"{d['design']['m']:.4f}"),
            ("x_cm (m)", lambda d: f"{d['design']['x_cm']:+.4f}"),
            ("Ixx (kg m^2)", lambda d: f"{d['design']['Ixx']:.4f}"),
            ("I (kg m^2)", lambda d: f"{d['design']['I']:.4f}"),
            ("nominal J", lambda d: f"{d['J_nominal']:.5g}"),
            ("mean J", lambda d: f"{d['J'].get('mean', nan):.5g}"),
            ("95th percentile J", lambda d: f"{d['J'].get('p95', nan):.5g}"),
            (f"P(epsilon <= {c['epsilon_tolerance']:g})",
             lambda d: f"{d['P_epsilon_under_tolerance']['probability']:.3f}"),
            ("failed samples", lambda d: f"{d['failed']}")]
    for label, cell in rows:
        lines.append(f"  {label:28s}" + "".join(f"{cell(c['designs'][n]):>16s}" for n in names))
    return "\n".join(lines)
