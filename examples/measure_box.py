"""Simulate a hand-held measurement of a 40 x 30 x 20 cm box with a phone, and measure it.

The whole chain through the Python API: a realistic hand motion (rest ~2 s on each corner A, B, C,
D, A, then the floor corner below A), the smartphone sensor model, rest detection, the error-state
filter with zero-velocity updates and the RTS smoother, and the box fit with honest sigmas.

    python examples/measure_box.py
"""

from __future__ import annotations

import numpy as np

import phonenav
from phonenav.motion import realistic

SIZE = (0.40, 0.30, 0.20)  # m: length (A->B), width (B->C), height (A->floor)


def main(seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    motion = realistic("box", SIZE, rng)  # random move/rest times, hand wobble, bulged paths
    imu = phonenav.simulate(motion, phonenav.preset("smartphone"), rng)  # ImuData, as a phone log reads
    m = phonenav.measure(imu, "box")  # rests -> filter + smoother -> geometry
    true = dict(length=SIZE[0], width=SIZE[1], height=SIZE[2], area=SIZE[0] * SIZE[1],
                volume=SIZE[0] * SIZE[1] * SIZE[2])
    print(f"{imu.duration:.1f} s recording, {m.n_rests} rests found")
    out = {}
    for q, unit, k in (("length", "mm", 1e3), ("width", "mm", 1e3), ("height", "mm", 1e3),
                       ("area", "cm2", 1e4), ("volume", "cm3", 1e6)):
        val, sig = getattr(m, q), getattr(m, f"{q}_sigma")
        print(f"{q:<7} {val * k:9.1f} {unit} +- {sig * k:.1f}   (true {true[q] * k:.1f}, "
              f"error {(val - true[q]) * k:+.1f} = {(val - true[q]) / sig:+.1f} sigma)")
        out[q] = (val, sig, true[q])
    for w in m.warnings:
        print(f"note [{w.code}]:", w.message)
    return out


if __name__ == "__main__":
    main()
