#!/usr/bin/env python3
"""Independent inverse CDF of the lobe's sampling density: writes data/reference_sampling.csv.

For a material (n, k, Q) the sampling density in the polar angle is

    p(theta) = F(theta) cos(theta) sin(theta) / Int,   F(t) = cos^k(a t) for t <= gran, 0 beyond,

on [0, theta_max], theta_max = min(gran, pi/2), with a = arccos(Q^(1/k)) / arccos(Q^(1/n)) and
gran = pi / (2a). Its CDF is C(theta) = Int(theta) / Int(theta_max).

Nothing here shares code with normfit: a and theta_max come from mpmath at 40 digits in the
plain definition (Q^(1/m) formed in high precision); the CDF is scipy's adaptive quadrature
(QUADPACK) in the original angle theta, accumulated over 400 sub-intervals of [0, theta_max];
the inversion is Brent's method inside the sub-interval that holds u (xtol 1e-16). The Rust test
(tests/sampling.rs) compares normfit's Sampler::inverse_cdf with these thetas to 1e-9.

Rows: 500 seeded uniform u per material (plus u = 1e-9, 1e-6, 0.5, 1 - 1e-6), 20 materials:
10^4 points and more. Columns n,k,Q,u,theta,theta_max. Usage: python3 scripts/reference_sampling.py
(about a minute).
"""
import csv
import os

import mpmath as mp
import numpy as np
from scipy import integrate, optimize

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
OUT_DIR = os.path.join(ROOT, "target", "reference_sampling")  # --out-dir data refreshes the fixture

MATERIALS = [
    (50, 3, 0.5), (1000, 3, 0.9), (50, 2.5, 0.5), (2, 4, 0.3), (1, 1, 0.5),
    (1e6, 0.5, 1 - 1e-9), (1e6, 3, 0.5), (3, 3, 0.4), (200, 0.5, 0.2), (10, 1.7, 0.8),
    (500, 20, 0.1), (5, 5, 0.4), (100, 4, 0.05), (20, 2, 0.99), (1, 2.5, 0.6),
    (7, 1, 0.1), (1000, 1, 0.5), (2000, 8, 0.3), (0.5, 1, 0.5), (30, 12.5, 0.7),
]
PIECES = 400
mp.mp.dps = 40


def geometry(n, k, q):
    q = mp.mpf(q)
    a = mp.acos(q ** (1 / mp.mpf(k))) / mp.acos(q ** (1 / mp.mpf(n)))
    gran = mp.pi / (2 * a)
    return float(a), float(min(gran, mp.pi / 2))


def sampler(n, k, q):
    a, tmax = geometry(n, k, q)

    def f(t):
        x = a * t
        if x >= np.pi / 2:
            return 0.0
        return np.cos(x) ** k * np.cos(t) * np.sin(t)

    def piece(lo, hi):
        return integrate.quad(f, lo, hi, epsabs=0.0, epsrel=1.2e-14, limit=200)[0]

    edges = np.linspace(0.0, tmax, PIECES + 1)
    edges[-1] = tmax
    masses = np.array([piece(edges[i], edges[i + 1]) for i in range(PIECES)])
    cum = np.concatenate([[0.0], np.cumsum(masses)])
    total = cum[-1]

    def inverse(u):
        target = u * total
        i = int(np.searchsorted(cum, target, side="right") - 1)
        i = min(max(i, 0), PIECES - 1)
        lo, hi = edges[i], edges[i + 1]
        g = lambda t: cum[i] + piece(lo, t) - target
        glo, ghi = g(lo), g(hi)
        if glo >= 0:
            return lo
        if ghi <= 0:
            return hi
        return optimize.brentq(g, lo, hi, xtol=1e-16, rtol=8.9e-16, maxiter=200)

    return tmax, inverse


def main():
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=OUT_DIR,
                    help="where reference_sampling.csv goes (data refreshes the committed fixture)")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    OUT = os.path.join(args.out_dir, "reference_sampling.csv")
    rng = np.random.default_rng(20261216)
    rows = []
    for (n, k, q) in MATERIALS:
        tmax, inverse = sampler(n, k, q)
        us = list(rng.uniform(0.0, 1.0, 500)) + [1e-9, 1e-6, 0.5, 1 - 1e-6]
        for u in us:
            rows.append((n, k, q, float(u), inverse(u), tmax))
        print(f"n={n} k={k} Q={q}: theta_max {tmax:.6g}", flush=True)
    with open(OUT, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["n", "k", "Q", "u", "theta", "theta_max"])
        for r in rows:
            w.writerow([repr(float(x)) for x in r])
    print(f"wrote {OUT}: {len(rows)} rows")


if __name__ == "__main__":
    main()
