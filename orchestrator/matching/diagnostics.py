"""Residual diagnostics at a fit: whiteness per channel, and the Cramer-Rao bounds corrected for
coloured residuals (docs/matching.md, "Residual diagnostics").

v is one channel's whitened residual (y - d) / sigma, in sample order (a file's samples in the
order of their times, whatever their spacing: jittered or gapped samples are taken as a
sequence, lag k = k samples on; a component reference's grid points), and G its rows of the
whitened residual's Jacobian with respect to the scaled parameters (orchestrator.matching.
information). Under the output-error model v is zero-mean white noise of unit variance, so the
mean is not removed: a bias shows as colour.

    autocovariance    gamma(k) = (1/N) sum_{i=1..N-k} v_i v_{i+k}
    autocorrelation   rho(k) = gamma(k) / gamma(0); for white noise about 95 % of lags lie
                      within +-1.96 / sqrt(N)
    Ljung-Box         Q = N (N + 2) sum_{k=1..h} rho(k)^2 / (N - k), chi-square with h degrees
                      of freedom for white noise (nothing of an ARMA model is fitted);
                      h = min(20, N // 5)

Morelli and Klein's correction of the bounds for coloured residuals (Morelli & Klein, NASA CR,
1994; Klein & Morelli, Aircraft System Identification, AIAA 2006, sec. 6.4): with
F = sum_c G_c^T G_c the Fisher information,

    Cov = F^-1 [ sum_c sum_{|k|<=K_c} gamma_c(k) sum_i g_{c,i}^T g_{c,i+k} ] F^-1

lags within a channel only (the channels' noises are taken as independent, R diagonal). The
lags are summed while they are not negligible: K_c is the last lag before the first whose
|rho(k)| lies inside the white-noise band 1.96 / sqrt(N) (K_c = 0 when rho(1) already does;
at most N // 2). With gamma(0) = 1 and gamma(k) = 0 (white noise of the stated sigma) Cov is
F^-1; gamma(0) is the residual's own variance, so a sigma stated too large or too small scales
the corrected bound by the ratio (the sandwich form). Pure computation.
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import gammaincc

BAND = 1.96
"""rho(k) within +-BAND / sqrt(N): white noise's 95 % band."""
MAX_LJUNG_BOX_LAGS = 20
"""h = min(MAX_LJUNG_BOX_LAGS, N // 5) lags for the Ljung-Box test."""
WHITE_P = 0.01
"""A channel whose Ljung-Box p-value is below this is not white (warned of)."""
TIME_OFFSET_RHO1 = 0.5
"""Without the output's rate: rho(1) above this points to a time-tag offset among the causes."""
SIGNIFICANT = 3.0
"""A bias or a time offset fitted to the residual is a likely cause when it is this many standard
errors from 0 ..."""
SHARE = 0.1
"""... and explains at least this fraction of the residual's sum of squares (a heuristic: both
may be listed, the larger share first; the lead's bias and time-offset parameters settle it)."""


DIRECT_LAGS = 64
"""Up to this many lags the sums are taken directly; beyond, through the FFT (O(N log N) for a
long file whatever its colour)."""


def _lagged_products(a: np.ndarray, b: np.ndarray, max_lag: int) -> np.ndarray:
    """sum_i a_i b_{i+k} for k = 0..max_lag (a, b of one length N; 0 for k >= N)."""
    n = len(a)
    lags = min(max_lag, n - 1)
    if lags <= DIRECT_LAGS:
        out = [float(a[:n - k] @ b[k:]) for k in range(lags + 1)]
    else:
        size = 1 << (2 * n - 1).bit_length()
        out = list(np.fft.irfft(np.conj(np.fft.rfft(a, size)) * np.fft.rfft(b, size), size)[:lags + 1])
    return np.array(out + [0.0] * (max_lag - lags))


def autocovariance(v, max_lag: int) -> np.ndarray:
    """gamma(0..max_lag) = (1/N) sum_i v_i v_{i+k} (mean not removed; module docstring)."""
    v = np.asarray(v, dtype=float)
    return _lagged_products(v, v, max_lag) / len(v)


def ljung_box_lags(n: int) -> int:
    """h = min(20, N // 5): enough lags to see a slow colour, few enough for N of a few hundred."""
    return max(1, min(MAX_LJUNG_BOX_LAGS, n // 5))


def ljung_box(rho: np.ndarray, n: int) -> tuple[float, float]:
    """(Q, p) of Ljung-Box over rho[1..h], h = len(rho) - 1; p = P(chi-square_h > Q)."""
    h = len(rho) - 1
    k = np.arange(1, h + 1)
    q = float(n * (n + 2) * np.sum(rho[1:] ** 2 / (n - k)))
    return q, float(gammaincc(h / 2.0, q / 2.0))


def truncation_lag(rho: np.ndarray, n: int) -> int:
    """K: the last lag before the first with |rho(k)| < BAND / sqrt(N) (rho holds lags 0..N // 2)."""
    inside = np.flatnonzero(np.abs(rho[1:]) < BAND / math.sqrt(n))
    return int(inside[0]) if len(inside) else len(rho) - 1


@dataclass(frozen=True)
class ChannelDiagnostics:
    """One channel's whiteness at the fit (module docstring)."""
    samples: int
    mean: float                 # of the whitened residual (in sigmas)
    mean_z: float               # mean / (sd / sqrt(N)): a bias far beyond chance when large
    rms: float                  # sqrt(gamma(0)): 1 for noise of the stated sigma
    rho: np.ndarray             # rho(0..h)
    lags: int                   # h
    outside_band: float         # the fraction of lags 1..h with |rho(k)| > 1.96 / sqrt(N)
    ljung_box_q: float
    ljung_box_p: float
    truncation: int             # K of the correction
    bias_share: float = math.nan            # of sum v^2 the mean explains
    time_offset_s: float | None = None      # tau of v ~ -tau (dy/dt) / sigma (None: no rate given)
    time_offset_z: float | None = None      # tau / its standard error (None: no rate given)
    time_offset_share: float | None = None  # of sum v^2 that tau explains (None: no rate given)

    @property
    def white(self) -> bool:
        return not self.ljung_box_p < WHITE_P

    def causes(self) -> list[str]:
        """What a non-white residual likely comes from, the larger share first: a time-tag
        offset (the residual follows the output's rate; without the rate, a large lag-1 value),
        a sensor bias (the mean explains much of it), and always model error."""
        causes: list[tuple[float, str]] = []         # (share, text)
        if self.time_offset_s is None or self.time_offset_z is None or self.time_offset_share is None:
            if self.rho[1] > TIME_OFFSET_RHO1:
                causes.append((0.0, f"a time-tag offset (lag-1 autocorrelation {self.rho[1]:.2f}: a shifted time "
                                    "column or a sensor delay)"))
        elif abs(self.time_offset_z) > SIGNIFICANT and self.time_offset_share >= SHARE:
            causes.append((self.time_offset_share,
                           f"a time-tag offset (the samples match the model at t {self.time_offset_s * 1e3:+.3g} ms, "
                           f"which explains {self.time_offset_share:.0%} of the residual; lag-1 autocorrelation "
                           f"{self.rho[1]:.2f})"))
        if abs(self.mean_z) > SIGNIFICANT and self.bias_share >= SHARE:
            causes.append((self.bias_share, f"a sensor bias (residual mean {self.mean:+.3g} sigma, "
                                            f"{abs(self.mean_z):.1f} standard errors from 0, which explains "
                                            f"{self.bias_share:.0%} of the residual)"))
        return [text for _share, text in sorted(causes, key=lambda c: -c[0])] + \
            ["model error (a missing or mis-modelled effect the parameters cannot absorb)"]

    def to_dict(self) -> dict:
        return {"samples": self.samples, "mean": self.mean, "mean_z": self.mean_z, "rms": self.rms,
                "rho": self.rho[1:].tolist(), "lags": self.lags, "band": BAND / math.sqrt(self.samples),
                "outside_band": self.outside_band, "ljung_box_q": self.ljung_box_q,
                "ljung_box_p": self.ljung_box_p, "white": self.white, "truncation_lag": self.truncation,
                "bias_share": self.bias_share, "time_offset_s": self.time_offset_s,
                "time_offset_z": self.time_offset_z, "time_offset_share": self.time_offset_share,
                "causes": [] if self.white else self.causes()}


def time_offset(v, rate) -> tuple[float, float, float]:
    """(tau, tau / its standard error, share of sum v^2) of v ~ -tau rate: the residual of
    samples z(t) = y(t + tau) is y(t) - y(t + tau) ~ -tau dy/dt; rate = (dy/dt) / sigma (1/s)."""
    v, rate = np.asarray(v, dtype=float), np.asarray(rate, dtype=float)
    norm = float(rate @ rate)
    if not norm > 0:
        return math.nan, math.nan, math.nan
    tau = -float(rate @ v) / norm
    left = v + tau * rate
    se = math.sqrt(float(left @ left) / max(len(v) - 1, 1) / norm)
    return tau, tau / se if se > 0 else math.inf, tau ** 2 * norm / float(v @ v)


def channel_diagnostics(v, rate=None) -> ChannelDiagnostics:
    """Whiteness of one channel's whitened residual v in sample order (at least 2 samples);
    rate: the fitted output's dy/dt / sigma at those samples (1/s), for the time-offset cause."""
    v = np.asarray(v, dtype=float)
    n = len(v)
    gamma = autocovariance(v, max(1, n // 2))
    if not gamma[0] > 0:                # an exact fit: nothing left to test
        nan = math.nan
        return ChannelDiagnostics(n, 0.0, 0.0, 0.0, np.full(2, nan), 1, nan, nan, nan, 0)
    rho = gamma / gamma[0]
    h = ljung_box_lags(n)
    q, p = ljung_box(rho[:h + 1], n)
    mean = float(np.mean(v))
    sd = float(np.std(v))
    mean_z = mean / (sd / math.sqrt(n)) if sd > 0 else math.inf
    outside = float(np.mean(np.abs(rho[1:h + 1]) > BAND / math.sqrt(n)))
    tau, tau_z, tau_share = (None, None, None) if rate is None else time_offset(v, rate)
    return ChannelDiagnostics(n, mean, mean_z, math.sqrt(gamma[0]), rho[:h + 1], h, outside, q, p,
                              truncation_lag(rho, n), mean ** 2 / gamma[0], tau, tau_z, tau_share)


def lagged_information(G, gamma) -> np.ndarray:
    """sum_{|k|<=K} gamma(k) sum_i g_i^T g_{i+k} of one channel: G (N, p) its whitened Jacobian
    rows in sample order, gamma (K + 1) its autocovariance at lags 0..K."""
    G = np.asarray(G, dtype=float)
    gamma = np.asarray(gamma, dtype=float)
    K = min(len(gamma), len(G)) - 1
    if K <= DIRECT_LAGS:
        middle = gamma[0] * (G.T @ G)
        for k in range(1, K + 1):
            cross = G[:-k].T @ G[k:]
            middle += gamma[k] * (cross + cross.T)
        return middle
    p = G.shape[1]
    middle = np.zeros((p, p))
    for a in range(p):
        for b in range(p):
            c = _lagged_products(G[:, a], G[:, b], K)      # sum_i g_ia g_(i+k)b
            middle[a, b] += gamma[0] * c[0] + gamma[1:K + 1] @ c[1:]
            middle[b, a] += gamma[1:K + 1] @ c[1:]
    return middle


def corrected_covariance(fisher, middle) -> np.ndarray:
    """F^-1 middle F^-1 (the pseudo-inverse of orchestrator.matching.information)."""
    from .information import PSEUDO_INVERSE_RCOND

    inverse = np.linalg.pinv(np.asarray(fisher, dtype=float), rcond=PSEUDO_INVERSE_RCOND, hermitian=True)
    return inverse @ np.asarray(middle, dtype=float) @ inverse


def coloured_middle(G, v, groups, rate=None) -> tuple[np.ndarray, dict]:
    """The middle matrix of the corrected covariance, summed over the channels, and each
    channel's diagnostics. G (n, p) and v (n) the whitened Jacobian and residual, groups (n) a
    channel label per element, rate (n, optional) the fitted output's dy/dt / sigma; each
    channel's elements are taken in their order in v (sample order)."""
    G, v, groups = np.asarray(G, dtype=float), np.asarray(v, dtype=float), np.asarray(groups)
    middle = np.zeros((G.shape[1], G.shape[1]))
    report = {}
    for label in dict.fromkeys(groups.tolist()):
        rows = groups == label
        found = channel_diagnostics(v[rows], None if rate is None else np.asarray(rate)[rows])
        report[label] = found
        if found.rms > 0:
            middle += lagged_information(G[rows], autocovariance(v[rows], found.truncation))
    return middle, report
