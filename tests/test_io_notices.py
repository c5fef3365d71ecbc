"""One way for notices: what the reader found reaches every result with its code, and its JSON.

Each recording is written as a plain unit-labelled CSV with the reader's usual troubles put in: one
exact duplicate row (``duplicate-rows``), a skip of 2 samples (``samples-missing``, info) and a
drop-out of 8 samples (``gap-bridged``). It is read back through :func:`read_recording` and given
to ``measure``, ``track`` and ``characterize``.
"""

from __future__ import annotations

import json

import numpy as np

from phonenav.characterize import characterize
from phonenav.data import ImuData
from phonenav.imu import preset, simulate_imu
from phonenav.io import read_recording, write_recording
from phonenav.measure import measure
from phonenav.motion import box
from phonenav.track import track
from phonenav.walk import simulate_walk

CODES = {"duplicate-rows", "samples-missing", "gap-bridged"}


def _troubled_csv(path, imu: ImuData, at: float) -> str:
    """``imu`` as a CSV with a duplicate row, 2 samples skipped and 8 lost around ``at`` (s after the start)."""
    k = int(np.searchsorted(imu.t, imu.t[0] + at))
    rows = np.column_stack([imu.t, imu.accel, imu.gyro])
    rows = np.delete(rows, np.r_[k:k + 2, k + 40:k + 48], axis=0)
    rows = np.insert(rows, k - 20, rows[k - 20], axis=0)
    head = "t (s),ax (m/s^2),ay (m/s^2),az (m/s^2),gx (rad/s),gy (rad/s),gz (rad/s)"
    np.savetxt(path, rows, delimiter=",", header=head, comments="", fmt="%.10g")
    return str(path)


def _read(tmp_path, imu, at):
    d = read_recording(_troubled_csv(tmp_path / "rec.csv", imu, at))
    assert {n.code for n in d.notices} >= CODES
    assert "warnings" not in d.meta  # no string copy beside the notices
    return d


def test_measure_keeps_the_reader_codes_in_the_result_and_its_json(tmp_path):
    imu = simulate_imu(box(0.4, 0.3, 0.2), preset("smartphone"), np.random.default_rng(4))
    d = _read(tmp_path, imu, at=1.0)  # inside the first rest: the measurement still holds
    res = measure(d, "box")
    assert {w.code for w in res.warnings} >= CODES
    codes = {w["code"] for w in json.loads(res.to_json())["warnings"]}
    assert codes >= CODES
    sev = {w.code: w.severity for w in res.warnings}
    assert sev["samples-missing"] == "info" and sev["gap-bridged"] == "warning"


def test_track_keeps_the_reader_codes_in_the_result_and_its_json(tmp_path):
    _, imu = simulate_walk(7, n_strides=3, rate_hz=100.0, stand_s=1.5)
    d = _read(tmp_path, imu, at=0.5)
    res = track(d, "foot")
    assert {w.code for w in res.warnings} >= CODES
    assert {w["code"] for w in res.to_json_dict()["warnings"]} >= CODES


def test_characterize_keeps_the_reader_codes_in_the_result_and_its_json(tmp_path):
    rng = np.random.default_rng(8)
    n = 6000
    t = np.arange(n) / 100.0
    still = ImuData(t, [0.0, 0.0, 9.81] + 2e-3 * rng.standard_normal((n, 3)), 1e-4 * rng.standard_normal((n, 3)))
    d = _read(tmp_path, still, at=20.0)
    c = characterize(d, g=9.81)
    assert {w.code for w in c.warnings} >= CODES
    assert {w["code"] for w in c.to_json_dict()["warnings"]} >= CODES


def test_phonenav_files_keep_notices_and_bridged_spans(tmp_path):
    _, imu = simulate_walk(7, n_strides=2, rate_hz=100.0, stand_s=1.0)
    d = _read(tmp_path, imu, at=0.5)
    write_recording(tmp_path / "again.csv", d)
    e = read_recording(tmp_path / "again.csv")
    assert e.notices == d.notices and e.bridged == d.bridged
