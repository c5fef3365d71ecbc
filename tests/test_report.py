"""The measurement report: figures that are not blank, an index.html with the numbers and relative
image links, and (where chromium is installed) a real browser rendering it."""

import os
import re
import shutil
import subprocess

import matplotlib.image as mpimg
import numpy as np
import pytest

from phonenav.data import Notice
from phonenav.imu import preset, simulate_imu
from phonenav.measure import MeasureConfig, MeasureResult, measure
from phonenav.motion import realistic
from phonenav.report import render_html, write_report


def _box_measurement():
    P = np.array([[0, 0, 0], [0.4, 0, 0], [0.4, 0.3, 0], [0, 0.3, 0], [0, 0, 0], [0, 0, -0.2]], float)
    P = P + np.random.default_rng(0).normal(0, 0.001, P.shape)
    m = MeasureResult.from_corners(P, np.eye(18) * 0.001 ** 2, "box", rests_s=[[2 * k, 2 * k + 1.5] for k in range(6)])
    m.warnings.append(Notice("odd", "a <b>bold</b> & odd warning"))
    return m


def _not_blank(path):
    img = mpimg.imread(path)
    return img.ndim == 3 and img[..., :3].std() > 0.02


@pytest.fixture(scope="module")
def full_report(tmp_path_factory):
    rng = np.random.default_rng(5)
    motion = realistic("box", (0.3, 0.25, 0.2), rng)
    prof = preset("smartphone")
    m = measure(simulate_imu(motion, prof, rng), "box", MeasureConfig(profile=prof))
    out = tmp_path_factory.mktemp("report")
    truth = {"length_m": 0.3, "width_m": 0.25, "height_m": 0.2, "area_m2": 0.075, "volume_m3": 0.015}
    return m, write_report(str(out), m, title="test box", truth=truth)


def test_html_numbers_truth_and_escaping():
    m = _box_measurement()
    truth = {"length_m": 0.4, "width_m": 0.3, "height_m": 0.2, "area_m2": 0.12, "volume_m3": 0.024}
    html = render_html(m, [("path.png", "the path")], "T & <x>", truth)
    assert f"{m.length * 1e3:.1f} ± {m.length_sigma * 1e3:.1f} mm" in html
    assert f"{m.volume * 1e3:.3f} ± {m.volume_sigma * 1e3:.3f} litres" in html
    assert f"{(m.length - 0.4) * 1e3:+.1f} mm" in html  # error column
    assert "&lt;b&gt;bold&lt;/b&gt; &amp; odd" in html and "<b>bold</b>" not in html
    assert "<title>T &amp; &lt;x&gt;</title>" in html
    assert html.count("<tr><td>") >= 5 + 5 + 6  # dimensions, sides, rests
    assert "A → A'" in html


def test_report_without_solution_still_draws_corners(tmp_path):
    m = _box_measurement()
    index = write_report(str(tmp_path), m)
    assert os.path.basename(index) == "index.html"
    assert _not_blank(tmp_path / "path.png")
    assert re.findall(r'<img src="([^"]+)"', open(index).read()) == ["path.png"]


def test_full_report_figures(full_report):
    m, index = full_report
    folder = os.path.dirname(index)
    imgs = re.findall(r'<img src="([^"]+)"', open(index, encoding="utf-8").read())
    assert set(imgs) == {"path.png", "velocity.png", "biases.png", "zupt.png", "raw.png"}
    for name in imgs:
        assert not os.path.isabs(name) and "/" not in name
        assert _not_blank(os.path.join(folder, name)), name


def test_page_renders_in_chromium(full_report, tmp_path):
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("chromium not installed")
    _, index = full_report
    shot = tmp_path / "out.png"
    cmd = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run",
           f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}", "--window-size=1200,900",
           "file://" + os.path.abspath(index)]
    subprocess.run(cmd, capture_output=True, timeout=60)
    assert shot.exists() and shot.stat().st_size > 5000
    assert _not_blank(shot)
