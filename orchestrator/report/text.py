"""Text reports: the method's Table 3 layout, the similarity report, run summaries.

Formatting only: every number comes in computed.
"""

from rv6dof.frames import STATE_NAMES
from rv6dof.vehicle import MassProperties

from ..matching.similarity import SimilarityGuess

ROWS = (("m", "m (kg)", "{:.4f}"), ("x_cm", "x_cm (m)", "{:+.4f}"), ("Ixx", "Ixx (kg m^2)", "{:.4f}"),
        ("I", "I (kg m^2)", "{:.4f}"))


def inertia_ratio(design: dict) -> float:
    """Ixx / (I - m x_cm^2)."""
    return MassProperties.from_design(design).inertia_ratio


PROPELLANT_ROWS = (("propellant_mass", "m_p (kg)", "{:.4f}"), ("propellant_station", "x_p (m)", "{:+.4f}"))
MOTOR_ROWS = (("total_impulse_N_s", "total impulse (N s)", "{:.1f}"), ("peak_thrust_N", "peak thrust (N)", "{:.1f}"),
              ("burn_time_s", "burn time (s)", "{:.2f}"), ("propellant_left_kg", "propellant left (kg)", "{:.4f}"))


def design_table(columns: dict[str, dict], scores: dict[str, tuple[float, float]] | None = None,
                 motor: dict[str, dict] | None = None) -> str:
    """Designs side by side (Table 3 layout), with Ixx/(I - m x_cm^2) and optional (J, epsilon).

    With propellant in any column: its mass and station and the launch mass m + m_p; motor
    (column -> result.json's motor section): the flight's total impulse, peak thrust, burn
    time and propellant left. A column without the value shows it blank.
    """
    names = list(columns)
    width = max(14, *(len(n) + 2 for n in names))

    def row(label: str, cells) -> str:
        return f"{label:22s}" + "".join(f"{c:>{width}s}" for c in cells)

    def cells(source: dict, key: str, fmt: str):
        return [fmt.format(source[n][key]) if key in source.get(n, {}) else "" for n in names]

    lines = [row("", names)]
    lines += [row(label, cells(columns, key, fmt)) for key, label, fmt in ROWS]
    lines.append(row("Ixx/(I - m x_cm^2)", [f"{inertia_ratio(columns[n]):.4f}" for n in names]))
    if any("propellant_mass" in c for c in columns.values()):
        lines += [row(label, cells(columns, key, fmt)) for key, label, fmt in PROPELLANT_ROWS]
        lines.append(row("m + m_p (kg)", [f"{c['m'] + c.get('propellant_mass', 0.0):.4f}"
                                          for c in columns.values()]))
    if motor:
        lines += [row(label, cells(motor, key, fmt)) for key, label, fmt in MOTOR_ROWS]
    if scores:
        lines.append(row("J", [_number(scores[n][0]) if n in scores else "" for n in names]))
        lines.append(row("epsilon (SMM)", [_number(scores[n][1]) if n in scores else "" for n in names]))
    return "\n".join(lines)


def thrust_comparison_table(comparison: dict, weights) -> str:
    """No thrust vs thrust (result.json's thrust_comparison): per window J, epsilon, the speed
    channel's epsilon and epsilon per weighted channel; then the lowest altitude with the
    speed matched."""
    flights = {k: v for k, v in comparison["flights"].items() if v["ok"]}
    windows = comparison["windows"]
    columns = [(f, w) for w in windows for f in flights]
    lines = [f"{'':22s}" + "".join(f"{f:>14s}" for f, _ in columns),
             f"{'window':22s}" + "".join(f"{w:>14s}" for _, w in columns)]

    def row(label: str, value) -> str:
        return f"{label:22s}" + "".join(f"{value(flights[f][w]):>14s}" for f, w in columns)

    lines.append(row("J", lambda s: _number(s["J"])))
    lines.append(row("epsilon (SMM)", lambda s: _number(s["epsilon"])))
    lines.append(row("speed epsilon", lambda s: f"{s['speed_epsilon']:.3g}"))
    for name, w in zip(STATE_NAMES, weights, strict=True):
        if w:
            lines.append(row(f"epsilon {name}", lambda s, name=name: f"{s['epsilon_channels'][name]:.3g}"))
    lines.append("windows: " + "; ".join(f"{w} {v['label']}" for w, v in windows.items()))
    tolerance = comparison["speed_matched_tolerance"]
    for f, entry in flights.items():
        matched = entry["speed_matched_to"]
        where = ("the whole window" if matched["whole_window"]
                 else f"{matched['altitude_ft']:,.0f} ft (t = {matched['time_s']:.2f} s)")
        lines.append(f"{f}: speed matched (|dV|/V <= {tolerance:g}) down to {where}; "
                     f"max |dV|/V {matched['max_relative_error']:.3g}")
    lines += [f"{f}: failed: {v['message']}" for f, v in comparison["flights"].items() if not v["ok"]]
    return "\n".join(lines)


def _number(value: float) -> str:
    return "failed" if value != value else f"{value:.5g}"


def similarity_report(guess: SimilarityGuess) -> str:
    lines = ["Similarity rules (method step 1):"]
    lines += [f"  {rule.parameter:5s} = {rule.value:+.5f}   {rule.reason}" for rule in guess.rules]
    lines.append("Similarity ratios along the reference trajectory (candidate / reference;"
                 " median [min, max]):")
    for r in guess.ratios:
        state = "matched" if r.matched else "UNMATCHED"
        lines.append(f"  Eq. {r.equation:6s} {r.median:10.4g} [{r.low:.4g}, {r.high:.4g}]  {state:9s}"
                     f"  {r.description}")
    unmatched = ", ".join(f"Eq. {r.equation}" for r in guess.unmatched) or "none"
    lines.append(f"Unmatched: {unmatched}")
    return "\n".join(lines)


def channel_table(j_channels: dict, eps_channels: dict, weights) -> str:
    """Weight, part of J and SMM epsilon per channel ({name: value}, result.json's form)."""
    lines = [f"{'channel':8s} {'weight':>7s} {'J part':>12s} {'epsilon':>10s}"]
    for name, w in zip(STATE_NAMES, weights, strict=True):
        lines.append(f"{name:8s} {w:7g} {j_channels[name]:12.5g} {eps_channels[name]:10.4g}")
    return "\n".join(lines)


def local_optima_table(optima) -> str:
    lines = [f"{'start':14s} {'status':15s} {'J':>12s} {'m':>8s} {'x_cm':>8s} {'Ixx':>8s} {'I':>8s}  active"]
    for o in optima:
        d = o.design
        lines.append(f"{o.start:14s} {o.status:15s} {o.J:12.5g} {d['m']:8.4f} {d['x_cm']:+8.4f} "
                     f"{d['Ixx']:8.4f} {d['I']:8.4f}  {', '.join(o.active) or '-'}")
    return "\n".join(lines)


def experiment_lines(summary: dict) -> list[str]:
    """One line per experiment of a fit or a simulate run: its J (weight, reference), or why it failed."""
    return [f"experiment {n}: J {e['J']:.6g} (weight {e['weight']:g}; reference {e['reference']})"
            + (f": failed, {e['message']}" if "message" in e else "")
            for n, e in summary.get("experiments", {}).items()]


def sequential_lines(summary: dict) -> list[str]:
    """The fits alone before the joint fit (result.json's sequential_start), none without them."""
    record = summary.get("sequential_start")
    if not record:
        return []
    alone = ", then ".join(f"{f['experiment']} ({f['status']}, J {f['J']:.6g})" for f in record["fits"])
    return [f"started one experiment at a time, least informative first: {alone}; "
            f"{record['trajectories']} trajectories before the joint fit"]


def fit_table(summary: dict, value: str = "fit") -> str:
    """The fit over several experiments: each parameter, its Cramer-Rao bound from all the
    experiments together (and corrected for coloured residuals, where computed) and from each
    alone (inf or > its range: not determined there); then the well-determined combinations and
    any whiteness warning."""
    parameters = summary["parameters"]
    cramer_rao = summary.get("cramer_rao") or {}
    bounds = cramer_rao.get("bounds") or {}
    corrected = (cramer_rao.get("corrected_bounds") or {}).get("all")
    columns = ["all"] + [k for k in bounds if k != "all"]
    head = f"{'parameter':18s} {value:>12s}" + "".join(f" {('CRLB ' + c)[:16]:>16s}" for c in columns[:1])
    head += f" {'corrected all':>16s}" if corrected else ""
    head += "".join(f" {('CRLB ' + c)[:16]:>16s}" for c in columns[1:])
    lines = [head]
    for name, value in parameters.items():
        cells = [bounds.get(c, {}).get(name, float("nan")) for c in columns]
        if corrected:
            cells.insert(1, corrected.get(name, float("nan")))
        lines.append(f"{name:18s} {value:12.6g}" + "".join(f" {b:16.4g}" for b in cells))
    lines += interval_lines(summary.get("intervals"))
    if cramer_rao.get("combinations"):
        lines += ["", *combination_lines(cramer_rao["combinations"])]
    lines += ["", *experiment_lines(summary), *sequential_lines(summary)]
    unavailable = cramer_rao.get("unavailable")
    if unavailable:
        lines += ["", f"warning: {unavailable}; the fit above stands, its uncertainty is unknown"]
    lines += [f"warning: {w}" for w in cramer_rao.get("warnings") or []]
    return "\n".join(lines)


def interval_lines(intervals: dict | None) -> list[str]:
    """result.json's intervals (studies.intervals): each parameter's 95 % interval, its kind and
    why; an end on a bound marked open; nothing where there are none."""
    if not intervals:
        return []
    if "unavailable" in intervals:
        return ["", f"95 % intervals: none ({intervals['unavailable']})"]

    def end(found: dict, side: str) -> str:
        return f"{found[side]:.6g}" + (" (bound)" if found[f"{side}_open"] else "")

    lines = ["", f"{'95 % interval':18s} {'lower':>18s} {'upper':>18s}  kind: why"]
    for name, found in intervals.items():
        lines.append(f"{name:18s} {end(found, 'lower'):>18s} {end(found, 'upper'):>18s}  "
                     f"{found['method']}: {found['why']}")
    return lines


def combination_lines(combinations: dict, directions: int = 2) -> list[str]:
    """The named combinations' relative bounds (plain, corrected for colour) and the best
    determined eigen-directions of F (result.json's cramer_rao.combinations; there also each
    parameter alone, relative)."""
    from ..matching.combinations import PARAMETER_ALONE, direction_text

    named = [r for r in combinations["named"] if r["meaning"] != PARAMETER_ALONE]
    corrected = all("corrected" in r for r in named)
    lines = [f"{'determined (1 sigma)':22s} {'value':>12s} {'CRLB':>10s}"
             + (f" {'corrected':>10s}" if corrected else "")]
    for row in named:
        lines.append(f"{row['name']:22s} {row['value']:12.6g} {100 * row['plain']['relative']:9.3g}%"
                     + (f" {100 * row['corrected']['relative']:9.3g}%" if corrected else ""))
    for d in combinations["directions"][:directions]:
        form = f"= {d['matches']}, cos {d['cosine']:.3f}" if d["matches"] else \
            f"closest {d['closest']}, cos {d['cosine']:.2f}"
        lines.append(f"eigen-direction {direction_text(d)}: {d['bound']:.3g} of a bound range ({form})")
    return lines


def profile_line(profile: dict) -> str:
    """A fit's profile-likelihood interval (result.json's profile) as one line."""
    if "unavailable" in profile:
        return f"warning: {profile['unavailable']}"

    def end(side: str) -> str:
        return f"{profile[side]:.6g}" + (" (its bound: open)" if profile[f"{side}_open"] else "")

    return (f"profile of {profile['parameter']}: 95 % interval [{end('lower')}, {end('upper')}] around "
            f"{profile['value']:.6g} (chi-square within {profile['level']:.2f} of its minimum "
            f"{profile['chi_square_min']:.6g}, the others refitted)")


def flight_ranking_rows(summary: dict) -> tuple[list[str], list[list[str]]]:
    """rank-flights' table: per candidate its rank, shrink and each chosen parameter's bound with it
    (the scenario's own bounds first, as "now"), or why it was not flown."""
    parameters = summary["parameters"]
    header = ["rank", "flight", "shrink", *(f"CRLB {p}" for p in parameters)]
    rows = [["", "now: " + ", ".join(summary["current"]["experiments"]), "",
             *(f"{summary['current']['bounds'][p]:.4g}" for p in parameters)]]
    for f in summary["flights"]:
        if "unavailable" in f:
            rows.append(["-", f["name"], "", f"not flown: {f['unavailable']}", *([""] * (len(parameters) - 1))])
        else:
            rows.append([str(f["rank"]), f["name"], f"{f['shrink']:.3g}x",
                         *(f"{f['bounds'][p]:.4g}" for p in parameters)])
    return header, rows


def flight_ranking_table(summary: dict) -> str:
    """flight_ranking_rows as fixed-width text."""
    header, rows = flight_ranking_rows(summary)
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    return "\n".join("  ".join(str(c).ljust(w) if i < 2 else str(c).rjust(w)
                               for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip()
                     for r in [header, *rows])
