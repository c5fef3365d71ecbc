"""Study (issue 10): gyro stamps 20 ms late (accel 100 Hz, gyro 59 Hz) - `late` - or a 2nd-order 20 Hz
low-pass on the accelerometer only - `lp`: the same boxes without the artefact (ref), with it and no time
alignment (art), with measure's time alignment (fixed).

    PYTHONPATH=src python benchmarks/study_time_offset.py 32 late
"""
import sys, time, dataclasses
import numpy as np
from scipy.signal import butter, lfilter
from phonenav import motion, imu as I
from phonenav.data import align_streams
sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from study_calibration import true_sides

def run(n_boxes=16, artefact="late", correct=True):
    prof = dataclasses.replace(I.preset("smartphone"), accel_rate_hz=100.0, gyro_rate_hz=59.0)
    res = {"ref": [], "art": [], "fixed": []}
    offs = []
    for k in range(n_boxes):
        rng = np.random.default_rng(5000 + k)
        mot = motion.realistic("box", rng=rng)
        ts = true_sides(mot)
        simu = I.simulate(mot, prof, np.random.default_rng(6000 + k))
        st = simu.truth.streams
        s = {"t_accel": st.t_accel, "accel": st.accel, "t_gyro": st.t_gyro, "gyro": st.gyro}
        meta = {kk: v for kk, v in simu.imu.meta.items()}
        ref = align_streams(s["t_accel"], s["accel"], s["t_gyro"], s["gyro"], rate_hz=100.0, meta=dict(meta))
        if artefact == "late":
            art = align_streams(s["t_accel"], s["accel"], s["t_gyro"] + 0.02, s["gyro"], rate_hz=100.0, meta=dict(meta))
        else:
            b, a = butter(2, 20.0 / 50.0)
            f0 = s["accel"][0]
            art = align_streams(s["t_accel"], lfilter(b, a, s["accel"] - f0, axis=0) + f0, s["t_gyro"], s["gyro"], rate_hz=100.0, meta=dict(meta))
        from phonenav.measure import measure, MeasureConfig
        for key, imu, ta in (("ref", ref, True), ("art", art, False), ("fixed", art, True)):
            try:
                r = measure(imu, "box", MeasureConfig(profile=I.preset("smartphone"), time_align=ta))
                sd, sg = np.asarray(r.fit.sides), np.asarray(r.fit.sides_sigma)
                if key == "fixed":
                    offs.append((r.time_offset.offset_s, r.time_offset.sigma_s))
                res[key].append(np.c_[sd - ts, sg])
            except Exception as exc:
                print(key, k, "failed", exc)
    o = np.array([(a, b if b is not None else np.nan) for a, b in offs])
    print(f"offset estimates: median {1e3*np.median(o[:,0]):.2f} ms, spread {1e3*np.std(o[:,0]):.2f} ms, median sigma {1e3*np.nanmedian(o[:,1]):.2f} ms")
    for key, v in res.items():
        v = np.vstack(v); e, sg = np.abs(v[:, 0]), v[:, 1]
        print(f"{key:6s} n={len(e)} median |side err| {1e3*np.median(e):.2f} mm  p95 {1e3*np.percentile(e,95):.2f} mm  "
              f"within 2 sigma {100*np.mean(e < 2*sg):.0f} %  median sigma {1e3*np.median(sg):.2f} mm")

if __name__ == "__main__":
    t = time.time(); run(int(sys.argv[1]), sys.argv[2]); print(time.time() - t, "s")
