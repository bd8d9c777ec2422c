#!/usr/bin/env python3
"""Independent values at the extremes of the accepted range: writes data/reference_extremes.csv.

Two kinds of rows, computed in mpmath alone (nothing shared with normfit):

* `coef`: coef(n, k, Q) = 1 / (2 pi Int), Int = integral_0^L cos^k(a t) cos t sin t dt,
  L = min(gran, pi/2), with a = arccos(Q^(1/k)) / arccos(Q^(1/n)) formed in the plain definition
  at 420 digits (so Q^(1/n) keeps its digits for n near f64::MAX and Q = 1 - 1e-16), and the
  integral by mpmath's tanh-sinh quadrature at 30 digits over s in [0, 1], t = L s, of the
  integrand divided by L (mpmath's quad stops on an absolute tolerance, so an integrand of size
  1e-154 must be brought to size 1 first: Int = L^2 integral_0^1 h(s) ds).
* `sample`: the root theta of C(theta) = u (C the lobe's CDF in theta), found from the end:
  the tail integral_theta^L = (1 - u) Int solved for the distance L - theta by bisection at 40
  digits (so u up to 1 - 2^-52 keeps its digits), and the density coef F(theta) cos(theta) there.

Columns: kind,n,k,Q,u,value,theta_max,pdf (u and pdf empty for coef rows; value is coef or
theta). Usage: python3 scripts/reference_extremes.py [--out-dir DIR] (default
target/reference; `--out-dir data` refreshes the fixture; about a minute; needs mpmath).
"""
import argparse
import csv
import os

import mpmath as mp

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))

COEF_POINTS = [
    (1e308, 3, 0.999999999999999), (1e305, 3, 1 - 1e-15), (1.7e308, 3, 1 - 1e-16),
    (1.7e308, 1, 0.5), (1e300, 3, 1 - 2.0 ** -53), (1e200, 2.5, 0.9999999),
    (1e12, 3, 0.5), (50, 3, 0.5),
]
SAMPLE_MATERIALS = [
    (1, 0.5, 0.5), (1.000000001, 1e-9, 0.5), (1e6, 0.5, 0.999999), (1e9, 1, 1e-6),
    (1e-9, 200, 0.5), (50, 3, 0.5),
]
US = [1e-12, 1e-6, 0.1, 0.5, 0.9, 1 - 1e-6, 1 - 1e-12, 1 - 2.0 ** -40, 1 - 2.0 ** -52,
      1 - 2.0 ** -53]


def geometry(n, k, q):
    with mp.workdps(420):
        q = mp.mpf(q)
        a = mp.acos(q ** (1 / mp.mpf(k))) / mp.acos(q ** (1 / mp.mpf(n)))
        gran = mp.pi / (2 * a)
        return +a, +min(gran, mp.pi / 2)


def lobe(a, k, tmax):
    """h(s) = F(t) cos t sin t / L at t = L s: the integrand in s, of size 1."""
    def h(s):
        t = tmax * s
        x = a * t
        if x >= mp.pi / 2:
            return mp.mpf(0)
        return mp.cos(x) ** k * mp.cos(t) * mp.sin(t) / tmax
    return h


def integral(h, lo, hi):
    """integral_lo^hi h(s) ds (lo, hi in s)."""
    return mp.quad(h, [lo, hi])


def coef(n, k, q):
    """coef, a, L and integral_0^1 h (Int = L^2 times it)."""
    with mp.workdps(30):
        a, tmax = geometry(n, k, q)
        a, tmax = mp.mpf(a), mp.mpf(tmax)
        total = integral(lobe(a, k, tmax), 0, 1)
        return 1 / (2 * mp.pi * tmax ** 2 * total), a, tmax, total


def root(n, k, q, u):
    with mp.workdps(40):
        c, a, tmax, total = coef(n, k, q)
        h = lobe(a, k, tmax)
        w = 1 - mp.mpf(u)  # u is a double: 1 - u is exact here
        target = w * total
        lo, hi = mp.mpf(0), mp.mpf(1)  # the distance 1 - s of the root from the end, in s
        for _ in range(200):
            mid = (lo + hi) / 2
            if integral(h, 1 - mid, 1) < target:
                lo = mid
            else:
                hi = mid
            if hi - lo <= mp.mpf(10) ** -36:
                break
        theta = tmax * (1 - (lo + hi) / 2)
        pdf = c * (mp.cos(a * theta) ** k) * mp.cos(theta)
        return theta, tmax, pdf


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "reference"),
                    help="where reference_extremes.csv goes (data refreshes the fixture)")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    rows = []
    for n, k, q in COEF_POINTS:
        c = coef(n, k, q)[0]
        rows.append(("coef", n, k, q, "", mp.nstr(c, 20), "", ""))
        print(f"coef n={n} k={k} Q={q!r}: {mp.nstr(c, 12)}", flush=True)
    for n, k, q in SAMPLE_MATERIALS:
        for u in US:
            theta, tmax, pdf = root(n, k, q, u)
            rows.append(("sample", n, k, q, repr(float(u)), mp.nstr(theta, 25),
                         mp.nstr(tmax, 25), mp.nstr(pdf, 20)))
        print(f"sample n={n} k={k} Q={q}: theta_max {mp.nstr(tmax, 10)}", flush=True)
    out = os.path.join(args.out_dir, "reference_extremes.csv")
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["kind", "n", "k", "Q", "u", "value", "theta_max", "pdf"])
        for r in rows:
            w.writerow([repr(float(x)) if isinstance(x, float) else x for x in r])
    print(f"wrote {out}: {len(rows)} rows")


if __name__ == "__main__":
    main()
