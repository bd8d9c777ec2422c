#!/usr/bin/env python3
"""An independent chi-square test of `normfit sample` (numpy/scipy, no code shared with normfit).

For every fixed material of data/scene_sampling.json (narrow, wide with n <= k, real k, both
uses, n = 10^6), 10^5 directions from `normfit sample --count 100000 --seed S --json` are binned
over (cos theta, phi) of the lobe's cap (40 x 12 cells, uniform in cos theta, i.e. in solid
angle). The expected count of each cell comes from this script's own density of the lobe,

    p(theta) = F(theta) cos(theta) sin(theta) / Int,   F = cos^k(a theta) up to gran,

with a and theta_max from mpmath at 40 digits and Int and the cells' masses from scipy's
adaptive quadrature; cells expected below 5 are pooled (smallest first); the p-value is
scipy.stats.chi2's; the significance is 0.01 with a Sidak correction over the materials. Each
sample's `pdf` is also compared with this density per solid angle (relative 1e-9).

Negative controls, which must fail the same test: the cosine-weighted hemisphere's directions
(numpy) against the lobe's density, and normfit's directions against the Blinn-Phong lobe's
density (n + 2) / (2 pi) cos^(n+1) theta, the lobe the paper approximates.

Usage: python3 scripts/chi2_sampling.py [--count N]; exits 1 when a check fails.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import mpmath as mp
import numpy as np
from scipy import integrate, stats

# The scripts' shared helpers, found beside this file however it is loaded.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scriptlib import ROOT, normfit_binary  # noqa: E402
N_MU, N_PHI = 40, 12
mp.mp.dps = 40


class Lobe:
    """The lobe's sampling density, from the definitions alone."""

    def __init__(self, n, k, q):
        mq = mp.mpf(q)
        a = mp.acos(mq ** (1 / mp.mpf(k))) / mp.acos(mq ** (1 / mp.mpf(n)))
        self.n, self.k, self.q = n, k, q
        self.a = float(a)
        self.theta_max = float(min(mp.pi / (2 * a), mp.pi / 2))
        self.total = self.mass(0.0, self.theta_max)

    def f(self, t):
        x = self.a * t
        return np.cos(x) ** self.k * np.cos(t) * np.sin(t) if x < np.pi / 2 else 0.0

    def mass(self, t0, t1):
        return integrate.quad(self.f, t0, t1, epsabs=0.0, epsrel=1e-13, limit=200)[0]

    def pdf_solid_angle(self, theta):
        """F cos / (2 pi Int) per solid angle."""
        x = self.a * theta
        f = np.where(x < np.pi / 2, np.cos(np.minimum(x, np.pi / 2)) ** self.k, 0.0)
        return f * np.cos(theta) / (2 * np.pi * self.total)

    def band_masses(self):
        """The probability of each cos(theta) band of the cap (uniform in cos theta)."""
        c0 = math.cos(self.theta_max)
        mus = 1.0 - (1.0 - c0) * np.arange(N_MU + 1) / N_MU
        thetas = np.arccos(np.clip(mus, -1.0, 1.0))
        thetas[-1] = self.theta_max
        return np.array([self.mass(thetas[i], thetas[i + 1]) for i in range(N_MU)]) / self.total


def chi2_test(dirs, band_p, cos_max):
    """(statistic, dof, p-value) of directions against band probabilities (phi uniform)."""
    dirs = np.asarray(dirs, dtype=np.float64)
    norm2 = np.sum(dirs * dirs, axis=1)
    mu = dirs[:, 2] / np.sqrt(norm2)
    # 1 - cos = sin^2 / (1 + cos): accurate for narrow lobes.
    one_minus = np.where(mu > 0, (dirs[:, 0] ** 2 + dirs[:, 1] ** 2) / norm2 / (1 + mu), 1 - mu)
    z = one_minus / (1.0 - cos_max)
    if np.any(~np.isfinite(z)) or np.any(z < -1e-9) or np.any(z > 1 + 1e-9):
        return math.inf, 0, 0.0
    i = np.minimum((np.clip(z, 0, 1) * N_MU).astype(int), N_MU - 1)
    phi = np.mod(np.arctan2(dirs[:, 1], dirs[:, 0]), 2 * np.pi)
    j = np.minimum((phi / (2 * np.pi) * N_PHI).astype(int), N_PHI - 1)
    observed = np.bincount(i * N_PHI + j, minlength=N_MU * N_PHI).astype(float)
    expected = np.repeat(band_p / N_PHI, N_PHI) * len(dirs)
    if np.any((expected <= 0) & (observed > 0)):
        return math.inf, 0, 0.0
    order = np.argsort(expected)
    cells, pe, po = [], 0.0, 0.0
    for e, o in zip(expected[order], observed[order]):
        if e >= 5 and pe == 0:
            cells.append((e, o))
            continue
        pe, po = pe + e, po + o
        if pe >= 5:
            cells.append((pe, po))
            pe = po = 0.0
    if pe > 0:
        e, o = cells[-1]
        cells[-1] = (e + pe, o + po)
    stat = sum((o - e) ** 2 / e for e, o in cells)
    dof = max(len(cells) - 1, 1)
    return stat, dof, float(stats.chi2.sf(stat, dof))


def normfit_samples(n, k, q, use, count, seed):
    out = subprocess.run(
        [normfit_binary(), "sample", "--n", repr(n), "--k", repr(k), "--Q", repr(q), "--use", use,
         "--count", str(count), "--seed", str(seed), "--json"],
        check=True, capture_output=True, text=True).stdout
    v = json.loads(out)
    s = v["samples"]
    dirs = np.array([[r["x"], r["y"], r["z"]] for r in s])
    theta = np.array([r["theta"] for r in s])
    pdf = np.array([r["pdf"] for r in s])
    return dirs, theta, pdf


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--count", type=int, default=100_000)
    args = ap.parse_args()
    with open(os.path.join(ROOT, "data", "scene_sampling.json")) as fh:
        scene = json.load(fh)
    materials = scene["materials"]
    alpha = 1 - (1 - 0.01) ** (1 / len(materials))
    failures = []
    for idx, m in enumerate(materials):
        n, k, q, use = m["n"], m["k"], m["Q"], m.get("use", "phong")
        lobe = Lobe(n, k, q)
        dirs, theta, pdf = normfit_samples(n, k, q, use, args.count, 100 + idx)
        stat, dof, p = chi2_test(dirs, lobe.band_masses(), math.cos(lobe.theta_max))
        want = lobe.pdf_solid_angle(theta)
        peak = lobe.pdf_solid_angle(0.0)
        rel = float(np.max(np.abs(pdf - want) / np.maximum(want, 1e-3 * peak)))
        ok = p >= alpha and rel <= 1e-9
        print(f"{m['name']} (n={n}, k={k}, Q={q}, {use}): chi2 {stat:.1f} / {dof}, p {p:.3g}; "
              f"pdf vs independent {rel:.1e}: {'ok' if ok else 'FAILED'}", file=sys.stderr)
        if not ok:
            failures.append(m["name"])
    # Negative controls on one material.
    m = materials[2]
    lobe = Lobe(m["n"], m["k"], m["Q"])
    cos_max = math.cos(lobe.theta_max)
    rng = np.random.default_rng(7)
    u1, u2 = rng.random(args.count), rng.random(args.count)
    r = np.sqrt(u1)
    hemi = np.stack([r * np.cos(2 * np.pi * u2), r * np.sin(2 * np.pi * u2), np.sqrt(1 - u1)], 1)
    p_hemi = chi2_test(hemi, lobe.band_masses(), cos_max)[2]
    dirs, _, _ = normfit_samples(m["n"], m["k"], m["Q"], "phong", args.count, 99)
    nn = m["n"]
    c0 = cos_max
    mus = 1.0 - (1.0 - c0) * np.arange(N_MU + 1) / N_MU
    # Blinn-Phong's density (n + 2) / (2 pi) cos^(n+1): band masses 2 pi int over mu.
    bp = (mus[:-1] ** (nn + 2) - mus[1:] ** (nn + 2))
    p_bp = chi2_test(dirs, bp, cos_max)[2]
    print(f"negative controls: cosine hemisphere vs the lobe p {p_hemi:.3g}; the lobe vs "
          f"Blinn-Phong p {p_bp:.3g} (must be < {alpha:.2e})", file=sys.stderr)
    if not (p_hemi < alpha and p_bp < alpha):
        failures.append("negative control")
    print(json.dumps({"materials": len(materials), "alpha": alpha, "failures": failures}))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
