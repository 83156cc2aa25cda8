"""Sample statistics of the Monte Carlo, streamed: nothing here grows with the number of samples.

- Mean and variance: Welford's update, merged a block at a time (Chan, Golub and
  LeVeque 1979, "Updating formulae and a pairwise algorithm for computing sample
  variances"); min and max.
- Quantiles (5, 50, 95 %): from a bounded uniform sample of the values, bottom-k by a
  hash of the sample's index (each value's key is splitmix64(index); the RESERVOIR
  smallest keys are kept). The reservoir is a function of which samples are done, not
  of the order they arrived, so a resumed or a parallel run keeps the same one. Exact
  (numpy's linear interpolation of every value) while n <= RESERVOIR; beyond, the
  quantile q is read at rank q of k = RESERVOIR values drawn without replacement, whose
  true rank has standard deviation sqrt(q (1 - q) / k) (the binomial; at k = 10,000:
  0.22 percentage points for p05 and p95, 0.5 for p50), stated in the summary as
  `quantile_rank_error` (one standard deviation, fraction of the distribution).
- The probability of staying at or under a tolerance: counts, with Wilson's 95 % score
  interval.
- Histograms: fixed bins on log10 of the value, BINS_PER_DECADE per decade from
  10^LOG10_LOW to 10^LOG10_HIGH, with counts of the values at or below 0 and outside.
"""

import math

import numpy as np

PERCENTILES = (5, 50, 95)
RESERVOIR = 10_000
"""Values kept for the quantiles of each quantity (16 bytes each: key and value)."""
BINS_PER_DECADE = 100
LOG10_LOW, LOG10_HIGH = -12, 12
"""The fixed histogram's range: 10^-12 to 10^12 (J of the example is 1e2-1e7, epsilon 1e-3-1)."""


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95 % by default)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    denominator = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def sample_keys(indices) -> np.ndarray:
    """splitmix64 of each index: the reservoir's keys, uniform on [0, 2^64)."""
    with np.errstate(over="ignore"):
        z = np.asarray(indices, dtype=np.uint64) + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        return z ^ (z >> np.uint64(31))


class Histogram:
    """Counts in fixed log10 bins; values <= 0 and values outside the range counted apart."""

    def __init__(self):
        self.counts = np.zeros((LOG10_HIGH - LOG10_LOW) * BINS_PER_DECADE, dtype=np.int64)
        self.not_positive = self.below = self.above = 0

    @staticmethod
    def edges() -> np.ndarray:
        return 10.0 ** (LOG10_LOW + np.arange((LOG10_HIGH - LOG10_LOW) * BINS_PER_DECADE + 1) / BINS_PER_DECADE)

    def add(self, values: np.ndarray) -> None:
        positive = values[values > 0]
        self.not_positive += int(values.size - positive.size)
        bins = np.floor((np.log10(positive) - LOG10_LOW) * BINS_PER_DECADE).astype(np.int64)
        self.below += int(np.sum(bins < 0))
        self.above += int(np.sum(bins >= self.counts.size))
        inside = bins[(bins >= 0) & (bins < self.counts.size)]
        self.counts += np.bincount(inside, minlength=self.counts.size)

    def populated(self) -> tuple[np.ndarray, np.ndarray]:
        """(counts, edges) of the bins from the first to the last that holds a value."""
        full = np.flatnonzero(self.counts)
        if full.size == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0)
        first, last = int(full[0]), int(full[-1]) + 1
        return self.counts[first:last], self.edges()[first:last + 1]

    def to_dict(self) -> dict:
        counts, edges = self.populated()
        return {"scale": "log10", "bins_per_decade": BINS_PER_DECADE,
                "low_edge": float(edges[0]) if edges.size else None, "counts": counts.tolist(),
                "not_positive": self.not_positive, "below_range": self.below, "above_range": self.above}


class StreamedStatistics:
    """n, mean, std (ddof 0), min, max, quantiles and a histogram of the finite values added."""

    def __init__(self, reservoir: int = RESERVOIR):
        self.capacity = reservoir
        self.n, self.mean, self.m2 = 0, 0.0, 0.0
        self.low, self.high = math.inf, -math.inf
        self.keys = np.zeros(0, dtype=np.uint64)
        self.values = np.zeros(0)
        self.histogram = Histogram()

    def add(self, values, keys) -> None:
        """A block of values with their samples' keys (sample_keys); nan and inf are skipped."""
        values = np.asarray(values, dtype=float)
        finite = np.isfinite(values)
        values, keys = values[finite], np.asarray(keys, dtype=np.uint64)[finite]
        if values.size == 0:
            return
        n_b, mean_b = values.size, float(values.mean())
        m2_b = float(np.sum((values - mean_b) ** 2))
        n = self.n + n_b
        delta = mean_b - self.mean
        self.mean += delta * n_b / n
        self.m2 += m2_b + delta * delta * self.n * n_b / n
        self.n = n
        self.low, self.high = min(self.low, float(values.min())), max(self.high, float(values.max()))
        self.histogram.add(values)
        keys, values = np.concatenate([self.keys, keys]), np.concatenate([self.values, values])
        if keys.size > self.capacity:
            kept = np.argpartition(keys, self.capacity - 1)[:self.capacity]
            keys, values = keys[kept], values[kept]
        self.keys, self.values = keys, values

    def state(self, prefix: str) -> dict:
        """Everything this holds, as arrays named prefix + field (for numpy.savez)."""
        h = self.histogram
        return {prefix + "scalars": np.array([self.n, self.mean, self.m2, self.low, self.high]),
                prefix + "keys": self.keys, prefix + "values": self.values, prefix + "counts": h.counts,
                prefix + "outside": np.array([h.not_positive, h.below, h.above], dtype=np.int64)}

    def restore(self, state, prefix: str) -> None:
        """What state() saved (a numpy.load of it)."""
        n, self.mean, self.m2, self.low, self.high = state[prefix + "scalars"].tolist()
        self.n = int(n)
        self.keys, self.values = state[prefix + "keys"], state[prefix + "values"]
        self.histogram.counts = state[prefix + "counts"].copy()
        self.histogram.not_positive, self.histogram.below, self.histogram.above = \
            (int(v) for v in state[prefix + "outside"])

    def summary(self) -> dict:
        if self.n == 0:
            return {"n": 0}
        result: dict = {"n": self.n, "mean": self.mean, "std": math.sqrt(max(self.m2, 0.0) / self.n),
                  "min": self.low, "max": self.high}
        result.update({f"p{q:02d}": float(np.percentile(self.values, q)) for q in PERCENTILES})
        if self.n > self.capacity:
            result["quantile_rank_error"] = {f"p{q:02d}": math.sqrt(q / 100 * (1 - q / 100) / self.capacity)
                                             for q in PERCENTILES}
        return result


def statistics(values: np.ndarray) -> dict:
    """StreamedStatistics of one array (samples indexed 0, 1, ...)."""
    stats = StreamedStatistics()
    values = np.asarray(values, dtype=float)
    stats.add(values, sample_keys(np.arange(values.size)))
    return stats.summary()


def probability(under: int, n: int) -> dict:
    """P(epsilon <= tolerance) from its counts: `under` of `n` samples, with Wilson's interval."""
    low, high = wilson_interval(under, n)
    return {"under": under, "of": n, "probability": under / n if n else math.nan, "interval_95": [low, high]}


def probability_under(values: np.ndarray, tolerance: float, n: int) -> dict:
    """P(epsilon <= tolerance) over n samples; values of failed samples are nan (not under)."""
    return probability(int(np.sum(np.asarray(values, dtype=float) <= tolerance)), n)
