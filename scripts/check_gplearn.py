#!/usr/bin/env python3
"""Check normfit's engine against real gplearn 0.4.3, side by side.

  1. evaluation parity: >= 2000 random programs made by gplearn's own generator (all 14
     functions, depths 2..8) evaluated by gplearn's `execute` and by `normfit eval-program`, on
     both training grids and on adversarial inputs (around +-0.001, zeros, signed zeros,
     subnormals, large magnitudes, inf, NaN);
  2. fitness parity: raw fitness for every metric with and without sample weights, the
     parsimony-penalized fitness and R^2 of the same programs (`normfit score`);
  3. search behaviour: both engines with the same settings on both grids over several seeds:
     final best raw fitness, R^2, program length and the per-generation average length and
     fitness, as medians with quartiles and two-sided Mann-Whitney U tests;
  4. time: wall time per run for both engines and the ratio (normfit's fits in-process through
     the Python package where it is installed, `scripts/test_python.py` installs it; else, or
     with --cli, through `normfit fit`);
  5. the committed fits: every fits/*.json program, evaluated by gplearn, earns its reported r2.

Writes check_gplearn.json (every figure) and check_gplearn.md (tables) into --out-dir:
target/check_gplearn by default, so the test command leaves the tree clean; the committed
fits/measurements/check_gplearn.* (which the report draws) come from `--out-dir fits/measurements`. Exits non-zero
when 1, 2 or 5 fails, or when normfit's median best fitness in 3 is worse than gplearn's with
p < 0.01.

Usage: python3 scripts/check_gplearn.py [--quick | --full] [--out-dir DIR] [--cli]
  --quick (default): 8 seeds, population 300, 30 generations; under 10 minutes on 2 cores.
  --full: 5 seeds at the paper's settings (population 300 / 400, 1000 generations); about an hour.
Without gplearn importable, it creates .venv from scripts/requirements.txt and re-runs itself
there.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time

# The scripts' shared helpers, found beside this file however it is loaded.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scriptlib import ROOT, normfit_binary, write_csv, write_json  # noqa: E402
VENV = os.path.join(ROOT, ".venv")


def bootstrap():
    """Re-runs this script inside .venv (created on first use) unless gplearn is importable."""
    try:
        import gplearn  # noqa: F401
        import scipy  # noqa: F401
        return
    except ImportError:
        pass
    py = os.path.join(VENV, "bin", "python")
    if os.path.abspath(sys.executable) == os.path.abspath(py):
        sys.exit("check_gplearn: gplearn is not importable even inside .venv")
    if not os.path.exists(py):
        print("check_gplearn: creating .venv with scripts/requirements.txt", file=sys.stderr)
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([py, "-m", "pip", "install", "-q", "-r",
                               os.path.join(ROOT, "scripts", "requirements.txt")])
    os.execv(py, [py, os.path.abspath(__file__)] + sys.argv[1:])


bootstrap()

import numpy as np  # noqa: E402
from scipy.stats import mannwhitneyu  # noqa: E402
from sklearn.metrics import r2_score  # noqa: E402
from gplearn._program import _Program  # noqa: E402
from gplearn.fitness import _fitness_map  # noqa: E402
from gplearn.functions import _Function, _function_map  # noqa: E402
from gplearn.genetic import SymbolicRegressor  # noqa: E402

ALL_FUNCTIONS = ["add", "sub", "mul", "div", "sqrt", "log", "abs", "neg", "inv", "max", "min",
                 "sin", "cos", "tan"]
TRANSCENDENTAL = {"log", "sin", "cos", "tan"}
METRICS = ["mean absolute error", "mse", "rmse", "pearson", "spearman"]
REL_TOL = 1e-12


def log(msg):
    print(f"check_gplearn: {msg}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------- programs as text


def to_text(program, names=None):
    """gplearn syntax with full-precision constants (gplearn's own str() keeps 3 decimals)."""
    out, pending = [], [0]
    for i, node in enumerate(program):
        if isinstance(node, _Function):
            pending.append(node.arity)
            out.append(node.name + "(")
            continue
        if isinstance(node, (int, np.integer)):
            out.append(names[node] if names else f"X{int(node)}")
        else:
            out.append(repr(float(node)))
        pending[-1] -= 1
        while pending[-1] == 0:
            pending.pop()
            pending[-1] -= 1
            out.append(")")
        if i != len(program) - 1:
            out.append(", ")
    return "".join(out)


def parse(text, names):
    """Our program text (gplearn syntax, any precision) into a gplearn node list."""
    import re
    tokens = re.findall(r"[A-Za-z_][A-Za-z0-9_]*|[-+0-9.eE]+|[(),]", text)
    nodes, i = [], 0
    while i < len(tokens):
        t = tokens[i]
        if t in "(),":
            i += 1
            continue
        if i + 1 < len(tokens) and tokens[i + 1] == "(":
            nodes.append(_function_map[t])
        elif t in names:
            nodes.append(names.index(t))
        elif re.fullmatch(r"X\d+", t):
            nodes.append(int(t[1:]))
        else:
            nodes.append(float(t))
        i += 1
    return nodes


def make_program(nodes, n_features):
    fs = [_function_map[f] for f in ALL_FUNCTIONS]
    arities = {}
    for f in fs:
        arities.setdefault(f.arity, []).append(f)
    return _Program(function_set=fs, arities=arities, init_depth=(2, 6),
                    init_method="half and half", n_features=n_features, const_range=(-1.0, 1.0),
                    metric=_fitness_map["mean absolute error"], p_point_replace=0.05,
                    parsimony_coefficient=0.001, random_state=np.random.RandomState(0),
                    program=nodes)


# ---------------------------------------------------------------- data


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        rows = [[float(v) for v in line.strip().split(",")] for line in f if line.strip()]
    return header, np.array(rows, dtype=float)


def adversarial_csv(path, seed=1):
    near = 0.001
    special = [0.0, -0.0, near, -near, np.nextafter(near, 0), np.nextafter(near, 1),
               -np.nextafter(near, 0), -np.nextafter(near, 1), 0.0009999, 0.0010001, 1e-300,
               -1e-300, 5e-324, 1.0, -1.0, -2.5, 7.0, 1e15, -1e15, 1e150, 1e300, -1e300, 1.7e308,
               math.nan, math.inf, -math.inf]
    r = random.Random(seed)
    rows = [(v, v, v) for v in special] + [tuple(r.choice(special) for _ in range(3))
                                           for _ in range(600)]
    write_csv(path, ["X0", "X1", "X2"], rows)
    return np.array(rows, dtype=float)


# ---------------------------------------------------------------- normfit


def run_normfit(binary, args, **kw):
    r = subprocess.run([binary] + args, capture_output=True, text=True, cwd=ROOT, **kw)
    if r.returncode != 0:
        raise RuntimeError(f"normfit {' '.join(args[:3])} failed: {r.stderr.strip()}")
    return r.stdout


def parse_matrix(text):
    return [np.array([float(v) for v in line.split(",")]) for line in text.strip().split("\n")]


# ---------------------------------------------------------------- 1. evaluation parity


def rel_diff(a, b):
    same = (a == b) | (np.isnan(a) & np.isnan(b))
    with np.errstate(all="ignore"):
        rel = np.abs(a - b) / np.maximum(np.maximum(np.abs(a), np.abs(b)), np.finfo(float).tiny)
    rel[same] = 0.0
    rel[np.isnan(rel)] = np.inf  # one NaN, the other not; or inf against a finite value
    return same.all(), float(rel.max())


def random_programs(count, seed):
    fs = [_function_map[f] for f in ALL_FUNCTIONS]
    arities = {}
    for f in fs:
        arities.setdefault(f.arity, []).append(f)
    rs = np.random.RandomState(seed)
    progs = []
    while len(progs) < count:
        lo = 2 + len(progs) % 4  # depth ranges (2,5) .. (5,8): every depth 2..8 occurs
        p = _Program(function_set=fs, arities=arities, init_depth=(lo, lo + 3),
                     init_method="half and half", n_features=3, const_range=(-1.0, 1.0),
                     metric=_fitness_map["mse"], p_point_replace=0.05,
                     parsimony_coefficient=0.001, random_state=rs)
        progs.append(p)
    return progs


ULP_PERTURBATION = 4 * np.finfo(float).eps


def perturbed_execute(program, X, signs):
    """gplearn's execute, with every log/sin/cos/tan result scaled by (1 + s * 4 eps), s = +-1
    drawn per node from `signs`: how far a program's value moves when its transcendental
    functions err by a few ulps, as numpy's SIMD routines and glibc's may."""
    def at(i):
        node = program[i]
        if isinstance(node, _Function):
            args, j = [], i + 1
            for _ in range(node.arity):
                v, j = at(j)
                args.append(v)
            with np.errstate(all="ignore"):
                out = node(*args)
                if node.name in TRANSCENDENTAL:
                    out = out * (1 + next(signs) * ULP_PERTURBATION)
            return out, j
        if isinstance(node, (int, np.integer)):
            return X[:, node], i + 1
        return np.repeat(float(node), X.shape[0]), i + 1
    return at(0)[0]


def sensitivity(program, X, g, trials=12, seed=0):
    """Largest change of the program's value over `trials` random ulp-level perturbations."""
    rng = random.Random(seed)
    worst = np.zeros(X.shape[0])
    for t in range(trials):
        if t == 0:
            signs = iter(lambda: 1, None)
        elif t == 1:
            signs = iter(lambda: -1, None)
        else:
            signs = iter(lambda: rng.choice((-1, 1)), None)
        with np.errstate(all="ignore"):
            d = np.abs(perturbed_execute(program.program, X, signs) - g)
        d[np.isnan(d)] = np.inf
        worst = np.maximum(worst, d)
    return worst


def check_evaluation(binary, progs, datasets, tmp):
    path = os.path.join(tmp, "programs.txt")
    with open(path, "w") as f:
        f.write("\n".join(to_text(p.program) for p in progs) + "\n")
    results = {}
    ok = True
    for name, (csv_path, X, extra) in datasets.items():
        ours = parse_matrix(run_normfit(binary, ["eval-program", "--programs", path, "--data",
                                                 csv_path] + extra))
        stats = {"programs": len(progs), "rows": int(X.shape[0]), "identical": 0,
                 "exact_programs": 0, "exact_identical": 0, "max_rel_diff": 0.0,
                 "worst_program": None, "beyond_tol": 0, "beyond_tol_explained": 0}
        for p, o in zip(progs, ours):
            with np.errstate(all="ignore"):
                g = p.execute(X)
            same, worst = rel_diff(g, o)
            same = bool(same)
            if worst > REL_TOL:
                # Explained if within what few-ulp differences of log/sin/cos/tan can cause.
                stats["beyond_tol"] += 1
                with np.errstate(all="ignore"):
                    diff = np.abs(g - o)
                    diff[(g == o) | (np.isnan(g) & np.isnan(o))] = 0.0
                    allowed = 2 * sensitivity(p, X, g) + REL_TOL * np.abs(g)
                stats["beyond_tol_explained"] += bool(np.all(diff <= allowed))
            exact = not ({n.name for n in p.program if isinstance(n, _Function)} & TRANSCENDENTAL)
            exact = bool(exact)
            stats["identical"] += same
            stats["exact_programs"] += exact
            stats["exact_identical"] += exact and same
            if worst > stats["max_rel_diff"]:
                stats["max_rel_diff"] = worst
                stats["worst_program"] = to_text(p.program)
        stats["pass"] = (stats["beyond_tol"] == stats["beyond_tol_explained"]
                         and stats["exact_identical"] == stats["exact_programs"])
        ok &= stats["pass"]
        results[name] = stats
        if name == "grid_low":
            grid_low_predictions = ours
        log(f"evaluation on {name}: {stats['identical']}/{len(progs)} identical, "
            f"exact-function programs {stats['exact_identical']}/{stats['exact_programs']} "
            f"identical, max relative difference {stats['max_rel_diff']:.3g}; "
            f"{stats['beyond_tol']} programs beyond {REL_TOL:g}, "
            f"{stats['beyond_tol_explained']} of them within their ulp sensitivity")
    depths = [p.depth_ for p in progs]
    used = sorted({n.name for p in progs for n in p.program if isinstance(n, _Function)})
    return {"datasets": results, "depth_min": int(min(depths)), "depth_max": int(max(depths)),
            "functions_used": used, "pass": bool(ok)}, grid_low_predictions


# ---------------------------------------------------------------- 2. fitness parity


def check_fitness(binary, progs, our_preds, grid_csv, tmp, parsimony=0.001):
    """gplearn's metrics applied to normfit's own predictions must reproduce `normfit score`
    (the metric implementations compared in isolation, <= 1e-12); the end-to-end difference
    (gplearn's metrics on gplearn's predictions) is reported too, for information."""
    header, data = read_csv(grid_csv)
    X, y = data[:, :3], data[:, 3]
    rng = np.random.RandomState(7)
    w = rng.uniform(0, 2, size=len(y))
    w[rng.rand(len(y)) < 0.1] = 0.0
    wpath = os.path.join(tmp, "weighted.csv")
    with open(wpath, "w") as f:
        f.write("n,k,Q,w,coef\n")
        for row, wi in zip(data, w):
            f.write(",".join(repr(float(v)) for v in [row[0], row[1], row[2], wi, row[3]]) + "\n")
    path = os.path.join(tmp, "fitness_programs.txt")
    with open(path, "w") as f:
        f.write("\n".join(to_text(p.program) for p in progs) + "\n")
    gl_preds = []
    for p in progs:
        with np.errstate(all="ignore"):
            gl_preds.append(p.execute(X))
    preds = our_preds
    finite = [bool(np.all(np.isfinite(yp))) for yp in preds]
    out = {"programs": len(progs), "finite_programs": int(sum(finite)), "cases": {}}
    ok = True
    for metric in METRICS:
        fit = _fitness_map[metric]
        for weighted in (False, True):
            args = ["score", "--programs", path, "--metric", metric, "--json",
                    "--parsimony-coefficient", repr(parsimony)]
            args += ["--data", wpath, "--sample-weight", "w"] if weighted else ["--data", grid_csv]
            ours = json.loads(run_normfit(binary, args))["results"]
            ww = w if weighted else np.ones(len(y))
            worst = {"raw_fitness": 0.0, "fitness": 0.0, "r2": 0.0}
            end_to_end = 0.0
            worst_non_finite = 0
            for p, yp, gp_, fin, o in zip(progs, preds, gl_preds, finite, ours):
                if not fin:
                    # Documented deviation: normfit gives the worst fitness, numpy NaN/inf.
                    expect = 0.0 if fit.greater_is_better else "inf"
                    worst_non_finite += o["raw_fitness"] != expect
                    continue
                with np.errstate(all="ignore"):
                    raw = float(fit(y, yp, ww))
                    r2 = float(r2_score(y, yp, sample_weight=ww))
                    if np.all(np.isfinite(gp_)):
                        raw_g = float(fit(y, gp_, ww))
                        end_to_end = max(end_to_end, abs(raw_g - raw) / max(abs(raw), 1e-300))
                pen = raw - parsimony * len(p.program) * fit.sign
                for key, ref in (("raw_fitness", raw), ("fitness", pen), ("r2", r2)):
                    val = o[key]
                    val = float(val) if not isinstance(val, str) else float(val.replace("NaN", "nan"))
                    d = abs(val - ref) / max(abs(val), abs(ref), 1e-300)
                    if not (math.isfinite(d) or val == ref):
                        d = math.inf
                    worst[key] = max(worst[key], d if val != ref else 0.0)
            case_ok = all(v <= REL_TOL for v in worst.values()) and worst_non_finite == 0
            ok &= case_ok
            out["cases"][f"{metric}{' weighted' if weighted else ''}"] = {
                "max_rel_diff": worst, "non_finite_not_worst": worst_non_finite,
                "end_to_end_raw_rel_diff": end_to_end, "pass": case_ok}
            log(f"fitness {metric}{' weighted' if weighted else ''}: max relative differences "
                f"raw {worst['raw_fitness']:.2g}, penalized {worst['fitness']:.2g}, "
                f"R^2 {worst['r2']:.2g} (end to end, raw: {end_to_end:.2g})")
    out["pass"] = bool(ok)
    return out


# ---------------------------------------------------------------- 3, 4. search behaviour, time


def run_gplearn(X, y, population, generations, seed):
    est = SymbolicRegressor(population_size=population, generations=generations,
                            random_state=seed)
    t0 = time.perf_counter()
    est.fit(X, y)
    wall = time.perf_counter() - t0
    rd = est.run_details_
    return {"best_fitness": float(est._program.raw_fitness_), "r2": float(est.score(X, y)),
            "length": int(est._program.length_), "wall_s": wall,
            "avg_length": [float(v) for v in rd["average_length"]],
            "avg_fitness": [float(v) for v in rd["average_fitness"]],
            "best_fitness_by_gen": [float(v) for v in rd["best_fitness"]],
            "elapsed_s": list(np.cumsum(rd["generation_time"]).astype(float)),
            "program": to_text(est._program.program, ["n", "k", "Q"])}


def run_ours(binary, grid_csv, population, generations, seed, tmp):
    out = os.path.join(tmp, f"fit_{seed}.json")
    t0 = time.perf_counter()
    run_normfit(binary, ["fit", "--data", grid_csv, "--population-size", str(population),
                         "--generations", str(generations), "--random-state", str(seed),
                         "--verbose", "0", "--out", out])
    wall = time.perf_counter() - t0
    d = json.load(open(out))
    return {"best_fitness": num(d["raw_fitness"]), "r2": num(d["r2"]), "length": d["length"],
            "wall_s": wall, "fit_wall_s": d["wall_s"], "threads": d["threads"],
            "avg_length": [g["avg_length"] for g in d["log"]],
            "avg_fitness": [num(g["avg_fitness"]) for g in d["log"]],
            "best_fitness_by_gen": [num(g["best_fitness"]) for g in d["log"]],
            "elapsed_s": [g["elapsed_s"] for g in d["log"]],
            "program": d["program"]}


def run_ours_package(grid_csv, population, generations, seed, tmp):
    """run_ours in-process, through the Python package (no process start, no CSV round trip);
    the same program and log as the CLI (python/tests checks that they agree)."""
    import normfit
    _, data = read_csv(grid_csv)
    X, y = data[:, :3], data[:, 3]
    est = normfit.SymbolicRegressor(population_size=population, generations=generations,
                                    random_state=seed, n_jobs=-1, feature_names=["n", "k", "Q"])
    t0 = time.perf_counter()
    est.fit(X, y)
    wall = time.perf_counter() - t0
    rd = est.run_details_
    return {"best_fitness": float(est._program.raw_fitness_), "r2": float(est.score(X, y)),
            "length": int(est._program.length_), "wall_s": wall, "fit_wall_s": wall,
            "threads": os.cpu_count(),
            "avg_length": [float(v) for v in rd["average_length"]],
            "avg_fitness": [float(v) for v in rd["average_fitness"]],
            "best_fitness_by_gen": [float(v) for v in rd["best_fitness"]],
            "elapsed_s": list(np.cumsum(rd["generation_time"]).astype(float)),
            "program": str(est._program)}


def package_available():
    try:
        import normfit  # noqa: F401
        return True
    except ImportError:
        return False


def num(v):
    """A number from normfit's JSON: numbers, null, or the strings NaN / inf / -inf."""
    if v is None:
        return math.nan
    return float(v)


def summary(values):
    v = np.array([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if len(v) == 0:
        return {"median": None, "q1": None, "q3": None, "n": 0}
    return {"median": float(np.median(v)), "q1": float(np.percentile(v, 25)),
            "q3": float(np.percentile(v, 75)), "n": int(len(v))}


def compare(a, b):
    a = [x for x in a if x is not None and math.isfinite(x)]
    b = [x for x in b if x is not None and math.isfinite(x)]
    if len(a) < 2 or len(b) < 2 or (len(set(a)) == 1 and set(a) == set(b)):
        return None
    return float(mannwhitneyu(a, b, alternative="two-sided").pvalue)


def check_search(binary, grids, seeds, settings, tmp, via="cli"):
    out = {"seeds": seeds, "grids": {}, "normfit_via": via}
    ok = True
    for name, csv_path in grids.items():
        population, generations = settings[name]
        _, data = read_csv(csv_path)
        X, y = data[:, :3], data[:, 3]
        runs = {"gplearn": [], "normfit": []}
        for s in range(seeds):
            runs["gplearn"].append(run_gplearn(X, y, population, generations, s))
            runs["normfit"].append(
                run_ours_package(csv_path, population, generations, s, tmp) if via == "package"
                else run_ours(binary, csv_path, population, generations, s, tmp))
            log(f"search {name} seed {s}: gplearn {runs['gplearn'][-1]['wall_s']:.2f} s "
                f"R^2 {runs['gplearn'][-1]['r2']:.5f}, normfit {runs['normfit'][-1]['wall_s']:.2f} s "
                f"R^2 {runs['normfit'][-1]['r2']:.5f}")
        g, o = runs["gplearn"], runs["normfit"]
        res = {"population_size": population, "generations": generations, "quantities": {},
               "trajectories": {}, "runs": runs}
        for q in ("best_fitness", "r2", "length"):
            res["quantities"][q] = {"gplearn": summary([r[q] for r in g]),
                                    "normfit": summary([r[q] for r in o]),
                                    "p_value": compare([r[q] for r in g], [r[q] for r in o])}
        gens = sorted({0, 1, 2, 5, 10, generations // 2, generations - 1} & set(range(generations)))
        for q in ("avg_length", "avg_fitness"):
            res["trajectories"][q] = [
                {"gen": k, "gplearn": summary([r[q][k] for r in g if len(r[q]) > k]),
                 "normfit": summary([r[q][k] for r in o if len(r[q]) > k]),
                 "p_value": compare([r[q][k] for r in g if len(r[q]) > k],
                                    [r[q][k] for r in o if len(r[q]) > k])} for k in gens]
        bf = res["quantities"]["best_fitness"]
        worse = (bf["normfit"]["median"] is not None and bf["gplearn"]["median"] is not None
                 and bf["normfit"]["median"] > bf["gplearn"]["median"]
                 and bf["p_value"] is not None and bf["p_value"] < 0.01)
        res["normfit_worse"] = bool(worse)
        ok &= not worse
        tg = float(np.median([r["wall_s"] for r in g]))
        to = float(np.median([r["wall_s"] for r in o]))
        res["time"] = {"gplearn_median_s": tg, "normfit_median_s": to, "speedup": tg / to,
                       "normfit_threads": o[0]["threads"], "gplearn_n_jobs": 1,
                       "note": "normfit wall time includes process start and JSON output"}
        out["grids"][name] = res
    out["pass"] = bool(ok)
    return out


# ---------------------------------------------------------------- 5. committed fits


def check_fits(binary):
    out, ok = [], True
    fits_dir = os.path.join(ROOT, "fits")
    for fname in sorted(os.listdir(fits_dir)):
        if not fname.endswith(".json") or fname.startswith("check_"):
            continue
        d = json.load(open(os.path.join(fits_dir, fname)))
        if not all(k in d for k in ("program", "r2", "data", "features")):
            continue
        # A fit record: `data` is relative to the record's own folder, `columns` maps each
        # feature name (what the program says) to its data column.
        header, data = read_csv(os.path.join(fits_dir, d["data"]))
        cols = [header.index(c) for c in d.get("columns", d["features"])]
        X, y = data[:, cols], data[:, header.index(d["target"])]
        prog = make_program(parse(d["program"], d["features"]), len(cols))
        with np.errstate(all="ignore"):
            r2 = float(r2_score(y, prog.execute(X)))
        diff = abs(r2 - d["r2"])
        good = diff <= 1e-9
        ok &= good
        out.append({"fit": fname, "reported_r2": d["r2"], "gplearn_r2": r2, "abs_diff": diff,
                    "pass": good})
        log(f"fit {fname}: reported R^2 {d['r2']:.12f}, gplearn computes {r2:.12f}")
    rust = check_generated_rust()
    ok &= rust["pass"]
    return {"fits": out, "generated_rust": rust, "pass": bool(ok and out)}


def check_generated_rust():
    """Compiles every generated source in fits/ (normalization.rs, best_full.rs) into a small
    program and compares each `coef_<fit>` with gplearn's evaluation of that fit's program on
    the fit's own data: <= 1e-12 relative (in practice identical)."""
    fits_dir = os.path.join(ROOT, "fits")
    results, ok = [], True
    for src in ("normalization.rs", "best_full.rs"):
        path = os.path.join(fits_dir, src)
        if not os.path.exists(path):
            continue
        text = open(path).read()
        names = [line.split("pub fn coef_")[1].split("(")[0] for line in text.splitlines()
                 if line.startswith("pub fn coef_")]
        with tempfile.TemporaryDirectory() as tmp:
            main = os.path.join(tmp, "main.rs")
            arms = "\n".join(f'            "{n}" => coef_{n}(v[0], v[1], v[2]),' for n in names)
            with open(main, "w") as f:
                f.write(f'#![allow(dead_code)]\ninclude!("{path}");\n'
                        "fn main() {\n    use std::io::BufRead;\n"
                        "    for line in std::io::stdin().lock().lines() {\n"
                        "        let line = line.unwrap();\n"
                        "        let mut it = line.split(',');\n"
                        "        let name = it.next().unwrap().to_string();\n"
                        "        let v: Vec<f64> = it.map(|x| x.parse().unwrap()).collect();\n"
                        "        let c = match name.as_str() {\n" + arms +
                        "\n            _ => f64::NAN,\n        };\n        println!(\"{c:?}\");\n    }\n}\n")
            exe = os.path.join(tmp, "gen")
            subprocess.check_call(["rustc", "--edition", "2021", "-O", "-o", exe, main])
            for name in names:
                d = json.load(open(os.path.join(fits_dir, f"{name}.json")))
                header, data = read_csv(os.path.join(fits_dir, d["data"]))
                X = data[:, [header.index(c) for c in d.get("columns", d["features"])]]
                with np.errstate(all="ignore"):
                    ref = make_program(parse(d["program"], d["features"]), len(d["features"])).execute(X)
                nkq = data[:, [header.index(c) for c in ("n", "k", "Q")]]
                lines = "".join(f"{name},{n!r},{k!r},{q!r}\n" for n, k, q in nkq.tolist())
                got = np.array([float(v) for v in subprocess.run(
                    [exe], input=lines, capture_output=True, text=True, check=True).stdout.split()])
                same, worst = rel_diff(ref, got)
                good = worst <= REL_TOL
                ok &= good
                results.append({"source": src, "function": f"coef_{name}", "rows": len(got),
                                "identical": bool(same), "max_rel_diff": worst, "pass": bool(good)})
                log(f"generated {src}: coef_{name} on {len(got)} rows of {d['data']}: "
                    f"{'identical' if same else f'max relative difference {worst:.3g}'}")
    return {"checks": results, "pass": bool(ok)}


# ---------------------------------------------------------------- report


def fmt(v, digits=4):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


def markdown(res):
    lines = [f"# normfit against gplearn 0.4.3 ({res['mode']} mode)", "",
             f"Machine: {res['machine']}. Generated by `scripts/check_gplearn.py --{res['mode']}`.",
             "", f"Overall: **{'PASS' if res['pass'] else 'FAIL'}**", "",
             "## 1. Evaluation parity", "",
             f"{res['evaluation']['datasets']['grid_low']['programs']} programs from gplearn's "
             f"generator (init_depth (2, 5) .. (5, 8)), depths {res['evaluation']['depth_min']}..{res['evaluation']['depth_max']}, "
             f"functions: {', '.join(res['evaluation']['functions_used'])}.", "",
             "| data | rows | identical | exact-function programs identical | max relative difference | beyond 1e-12 | of those within ulp sensitivity | pass |",
             "|---|---|---|---|---|---|---|---|"]
    for name, s in res["evaluation"]["datasets"].items():
        lines.append(f"| {name} | {s['rows']} | {s['identical']}/{s['programs']} | "
                     f"{s['exact_identical']}/{s['exact_programs']} | {s['max_rel_diff']:.3g} | "
                     f"{s['beyond_tol']} | {s['beyond_tol_explained']} | "
                     f"{'yes' if s['pass'] else 'NO'} |")
    lines += ["", "Programs of add, sub, mul, div, sqrt, abs, neg, inv, max, min (IEEE-exact "
              "operations) must agree bit for bit. Programs with log, sin, cos or tan may differ "
              "where numpy's SIMD routines and glibc's differ in the last ulps; a difference above "
              "1e-12 relative passes only if it is within twice the program's measured change "
              "under 4-ulp perturbations of those functions (ill-conditioned programs, e.g. tan "
              "of tan near a pole).", "", "## 2. Fitness parity (grid_low)", "",
              "gplearn's metric functions on normfit's predictions against `normfit score` (the "
              "metrics compared in isolation); the last column is gplearn end to end (its own "
              "predictions), for information.", "",
              "| metric | raw | penalized | R^2 | pass | end to end, raw |", "|---|---|---|---|---|---|"]
    for name, c in res["fitness"]["cases"].items():
        m = c["max_rel_diff"]
        lines.append(f"| {name} | {m['raw_fitness']:.2g} | {m['fitness']:.2g} | {m['r2']:.2g} | "
                     f"{'yes' if c['pass'] else 'NO'} | {c['end_to_end_raw_rel_diff']:.2g} |")
    lines += ["", f"Compared on the {res['fitness']['finite_programs']} of "
              f"{res['fitness']['programs']} programs with finite predictions; on the others "
              "normfit gives the worst fitness by design (numpy gives NaN).", "",
              "## 3. Search behaviour", ""]
    for name, g in res["search"]["grids"].items():
        lines += [f"### {name}: population {g['population_size']}, {g['generations']} generations, "
                  f"{res['search']['seeds']} seeds", "",
                  "| quantity | gplearn median [q1, q3] | normfit median [q1, q3] | Mann-Whitney p |",
                  "|---|---|---|---|"]
        for q, v in g["quantities"].items():
            a, b = v["gplearn"], v["normfit"]
            lines.append(f"| {q} | {fmt(a['median'])} [{fmt(a['q1'])}, {fmt(a['q3'])}] | "
                         f"{fmt(b['median'])} [{fmt(b['q1'])}, {fmt(b['q3'])}] | {fmt(v['p_value'], 3)} |")
        for q, rows in g["trajectories"].items():
            lines += ["", f"{q} by generation:", "",
                      "| gen | gplearn median | normfit median | p |", "|---|---|---|---|"]
            for r in rows:
                lines.append(f"| {r['gen']} | {fmt(r['gplearn']['median'])} | "
                             f"{fmt(r['normfit']['median'])} | {fmt(r['p_value'], 3)} |")
        t = g["time"]
        lines += ["", f"Time per run: gplearn {t['gplearn_median_s']:.2f} s (n_jobs 1), normfit "
                  f"{t['normfit_median_s']:.3f} s ({t['normfit_threads']} threads, process start "
                  f"included): **{t['speedup']:.0f}x**.", ""]
    lines += ["## 5. Committed fits", "", "| fit | reported R^2 | R^2 by gplearn | difference | pass |",
              "|---|---|---|---|---|"]
    for f in res["fits"]["fits"]:
        lines.append(f"| {f['fit']} | {f['reported_r2']:.12f} | {f['gplearn_r2']:.12f} | "
                     f"{f['abs_diff']:.2g} | {'yes' if f['pass'] else 'NO'} |")
    lines += ["", "Generated Rust, compiled with rustc, against gplearn's evaluation of the same fit:", "",
              "| source | function | rows | identical | max relative difference | pass |",
              "|---|---|---|---|---|---|"]
    for c in res["fits"]["generated_rust"]["checks"]:
        lines.append(f"| {c['source']} | `{c['function']}` | {c['rows']} | {c['identical']} | "
                     f"{c['max_rel_diff']:.2g} | {'yes' if c['pass'] else 'NO'} |")
    return "\n".join(lines) + "\n"


def write_atomic(path, text):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--quick", action="store_true", help="8 seeds, population 300, 30 generations (default)")
    mode.add_argument("--full", action="store_true", help="5 seeds at the paper's settings")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "check_gplearn"))
    ap.add_argument("--programs", type=int, default=2000, help="random programs for 1 and 2")
    ap.add_argument("--cli", action="store_true",
                    help="run normfit's fits in 3 through the CLI even where the Python package "
                         "is installed (by default it is used in-process when importable)")
    args = ap.parse_args()
    full = args.full
    t_start = time.perf_counter()
    binary = normfit_binary()
    grids = {"grid_low": os.path.join(ROOT, "data", "grid_low.csv"),
             "grid_high": os.path.join(ROOT, "data", "grid_high.csv")}
    with tempfile.TemporaryDirectory() as tmp:
        adv_path = os.path.join(tmp, "adversarial.csv")
        adv = adversarial_csv(adv_path)
        datasets = {name: (path, read_csv(path)[1][:, :3], []) for name, path in grids.items()}
        datasets["adversarial"] = (adv_path, adv, ["--target", "none"])
        progs = random_programs(args.programs, seed=20230)
        res = {"mode": "full" if full else "quick", "gplearn_version": "0.4.3",
               "numpy_version": np.__version__,
               "machine": f"{os.cpu_count()} cores, {os.uname().machine}, {os.uname().sysname}"}
        res["evaluation"], ours_low = check_evaluation(binary, progs, datasets, tmp)
        res["fitness"] = check_fitness(binary, progs, ours_low, grids["grid_low"], tmp)
        if full:
            seeds, settings = 5, {"grid_low": (300, 1000), "grid_high": (400, 1000)}
        else:
            seeds, settings = 8, {"grid_low": (300, 30), "grid_high": (300, 30)}
        via = "package" if package_available() and not args.cli else "cli"
        log(f"search: normfit through the {'Python package, in-process' if via == 'package' else 'CLI'}")
        res["search"] = check_search(binary, grids, seeds, settings, tmp, via)
        res["fits"] = check_fits(binary)
    res["pass"] = bool(res["evaluation"]["pass"] and res["fitness"]["pass"]
                       and res["search"]["pass"] and res["fits"]["pass"])
    res["wall_s"] = time.perf_counter() - t_start
    os.makedirs(args.out_dir, exist_ok=True)
    write_json(os.path.join(args.out_dir, "check_gplearn.json"), "check_gplearn", res)
    write_atomic(os.path.join(args.out_dir, "check_gplearn.md"), markdown(res))
    failed = [k for k in ("evaluation", "fitness", "search", "fits") if not res[k]["pass"]]
    summary_line = "passed" if not failed else "FAILED: " + ", ".join(failed)
    log(f"{summary_line} in {res['wall_s']:.0f} s; wrote {args.out_dir}/check_gplearn.md")
    # A plain closing line that CI can read.
    checks = [res[k]["pass"] for k in ("evaluation", "fitness", "search", "fits")]
    print(f"check_gplearn: {sum(checks)} passed, {len(checks) - sum(checks)} failed")
    sys.exit(0 if res["pass"] else 1)


if __name__ == "__main__":
    main()
