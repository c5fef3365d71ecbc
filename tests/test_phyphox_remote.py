"""The phyphox remote-interface client against a fake phone (127.0.0.1, phyphox's JSON): addresses,
the buffer check, incremental reads that never repeat nor skip a sample at phyphox's 8-digit
precision, and what a dropped connection, a stall, a clear and a reload do to the data held."""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from phyphox_fakeserver import FakePhone, FakePhyphoxServer, as_received, java_format, nudge  # noqa: E402

from phonenav.data import RecordingError  # noqa: E402
from phonenav.io.phyphox_remote import (PhoneUnreachable, PhyphoxClient, StreamReader, find_streams,  # noqa: E402
                                     parse_address)


def streams_from(t0=0.0, n=2000, seed=1):
    rng = np.random.default_rng(seed)
    ta = t0 + np.arange(n) * 0.01 + rng.uniform(0, 1e-4, n)
    tg = t0 + np.arange(n) * 0.01 + 0.0037
    return {"accel": (ta, rng.normal(0, 1, (n, 3)) + [0, 0, 9.81]), "gyro": (tg, rng.normal(0, 0.01, (n, 3)))}


@pytest.mark.parametrize("spec, want", [("192.168.0.42", ("192.168.0.42", 8080)),
                                        ("192.168.0.42:80", ("192.168.0.42", 80)),
                                        ("http://10.0.0.5:8081/", ("10.0.0.5", 8081)),
                                        ("phone.local", ("phone.local", 8080))])
def test_parse_address(spec, want):
    assert parse_address(spec) == want


@pytest.mark.parametrize("spec", ["", "1.2.3.4:99999", "1.2.3.4:x"])
def test_parse_address_bad(spec):
    with pytest.raises(ValueError):
        parse_address(spec)


def test_java_number_format_and_threshold_nudge():
    assert java_format(12.3456789) == "1.2345679E1" and java_format(0.0) == "0E0"
    assert java_format(-0.015316041) == "-1.5316041E-2" and java_format(9.81) == "9.81E0"
    assert nudge(12.345678) == pytest.approx(12.345679, abs=1e-12)


def config(inputs, buffers):
    return {"title": "t", "buffers": [{"name": b, "size": 0} for b in buffers], "inputs": inputs}


def test_find_streams_names_what_is_missing():
    acc = {"source": "accelerometer", "outputs": [{"x": "ax"}, {"y": "ay"}, {"z": "az"}, {"t": "at"}]}
    gyr = {"source": "gyroscope", "outputs": [{"x": "gx"}, {"y": "gy"}, {"z": "gz"}]}
    lin = {"source": "linear_acceleration", "outputs": [{"x": "lx"}, {"y": "ly"}, {"z": "lz"}, {"t": "lt"}]}
    found = find_streams(config([acc, {**gyr, "outputs": gyr["outputs"] + [{"t": "gt"}]}],
                                ["ax", "ay", "az", "at", "gx", "gy", "gz", "gt"]), "phone")
    assert found["accel"].t == "at" and found["gyro"].xyz == ("gx", "gy", "gz")
    with pytest.raises(RecordingError, match=r"gyroscope without buffers for t") as e:
        find_streams(config([acc, gyr], ["ax", "ay", "az", "at", "gx", "gy", "gz"]), "phone at x")
    assert str(e.value).startswith("phone at x: ") and "phonenav phyphox-experiment" in str(e.value)
    with pytest.raises(RecordingError, match=r"no accelerometer WITH gravity sensor.*gravity removed"):
        find_streams(config([lin, {**gyr, "outputs": gyr["outputs"] + [{"t": "gt"}]}],
                            ["lx", "ly", "lz", "lt", "gx", "gy", "gz", "gt"]), "phone")
    with pytest.raises(RecordingError, match=r"no accelerometer WITH gravity sensor; no gyroscope sensor"):
        find_streams(config([], []), "phone")
    # a /config without 'inputs': phonenav's (= phyphox's simple experiment's) buffer names
    names = ["acc_time", "accX", "accY", "accZ", "gyr_time", "gyrX", "gyrY", "gyrZ"]
    bare = {"title": "t", "buffers": [{"name": b, "size": 0} for b in names]}
    assert find_streams(bare, "phone")["gyro"].t == "gyr_time"
    bare["buffers"] = bare["buffers"][:6]
    with pytest.raises(RecordingError, match=r"no buffers gyrY, gyrZ \(gyroscope\)"):
        find_streams(bare, "phone")


def read_all(phone, polls=None, **client_kw):
    with FakePhyphoxServer(phone) as srv:
        client = PhyphoxClient("127.0.0.1", srv.port, **client_kw)
        reader = StreamReader(client, find_streams(client.config(), client.label))
        assert client.control("start")
        errors, n = 0, 0
        while n < (polls or 5000):
            n += 1
            try:
                poll = reader.poll()
            except PhoneUnreachable:
                errors += 1
                assert errors < 20, "the fake phone keeps failing"
                continue
            if polls is None and phone.now() > phone.streams["accel"][0][-1] + 0.1 and not any(poll.new.values()):
                break
        return reader, phone, errors


def test_incremental_reads_at_8_digits_never_repeat_or_skip():
    streams = streams_from(t0=999.0)  # times ~1000 s: 8 digits leave 1e-5 s, thresholds must still work
    phone = FakePhone(streams, step_s=0.37, start_delay_s=0)
    phone.phone_time = 998.9  # the phone has been measuring for a while
    reader, phone, errors = read_all(phone)
    want = as_received(streams)
    for role in ("accel", "gyro"):
        t, xyz = reader.current.streams[role].arrays()
        np.testing.assert_array_equal(t, want[role][0])
        np.testing.assert_array_equal(xyz, want[role][1])
    gets = [p for p in phone.log if p.startswith("/get")]
    assert "full" in gets[0] and all("full" not in p for p in gets[1:])
    assert errors == 0 and not reader.finished


def test_dropped_and_stalled_answers_lose_nothing():
    streams = streams_from()
    phone = FakePhone(streams, step_s=0.5, drop={3, 4, 9}, stall={6}, stall_s=0.6, start_delay_s=0)
    reader, phone, errors = read_all(phone, timeout=0.3)
    assert errors == 4
    want = as_received(streams)
    for role in ("accel", "gyro"):
        t, xyz = reader.current.streams[role].arrays()
        np.testing.assert_array_equal(t, want[role][0])
        np.testing.assert_array_equal(xyz, want[role][1])


def test_reload_keeps_the_first_run_as_a_finished_segment():
    before, after = streams_from(n=300, seed=2), streams_from(n=500, seed=3)
    phone = FakePhone(before, step_s=0.5, restart_at=5, after_restart=after, start_delay_s=0)
    reader, phone, errors = read_all(phone)
    assert len(reader.finished) == 1
    t_old, _ = reader.finished[0].streams["accel"].arrays()
    np.testing.assert_array_equal(t_old, as_received(before)["accel"][0][: len(t_old)])
    assert len(t_old) == 200  # 4 polls x 0.5 s at 100 Hz before the reload
    t_new, a_new = reader.current.streams["accel"].arrays()
    np.testing.assert_array_equal(t_new, as_received(after)["accel"][0])
    np.testing.assert_array_equal(a_new, as_received(after)["accel"][1])


def test_clear_is_a_restart_and_a_full_answer_that_continues_is_not():
    streams = streams_from(n=400)
    with FakePhyphoxServer(FakePhone(streams, step_s=0.5, start_delay_s=0, on_clear=streams_from(n=400, seed=7))) as srv:
        client = PhyphoxClient("127.0.0.1", srv.port)
        reader = StreamReader(client, find_streams(client.config(), client.label))
        client.control("start")
        for _ in range(3):
            reader.poll()
        srv.phone.force_full = True  # phyphox answers 'full' once after another client's clear...
        poll = reader.poll()  # ...but the data continue: only the tail is new
        assert not poll.restarted and reader.current.streams["accel"].count == 200
        np.testing.assert_array_equal(reader.current.streams["accel"].arrays()[0],
                                      as_received(streams)["accel"][0][:200])
        client.control("clear")  # the data are gone and time starts again (Android: the next answer is full)
        client.control("start")
        poll = reader.poll()
        assert poll.restarted and len(reader.finished) == 1
        assert reader.finished[0].streams["accel"].count == 200 and reader.current.streams["accel"].count == 50


def test_null_values_are_dropped_not_repeated():
    streams = streams_from(n=600)
    ta, xyz = streams["accel"]
    xyz = xyz.copy()
    xyz[[49, 50, 199], 0] = np.nan  # phyphox sends NaN as null; 199 ends the 4th read of 50 samples
    streams["accel"] = (ta, xyz)
    reader, phone, errors = read_all(FakePhone(streams, step_s=0.5))
    t, got = reader.current.streams["accel"].arrays()
    keep = np.isfinite(xyz[:, 0])
    np.testing.assert_array_equal(t, as_received(streams)["accel"][0][keep])
    assert np.isfinite(got).all() and len(t) == 597
