"""phonenav.quantiles gives scipy.stats' chi-square and normal quantiles exactly."""

import numpy as np
from scipy import stats

from phonenav.quantiles import chi2_isf, chi2_ppf, norm_isf, norm_ppf, t_ppf


def test_the_same_numbers_as_scipy_stats():
    p = np.concatenate([np.logspace(-300, -1, 200), np.linspace(0.01, 0.99, 99), 1.0 - np.logspace(-15, -2, 50)])
    for k in (1, 2, 3, 6, 7.5, 60, 6000):
        assert np.array_equal(chi2_isf(p, k), stats.chi2.isf(p, k))
        assert np.array_equal(chi2_ppf(p, k), stats.chi2.ppf(p, k))
    assert np.array_equal(norm_isf(p), stats.norm.isf(p))
    assert np.array_equal(norm_ppf(p), stats.norm.ppf(p))
    for k in (1, 2, 3, 4.5, 30, 1000):
        assert np.array_equal(t_ppf(p, k), stats.t.ppf(p, k))
    k = np.arange(1, 40)
    assert np.array_equal(chi2_isf(1e-3, k), stats.chi2.isf(1e-3, k))
    assert np.array_equal(chi2_ppf(0.5, 6 * k) / k, stats.chi2.ppf(0.5, 6 * k) / k)


def test_known_values():
    assert abs(chi2_isf(0.05, 1) - 1.959963984540054**2) < 1e-12
    assert abs(chi2_ppf(0.5, 2) - 2 * np.log(2)) < 1e-14
    assert abs(norm_isf(0.025) - 1.959963984540054) < 1e-14
    assert abs(t_ppf(0.975, 1) - 12.706204736174698) < 1e-9  # Cauchy: tan(0.475 pi)
