"""A short synthetic matching case with a known answer (fast: 44 steps of 0.04 s).

The target is the lightweight vehicle flown with TRUE (inside the bounds), from
262,000 ft down to 245,000 ft (1.76 s, where the air is dense enough for the
aerodynamic moments to matter); the candidate's free parameters are x_cm and
Ixx, m and I are held at their true values. The weights are 1/sigma^2 of the
stated measurement noise, so J is the output-error cost of that noise.
"""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "models" / "scenarios" / "example.yaml"
TRUE = {"m": 12.0, "x_cm": -0.03, "Ixx": 0.65, "I": 5.2}
NOISE = {"v": 0.05, "w": 0.05, "q": 1.0e-4, "r": 1.0e-4}


def synthetic_text(fmu: Path, *, free=("x_cm", "Ixx"), spin: float | None = None, extra_objective: str = "",
                   weights: str | None = None) -> str:
    text = EXAMPLE.read_text()
    text = text.replace("../vehicles/", f"{ROOT / 'models' / 'vehicles'}/")
    text = text.replace("../../build/RV6DOF.fmu", str(fmu))
    vehicle = f"{ROOT / 'models' / 'vehicles'}/"
    values = ", ".join(f"{k}: {v}" for k, v in TRUE.items())
    text = text.replace(f"    vehicle: {vehicle}full_weight.yaml",
                        f"    vehicle: {vehicle}lightweight.yaml\n    parameters: {{{values}}}")
    text = text.replace(f"    vehicle: {vehicle}lightweight.yaml\n  candidate:",
                        f"    vehicle: {vehicle}lightweight.yaml\n  candidate:")
    text = re.sub(r"(  candidate:\n    vehicle: [^\n]+)", rf"\1\n    parameters: {{{values}}}", text, count=1)
    text = text.replace("altitude_ft: 400000", "altitude_ft: 262000")
    text = text.replace("step_s: 0.01 ", "step_s: 0.04 ").replace("max_step_s: 0.02 ", "max_step_s: 0.04 ")
    if spin is not None:
        text = re.sub(r"p_bar_rad_s: [0-9.]+", f"p_bar_rad_s: {spin}", text, count=1)
    noise = ", ".join(f"{k}: {v}" for k, v in NOISE.items())
    w = weights or ", ".join(f"{k}: {1 / v**2:.12g}" for k, v in NOISE.items())
    text = re.sub(r"  weights: \{[^}]*\}", f"  weights: {{{w}}}\n  noise: {{{noise}}}{extra_objective}", text)
    text = re.sub(r"  constraints:.*?\n  method:", "  method:", text, flags=re.S)
    text = re.sub(r"  free: \[[^\]]*\]", f"  free: [{', '.join(free)}]", text)
    text = re.sub(r"  bounds:\s*#[^\n]*\n(    [^\n]*\n)+",
                  "  bounds:\n" + "".join(f"    {k}: {b}\n" for k, b in
                                          (("m", "[1.0e-6, 14.996]"), ("x_cm", "[-0.125, 0.125]"),
                                           ("Ixx", "[0.5, 0.8]"), ("I", "[3.0, 6.234375]"))), text)
    return text


def write_synthetic(folder: Path, fmu: Path, name: str = "synthetic.yaml", **options) -> Path:
    path = Path(folder) / name
    path.write_text(synthetic_text(fmu, **options))
    return path
