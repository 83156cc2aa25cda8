"""Sample statistics of the Monte Carlo: moments, percentiles, a proportion and its interval."""

import math

import numpy as np

PERCENTILES = (5, 50, 95)


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def statistics(values: np.ndarray) -> dict:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {"n": 0}
    result = {"n": int(values.size), "mean": float(values.mean()), "std": float(values.std(ddof=0)),
              "min": float(values.min()), "max": float(values.max())}
    result.update({f"p{q:02d}": float(np.percentile(values, q)) for q in PERCENTILES})
    return result


def probability_under(values: np.ndarray, tolerance: float, n: int) -> dict:
    """P(epsilon <= tolerance) over n samples; values of failed samples are nan (not under)."""
    under = int(np.sum(np.asarray(values, dtype=float) <= tolerance))
    low, high = wilson_interval(under, n)
    return {"under": under, "of": n, "probability": under / n if n else math.nan,
            "interval_95": [low, high]}
