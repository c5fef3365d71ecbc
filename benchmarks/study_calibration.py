"""Study (issue 10): an uncalibrated phone (accel scale 1 %, misalignment 5 mrad, bias 50 mg, drawn per
phone) -> `calibrate` on 12 poses of the same phone -> `measure` boxes with that profile (measure applies
the correction). Also the same boxes measured with the default `uncalibrated-phone` profile, and a
clean `smartphone` phone. Prints median/p95 |side error|, 2-sigma coverage, median sigma.

    PYTHONPATH=src python benchmarks/study_calibration.py 32
"""
import sys, time, dataclasses
import numpy as np
from phonenav import motion, imu as I
from phonenav.data import ImuData
from phonenav.characterize import calibrate_multiposition, apply_calibration
from phonenav.units import MG

def poses12():
    faces = [(0,0,1),(0,0,-1),(1,0,0),(-1,0,0),(0,1,0),(0,-1,0)]
    s = 1/np.sqrt(2)
    edges = [(s,0,s),(-s,0,s),(0,s,s),(0,-s,s),(s,s,0),(-s,-s,0)]
    return [np.array(u, float) for u in faces + edges]

def calib_recording(E, prof, rng, n_poses=12, g=9.81, rest_s=4.0, move_s=1.5, fs=100.0):
    A, W = [], []
    Ma = E.accel_matrix()
    na = prof.accel_noise_density*np.sqrt(fs); ng = prof.gyro_noise_density*np.sqrt(fs)
    for u in poses12()[:n_poses]:
        f = g*u
        nr, nm = int(rest_s*fs), int(move_s*fs)
        A += [f @ Ma.T + E.accel_bias + na*rng.standard_normal((nr,3)), f @ Ma.T + E.accel_bias + 1.5*rng.standard_normal((nm,3))]
        W += [E.gyro_bias + ng*rng.standard_normal((nr,3)), rng.standard_normal((nm,3))]
    a, w = np.vstack(A), np.vstack(W)
    return ImuData(np.arange(len(a))/fs, a, w, None, {"source": "poses"})

def measure_box(imu, profile):
    from phonenav.measure import measure, MeasureConfig
    r = measure(imu, "box", MeasureConfig(profile=profile))
    return np.asarray(r.fit.sides), np.asarray(r.fit.sides_sigma)

def true_sides(mot):
    c = mot.truth().corners
    return np.linalg.norm(np.diff(c, axis=0), axis=1)

def run(n_boxes=16, seed0=0, apply_here=False):
    uncal = dataclasses.replace(I.preset("smartphone"), accel_scale_sigma=0.01, accel_misalignment_sigma=0.005, accel_bias_sigma=50*MG)
    res = {"clean": [], "uncal": [], "cal": []}
    for k in range(n_boxes):
        rng = np.random.default_rng(1000 + seed0 + k)
        E = I.draw_errors(uncal, rng)
        mot = motion.realistic("box", rng=rng)
        ts = true_sides(mot)
        box = I.simulate_imu(mot, uncal, np.random.default_rng(2000 + k), errors=E)
        clean = I.simulate_imu(mot, I.preset("smartphone"), np.random.default_rng(2000 + k))
        cal = calibrate_multiposition(calib_recording(E, uncal, np.random.default_rng(3000+k)), g=9.81)
        prof = cal.to_profile()
        for key, imu, p in (("clean", clean, I.preset("smartphone")), ("uncal", box, I.preset("uncalibrated-phone")),
                            ("cal", apply_calibration(box, prof) if apply_here else box, prof)):
            try:
                s, sg = measure_box(imu, p)
                res[key].append(np.c_[s - ts, sg])
            except Exception as exc:
                print(key, k, "failed", exc)
    for key, v in res.items():
        if not v: continue
        v = np.vstack(v); e, sg = np.abs(v[:, 0]), v[:, 1]
        print(f"{key:6s} n={len(e)} median |side err| {1e3*np.median(e):.2f} mm  p95 {1e3*np.percentile(e,95):.2f} mm  "
              f"within 2 sigma {100*np.mean(e < 2*sg):.0f} %  median sigma {1e3*np.median(sg):.2f} mm")

if __name__ == "__main__":
    t = time.time(); run(int(sys.argv[1]) if len(sys.argv) > 1 else 16); print(f"{time.time() - t:.0f} s")
