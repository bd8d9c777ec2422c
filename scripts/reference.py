#!/usr/bin/env python3
"""Independent 30-digit reference values of Int(n, k, Q) and coef(n, k, Q), with mpmath.

Int(n, k, Q) = integral_0^L cos^k(a t) cos(t) sin(t) dt,  L = min(gran, pi/2),
a = arccos(Q^(1/k)) / arccos(Q^(1/n)),  gran = pi / (2 a),  coef = 1 / (2 pi Int).

This is deliberately the naive definition in the original angle t, evaluated at 50 working
digits (mpmath's tanh-sinh quadrature), so it shares nothing with normfit's algorithms (the
substitution u = a t, the closed form, the cancellation-free arccos). Inputs are the exact
binary values of the f64 numbers written in the CSV, so normfit reads the same points.

Writes:
  data/reference_int.csv   >= 200 points, regular and extreme (narrow lobes n up to 1e6,
                           k in [0.5, 20], Q in [1e-6, 1 - 1e-9], n < k, n == k)
  data/reference_grid.csv  every point of the paper's two training grids

Usage: python3 scripts/reference.py [--out-dir DIR]   (default target/reference; data refreshes the fixtures)   (needs mpmath)
"""
import argparse
import math
import os
import random
import sys

import mpmath as mp

mp.mp.dps = 50


def integral(n, k, q):
    n, k, q = mp.mpf(n), mp.mpf(k), mp.mpf(q)
    a = mp.acos(q ** (1 / k)) / mp.acos(q ** (1 / n))
    gran = mp.pi / (2 * a)
    upper = min(gran, mp.pi / 2)
    # max(., 0): at the node nearest gran, cos(a t) may round to a tiny negative number.
    f = lambda t: max(mp.cos(a * t), 0) ** k * mp.cos(t) * mp.sin(t)
    value, err = mp.quad(f, [0, upper], error=True, maxdegree=10)
    return value, err


def regime(n, k, q):
    extreme = n > 1e4 or n <= k or k < 1 or k > 5 or q < 1e-3 or q > 1 - 1e-4
    return "extreme" if extreme else "regular"


def reference_points():
    rng = random.Random(2023)
    pts = []
    # Regular domain: random points, half with integer k (closed form), half real k.
    for i in range(120):
        n = 10 ** rng.uniform(0.2, 4)
        k = float(rng.randint(1, 5)) if i % 2 == 0 else rng.uniform(1, 5)
        q = rng.uniform(0.01, 0.99)
        if n <= k:
            n = k + 1 + n
        pts.append((n, k, q))
    # Narrow lobes at the extremes of Q.
    for n in (1e5, 1e6):
        for q in (1e-6, 0.5, 1 - 1e-6, 1 - 1e-9):
            for k in (0.5, 1.0, 3.0, 7.5, 20.0):
                pts.append((n, k, q))
    # n < k: the lobe is clipped at the horizon.
    for n in (0.1, 0.5, 1.0):
        for k in (1.5, 2.5, 5.0, 20.0):
            for q in (1e-6, 0.5, 1 - 1e-9):
                pts.append((n, k, q))
    # n == k: F is Blinn-Phong itself.
    for k in (0.5, 1.0, 3.0, 20.0):
        for q in (0.1, 0.9):
            pts.append((k, k, q))
    # Random extremes.
    for i in range(40):
        n = 10 ** rng.uniform(0, 6)
        k = rng.uniform(0.5, 20) if i % 2 else float(rng.randint(1, 20))
        q = 10 ** -rng.uniform(3, 6) if i % 4 < 2 else 1 - 10 ** -rng.uniform(4, 9)
        pts.append((n, k, q))
    return pts


def grid_points():
    ns = [1, 2, 3, 4, 5, 7, 10, 20, 50, 100, 200, 500, 1000]
    qs = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9]
    return [(float(n), float(k), q) for n in ns for k in range(1, 6) for q in qs]


def write(path, rows, header):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(header + "\n")
        for r in rows:
            f.write(",".join(r) + "\n")
    os.replace(tmp, path)


def compute(points, with_regime):
    rows = []
    for i, (n, k, q) in enumerate(points):
        value, err = integral(n, k, q)
        if not err < value * mp.mpf(10) ** -32:
            sys.exit(f"reference quadrature did not converge at n={n} k={k} Q={q}: err {err}")
        coef = 1 / (2 * mp.pi * value)
        row = [repr(n), repr(k), repr(q)]
        if with_regime:
            row.append(regime(n, k, q))
        row += [mp.nstr(value, 30, min_fixed=1, max_fixed=0), mp.nstr(coef, 30, min_fixed=1, max_fixed=0)]
        rows.append(row)
        if (i + 1) % 50 == 0:
            print(f"  {i + 1}/{len(points)}", file=sys.stderr)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=os.path.join(os.path.dirname(__file__), "..", "target", "reference"),
                    help="where the CSV files go (default target/reference; data refreshes the committed fixtures)")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    pts = reference_points()
    print(f"reference_int.csv: {len(pts)} points", file=sys.stderr)
    write(os.path.join(args.out_dir, "reference_int.csv"), compute(pts, True), "n,k,Q,regime,int,coef")
    gp = grid_points()
    print(f"reference_grid.csv: {len(gp)} points", file=sys.stderr)
    write(os.path.join(args.out_dir, "reference_grid.csv"), compute(gp, False), "n,k,Q,int,coef")


if __name__ == "__main__":
    main()
