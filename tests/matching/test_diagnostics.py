"""Residual diagnostics (issue 31, item 4): whiteness of a residual, Ljung-Box, and Morelli and
Klein's correction of the Cramer-Rao bounds for coloured residuals, against closed forms.

The correction's reference: the mean of N samples of a stationary AR(1) process
v_i = phi v_{i-1} + e_i of variance sigma^2 has the variance

    var(mean) = sigma^2 / N^2 sum_{i,j} phi^|i-j|
              = sigma^2 / N [(1 + phi) / (1 - phi) - 2 phi (1 - phi^N) / (N (1 - phi)^2)]

(the sum of the autocovariances phi^k sigma^2 over the N x N lags), which tends to
sigma^2 / N (1 + phi) / (1 - phi); the plain bound of the mean is sigma^2 / N.
"""

import math

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.stats import chi2

from orchestrator.matching.diagnostics import (
    BAND,
    DIRECT_LAGS,
    autocovariance,
    channel_diagnostics,
    coloured_middle,
    corrected_covariance,
    lagged_information,
    ljung_box,
    ljung_box_lags,
    truncation_lag,
)


def ar1(phi: float, n: int, seed: int) -> np.ndarray:
    """A stationary AR(1) series of unit variance (its first value drawn from the stationary law)."""
    rng = np.random.default_rng(seed)
    e = rng.normal(0.0, math.sqrt(1 - phi ** 2), n)
    first = rng.normal()
    rest = lfilter([1.0], [1.0, -phi], e[1:], zi=[phi * first])[0]       # v_i = phi v_{i-1} + e_i
    return np.concatenate([[first], rest])


def mean_variance(phi: float, n: int) -> float:
    """The exact variance of the mean of n unit-variance AR(1) samples (module docstring)."""
    return ((1 + phi) / (1 - phi) - 2 * phi * (1 - phi ** n) / (n * (1 - phi) ** 2)) / n


def test_white_noise_gives_uniform_ljung_box_p_values_and_no_colour():
    """400 seeds of N = 200 white samples: p below 0.1 in a tenth of them (binomial 3 sigma:
    +-0.045), below 0.01 in at most 3 %, and on average 5 % of the lags outside the band."""
    found = [channel_diagnostics(np.random.default_rng(seed).normal(size=200)) for seed in range(400)]
    p = np.array([f.ljung_box_p for f in found])
    assert all(f.lags == 20 for f in found)
    assert abs(np.mean(p < 0.1) - 0.1) < 0.045
    assert abs(np.mean(p < 0.5) - 0.5) < 0.075
    assert np.mean(p < 0.01) <= 0.03
    assert abs(np.mean([f.outside_band for f in found]) - 0.05) < 0.01
    assert np.mean([f.white for f in found]) >= 0.97


def test_ljung_box_is_the_chi_square_tail_of_its_statistic():
    rho = np.array([1.0, 0.3, -0.2, 0.1])
    n = 50
    q = n * (n + 2) * (0.09 / 49 + 0.04 / 48 + 0.01 / 47)
    assert ljung_box(rho, n) == pytest.approx((q, chi2.sf(q, 3)), rel=1e-12)
    assert [ljung_box_lags(n) for n in (4, 10, 100, 110, 5000)] == [1, 2, 20, 20, 20]


def test_an_ar1_residual_has_rho1_phi():
    """N = 200,000: rho(1) within 0.01 of phi (its spread sqrt((1 - phi^2) / N) is 0.0018)."""
    for phi in (0.3, 0.6, -0.4):
        found = channel_diagnostics(ar1(phi, 200_000, 7))
        assert found.rho[1] == pytest.approx(phi, abs=0.01)
        assert found.rho[2] == pytest.approx(phi ** 2, abs=0.01)
        assert not found.white


def test_the_correction_of_a_mean_is_the_ar1_closed_form_with_the_true_autocovariance():
    """S a column of ones (the mean of N samples, stated sigma 1): with gamma(k) = phi^k at
    every lag the corrected variance is the exact finite-N form to rounding, and the asymptotic
    sigma^2 / N (1 + phi) / (1 - phi) to O(1 / N)."""
    n = 20_000
    G = np.ones((n, 1))
    F = G.T @ G
    for phi in (0.2, 0.5, 0.9):
        gamma = phi ** np.arange(n)
        variance = corrected_covariance(F, lagged_information(G, gamma))[0, 0]
        assert variance == pytest.approx(mean_variance(phi, n), rel=1e-10)
        assert variance == pytest.approx((1 + phi) / (1 - phi) / n, rel=2 * phi / (n * (1 - phi) ** 2) * 1.01)
        assert variance > np.linalg.inv(F)[0, 0] * (1 + phi) / (1 - phi) * (1 - 1e-3)


def test_the_correction_of_a_mean_estimated_from_its_residual():
    """The same from the data: the residual of the mean of an AR(1) series (phi = 0.5,
    N = 200,000), its autocovariance truncated by the rule (K near ln(1.96 / sqrt(N)) / ln(phi)
    = 7.8), against the closed form: within 3 % (the estimate's spread is about 1 %, the
    truncated tail 2 phi^(K+1) / (1 - phi) / 3 = 0.5 %); the plain bound is 3 times too small."""
    n, phi = 200_000, 0.5
    x = ar1(phi, n, 11)
    v = x - x.mean()                      # the residual at the fit of the mean, sigma = 1 stated
    middle, found = coloured_middle(np.ones((n, 1)), v, np.zeros(n))
    assert 6 <= found[0].truncation <= 10
    variance = corrected_covariance(np.array([[n]]), middle)[0, 0]
    assert variance == pytest.approx(mean_variance(phi, n), rel=0.03)
    assert variance / (1 / n) == pytest.approx(3.0, rel=0.03)


def test_white_residuals_leave_the_bounds_as_they_are():
    """gamma(0) = 1 and gamma(k) = 0: the corrected covariance is F^-1 (to rounding)."""
    G = np.random.default_rng(3).normal(size=(300, 4)) * [1.0, 10.0, 0.1, 3.0]
    F = G.T @ G
    for gamma in ([1.0], [1.0, 0.0, 0.0, 0.0]):
        assert np.allclose(corrected_covariance(F, lagged_information(G, gamma)), np.linalg.inv(F),
                           rtol=1e-10, atol=0)


@pytest.mark.parametrize("n, lags", [(12, 3), (150, 100)])       # direct sums, and through the FFT
def test_lagged_information_is_the_double_sum_over_the_samples(n, lags):
    """sum_i sum_j g_i^T gamma(i - j) g_j with gamma(k) = 0 beyond K; the autocovariance too."""
    assert (lags - 1 > DIRECT_LAGS) is (n == 150)
    rng = np.random.default_rng(5)
    G = rng.normal(size=(n, 3))
    gamma = rng.normal(size=lags) * 0.3 ** np.arange(lags)
    brute = sum(np.outer(G[i], G[j]) * gamma[abs(i - j)] for i in range(n) for j in range(n) if abs(i - j) < lags)
    assert np.allclose(lagged_information(G, gamma), brute, rtol=1e-12, atol=1e-12)
    v = G[:, 0]
    assert np.allclose(autocovariance(v, lags + 5), [v[:n - k] @ v[k:] / n if k < n else 0.0
                                                     for k in range(lags + 6)], rtol=1e-12, atol=1e-14)


def test_channels_are_corrected_within_themselves():
    """Two channels' elements interleaved (time-major): each one's lags are taken within it, so
    the middle matrix is the sum of each channel's own."""
    rng = np.random.default_rng(8)
    n = 4000                                  # rho(1)'s spread sqrt((1 - phi^2) / n) = 0.011
    G = rng.normal(size=(2 * n, 2))
    v = np.empty(2 * n)
    v[0::2], v[1::2] = ar1(0.7, n, 1), rng.normal(size=n)
    groups = np.array(["q", "r"] * n, dtype=object)
    middle, found = coloured_middle(G, v, groups)
    each = sum(lagged_information(G[groups == c], autocovariance(v[groups == c], found[c].truncation))
               for c in ("q", "r"))
    assert np.allclose(middle, each, rtol=1e-13)
    assert found["q"].truncation >= 2 and found["q"].rho[1] == pytest.approx(0.7, abs=0.1)


def test_the_truncation_rule():
    n = 100                                   # band 0.196
    assert truncation_lag(np.array([1.0, 0.1, 0.5]), n) == 0
    assert truncation_lag(np.array([1.0, 0.5, 0.3, 0.1, 0.5]), n) == 2
    assert truncation_lag(np.array([1.0, 0.5, 0.3]), n) == 2     # never inside: every lag held
    assert BAND == 1.96


def test_a_bias_and_a_time_offset_are_named_among_the_causes():
    rng = np.random.default_rng(2)
    t = np.arange(200) * 0.1
    rate = 20.0 * np.cos(2 * np.pi * t / 3.0)          # (dy/dt) / sigma, 1/s
    bias = channel_diagnostics(0.8 + rng.normal(size=200), rate)
    assert not bias.white and bias.causes()[0].startswith("a sensor bias (residual mean +0.79")
    assert all("time-tag" not in c for c in bias.causes())
    shifted = channel_diagnostics(-0.05 * rate + rng.normal(size=200), rate)      # z(t) = y(t + 50 ms)
    assert shifted.time_offset_s == pytest.approx(0.05, rel=0.05)
    assert not shifted.white and shifted.causes()[0].startswith("a time-tag offset (the samples match the model "
                                                                "at t +50")
    assert shifted.causes()[-1].startswith("model error")
    late = channel_diagnostics(-0.15 * rate + rng.normal(size=200))      # without the rate: rho(1) 0.8
    assert late.rho[1] > 0.5 and late.causes()[0].startswith("a time-tag offset (lag-1 autocorrelation 0.")
