#!/usr/bin/env python3
"""Independent reference values for the report's Table 1 and the paper-formula column of Table 2.

Plain float64 numpy/scipy, sharing no code or algorithm with normfit:
  Table 1: max over integer n in [k+1, 1000] of max |cos^k(a x) - cos^n(x)| / cos^n(x) over the
           zone cos^n(x) >= level (a dense 4001-point scan refined by bounded Brent search),
           with a = arccos(Q^(1/k)) / arccos(Q^(1/n)) computed naively.
  Table 2: max over integer n in [k+1, 1000] of |coef_paper * 2 pi * Int - 1| with Int by
           scipy.integrate.quad of the definition in the original angle t.

Writes reference_table1.csv (Q,k,percent) and reference_table2_paper.csv (Q,k,paper_formula)
into --out-dir: target/reference_tables by default, data to refresh the committed fixtures.
Usage: python3 scripts/reference_tables.py [--zone-level 0.6] [--out-dir DIR]
(needs numpy and scipy: the venv of scripts/requirements.txt has them).
"""
import argparse
import os
import sys

import numpy as np
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def zone_max(n, k, q, level):
    a = np.arccos(q ** (1 / k)) / np.arccos(q ** (1 / n))
    x_end = np.arccos(level ** (1 / n))

    def r(x):
        f = np.where(a * x < np.pi / 2, np.cos(a * x), 0.0) ** k
        bf = np.cos(x) ** n
        return np.abs(f - bf) / bf

    xs = np.linspace(0, x_end, 4001)
    v = r(xs)
    i = int(np.argmax(v))
    lo, hi = xs[max(i - 1, 0)], xs[min(i + 1, len(xs) - 1)]
    best = v[i]
    if hi > lo:
        res = minimize_scalar(lambda x: -r(x), bounds=(lo, hi), method="bounded",
                              options={"xatol": 1e-14})
        best = max(best, -res.fun)
    return best


def paper(n, k, q):
    if q <= 0.45:
        return 0.608 * n * (q - 0.193) / (2 * q + 2 * k) + 0.161 * n + 0.284
    return 0.743 * q * (0.167 * n - 0.0133 * k * n) / k + 0.167 * n + 0.245


def integral(n, k, q):
    a = np.arccos(q ** (1 / k)) / np.arccos(q ** (1 / n))
    upper = min(np.pi / (2 * a), np.pi / 2)
    f = lambda t: max(np.cos(a * t), 0.0) ** k * np.cos(t) * np.sin(t)
    return quad(f, 0, upper, epsabs=0, epsrel=1e-12, limit=200)[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--zone-level", type=float, default=0.6,
                    help="the zone cos^n(x) >= level of Table 1 (default 0.6)")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "reference_tables"),
                    help="where the two CSV files go (data refreshes the committed fixtures)")
    args = ap.parse_args()
    t1, t2 = [], []
    for qi in range(1, 10):
        q = qi / 10
        for k in range(1, 6):
            ns = range(k + 1, 1001)
            t1.append((q, k, 100 * max(zone_max(n, k, q, args.zone_level) for n in ns)))
            t2.append((q, k, max(abs(paper(n, k, q) * 2 * np.pi * integral(n, k, q) - 1)
                                 for n in ns)))
            print(f"Q={q} k={k}: table1 {t1[-1][2]:.3f}%  table2 {t2[-1][2]:.4f}", file=sys.stderr)
    for name, header, rows in (("reference_table1.csv", "Q,k,percent", t1),
                               ("reference_table2_paper.csv", "Q,k,paper_formula", t2)):
        os.makedirs(args.out_dir, exist_ok=True)
        path = os.path.join(args.out_dir, name)
        with open(path + ".tmp", "w") as f:
            f.write(header + "\n")
            for q, k, v in rows:
                f.write(f"{q},{k},{float(v)!r}\n")
        os.replace(path + ".tmp", path)


if __name__ == "__main__":
    main()
