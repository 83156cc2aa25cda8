"""Figure of an AltitudeProfile (profile.py): draws, never computes.

Altitude in thousands of feet on the x axis (km on a twin axis), one panel
per quantity: C_A(0), C_N slope, x_cp, C_mq, C_lp and Kn.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .profile import FT_TO_M, AltitudeProfile  # noqa: E402


def _kft_to_km(x):
    return x * FT_TO_M


def _km_to_kft(x):
    return x / FT_TO_M


def plot_profile(profile: AltitudeProfile, path: str | Path) -> Path:
    """Write the six-panel PNG of `profile` to `path`."""
    kft = profile.altitude_m / FT_TO_M / 1000.0
    station = profile.moment_station_m
    panels = [
        (profile.C_A0, "$C_A$ at $\\alpha = 0$", None),
        (profile.C_Na, "$C_{N\\alpha}$ (1/rad)", None),
        (profile.x_cp_from_nose_m, "$x_{cp}$ behind nose (m)", station),
        (profile.C_mq, f"$C_{{mq}}$ about {station:g} m", None),
        (profile.C_lp, "$C_{lp}$", None),
        (profile.knudsen, f"Kn = $\\lambda$ / {profile.knudsen_length_m:g} m (US 1976)", None),
    ]
    fig, axes = plt.subplots(3, 2, figsize=(10, 10), sharex=True, constrained_layout=True)
    for ax, (values, label, hline) in zip(axes.flat, panels, strict=False):
        ax.plot(kft, values, color="tab:blue")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        if hline is not None:
            ax.axhline(hline, color="tab:red", lw=0.8, ls="--", label="moment station")
            ax.legend(loc="best", fontsize="small")
    axes.flat[-1].set_yscale("log")
    for ax in axes[-1]:
        ax.set_xlabel("altitude (kft)")
    for ax in axes[0]:
        top = ax.secondary_xaxis("top", functions=(_kft_to_km, _km_to_kft))
        top.set_xlabel("altitude (km)")
    fig.suptitle(f"{profile.name}: coefficients at $\\alpha \\to 0$ along the altitude window")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
