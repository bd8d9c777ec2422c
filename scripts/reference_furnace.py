#!/usr/bin/env python3
"""Independent white-furnace reference: data/reference_furnace.csv.

For each material (n, k, Q), use and incidence angle, the directional albedo
    A(theta_i) = integral over the hemisphere of f(i, o) cos(theta_o) d omega_o
is integrated here by scipy in the plain spherical angles (theta_o, phi_o) of the outgoing
direction, straight from the BRDF definitions (no change of variables, no closed forms, no code
shared with normfit):

    phong:       f = coef F(angle(r, o)),               r = 2 (n.i) n - i
    microfacet:  f = coef F(theta_h) / (4 cos_i cos_o),  h = (i + o) / |i + o|
    blinn-brdf:  f = c F(theta_h),                      c = 1 / integral F(theta_h(o)) cos_o d omega_o
                                                        (view along the normal)

F(x) = cos^k(a x) for a x < pi/2, else 0, a = arccos(Q^(1/k)) / arccos(Q^(1/n)); the coefficients
are integrated here too (coef = 1 / integral F(theta) cos(theta) d omega). Run it to regenerate the
fixture (needs numpy and scipy, as in scripts/requirements.txt); the Rust tests compare against the
committed file.
"""
import math
import os

import numpy as np
from scipy import integrate

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MATERIALS = [(50.0, 3.0, 0.5), (10.0, 2.5, 0.8), (200.0, 2.0, 0.3), (20.0, 4.0, 0.2)]
ANGLES = [0.0, 30.0, 60.0, 80.0]
USES = ["phong", "microfacet", "blinn-brdf"]
TOL = dict(epsabs=1e-12, epsrel=1e-11, limit=400)


def lobe(n, k, q):
    a = math.acos(q ** (1 / k)) / math.acos(q ** (1 / n))

    def F(x):
        u = a * abs(x)
        return math.cos(u) ** k if u < math.pi / 2 else 0.0

    return F, math.pi / (2 * a)


def hemisphere(g, theta_breaks=()):
    """integral over theta in [0, pi/2], phi in [0, 2 pi] of g(theta, phi) sin(theta)."""
    def inner(t):
        return 2 * integrate.quad(lambda p: g(t, p), 0.0, math.pi, **TOL)[0] * math.sin(t)
    pts = sorted(b for b in theta_breaks if 0 < b < math.pi / 2)
    return integrate.quad(inner, 0.0, math.pi / 2, points=pts or None, **TOL)[0]


def direction(t, p):
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


def angle(u, v):
    return math.acos(max(-1.0, min(1.0, float(np.dot(u, v)))))


def albedo(n, k, q, use, theta_i):
    F, gran = lobe(n, k, q)
    i = np.array([math.sin(theta_i), 0.0, math.cos(theta_i)])
    nrm = np.array([0.0, 0.0, 1.0])
    if use == "blinn-brdf":
        # c: view along the normal, theta_h = theta_o / 2.
        c = 1.0 / hemisphere(lambda t, p: F(t / 2) * math.cos(t), [2 * gran])
    else:
        c = 1.0 / hemisphere(lambda t, p: F(t) * math.cos(t), [gran])
    r = 2 * np.dot(nrm, i) * nrm - i

    def g(t, p):
        o = direction(t, p)
        cos_o = o[2]
        if use == "phong":
            return c * F(angle(r, o)) * cos_o
        h = i + o
        h = h / np.linalg.norm(h)
        th = angle(h, nrm)
        if use == "microfacet":
            return c * F(th) / (4 * math.cos(theta_i) * cos_o) * cos_o
        return c * F(th) * cos_o

    breaks = [theta_i - gran, theta_i + gran, 2 * gran - theta_i, theta_i]
    return c, hemisphere(g, breaks)


def main():
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "reference_furnace"),
                    help="where reference_furnace.csv goes (data refreshes the committed fixture)")
    args = ap.parse_args()
    os.makedirs(args.out_dir, exist_ok=True)
    rows = ["n,k,Q,use,theta_i_deg,coef,albedo"]
    for n, k, q in MATERIALS:
        for use in USES:
            for deg in ANGLES:
                c, a = albedo(n, k, q, use, math.radians(deg))
                rows.append(f"{n!r},{k!r},{q!r},{use},{deg!r},{c!r},{a!r}")
                print(rows[-1], flush=True)
    with open(os.path.join(args.out_dir, "reference_furnace.csv"), "w") as f:
        f.write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
