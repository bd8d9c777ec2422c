#!/usr/bin/env python3
"""Independent reference values of the GGX families (ggx-dfg, ggx-albedo, ggx-albedo-avg), with scipy.

Written apart from normfit's Rust (src/family/ggx.rs), from the definitions only:

  A  = integral over the hemisphere of D G / (4 NoL NoV) (1 - (1 - VoH)^5) NoL dl,
  B  = the same with (1 - VoH)^5,   E = A + B (F = 1),   E_avg = 2 integral_0^1 E(mu) mu dmu,

D the GGX distribution with alpha = roughness^2, G either UE4's Schlick-GGX (k = alpha / 2) or
the height-correlated Smith term. Where normfit integrates in the variable of GGX's importance
sampling with the horizon cut found in closed form, this script integrates over the half
vector's polar angle in t = tan(theta_h) / alpha (so D sin(theta_h) dtheta_h becomes
t sqrt(1 + alpha^2 t^2) / (pi (1 + t^2)^2) dt), t mapped onto [0, 1) by t = u / (1 - u), and
finds the azimuth where the reflected direction meets the horizon by root finding (brentq);
both levels are scipy's adaptive quad (QUADPACK). A point counts as converged where quad's
error estimates sum below 1e-9.

Writes data/reference_ggx.csv (family,visibility,p0,p1,output,value,err,converged): a grid
reaching NoV = 0.02 and roughness = 0.05 for ggx-dfg (both visibilities) and ggx-albedo, and
roughness levels for ggx-albedo-avg.

Usage: python3 scripts/reference_ggx.py [--out-dir DIR]   (default target/reference; data refreshes the fixture)   (needs scipy)
"""
import argparse
import math
import os
import sys

from scipy import integrate, optimize

TOL = 1e-11


def g_schlick(nol, nov, alpha):
    k = alpha / 2.0
    return (nol / (nol * (1 - k) + k)) * (nov / (nov * (1 - k) + k))


def g_smith(nol, nov, alpha):
    a2 = alpha * alpha
    lam_v = (-1 + math.sqrt(1 + a2 * (1 - nov * nov) / (nov * nov))) / 2
    lam_l = (-1 + math.sqrt(1 + a2 * (1 - nol * nol) / (nol * nol))) / 2
    return 1.0 / (1.0 + lam_v + lam_l)


VIS = {"schlick": g_schlick, "smith-correlated": g_smith}
WEIGHT = {
    "A": lambda voh: 1 - (1 - voh) ** 5,
    "B": lambda voh: (1 - voh) ** 5,
    "E": lambda voh: 1.0,
}


def integrand_phi(phi, th, nov, alpha, g, w):
    sv = math.sqrt(1 - nov * nov)
    h = (math.sin(th) * math.cos(phi), math.sin(th) * math.sin(phi), math.cos(th))
    v = (sv, 0.0, nov)
    voh = sum(a * b for a, b in zip(v, h))
    l = tuple(2 * voh * hc - vc for hc, vc in zip(h, v))
    nol = l[2]
    if nol <= 0 or voh <= 0:
        return 0.0
    return g(nol, nov, alpha) * voh / nov * w(voh)


def phi_limit(th, nov):
    """The azimuth in [0, pi] beyond which the reflected direction is below the horizon."""
    sv = math.sqrt(1 - nov * nov)

    def nol(phi):
        voh = sv * math.sin(th) * math.cos(phi) + nov * math.cos(th)
        return 2 * voh * math.cos(th) - nov

    if nol(math.pi) > 0:
        return math.pi
    if nol(0.0) <= 0:
        return 0.0
    return optimize.brentq(nol, 0.0, math.pi, xtol=1e-15, rtol=1e-15)


def dfg(nov, rough, vis, out):
    alpha = rough * rough
    g, w = VIS[vis], WEIGHT[out]
    if alpha == 0:
        f = (1 - nov) ** 5
        return {"A": 1 - f, "B": f, "E": 1.0}[out], 0.0
    errs = []

    def outer(u):
        if u >= 1:
            return 0.0
        t = u / (1 - u)
        dt = 1 / (1 - u) ** 2
        th = math.atan(alpha * t)
        lim = phi_limit(th, nov)
        if lim <= 0:
            return 0.0
        val, err = integrate.quad(integrand_phi, 0.0, lim, args=(th, nov, alpha, g, w),
                                  epsabs=TOL, epsrel=TOL, limit=200)
        errs.append(err)
        # Both halves of the azimuth, over pi from D.
        return 2 * val * t * math.sqrt(1 + alpha * alpha * t * t) / (math.pi * (1 + t * t) ** 2) * dt

    val, err = integrate.quad(outer, 0.0, 1.0, epsabs=TOL, epsrel=TOL, limit=400)
    return val, err + (max(errs) if errs else 0.0)


def albedo_avg(rough, vis):
    errs = []

    def f(mu):
        if mu <= 0:
            return 0.0
        v, e = dfg(mu, rough, vis, "E")
        errs.append(e)
        return v * mu

    val, err = integrate.quad(f, 0.0, 1.0, epsabs=1e-9, epsrel=1e-9, limit=100)
    return 2 * val, 2 * (err + (max(errs) if errs else 0.0))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out-dir", default="target/reference",
                    help="folder of reference_ggx.csv (data refreshes the committed fixture)")
    ap.add_argument("--quick", action="store_true", help="a few points only (a smoke test)")
    args = ap.parse_args()
    nov = [0.02, 0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.9, 1.0]
    rough = [0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 0.85, 1.0]
    avg_rough = [0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 1.0]
    if args.quick:
        nov, rough, avg_rough = [0.02, 1.0], [0.05, 1.0], [0.5]
    rows = []
    jobs = []
    for vis in ("schlick", "smith-correlated"):
        for p0 in nov:
            for p1 in rough:
                for out in ("A", "B"):
                    jobs.append(("ggx-dfg", vis, p0, p1, out))
    for p0 in nov:
        for p1 in rough:
            jobs.append(("ggx-albedo", "smith-correlated", p0, p1, "E"))
    for i, (fam, vis, p0, p1, out) in enumerate(jobs):
        v, e = dfg(p0, p1, vis, out)
        rows.append((fam, vis, repr(p0), repr(p1), out, repr(v), repr(e), int(e < 1e-9)))
        if i % 20 == 0:
            print(f"reference_ggx: {i + 1} of {len(jobs)}", file=sys.stderr)
    for r in avg_rough:
        v, e = albedo_avg(r, "smith-correlated")
        rows.append(("ggx-albedo-avg", "smith-correlated", repr(r), "", "E_avg", repr(v), repr(e),
                     int(e < 1e-8)))
        print(f"reference_ggx: E_avg({r}) = {v}", file=sys.stderr)
    os.makedirs(args.out_dir, exist_ok=True)
    path = os.path.join(args.out_dir, "reference_ggx.csv")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("family,visibility,p0,p1,output,value,err,converged\n")
        for r in rows:
            f.write(",".join(str(x) for x in r) + "\n")
    os.replace(tmp, path)
    print(f"reference_ggx: wrote {len(rows)} values to {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
