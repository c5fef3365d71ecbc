"""SHA-256 digests of the numba kernels' outputs, to check a change keeps them bit for bit.

Sixteen filter configurations (attitude n/b x feedback/linearized x random-walk/Gauss-Markov
biases x {sampling error on; sampling error off with heading hold and unmodelled errors})
on one seeded simulated box, plus the whole ``measure()`` chain on it, ``track()`` on a
seeded simulated walk and the strapdown integrators. Digests depend on the machine (CPU,
libm), so compare runs on one machine:

    python benchmarks/filter_digests.py --save before.json      # before the change
    python benchmarks/filter_digests.py --check before.json     # after: exit 1 if any differs
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import sys

import numpy as np


def _digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        if a is None:
            h.update(b"None")
            continue
        a = np.ascontiguousarray(np.asarray(a))
        h.update(str(a.dtype).encode() + str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _solution_digest(sol) -> str:
    return _digest(sol.t, sol.p, sol.v, sol.q, sol.ba, sol.bg, sol.epoch_std_filter, sol.epoch_std_smoothed,
                   sol.zupt_innovations, sol.zupt_std, sol.corners, sol.corner_cov,
                   sol.corner_state_cov, sol.corners_filter)


def digests() -> dict[str, str]:
    """Name -> digest of every checked output."""
    from phonenav import measure, preset
    from phonenav.cli.simulate import simulate_recording
    from phonenav.eskf import FilterConfig, run_filter
    from phonenav.rests import find_rests
    from phonenav.strapdown import mechanise
    from phonenav.track import track
    from phonenav.walk import simulate_walk

    out = {}
    profile = preset("smartphone")
    _, sim = simulate_recording("box", (0.4, 0.3, 0.2), profile, 7)
    imu = sim.imu
    rests = find_rests(imu, profile=profile, n_expected=6).rests
    spans = [(r.i_start, r.i_end) for r in rests]
    for att, mode, bias, extra in itertools.product("nb", ("feedback", "linearized"),
                                                    ("random_walk", "gauss_markov"), (False, True)):
        cfg = FilterConfig(attitude=att, mode=mode, bias_model=bias, sampling_error=not extra,
                           heading_hold=extra, unmodelled=extra)
        out[f"filter {att} {mode} {bias} {'hold+unmodelled' if extra else 'sampling'}"] = \
            _solution_digest(run_filter(imu, spans, profile, cfg))
    m = measure(imu, "box")
    out["measure box"] = _digest(m.fit.corners, m.fit.corner_cov, m.fit.sides, m.fit.sides_sigma,
                                 m.fit.length, m.fit.length_sigma, m.fit.volume, m.fit.volume_sigma)
    _, walk = simulate_walk(3, n_strides=6)
    tr = track(walk, "foot")
    out["track walk"] = _digest(tr.t, tr.p, tr.v, tr.std_p, tr.final_cov)
    for method in ("high", "euler"):
        nav = mechanise(imu, method=method)
        out[f"strapdown {method}"] = _digest(*(getattr(nav, k) for k in ("p", "v", "q")))
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--save", metavar="FILE")
    group.add_argument("--check", metavar="FILE")
    args = parser.parse_args(argv)
    now = digests()
    if args.save:
        with open(args.save, "w") as fh:
            json.dump(now, fh, indent=1, sort_keys=True)
        print(f"saved {len(now)} digests to {args.save}")
        return 0
    with open(args.check) as fh:
        before = json.load(fh)
    bad = [k for k in before if now.get(k) != before[k]]
    for k in sorted(now):
        print(f"{'same' if now[k] == before.get(k) else 'DIFFERENT':9s} {k}")
    print(f"{len(now) - len(bad)} of {len(now)} bit for bit" + (f"; differ: {bad}" if bad else ""))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
