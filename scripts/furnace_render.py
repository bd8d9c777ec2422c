#!/usr/bin/env python3
"""Mitsuba 3 as the referee: the white furnace rendered with normfit's lobe, pixel by pixel against
`normfit furnace`, and the paper's comparison rendered.

The furnace: a unit sphere under a white constant emitter, direct lighting only (Mitsuba's
`direct` integrator: emitter and BSDF sampling with multiple importance sampling, so the BSDF
plugin's pdf matters), an orthographic camera, a box pixel filter, Mitsuba's `scalar_rgb`
variant, and the BSDF plugin `normfit` (`normfit.mitsuba`, which calls normfit's exact sampler).
A pixel's expected value is `normfit furnace`'s directional albedo at its incidence angle
(theta_i = asin(r), r the distance from the sphere's centre in the image), averaged over the
pixel (16 x 16 points, the albedo interpolated by a cubic spline from `normfit furnace` at every
0.25 degrees). The Monte Carlo error of each pixel is its own standard error, from the first and
second moments Mitsuba's `moment` integrator records (luminance Y). Tested: every third pixel in
each direction whose whole area lies inside theta_i <= 75 degrees; a render passes when every
tested pixel is within 4 standard errors of its expected value, and the centre pixel within 4
standard errors of 1 wherever the albedo at normal incidence is 1 (phong always; microfacet
while the lobe ends before 45 degrees).

The comparison (the paper's figure, rendered): the same sphere under one directional light with
the Blinn-Phong lobe cos^n (normalized, (n + 2) / (2 pi)) and with the angle-based lobe
cos^k(a x) (normalized by the exact coef), side by side, and their largest difference.

Writes furnace_render.json and PNGs under furnace_render/ into --out-dir (default target/furnace_render;
--out-dir fits/measurements refreshes the committed ones: `normfit report --paper`
shows them). Exits 1 when any check fails.

Usage: python3 scripts/furnace_render.py [--quick] [--out-dir fits/measurements]
(needs mitsuba 3.9.1 and the Python package: scripts/test_python.py installs both into .venv;
about a minute; --quick: two materials at 17 x 17 pixels, for the tests.)
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np
from scipy.interpolate import CubicSpline

# The scripts' shared helpers, found beside this file however it is loaded.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scriptlib import ROOT, normfit_binary, write_json  # noqa: E402
MATERIALS = [
    # (n, k, Q): mid, narrow, wide (n < k: the horizon cuts the lobe), real k.
    (50, 3, 0.5), (1000, 3, 0.9), (2, 4, 0.3), (50, 2.5, 0.5),
]
QUICK = [(50, 3, 0.5), (2, 4, 0.3)]
MAX_THETA_I = 75.0
Z_LIMIT = 4.0


def furnace_table(n, k, q, use, fit=None):
    """`normfit furnace` at every 0.25 degrees: (angles, albedo, coef, normal-incidence albedo)."""
    angles = [i * 0.25 for i in range(0, 360)]
    cmd = [normfit_binary(), "furnace", "--n", str(n), "--k", str(k), "--Q", str(q), "--use", use,
           "--angles", ",".join(repr(a) for a in angles), "--json"]
    if fit:
        cmd += ["--fit", fit]
    out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    a = np.array([r["theta_i_deg"] for r in out["rows"]])
    v = np.array([r["albedo"] for r in out["rows"]])
    return a, v, out["coef"]


def render(mi, bsdf, res, spp, seed, emitter, integrator):
    scene = mi.load_dict({
        "type": "scene",
        "integrator": integrator,
        "sensor": {
            "type": "orthographic",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0],
                                                        up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": res, "height": res,
                     "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": spp, "seed": seed},
        },
        "emitter": emitter,
        "sphere": {"type": "sphere", "bsdf": bsdf},
    })
    mi.render(scene)
    bmp = scene.sensors()[0].film().bitmap()
    names = [bmp.struct_()[i].name for i in range(bmp.channel_count())]
    return np.array(bmp), names


def pixel_grid(res):
    """Pixel edges in camera space: the film spans [-1, 1] in x and y."""
    return np.linspace(-1.0, 1.0, res + 1)


def expected_image(res, spline):
    """Each pixel's mean albedo over its area, and which pixels lie inside theta_i <= 75 deg."""
    edges = pixel_grid(res)
    sub = (np.arange(16) + 0.5) / 16
    rmax = math.sin(math.radians(MAX_THETA_I))
    exp = np.full((res, res), np.nan)
    inside = np.zeros((res, res), dtype=bool)
    for i in range(res):
        for j in range(res):
            x0, x1 = edges[j], edges[j + 1]
            y0, y1 = edges[i], edges[i + 1]
            corners = [math.hypot(x, y) for x in (x0, x1) for y in (y0, y1)]
            if max(corners) > rmax:
                continue
            xs = x0 + (x1 - x0) * sub
            ys = y0 + (y1 - y0) * sub
            r = np.hypot(xs[None, :], ys[:, None])
            theta = np.degrees(np.arcsin(np.minimum(r, 1.0)))
            exp[i, j] = float(np.mean(spline(theta)))
            inside[i, j] = True
    return exp, inside


def save_png(mi, img, path, scale, exposure=1.0):
    rgb = np.clip(img[:, :, :3] * exposure, 0.0, 1.0)
    if scale > 1:
        rgb = np.repeat(np.repeat(rgb, scale, axis=0), scale, axis=1)
    bmp = mi.Bitmap(np.ascontiguousarray(rgb, dtype=np.float32), mi.Bitmap.PixelFormat.RGB)
    bmp = bmp.convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, srgb_gamma=True)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    bmp.write(path)


def furnace_case(mi, n, k, q, use, res, spp, seed, out_dir, fit=None):
    angles, albedo, coef = furnace_table(n, k, q, use, fit)
    spline = CubicSpline(angles, albedo)
    bsdf = {"type": "normfit", "n": float(n), "k": float(k), "Q": float(q), "use": use}
    if fit:
        bsdf["coef"] = os.path.join(ROOT, fit)
    img, names = render(mi, bsdf, res, spp, seed,
                        {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
                        {"type": "moment", "nested": {"type": "direct"}})
    m1 = img[:, :, names.index("nested.Y")]
    m2 = img[:, :, names.index("m2_nested.Y")]
    se = np.sqrt(np.maximum(m2 - m1 * m1, 0.0) / (spp - 1))
    exp, inside = expected_image(res, spline)
    tested = inside.copy()
    mask = np.zeros_like(tested)
    mask[::3, ::3] = True
    c = res // 2
    mask[c, c] = True
    tested &= mask
    z = np.where(tested, (m1 - exp) / np.where(se > 0, se, np.inf), 0.0)
    worst = float(np.max(np.abs(z[tested])))
    from normfit import Sampler
    theta_max = Sampler(n, k, q, use).theta_max
    # Albedo 1 at normal incidence: phong always; microfacet while the lobe ends before 45 deg.
    unit_normal = use == "phong" or theta_max <= math.pi / 4
    centre_value, centre_se = float(m1[c, c]), float(se[c, c])
    centre_ok = (not unit_normal or fit is not None
                 or abs(centre_value - 1.0) <= Z_LIMIT * centre_se)
    name = f"furnace_n{n}_k{k}_Q{q}_{use}" + ("_fit" if fit else "")
    image = os.path.join("furnace_render", name.replace(".", "p") + ".png")
    save_png(mi, img, os.path.join(out_dir, image), 4)
    passed = worst <= Z_LIMIT and centre_ok
    row = {
        "n": n, "k": k, "Q": q, "use": use, "coef": "exact" if not fit else fit,
        "coef_value": coef, "resolution": res, "spp": spp, "seed": seed,
        "pixels_tested": int(tested.sum()), "max_abs_z": worst,
        "median_se": float(np.median(se[tested])),
        "centre": {"value": centre_value, "se": centre_se, "expected": float(exp[c, c]),
                   "albedo_one": unit_normal},
        "passed": bool(passed), "image": image,
    }
    print(f"{name}: {row['pixels_tested']} pixels, max |z| {worst:.2f}, centre "
          f"{centre_value:.4f} +- {centre_se:.4f} (expected {exp[c, c]:.4f}): "
          f"{'ok' if passed else 'FAILED'}", file=sys.stderr, flush=True)
    return row


def comparison(mi, n, k, q, res, spp, out_dir):
    light = {"type": "directional", "direction": [0.45, 0.35, -1.0],
             "irradiance": {"type": "rgb", "value": 1.0}}
    imgs = {}
    for lobe in ("blinn-phong", "angle"):
        bsdf = {"type": "normfit", "n": float(n), "k": float(k), "Q": float(q), "use": "phong",
                "lobe": lobe}
        img, _ = render(mi, bsdf, res, spp, 3, light, {"type": "direct"})
        imgs[lobe] = img[:, :, :3]
    a, b = imgs["blinn-phong"][:, :, 1], imgs["angle"][:, :, 1]
    peak = float(max(a.max(), b.max()))
    diff = float(np.max(np.abs(a - b)))
    # One exposure for both (the highlight's peak at 1), so the shapes compare; and |a - b|.
    for lobe, img in imgs.items():
        save_png(mi, img, os.path.join(out_dir, "furnace_render", f"compare_{lobe}.png"), 2,
                 1.0 / peak)
    d = np.abs(imgs["blinn-phong"] - imgs["angle"])
    save_png(mi, d, os.path.join(out_dir, "furnace_render", "compare_difference.png"), 2,
             1.0 / peak)
    print(f"comparison n={n} k={k} Q={q}: peak {peak:.3f}, largest difference {diff:.3f}",
          file=sys.stderr)
    return {"n": n, "k": k, "Q": q, "use": "phong", "resolution": res, "spp": spp,
            "peak": peak, "max_abs_difference": diff,
            "images": {"blinn-phong": "furnace_render/compare_blinn-phong.png",
                       "angle": "furnace_render/compare_angle.png",
                       "difference": "furnace_render/compare_difference.png"}}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="two materials at 17 x 17 pixels")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "furnace_render"),
                    help="where furnace_render.json and its PNGs go (fits refreshes the committed ones)")
    args = ap.parse_args()
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    import normfit.mitsuba
    normfit.mitsuba.register()
    res, spp = (17, 64) if args.quick else (33, 64)
    rows = []
    for idx, (n, k, q) in enumerate(QUICK if args.quick else MATERIALS):
        for use in ("phong", "microfacet"):
            rows.append(furnace_case(mi, n, k, q, use, res, spp, 10 + idx, args.out_dir))
    if not args.quick:
        # A fitted coefficient: albedo error, never bias (the expected values use it too).
        rows.append(furnace_case(mi, 50, 3, 0.5, "phong", res, spp, 30, args.out_dir,
                                 fit="fits/best_full.json"))
    out = {
        "variant": "scalar_rgb", "mitsuba": mi.__version__,
        "integrator": "moment(direct)", "max_theta_i_deg": MAX_THETA_I, "z_limit": Z_LIMIT,
        "renders": rows,
        "comparison": None if args.quick else comparison(mi, 50, 3, 0.5, 128, 16, args.out_dir),
        "passed": all(r["passed"] for r in rows),
    }
    if not args.quick:
        write_json(os.path.join(args.out_dir, "furnace_render.json"), "furnace_render", out)
    print(json.dumps({"passed": out["passed"], "renders": len(rows)}))
    sys.exit(0 if out["passed"] else 1)


if __name__ == "__main__":
    main()
