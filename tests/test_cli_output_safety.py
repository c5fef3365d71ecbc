"""Outputs never destroy an input or each other, appear whole or not at all, and one run writes
an output at a time: identity (not name) against the inputs, every pair of outputs checked before
any work, the atomic file and folder helpers, the per-output lock, and the smaller option checks."""

import hashlib
import os
import pathlib
import zipfile

import numpy as np
import pytest

from phonenav.cli.main import main
from phonenav.data import ImuData, RecordingError
from phonenav.io import write_recording
from phonenav.io.outputs import OutputLocks, atomic_file, staged_folder, write_text


def sha(path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def still_imu(n=400, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    return ImuData(t, [0.0, 0.0, 9.81] + 0.01 * rng.standard_normal((n, 3)), 0.001 * rng.standard_normal((n, 3)),
                   meta={"source": "still"})


@pytest.fixture
def rec(tmp_path):
    path = tmp_path / "box.zip"
    write_recording(path, still_imu(), "phyphox")
    return path


def refused(argv, capsys, match):
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err and match in err, err
    return err


def test_a_hard_link_to_the_recording_is_the_recording(rec, tmp_path, capsys):
    link = tmp_path / "link.zip"
    os.link(rec, link)
    before = sha(rec)
    refused(["measure", rec, "--shape", "box", "--json", link], capsys, "would overwrite the input")
    assert sha(rec) == before and zipfile.is_zipfile(rec)


def test_a_hard_link_to_a_file_inside_an_input_folder_is_inside_it(tmp_path, capsys):
    folder = tmp_path / "rec"
    write_recording(folder, still_imu(), "phyphox")
    link = tmp_path / "x.csv"
    os.link(folder / "Accelerometer.csv", link)
    before = sha(folder / "Accelerometer.csv")
    refused(["track", folder, "--mount", "foot", "--csv", link], capsys, "inside the input")
    assert sha(folder / "Accelerometer.csv") == before


def test_simulate_truth_onto_its_own_recording_is_refused_before_simulating(tmp_path, capsys):
    out = tmp_path / "x.zip"
    refused(["simulate", out, "--truth", out], capsys, "name the same path")
    assert not out.exists()


@pytest.mark.parametrize("argv, match", [
    (["measure", "{rec}", "--shape", "box", "--json", "{d}/rep/index.html", "--report", "{d}/rep"], "writes itself"),
    (["characterize", "{rec}", "--json", "{d}/p.json", "--profile-out", "{d}/p.json"], "name the same path"),
    (["calibrate", "{rec}", "--profile-out", "{d}/cp.json", "--json", "{d}/cp.json"], "name the same path"),
    (["track", "{rec}", "--mount", "foot", "--csv", "{d}/t", "--json", "{d}/t"], "name the same path"),
    (["characterize", "{rec}", "--report", "{d}/r", "--json", "{d}/r/characterization.json"], "writes itself"),
    (["track", "{rec}", "--mount", "foot", "--report", "{d}/r", "--json", "{d}/r"], "name the same path"),
    (["accuracy", "--json", "{d}/a/x.png", "--report", "{d}/a"], "writes itself"),
    (["phyphox-experiment", "{d}/e.phyphox", "--html", "{d}/e.phyphox"], "name the same path"),
])
def test_two_outputs_on_one_path_are_refused_before_any_work(tmp_path, capsys, argv, match):
    """The recording is garbage: a refusal naming the outputs shows they were checked before reading."""
    garbage = tmp_path / "garbage.csv"
    garbage.write_bytes(b"\x00\x01 not a recording")
    argv = [a.format(rec=garbage, d=tmp_path) for a in argv]
    refused(argv, capsys, match)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["garbage.csv"]


def test_a_json_beside_the_report_files_is_accepted(tmp_path, capsys):
    """Only the names the report writes collide: rep/my.json is fine."""
    from phonenav.io.paths import check_pairs

    check_pairs({"--json": str(tmp_path / "rep" / "my.json"), "--report": str(tmp_path / "rep")},
                folders={"--report"}, folder_files={"--report": ("index.html", "*.png")})
    with pytest.raises(RecordingError, match="writes itself"):
        check_pairs({"--json": str(tmp_path / "rep" / "fig.png"), "--report": str(tmp_path / "rep")},
                    folders={"--report"}, folder_files={"--report": ("index.html", "*.png")})


def test_atomic_file_keeps_the_old_file_when_the_writer_fails(tmp_path):
    out = tmp_path / "out.json"
    out.write_text("old")
    with pytest.raises(ZeroDivisionError):
        with atomic_file(out) as fh:
            fh.write("half of the new")
            1 / 0
    assert out.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["out.json"]
    with pytest.raises(KeyboardInterrupt):
        with atomic_file(out) as fh:
            fh.write("x")
            raise KeyboardInterrupt
    assert out.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["out.json"]
    write_text(out, "new")
    assert out.read_text() == "new" and sorted(os.listdir(tmp_path)) == ["out.json"]
    mode = os.stat(out).st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    assert mode == 0o666 & ~umask  # as a plain open() would make it


def test_atomic_file_replaces_a_link_instead_of_writing_through_it(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    hard, soft = tmp_path / "hard.txt", tmp_path / "soft.txt"
    os.link(target, hard)
    os.symlink(target, soft)
    write_text(hard, "new")
    write_text(soft, "new")
    assert target.read_text() == "keep me" and hard.read_text() == "new" and not soft.is_symlink()


def test_staged_folder_appears_whole_and_keeps_other_files(tmp_path):
    new = tmp_path / "rep"
    with pytest.raises(RuntimeError):
        with staged_folder(new) as tmp:
            pathlib.Path(tmp, "a.png").write_text("a")
            raise RuntimeError
    assert os.listdir(tmp_path) == []
    with staged_folder(new) as tmp:
        pathlib.Path(tmp, "a.png").write_text("a")
        assert not new.exists()  # nothing under the final name until the block ends
    assert os.listdir(new) == ["a.png"]
    (new / "notes.txt").write_text("mine")
    with staged_folder(new) as tmp:
        pathlib.Path(tmp, "a.png").write_text("a2")
        pathlib.Path(tmp, "sub").mkdir()
        pathlib.Path(tmp, "sub", "b.png").write_text("b")
    assert sorted(os.listdir(new)) == ["a.png", "notes.txt", "sub"]
    assert (new / "a.png").read_text() == "a2" and (new / "notes.txt").read_text() == "mine"


def test_a_second_run_on_the_same_output_refuses_while_the_first_writes(rec, tmp_path, capsys):
    other = OutputLocks()  # another phonenav run holding the output
    out = tmp_path / "m.json"
    other.acquire(str(out), "--json")
    try:
        err = refused(["measure", rec, "--shape", "box", "--json", out], capsys, "another phonenav run")
        assert f"process {os.getpid()}" in err
        report = tmp_path / "rep"
        other.acquire(str(report), "--report", folder=True)
        refused(["track", rec, "--mount", "foot", "--report", report], capsys, "another phonenav run")
    finally:
        other.release()
    assert not out.exists() and not report.exists()  # the lock's folder went with the lock
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.zip"]


def test_locks_are_released_after_each_run(rec, tmp_path, capsys):
    out = tmp_path / "m.json"
    for _ in range(2):  # the second run is not blocked by the first
        main(["characterize", str(rec), "--json", str(out)])
        capsys.readouterr()
    assert not any(p.name.endswith(".lock") for p in tmp_path.iterdir())


def test_places_that_cannot_be_written_are_refused_up_front(rec, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    refused(["measure", rec, "--json", afile / "m.json"], capsys, "is not a folder")
    (tmp_path / "adir").mkdir()
    refused(["measure", rec, "--json", tmp_path / "adir"], capsys, "is a folder")
    os.mkfifo(tmp_path / "fifo")
    refused(["measure", rec, "--json", tmp_path / "fifo"], capsys, "FIFO that nobody reads")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_a_read_only_folder_is_refused_up_front(rec, tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        refused(["measure", rec, "--json", ro / "m.json"], capsys, "not writable")
    finally:
        ro.chmod(0o700)


def test_a_missing_folder_is_created_and_removed_again_when_the_run_fails(tmp_path, capsys):
    garbage = tmp_path / "garbage.csv"
    garbage.write_bytes(b"\x00\x01 not a recording")
    assert main(["measure", str(garbage), "--json", str(tmp_path / "new" / "deeper" / "m.json")]) == 2
    capsys.readouterr()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["garbage.csv"]


def test_lever_arm_over_half_a_metre_long_is_refused(rec, capsys):
    refused(["measure", rec, "--shape", "box", "--lever-arm", "0.4", "0.4", "0.4"], capsys, "length 0.693 m")
    refused(["simulate", rec.parent / "s.zip", "--lever-arm", "0.4", "0.4", "0.4"], capsys, "at most 0.5 m")


def test_track_rate_zero_and_simulate_one_point_polygon_are_refused(rec, tmp_path, capsys):
    refused(["track", rec, "--mount", "foot", "--rate", "0"], capsys, "--rate 0")
    refused(["simulate", tmp_path / "p.zip", "--shape", "polygon", "--points", "0,0"], capsys, "at least 3 points")
    refused(["simulate", tmp_path / "p.zip", "--shape", "path", "--points", "0,0;0,0"], capsys, "closer than 1 cm")
    refused(["simulate", tmp_path / "p.zip", "--size", "1e308", "1", "1"], capsys, "--size")
    assert not (tmp_path / "p.zip").exists()


def test_accuracy_runs_beyond_memory_are_refused_up_front(capsys):
    refused(["accuracy", "--runs", "1000000000"], capsys, "of free memory")
    refused(["accuracy", "--runs", "1", "--move-time", "1", "inf"], capsys, "--move-time")
    refused(["accuracy", "--runs", "1", "--workers", "1000000000"], capsys, "--workers")


def test_api_takes_str_bytes_and_pathlike_paths(tmp_path):
    import phonenav
    from phonenav.imu import preset, simulate
    from phonenav.motion import poses, still

    rng = np.random.default_rng(3)
    write_recording(tmp_path / "still.zip", simulate(still(1.0), preset("smartphone"), rng).imu, "phyphox")
    write_recording(tmp_path / "faces.zip", simulate(poses(6), preset("smartphone"), rng).imu, "phyphox")
    for kind in (str, os.fsencode, pathlib.Path):
        c = phonenav.characterize(kind(str(tmp_path / "still.zip")))
        assert c.duration_s > 50
        cal = phonenav.calibrate(kind(str(tmp_path / "faces.zip")))
        assert cal.n_poses == 6
        imu = phonenav.read_recording(kind(str(tmp_path / "still.zip")))
        assert imu.source == str(tmp_path / "still.zip")
        with pytest.raises(RecordingError) as err:  # read fine; a still phone has no box in it
            phonenav.measure(kind(str(tmp_path / "still.zip")), "box")
        assert str(err.value).startswith(str(tmp_path / "still.zip") + ": ")
    with pytest.raises(TypeError, match="not int"):
        phonenav.read_recording(3)
