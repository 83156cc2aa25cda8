"""Profile-likelihood interval of one parameter (docs/matching.md, "Profile likelihood").

theta_k is fixed on a grid over its bounds and the other parameters refitted at each point;
with the noise stated (the cost a chi-square), the 95 % interval is where

    chi^2(theta_k) - chi^2_min <= 3.84     (chi-square, 1 degree of freedom, 0.95)

(Klein & Morelli 2006, sec. 6.5; Jategaonkar 2015). Unlike the Cramer-Rao bound it follows
the cost's own shape, so a parameter the data see only through a nonlinear combination, or
one whose interval reaches a bound (then open on that side), gets an honest interval.
Pure computation.
"""

import math

import numpy as np

CHI_SQUARE_95 = 3.841458820694124
"""The 0.95 quantile of chi-square with one degree of freedom (scipy.stats.chi2.ppf(0.95, 1))."""


def profile_grid(lower: float, upper: float, value: float, points: int) -> tuple[np.ndarray, int]:
    """`points` values evenly over [lower, upper] with `value` (the fit's) among them, sorted,
    and the index of `value`."""
    grid = np.union1d(np.linspace(lower, upper, points), [value])
    return grid, int(np.flatnonzero(grid == value)[0])


def interval(grid, rise, centre: int, level: float = CHI_SQUARE_95) -> dict:
    """The interval around grid[centre] where rise = chi^2 - chi^2_min stays <= level: each end
    interpolated linearly between the last grid point inside and the first outside; an end that
    reaches the grid's (the bound) is open there."""
    grid, rise = np.asarray(grid, dtype=float), np.asarray(rise, dtype=float)
    ends, open_ends = [], []
    for step in (-1, 1):
        k = centre
        while 0 <= k + step < len(grid) and np.isfinite(rise[k + step]) and rise[k + step] <= level:
            k += step
        outside = k + step
        if 0 <= outside < len(grid) and np.isfinite(rise[outside]):
            t = (level - rise[k]) / (rise[outside] - rise[k])
            ends.append(float(grid[k] + t * (grid[outside] - grid[k])))
            open_ends.append(False)
        else:
            ends.append(float(grid[k]))
            open_ends.append(True)
    return {"lower": ends[0], "upper": ends[1], "lower_open": open_ends[0], "upper_open": open_ends[1],
            "level": level, "half_width": (ends[1] - ends[0]) / 2 if not any(open_ends) else math.inf}


Z_95 = math.sqrt(CHI_SQUARE_95)
"""The two-sided 95 % point of a Gaussian, 1.95996: the linear interval is estimate +- Z_95 bounds."""
LINEAR_TOLERANCE = 0.25
"""The linear interval stands where chi-square at both its ends rises within this fraction of
CHI_SQUARE_95 (docs/matching.md, "Intervals")."""


def linear_path_ends(z: np.ndarray, covariance: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The two ends of parameter k's linear 95 % interval on its linearised profile path (scaled
    parameters): z -+ Z_95 C e_k / sqrt(C_kk), C = F^-1. Along it the others follow their
    regression on theta_k, so a cost that is quadratic rises by exactly CHI_SQUARE_95 at each end."""
    step = Z_95 * covariance[:, k] / math.sqrt(covariance[k, k])
    return z - step, z + step


def linear_holds(rises) -> bool:
    """Whether chi-square's rise at each end of a linear interval is within LINEAR_TOLERANCE of
    CHI_SQUARE_95 (a quadratic cost's)."""
    return all(math.isfinite(r) and abs(r / CHI_SQUARE_95 - 1.0) <= LINEAR_TOLERANCE for r in rises)
