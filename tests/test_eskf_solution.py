"""The filter's output types: Solution and its typed FilterDiagnostics (and the dict view of them)."""

from __future__ import annotations


def test_filter_diagnostics_are_typed_and_the_old_meta_view_reads_them():
    import numpy as np

    from phonenav.eskf import FilterConfig, FilterDiagnostics, FilterTiming, Solution

    diag = FilterDiagnostics(
        config=FilterConfig(), n_epochs=4, smoothed=True, sigma_zupt=1e-3, zupt_sigma_per_rest=np.array([1e-3]),
        n_impacts=0, n_bridged=0, sigma_zaru=1e-3, q_accel=1e-3, q_gyro=1e-4, q_bias_accel=1e-5, q_bias_gyro=1e-6,
        k_unmodelled=0.0, P0=np.eye(15), R0=np.eye(3), P_final=2 * np.eye(15), attitude_std_frame="n",
        timing=FilterTiming(1.0, 2.0, 3.0, 4.0), initialised_at_rest=True)
    z = np.zeros((0, 3))
    sol = Solution(*([z] * 16), corner_cov=None, corner_state_cov=z, corners_filter=z, corner_cov_filter=z,
                   zupt_t=z, zupt_innovations=z, zupt_std=z, epoch_index=z, epoch_std_filter=z,
                   epoch_std_smoothed=None, diagnostics=diag)
    meta = sol.meta
    assert meta["P_final"] is diag.P_final and meta["timing"] == {"filter_s": 1.0, "smoother_s": 2.0,
                                                                  "filter_cpu_s": 3.0, "smoother_cpu_s": 4.0}
    assert "epoch_P_filter" not in meta and meta["sigma_zupt"] == 1e-3
