"""Generate models/atmosphere/us1976.csv (US Standard Atmosphere 1976, 0-1000 km).

Source: U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562, NASA-TM-X-74335) as
computed by the ussa1976 package (PyPI, MIT; species integration above 86 km).
ussa1976 is a heavy dev-only dependency, never needed at run time.

Regenerate from the repository root with:

    .venv/bin/pip install ussa1976==0.3.4
    .venv/bin/python scripts/generate_atmosphere_table.py

The altitude grid is uniform so the run-time lookup (rv6dof.atmosphere) is O(1)
by index. The script picks the coarsest spacing in CANDIDATE_SPACINGS_M whose
linear interpolation (of log for pressure, density, number density and mean
free path; of the value for temperature, speed of sound and molar mass) stays
within MAX_REL_ERROR of ussa1976 at grid midpoints, random altitudes and the
layer boundaries, and fails if none does. The error is largest at the kinks of
the temperature profile (11.02 and 47.35 km), so it depends on where the kinks
fall in an interval, not only on the spacing.

Derived columns:
    molar mass M: sum(n_i M_i) / sum(n_i) over species above 86 km,
        ussa1976's sea-level M0 = 0.0289644 kg/mol at and below 86 km;
    speed of sound a = sqrt(1.4 * 8.31446 * T / M) [m/s];
    mean free path lambda = sqrt(2) / (2 pi sigma^2 n), sigma = 3.65e-10 m.
ussa1976's viscosity constant is wrong (BETA 1e12 too large); viscosity is not
tabulated.
"""

import argparse
import math
import sys
from pathlib import Path

import numpy as np

PINNED_VERSION = "0.3.4"
TOP_M = 1_000_000.0
CANDIDATE_SPACINGS_M = (1000.0, 500.0, 400.0, 320.0, 250.0, 200.0, 125.0, 100.0)
MAX_REL_ERROR = 1e-3
N_RANDOM = 5000
GAMMA = 1.4
R_GAS = 8.31446  # J/(mol K)
SIGMA_M = 3.65e-10  # effective collision diameter, US 1976
Z_LOW_HIGH_M = 86e3  # ussa1976's boundary between its two models

# (name, interpolate in log?) in file order after altitude_m.
COLUMNS = (
    ("temperature_K", False),
    ("pressure_Pa", True),
    ("density_kg_m3", True),
    ("speed_of_sound_m_s", False),
    ("mean_free_path_m", True),
    ("number_density_m3", True),
    ("molar_mass_kg_mol", False),
)
OUTPUT = Path(__file__).resolve().parents[1] / "models" / "atmosphere" / "us1976.csv"


def compute_columns(z_m):
    """Table columns at geometric altitudes z_m [m], as a dict of arrays (SI)."""
    import ussa1976
    from ussa1976.constants import M0, M

    ds = ussa1976.compute(z=np.asarray(z_m, dtype=float), variables=["t", "p", "n", "n_tot", "rho"])
    n_i = ds["n"].values  # (species, z), 1/m^3
    m_i = np.array([M[s] for s in ds["s"].values])[:, np.newaxis]
    molar_mass = np.where(
        ds["z"].values <= Z_LOW_HIGH_M, M0, (n_i * m_i).sum(axis=0) / n_i.sum(axis=0)
    )
    t = ds["t"].values
    n_tot = ds["n_tot"].values
    return {
        "temperature_K": t,
        "pressure_Pa": ds["p"].values,
        "density_kg_m3": ds["rho"].values,
        "speed_of_sound_m_s": np.sqrt(GAMMA * R_GAS * t / molar_mass),
        "mean_free_path_m": math.sqrt(2.0) / (2.0 * math.pi * SIGMA_M**2 * n_tot),
        "number_density_m3": n_tot,
        "molar_mass_kg_mol": molar_mass,
    }


def check_points(z_grid_m, rng):
    """Off-grid altitudes [m]: midpoints, random points, layer boundaries +- 1 m."""
    from ussa1976.constants import R0, H

    kinks = np.concatenate([R0 * H / (R0 - H), [86e3, 91e3, 110e3, 120e3, 150e3, 500e3]])
    z = np.concatenate(
        [
            0.5 * (z_grid_m[1:] + z_grid_m[:-1]),
            rng.uniform(0.0, TOP_M, N_RANDOM),
            kinks - 1.0,
            kinks + 1.0,
        ]
    )
    return np.unique(z[(z > 0.0) & (z < TOP_M)])


def max_errors(z_grid_m, grid, z_check_m, ref):
    """Per column: (max relative interpolation error, altitude [m] where it occurs)."""
    out = {}
    for name, in_log in COLUMNS:
        if in_log:
            value = np.exp(np.interp(z_check_m, z_grid_m, np.log(grid[name])))
        else:
            value = np.interp(z_check_m, z_grid_m, grid[name])
        err = np.abs(value / ref[name] - 1.0)
        i = int(np.argmax(err))
        out[name] = (float(err[i]), float(z_check_m[i]))
    return out


def choose_grid():
    """Coarsest candidate grid within MAX_REL_ERROR: (spacing, z, columns, errors)."""
    rng = np.random.default_rng(1976)
    for dh in CANDIDATE_SPACINGS_M:
        z = np.arange(round(TOP_M / dh) + 1) * dh
        grid = compute_columns(z)
        z_check = check_points(z, rng)
        errors = max_errors(z, grid, z_check, compute_columns(z_check))
        worst = max(e for e, _ in errors.values())
        print(f"spacing {dh:g} m: max relative error {worst:.3e} at {len(z_check)} points")
        if worst <= MAX_REL_ERROR:
            return dh, z, grid, errors
    raise SystemExit(f"no candidate spacing keeps interpolation within {MAX_REL_ERROR:g}")


def write_csv(path, dh, z, grid, errors, version):
    """Write the table with '#' header lines describing source and units."""
    err_text = ", ".join(f"{name} {e:.1e}" for name, (e, _) in errors.items())
    header = [
        f"# US Standard Atmosphere 1976 (NOAA-S/T 76-1562), 0-1000 km geometric altitude, uniform {dh:g} m grid",
        f"# Source: ussa1976 {version} (PyPI); molar mass from species above 86 km, 0.0289644 kg/mol below",
        "# Derived: speed_of_sound = sqrt(1.4 * 8.31446 * T / M); "
        "mean_free_path = sqrt(2) / (2 pi sigma^2 n), sigma = 3.65e-10 m",
        "# Generated by: .venv/bin/python scripts/generate_atmosphere_table.py",
        "# Units: altitude m, temperature K, pressure Pa, density kg/m^3, speed of sound m/s, "
        "mean free path m, number density 1/m^3, molar mass kg/mol",
        f"# Max interpolation error vs ussa1976 (linear in log for p, rho, n, mfp): {err_text}",
        "altitude_m," + ",".join(name for name, _ in COLUMNS),
    ]
    rows = [
        f"{z[i]:.1f}," + ",".join(f"{grid[name][i]:.6e}" for name, _ in COLUMNS)
        for i in range(len(z))
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(header + rows) + "\n", encoding="ascii")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=OUTPUT, help="CSV path (default: %(default)s)")
    args = parser.parse_args(argv)

    import ussa1976

    if ussa1976.__version__ != PINNED_VERSION:
        raise SystemExit(
            f"ussa1976 {ussa1976.__version__} found, {PINNED_VERSION} pinned: "
            f".venv/bin/pip install ussa1976=={PINNED_VERSION}"
        )
    dh, z, grid, errors = choose_grid()
    write_csv(args.output, dh, z, grid, errors, ussa1976.__version__)
    for name, (e, where) in errors.items():
        print(f"  {name:20s} max error {e:.3e} at {where / 1e3:.3f} km")
    print(f"wrote {args.output} ({len(z)} rows, {args.output.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
