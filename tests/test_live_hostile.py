"""``phonenav record`` against Android and iOS fake phones that misbehave: nothing received is lost,
no wait is unbounded, no traceback, and the saved file says what the phone said.

The fake phone (``phyphox_fakeserver.py``) follows each app's server: Android's 8-digit numbers,
its forced full answer after a clear and its 400 ms start loop; iOS's full doubles, its forced full
answer only for the literal ``partial``, its session id that a clear does not change."""

import os
import socket
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from phyphox_fakeserver import (ANDROID_META, IOS_META, FakePhone, FakePhyphoxServer, as_received,  # noqa: E402
                                java_format, nudge, swift_format)

from phonenav.cli.main import main  # noqa: E402


def still(T=3.0, rate=100.0, seed=0):
    """A phone lying still for ``T`` s: two clocks, noise of a phone."""
    rng = np.random.default_rng(seed)
    n = int(T * rate)
    ta = np.arange(n) / rate + 0.001 + rng.uniform(0, 1e-4, n)
    tg = np.arange(n) / rate + 0.004
    return {"accel": (ta, [0.0, 0.0, 9.81] + 0.02 * rng.standard_normal((n, 3))),
            "gyro": (tg, 0.002 * rng.standard_normal((n, 3)))}


def record(capsys, phone, out, *extra, poll="0.02", give_up="0.5"):
    """``phonenav record`` in this process: (exit code, stdout, stderr, seconds)."""
    t0 = time.monotonic()
    with FakePhyphoxServer(phone) as srv:
        code = main(["record", "--phyphox", srv.address, "--out", str(out), "--poll", poll, "--timeout", "0.4",
                     "--give-up", give_up, "--shape", "path", "--no-measure", *extra])
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err and cap.err.count("\n") <= 1, cap.err
    return code, cap.out, cap.err, time.monotonic() - t0


def saved(path):
    """(t, xyz) per stream and meta/device.csv rows of a saved phyphox zip."""
    out = {}
    with zipfile.ZipFile(path) as z:
        for role, name in (("accel", "Accelerometer.csv"), ("gyro", "Gyroscope.csv")):
            rows = np.loadtxt(z.open(name), delimiter=",", skiprows=1, ndmin=2)
            out[role] = (rows[:, 0], rows[:, 1:4])
        dev = z.read("meta/device.csv").decode().splitlines()[1:]
    out["device"] = dict(tuple(c.strip('"') for c in line.split('","')) for line in dev)
    return out


def assert_holds(path, streams, platform="android", first=None):
    """The saved file holds the first ``first`` samples of ``streams`` as the phone sent them
    (10 significant digits in the CSV)."""
    got, want = saved(path), as_received(streams, platform)
    for role in ("accel", "gyro"):
        t, xyz = want[role]
        k = len(got[role][0]) if first is None else first
        np.testing.assert_allclose(got[role][0], t[:k], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(got[role][1], xyz[:k], rtol=1e-9, atol=1e-9)
    return got


# -- the fake phone's own semantics ----------------------------------------------------------

def test_the_fake_follows_each_apps_numbers_and_thresholds():
    assert java_format(12.3456789) == "1.2345679E1" and swift_format(12.3456789) == "12.3456789"
    assert nudge(-2.0) > -2.0 and np.isnan(nudge(-2.0, ios=True)) and nudge(0.0, ios=True) == 0.0
    s = still(1.0)
    for platform in ("android", "ios"):
        ph = FakePhone(s, platform=platform, step_s=0.5, start_delay_s=0)
        ph.measuring = True
        ph.phone_time = 0.5
        ph.clear()  # forced full: Android for any request, iOS only for the literal 'partial'
        ph.phone_time = 0.5
        _, text = ph.get([("acc_time", "0.2")])
        assert ('"full"' in text) == (platform == "android")
        ph.force_full = True
        _, text = ph.get([("acc_time", "partial")])
        assert '"full"' in text
        code, text = ph.get([("acc_time", "abc")])
        assert (code == 400) == (platform == "android")  # iOS takes a bad threshold as -inf
        _, text = ph.get([("acc_time", "")])
        assert '"single"' in text


# -- before connecting ----------------------------------------------------------------------

def test_out_is_checked_before_connecting(tmp_path, capsys):
    phone = FakePhone(still())
    with FakePhyphoxServer(phone) as srv:
        for out, match in ((tmp_path / "missing" / "r.zip", "does not exist"),
                           (tmp_path / "afile" / "r.zip", "is not a folder")):
            (tmp_path / "afile").write_text("x")
            assert main(["record", "--phyphox", srv.address, "--out", str(out)]) == 2
            err = capsys.readouterr().err
            assert match in err and err.count("\n") == 1
        (tmp_path / "r.zip.part").mkdir()
        assert main(["record", "--phyphox", srv.address, "--out", str(tmp_path / "r.zip")]) == 2
        assert "r.zip.part exists" in capsys.readouterr().err
    assert phone.log == []  # not one request


@pytest.mark.parametrize("opt, value", [("--give-up", "nan"), ("--poll", "nan"), ("--poll", "inf"),
                                        ("--timeout", "nan"), ("--timeout", "inf"), ("--timeout", "0"),
                                        ("--give-up", "-1"), ("--poll", "1e308"), ("--rests", "1000000")])
def test_numeric_options_are_refused_in_one_line(tmp_path, capsys, opt, value):
    argv = ["record", "--phyphox", "127.0.0.1:9", "--out", str(tmp_path / "r.zip"), opt, value]
    if opt == "--rests":
        argv += ["--shape", "path"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"phonenav: error: {opt} ") and err.count("\n") == 1


def test_a_phone_never_reached_fails_fast(tmp_path, capsys):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there
    t0 = time.monotonic()
    assert main(["record", "--phyphox", f"127.0.0.1:{port}", "--out", str(tmp_path / "r.zip")]) == 2
    err = capsys.readouterr().err
    assert time.monotonic() - t0 < 10 and "no answer after 3 tries" in err and "received" not in err
    assert os.listdir(tmp_path) == []


# -- during the session ---------------------------------------------------------------------

@pytest.mark.parametrize("platform", ["android", "ios"])
def test_the_saved_recording_carries_the_phones_own_metadata(tmp_path, capsys, platform):
    s = still()
    code, out, err, _ = record(capsys, FakePhone(s, platform=platform, step_s=0.1), tmp_path / "r.zip")
    assert code == 2 and "no new sample" in err  # a still phone never completes a path: --give-up ends it
    got = assert_holds(tmp_path / "r.zip", s, platform, first=len(s["accel"][0]))
    assert got["device"] == {k: str(v) for k, v in (IOS_META if platform == "ios" else ANDROID_META).items()}
    assert "press play" not in out  # Android's 400 ms start loop is expected, not a paused phone


def test_meta_that_is_not_an_object_is_not_saved_as_metadata(tmp_path, capsys):
    s = still()
    code, out, err, _ = record(capsys, FakePhone(s, step_s=0.1, meta=[1, 2, 3]), tmp_path / "r.zip")
    assert "no device metadata from the phone (/meta: a JSON list" in out
    assert saved(tmp_path / "r.zip")["device"] == {}


@pytest.mark.parametrize("path", ["/get", "/config"])
def test_a_server_sending_a_byte_at_a_time_is_bounded_on_the_whole_answer(tmp_path, capsys, path):
    code, out, err, secs = record(capsys, FakePhone(still(), step_s=0.1, trickle={path: 50}), tmp_path / "r.zip")
    assert code == 2 and secs < 15
    assert "no complete answer within 0.4 s" in err + out
    assert not (tmp_path / "r.zip").exists()


def test_a_huge_answer_is_refused_without_reading_it(tmp_path, capsys):
    code, out, err, secs = record(capsys, FakePhone(still(), step_s=0.1, huge={"/get": 100_000_000}),
                                  tmp_path / "r.zip")
    assert code == 2 and "announced an answer of 100 MB" in err and len(err) < 300 and secs < 15


def test_config_nested_100000_deep_is_one_line(tmp_path, capsys):
    deep = "[" * 100000 + "]" * 100000
    code, out, err, _ = record(capsys, FakePhone(still(), step_s=0.1, invalid={"/config": deep}), tmp_path / "r.zip")
    assert code == 2 and "JSON nested too deep" in err and len(err) < 300


def test_full_answers_that_are_sometimes_shorter_are_no_restarts(tmp_path, capsys):
    s = still(4.0)
    code, out, err, _ = record(capsys, FakePhone(s, step_s=0.1, shrink=2, start_delay_s=0), tmp_path / "r.zip")
    assert "restart" not in out and sorted(os.listdir(tmp_path)) == ["r.zip"]
    assert_holds(tmp_path / "r.zip", s, first=len(s["accel"][0]))


def test_a_restart_file_that_exists_moves_to_the_next_free_name(tmp_path, capsys):
    before, after = still(2.0, seed=1), still(3.0, seed=2)
    (tmp_path / "r.restart-1.zip").write_bytes(b"an earlier session")
    code, out, err, _ = record(capsys, FakePhone(before, step_s=0.1, restart_at=15, after_restart=after,
                                                 start_delay_s=0), tmp_path / "r.zip")
    assert (tmp_path / "r.restart-1.zip").read_bytes() == b"an earlier session"
    assert "saved the data before a restart to" in out and str(tmp_path / "r.restart-2.zip") in out
    assert_holds(tmp_path / "r.restart-2.zip", before)
    assert_holds(tmp_path / "r.zip", after, first=len(after["accel"][0]))


@pytest.mark.parametrize("platform", ["android", "ios"])
def test_a_clear_on_the_phone_is_a_restart_on_both_apps(tmp_path, capsys, platform):
    """iOS answers a threshold read after a clear with nothing (its new times are below the
    threshold), and its session id stays: the stalled stream makes the reader ask the phone's
    last time, which is below the one held."""
    before, after = still(6.0, seed=1), still(3.0, seed=2)
    phone = FakePhone(before, platform=platform, step_s=0.05, clear_at=50, after_restart=after, start_delay_s=0)
    code, out, err, _ = record(capsys, phone, tmp_path / "r.zip", poll="0.05", give_up="0.8")
    assert "restarted on the phone (data cleared)" in out
    first = assert_holds(tmp_path / "r.restart-1.zip", before, platform)
    assert len(first["accel"][0]) >= 200  # the 2.5 s before the clear
    assert_holds(tmp_path / "r.zip", after, platform, first=len(after["accel"][0]))  # the new run, whole


def test_time_that_jumps_back_ends_with_a_message_and_keeps_both_parts(tmp_path, capsys):
    s = still(6.0)
    code, out, err, secs = record(capsys, FakePhone(s, step_s=0.05, clock_back=(2.0, 5.0), start_delay_s=0),
                                  tmp_path / "r.zip", poll="0.05")
    assert code == 2 and "time went back by 5.0 s after 2.0 s" in err and secs < 20
    t_before = saved(tmp_path / "r.restart-1.zip")["accel"][0]
    t_after = saved(tmp_path / "r.zip")["accel"][0]
    want = as_received(s)["accel"][0]
    np.testing.assert_allclose(t_before, want[want <= 2.0], atol=1e-9)  # every sample before the jump
    assert len(t_after) > 0 and t_after[0] < 0  # the first ones after it (2.0 s -> -3.0 s)
