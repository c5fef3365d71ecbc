"""The worked error models of appendix A predict true-minus-mechanised to first order."""

import numpy as np
import pytest

from phonenav import platforms

T = np.linspace(0.0, 5.0, 201)


def one_axis_case(scale):
    f_true = lambda t: 0.5 * np.sin(1.3 * t) + 9.81 * np.sin(0.05 * np.sin(t))  # noqa: E731
    w_true = lambda t: 0.05 * np.cos(t)  # noqa: E731
    df = lambda t: scale * (0.02 + 0.01 * np.cos(3 * t))  # noqa: E731
    dw = lambda t: scale * 2e-3  # noqa: E731
    dx0 = scale * np.array([1e-3, 2e-3, 1e-3])
    x0 = np.array([0.0, 0.1, 0.0])
    truth = platforms.one_axis(f_true, w_true, x0, T)
    f_mech = lambda t: f_true(t) - df(t)  # noqa: E731
    mech = platforms.one_axis(f_mech, lambda t: w_true(t) - dw(t), x0 - dx0, T)
    pred = platforms.one_axis_error(mech, f_mech, df, dw, dx0)
    return truth.x - mech.x, pred.x


def two_axis_case(scale):
    f_true = lambda t: np.array([0.3 * np.sin(t), 9.81 + 0.2 * np.cos(2 * t)])  # noqa: E731
    w_true = lambda t: 0.4 * np.sin(0.7 * t)  # noqa: E731
    df = lambda t: scale * np.array([0.01, -0.02 * np.sin(t)])  # noqa: E731
    dw = lambda t: scale * 1e-3 * (1 + np.cos(t))  # noqa: E731
    dx0 = scale * np.array([1e-3, -1e-3, 5e-4, 0.0, 2e-3])
    x0 = np.array([0.0, 0.0, 0.0, 0.0, 0.1])
    truth = platforms.two_axis(f_true, w_true, x0, T)
    f_mech = lambda t: f_true(t) - df(t)  # noqa: E731
    mech = platforms.two_axis(f_mech, lambda t: w_true(t) - dw(t), x0 - dx0, T)
    pred = platforms.two_axis_error(mech, f_mech, df, dw, dx0)
    return truth.x - mech.x, pred.x


@pytest.mark.parametrize("case,scales", [(one_axis_case, (16.0, 8.0, 4.0)), (two_axis_case, (1.0, 0.5, 0.25))])
def test_linearised_error_model_is_first_order_accurate(case, scales):
    """What the linear model misses is of second order at least: halving the input errors
    cuts the residual by 4 or more, while the error itself only halves."""
    residuals, sizes = [], []
    for scale in scales:
        actual, predicted = case(scale)
        sizes.append(np.abs(actual).max())
        residuals.append(np.abs(actual - predicted).max())
    for k in range(2):
        assert 1.8 < sizes[k] / sizes[k + 1] < 2.2
        assert residuals[k] / residuals[k + 1] > 3.5
    assert residuals[0] < 0.01 * sizes[0]


def test_one_axis_level_platform_is_plain_double_integration():
    f = lambda t: 0.2 * np.ones_like(t)  # noqa: E731
    run = platforms.one_axis(f, lambda t: 0.0, [0.0, 0.0, 0.0], T)
    np.testing.assert_allclose(run.x[:, 0], 0.1 * T**2, atol=1e-9)


def test_two_axis_resting_platform_stays_put():
    run = platforms.two_axis(lambda t: np.array([0.0, 9.81]), lambda t: 0.0, np.zeros(5), T)
    assert np.abs(run.x).max() < 1e-9
