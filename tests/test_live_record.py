"""``phonenav record`` against a fake phone replaying a simulated box through phyphox's JSON: the
guidance, the saved recording (exactly what the phone held: nothing lost through a dropped
connection, a stall or a restart), the measurement (equal to offline ``measure`` of the same data),
the rest tracker against the detector on the whole recording, and the one-line errors."""

import json
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from phyphox_fakeserver import FakePhone, FakePhyphoxServer, as_received, simulated_box  # noqa: E402

from phonenav.cli.main import main  # noqa: E402
from phonenav.data import ImuData  # noqa: E402
from phonenav.live import RestTracker, corner_labels  # noqa: E402
from phonenav.io import write_recording  # noqa: E402
from phonenav.rests import find_rests  # noqa: E402


@pytest.fixture(scope="module")
def box():
    return simulated_box(seed=4)


def phone_data(phone):
    """What the phone holds now, as it sends it (8 digits)."""
    b = phone.buffers()
    raw = {role: (b[n[0]], np.column_stack([b[x] for x in n[1:]])) for role, n in FakePhone.BUFFERS.items()}
    return as_received(raw)


def saved_streams(path):
    """(t, xyz) per stream from a saved phyphox zip, read as numbers straight from the CSVs."""
    out = {}
    with zipfile.ZipFile(path) as z:
        for role, name in (("accel", "Accelerometer.csv"), ("gyro", "Gyroscope.csv")):
            rows = np.loadtxt(z.open(name), delimiter=",", skiprows=1)
            out[role] = (rows[:, 0], rows[:, 1:4])
    return out


def run_record(capsys, phone, out, *extra):
    with FakePhyphoxServer(phone) as srv:
        code = main(["record", "--phyphox", srv.address, "--out", str(out), "--poll", "0", "--timeout", "0.3",
                     "--give-up", "10", *extra])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def test_record_box_guides_saves_everything_and_measures_as_offline(box, tmp_path, capsys):
    streams, _ = box
    phone = FakePhone(streams, step_s=0.2, drop={20, 21}, stall={50}, stall_s=0.5)
    out, js = tmp_path / "rec.zip", tmp_path / "live.json"
    code, text, err = run_record(capsys, phone, out, "--shape", "box", "--json", str(js))
    assert code == 0, err
    lines = text.splitlines()
    order = ["hold still on A", "A: still for", "move to B", "rest A found", "hold still on B", "rest D found",
             "move to A'", "hold still on A'", "that was the last corner", "all 6 rests found", "saved"]
    pos = [next(i for i, ln in enumerate(lines) if key in ln) for key in order]
    assert pos == sorted(pos), lines
    # the dropped and the stalled requests are reported (on a loaded machine an ordinary request may time out too)
    assert sum("does not answer" in ln for ln in lines) >= 2 and "nothing was lost" in text
    # the saved file holds exactly what the phone held when it was stopped
    held, saved = phone_data(phone), saved_streams(out)
    for role in ("accel", "gyro"):
        np.testing.assert_array_equal(saved[role][0], held[role][0])
        np.testing.assert_array_equal(saved[role][1], held[role][1])
    assert held["accel"][0][-1] > 24.9  # stopped after the last corner's 2 s, not before
    # offline: the same data written independently, measured by `phonenav measure`
    offline_rec, offline_js = tmp_path / "offline.zip", tmp_path / "offline.json"
    imu = ImuData(held["accel"][0], held["accel"][1], held["accel"][1] * 0, meta={"source": "x"})
    write_recording(str(offline_rec), imu, "phyphox", streams=held)
    assert main(["measure", str(offline_rec), "--shape", "box", "--json", str(offline_js)]) == 0
    live_m, offline_m = json.load(open(js)), json.load(open(offline_js))
    live_meta, offline_meta = live_m.pop("metadata"), offline_m.pop("metadata")
    assert live_m == offline_m  # the numbers; the metadata names each command and its file
    assert (live_meta["command"], offline_meta["command"]) == ("record", "measure")
    assert abs(live_m["height_m"] - 0.15) < 0.006 and live_m["n_rests"] == 6


def test_restart_on_the_phone_starts_over_and_keeps_the_first_part(box, tmp_path, capsys):
    streams, _ = box
    junk = {r: (t[t < 6.0], x[t < 6.0]) for r, (t, x) in streams.items()}
    phone = FakePhone(junk, step_s=0.25, restart_at=16, after_restart=streams, start_delay_s=0)
    out = tmp_path / "rec.zip"
    code, text, err = run_record(capsys, phone, out, "--shape", "box", "--no-measure")
    assert code == 0, err
    assert "restarted on the phone" in text and "all 6 rests found" in text
    first = saved_streams(tmp_path / "rec.restart-1.zip")
    np.testing.assert_array_equal(first["accel"][0], as_received(junk)["accel"][0][: len(first["accel"][0])])
    assert len(first["accel"][0]) > 300  # the 3.75 s before the reload, at 100 Hz
    held, saved = phone_data(phone), saved_streams(out)
    for role in ("accel", "gyro"):
        np.testing.assert_array_equal(saved[role][0], held[role][0])
        np.testing.assert_array_equal(saved[role][1], held[role][1])


def test_path_ends_with_ctrl_c_saves_and_measures(box, tmp_path, capsys, monkeypatch):
    """A path has no fixed count: Ctrl-C ends it; the phone is stopped, everything is saved, measured."""
    streams, _ = box
    phone = FakePhone(streams, step_s=0.2)
    real_sleep = time.sleep

    pressed = []

    def sleep(s):
        if phone.phone_time > 12.0 and phone.measuring and not pressed:
            pressed.append(1)  # Ctrl-C, once
            raise KeyboardInterrupt
        real_sleep(min(s, 0.01))

    monkeypatch.setattr(time, "sleep", sleep)
    out, js = tmp_path / "rec.zip", tmp_path / "m.json"
    code, text, err = run_record(capsys, phone, out, "--shape", "path", "--json", str(js))
    monkeypatch.undo()
    assert code == 0, err
    assert "stopped (Ctrl-C)" in text and "rest C found" in text and not phone.measuring
    held, saved = phone_data(phone), saved_streams(out)
    np.testing.assert_array_equal(saved["accel"][0], held["accel"][0])
    m = json.load(open(js))
    assert m["shape"] == "path" and m["n_rests"] == 3  # A, B, C before 12 s; D only began at 14.1 s
    assert abs(m["sides_m"][0] - 0.35) < 0.006 and abs(m["sides_m"][1] - 0.25) < 0.006


def test_experiment_without_gyroscope_is_refused(box, tmp_path, capsys):
    streams, _ = box
    phone = FakePhone(streams, step_s=0.2, sensors=("accelerometer", "magnetometer"))
    code, text, err = run_record(capsys, phone, tmp_path / "rec.zip", "--shape", "box")
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "no gyroscope sensor" in err and "phonenav phyphox-experiment" in err
    assert not (tmp_path / "rec.zip").exists() and not any("/control" in p for p in phone.log)


def test_lost_phone_saves_what_was_received(box, tmp_path, capsys):
    streams, _ = box
    phone = FakePhone(streams, step_s=0.2, drop=set(range(12, 10**5)), start_delay_s=0)
    out = tmp_path / "rec.zip"
    code, text, err = run_record(capsys, phone, out, "--shape", "rectangle", "--give-up", "0.5")
    assert code == 2 and "lost the phone" in err and str(out) in err and err.count("\n") == 1
    saved = saved_streams(out)
    want = as_received(streams)["accel"][0]
    np.testing.assert_array_equal(saved["accel"][0], want[: len(saved["accel"][0])])
    assert len(saved["accel"][0]) == np.searchsorted(streams["accel"][0], 11 * 0.2, side="right")


def test_bad_arguments(tmp_path, capsys):
    (tmp_path / "x.zip").write_text("")
    for argv in (["record", "--phyphox", "1.2.3.4:99999"],
                 ["record", "--phyphox", "127.0.0.1:9", "--out", str(tmp_path / "x.zip")],
                 ["record", "--phyphox", "127.0.0.1:9", "--shape", "box", "--rests", "7"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("phonenav: error: ") and err.count("\n") == 1


@pytest.mark.slow
def test_tracker_counts_the_rests_the_detector_finds_on_the_whole_recording(box):
    streams, imu = box
    (ta, a), (tg, w) = streams["accel"], streams["gyro"]
    tracker = RestTracker("box")
    events = []
    for tn in np.arange(0.3, ta[-1] + 0.1, 0.1):
        ka, kg = np.searchsorted(ta, tn), np.searchsorted(tg, tn)
        events += [(tn, e) for e in tracker.update(ta[:ka], a[:ka], tg[:kg], w[:kg])]
    kinds = [e.kind for _, e in events]
    assert kinds.count("rest-found") == 5 and kinds[-1] == "complete" and tracker.complete
    whole = find_rests(imu, profile=tracker.profile, n_expected=6, exact=True)
    spans = [(whole.rests[g[0]].t_start - imu.t[0], whole.rests[g[-1]].t_end - imu.t[0]) for g in whole.groups]
    assert len(spans) == 6
    for (a0, b0), (a1, b1) in zip(tracker.counted, spans):
        assert abs(a0 - a1) < 0.1 and abs(b0 - b1) < 0.1
    for tn, e in events:  # guidance is given within 0.5 s of the phone reaching that state
        if e.kind == "rest-found":
            assert tn - e.t < tracker.settle_s + 0.2
        if e.kind == "rest-long-enough":
            assert tn - (e.t - e.duration + tracker.target_rest_s) < 0.5
    labels = [e.label for _, e in events if e.kind == "rest-found"]
    assert labels == corner_labels("box", 5)
