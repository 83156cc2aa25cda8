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


def design_table(columns: dict[str, dict], scores: dict[str, tuple[float, float]] | None = None) -> str:
    """Designs side by side (Table 3 layout), with Ixx/(I - m x_cm^2) and optional (J, epsilon)."""
    names = list(columns)
    width = max(14, *(len(n) + 2 for n in names))
    lines = [f"{'':22s}" + "".join(f"{n:>{width}s}" for n in names)]
    for key, label, fmt in ROWS:
        lines.append(f"{label:22s}" + "".join(f"{fmt.format(columns[n][key]):>{width}s}" for n in names))
    lines.append(f"{'Ixx/(I - m x_cm^2)':22s}"
                 + "".join(f"{inertia_ratio(columns[n]):>{width}.4f}" for n in names))
    if scores:
        lines.append(f"{'J':22s}" + "".join(
            f"{_number(scores[n][0]) if n in scores else '':>{width}s}" for n in names))
        lines.append(f"{'epsilon (SMM)':22s}" + "".join(
            f"{_number(scores[n][1]) if n in scores else '':>{width}s}" for n in names))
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


def channel_table(j_channels, eps_channels, weights) -> str:
    lines = [f"{'channel':8s} {'weight':>7s} {'J part':>12s} {'epsilon':>10s}"]
    for name, w, j, e in zip(STATE_NAMES, weights, j_channels, eps_channels, strict=False):
        lines.append(f"{name:8s} {w:7g} {j:12.5g} {e:10.4g}")
    return "\n".join(lines)


def local_optima_table(optima) -> str:
    lines = [f"{'start':14s} {'status':15s} {'J':>12s} {'m':>8s} {'x_cm':>8s} {'Ixx':>8s} {'I':>8s}  active"]
    for o in optima:
        d = o.design
        lines.append(f"{o.start:14s} {o.status:15s} {o.J:12.5g} {d['m']:8.4f} {d['x_cm']:+8.4f} "
                     f"{d['Ixx']:8.4f} {d['I']:8.4f}  {', '.join(o.active) or '-'}")
    return "\n".join(lines)
