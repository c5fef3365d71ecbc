"""phonenav's phyphox experiment: a well-formed experiment whose every reference resolves, the
accelerometer WITH gravity (not linear acceleration) and the gyroscope at the asked rate, an export
the phyphox reader reads back, the packaged copy, and the CLI (file, QR code, HTML, errors)."""

import os
import urllib.error
import xml.etree.ElementTree as ET
import zipfile
from importlib import resources

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.phyphox_experiment import ACCEL_BUFFERS, EXPORT_COLUMNS, GYRO_BUFFERS, experiment_xml
from phonenav.io import read_recording


def test_experiment_structure_and_references():
    root = ET.fromstring(experiment_xml(200))
    assert root.tag == "phyphox" and root.get("version") == "1.14"
    containers = [c.text for c in root.find("data-containers")]
    assert sorted(containers) == sorted(ACCEL_BUFFERS + GYRO_BUFFERS)
    assert all(c.get("size") == "0" for c in root.find("data-containers"))  # unlimited: keeps the whole run
    sensors = {s.get("type"): s for s in root.find("input").findall("sensor")}
    assert set(sensors) == {"accelerometer", "gyroscope"}  # with gravity; no linear_acceleration
    for kind, names in (("accelerometer", ACCEL_BUFFERS), ("gyroscope", GYRO_BUFFERS)):
        s = sensors[kind]
        assert float(s.get("rate")) == 200.0
        outs = {o.get("component"): o.text for o in s.findall("output")}
        assert outs == dict(zip("txyz", names))
    refs = [i.text for i in root.iter("input") if i.get("axis")] + [d.text for d in root.iter("data")]
    assert refs and set(refs) <= set(containers)
    infos = [i.get("label") for i in root.iter("info")]
    assert any("corner A" in s for s in infos) and any("phonenav record" in s for s in infos)
    sets = {s.get("name"): [(d.get("name"), d.text) for d in s] for s in root.find("export")}
    assert sets == {"Accelerometer": list(zip(EXPORT_COLUMNS["Accelerometer"], ACCEL_BUFFERS)),
                    "Gyroscope": list(zip(EXPORT_COLUMNS["Gyroscope"], GYRO_BUFFERS))}


@pytest.mark.parametrize("rate", [5.0, 1000.0])
def test_rate_out_of_range(rate):
    with pytest.raises(ValueError, match="Hz"):
        experiment_xml(rate)


def test_export_layout_is_what_the_reader_reads(tmp_path):
    """Write the zip phyphox makes from the experiment's export sets (one CSV per set, columns as
    named there, phyphox's number format) and read it with phonenav's reader."""
    root = ET.fromstring(experiment_xml(100))
    rng = np.random.default_rng(3)
    n = 300
    values = {"acc_time": np.arange(n) * 0.01, "gyr_time": np.arange(n) * 0.01 + 0.004}
    for b in ACCEL_BUFFERS[1:]:
        values[b] = rng.normal(0, 0.1, n) + (9.81 if b == "accZ" else 0.0)
    for b in GYRO_BUFFERS[1:]:
        values[b] = rng.normal(0, 0.01, n)
    path = tmp_path / "export.zip"
    with zipfile.ZipFile(path, "w") as z:
        for s in root.find("export"):
            cols = [(d.get("name"), values[d.text]) for d in s]
            head = ",".join(f'"{c}"' for c, _ in cols)
            rows = "\n".join(",".join(f"{v[i]:.9E}".replace("E+0", "E").replace("E-0", "E-") for _, v in cols)
                             for i in range(n))
            z.writestr(f"{s.get('name')}.csv", head + "\n" + rows + "\n")
    imu = read_recording(str(path))
    assert imu.meta["format"] == "phyphox"
    k = len(imu.t) // 2
    j = np.searchsorted(values["acc_time"], imu.t[k])
    assert abs(np.mean(imu.accel[:, 2]) - np.mean(values["accZ"])) < 0.02
    np.testing.assert_allclose(imu.accel[5:-5].mean(axis=0),
                               [values[b][5:-5].mean() for b in ACCEL_BUFFERS[1:]], atol=0.02)
    assert 0 < j < n and imu.gyro.shape == imu.accel.shape


def test_packaged_experiment_is_the_generated_one():
    text = resources.files("phonenav").joinpath("data_files/phonenav.phyphox").read_text(encoding="utf-8")
    assert text == experiment_xml(100)


def test_cli_writes_experiment_qr_and_html(tmp_path, capsys):
    out = tmp_path / "pn.phyphox"
    assert main(["phyphox-experiment", "--rate", "50", "--url", "http://example.org/pn.phyphox", str(out)]) == 0
    text = capsys.readouterr().out
    assert out.read_text() == experiment_xml(50)
    page = (tmp_path / "pn.html").read_text()
    assert "<svg" in page and "http://example.org/pn.phyphox" in page and "Add experiment from QR code" in page
    qr_rows = [r for r in text.splitlines() if set(r) <= set("█▀▄ ") and len(r) > 20]
    assert len(qr_rows) > 10 and len({len(r) for r in qr_rows}) == 1  # a square block of QR modules
    import segno

    assert segno.make("http://example.org/pn.phyphox", error="m").svg_inline(scale=6) in page


def test_cli_bad_rate_and_name(tmp_path, capsys):
    for argv in (["phyphox-experiment", "--rate", "5", str(tmp_path / "a.phyphox")],
                 ["phyphox-experiment", str(tmp_path / "a.xml")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("phonenav: error: ") and err.count("\n") == 1
    assert not os.listdir(tmp_path)


def test_serve_files_gives_the_phone_the_experiment():
    import socket
    import threading
    import urllib.request

    from phonenav.io.phyphox_remote import serve_files

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    body = experiment_xml(100).encode()
    stop = threading.Event()
    th = threading.Thread(target=serve_files, args=({"/pn.phyphox": body}, port, "127.0.0.1", stop), daemon=True)
    th.start()
    try:
        for _ in range(50):
            try:
                got = urllib.request.urlopen(f"http://127.0.0.1:{port}/pn.phyphox", timeout=2).read()
                break
            except OSError:
                import time

                time.sleep(0.05)
        assert got == body
        with pytest.raises(urllib.error.HTTPError):
            urllib.request.urlopen(f"http://127.0.0.1:{port}/other", timeout=2)
    finally:
        stop.set()
        th.join(timeout=5)
    assert not th.is_alive()
