"""Does the fit gate fire on honest boxes? The families benchmark's boxes, counted by the gate's code.

The gate (:func:`phonenav.gates.fit_gate`) makes a measurement unreliable when its shape fit's
chi-square is beyond the 5-sigma quantile of chi2(dof). It is defined from the distribution, not
tuned; this study only counts, per family of :data:`phonenav.accuracy.FAMILIES` and per profile
(matching, default), how many honest hand-held boxes it flags (``fit-far-outside-model``), and
the smallest chi2 upper-tail probability seen.

Usage: ``python benchmarks/study_fit_gate.py [--split held_out|dev] [--runs N] [--family A,B]``
(default: held_out, 40 boxes per family, every family).
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    from scipy import stats

    from phonenav import accuracy
    from phonenav.accuracy import FAMILIES
    from phonenav.accuracy.stats import SIDES

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--split", default="held_out", choices=("held_out", "dev"))
    p.add_argument("--runs", type=int, default=40)
    p.add_argument("--family", default=",".join(FAMILIES))
    p.add_argument("--workers", type=int, default=None)
    args = p.parse_args(argv)
    families = args.family.split(",")
    configs = [accuracy.family_config(f, args.split, args.runs) for f in families]
    results = accuracy.run_studies(configs, workers=args.workers, progress=sys.stderr.isatty(), desc="boxes")
    print(f"fit gate on the {args.split} split, {args.runs} boxes per family (sides U(0.1, 0.6) m);")
    print("flagged: the gate fired; of those 'wrong': a side beyond 5 sigma (the gate was right); 'missed': a side")
    print("beyond 5 sigma, the gate silent and no other reason given (still a confident wrong answer)")
    print(f"{'family':<13}{'profile':<10}{'measured':>9}{'flagged':>8}{'wrong':>6}{'missed':>7}{'min p':>10}")
    total = {"ok": 0, "flagged": 0, "wrong": 0, "missed": 0}
    for cfg, res in zip(configs, results):
        for prof in cfg.filter_profiles:
            ok = [r for r in (r["by_profile"][prof] for r in res.runs) if r.get("ok")]
            row = {"ok": len(ok), "flagged": 0, "wrong": 0, "missed": 0}
            for r in ok:
                z = max((abs(r["value"][q] - r["truth"][q]) / r["sigma"][q] for q in SIDES if q in r["value"]),
                        default=0.0)
                hit = "fit-far-outside-model" in (r.get("codes") or [])
                row["flagged"] += hit
                row["wrong"] += hit and z > 5
                row["missed"] += (not hit) and z > 5 and r.get("reliable", True)
            ps = [stats.chi2.sf(r["chi2"], r["dof"]) for r in ok if r.get("chi2") is not None and r.get("dof")]
            total = {k: total[k] + row[k] for k in total}
            print(f"{cfg.family:<13}{prof:<10}{row['ok']:>9}{row['flagged']:>8}{row['wrong']:>6}{row['missed']:>7}"
                  f"{min(ps) if ps else float('nan'):>10.2g}")
    print(f"all: {total['flagged']} of {total['ok']} measured boxes flagged, {total['wrong']} of them with a side "
          f"beyond 5 sigma; {total['missed']} boxes beyond 5 sigma not flagged and reliable")
    return 0


if __name__ == "__main__":
    sys.exit(main())
