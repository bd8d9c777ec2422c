#!/usr/bin/env python3
"""normfit against gplearn and pyoperon on one task: coef over the full domain.

Task: Q in [0.1, 0.9], real k in [1, 5], real n in [k+1, 1000]. Features k, a2 = a^2, s = 1/a^2
(the derived per-material quantities of `normfit grid --derived`); target t = coef * s = coef / a^2,
so that plain squared error on t is squared relative error on coef (pyoperon takes no sample
weights) and every engine sees the same problem. Training: data/train_full.csv (1500 random
points); validation: data/validation.csv (10^4 other random points). For each engine, budget
(population, generations) and seed: wall time, validation R^2 of coef and validation max energy
error = max |coef_fit / coef - 1| (= max |coef_fit * 2 pi * Int - 1|).

Engines:
  normfit-gplearn   normfit in gplearn-mirror mode (no constant optimization, one program)
  normfit-lm-front  normfit with --optimize-constants and --pareto (front member <= 35 nodes)
  gplearn           gplearn 0.4.3 SymbolicRegressor, same settings as normfit-gplearn
  pyoperon          pyoperon 0.6.2 SymbolicRegressor (add, sub, mul, div; its own defaults
                    otherwise: local search of constants, NSGA2-free single objective)

Writes fits/compare_engines.json and fits/compare_engines.md; `normfit report` draws the chart.
  normfit-ls        normfit with --linear-scaling (parsimony 1e-9)
  normfit-accurate  normfit --preset accurate
  pyoperon-lm5      pyoperon with 5 Levenberg-Marquardt iterations per individual

Usage: python3 scripts/compare_engines.py [--seeds 3] [--budgets 300x20,1000x40] [--engines LIST]
  [--out-dir DIR]
Needs scripts/requirements-compare.txt (gplearn, pyoperon).
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
PARSIMONY = 1e-6


def read(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
        data = np.array([[float(v) for v in l.split(",")] for l in f if l.strip()])
    col = {h: data[:, i] for i, h in enumerate(header)}
    X = np.column_stack([col["k"], col["a2"], col["s"]])
    return X, col["coef"] * col["s"], col["coef"], col["a2"]


def write_task(path, X, t):
    with open(path, "w") as f:
        f.write("k,a2,s,t\n")
        for row, v in zip(X, t):
            f.write(",".join(repr(float(x)) for x in row) + f",{float(v)!r}\n")


def scores(t_pred, coef, a2):
    pred = t_pred * a2
    if not np.all(np.isfinite(pred)):
        return float("nan"), float("inf")
    r2 = 1 - np.sum((coef - pred) ** 2) / np.sum((coef - coef.mean()) ** 2)
    return float(r2), float(np.max(np.abs(pred / coef - 1)))


# normfit's configurations: the flags beyond the common ones.
NORMFIT = {
    "normfit-gplearn": ["--parsimony-coefficient", repr(PARSIMONY)],
    "normfit-lm-front": ["--optimize-constants", "--parsimony-coefficient", "1e-8",
                         "--pareto-max-length", "35"],
    "normfit-ls": ["--linear-scaling", "--parsimony-coefficient", "1e-9"],
    "normfit-accurate": ["--preset", "accurate"],
}


def run_normfit(binary, train_csv, val_csv, pop, gens, seed, engine, tmp):
    out = os.path.join(tmp, f"nf_{engine}_{pop}_{gens}_{seed}.json")
    args = [binary, "fit", "--data", train_csv, "--features", "k,a2,s", "--target", "t",
            "--metric", "mse", "--population-size", str(pop), "--generations", str(gens),
            "--random-state", str(seed), "--verbose", "0", "--n-jobs", "1", "--out", out]
    args += NORMFIT[engine]
    t0 = time.perf_counter()
    subprocess.run(args, check=True, capture_output=True)
    wall = time.perf_counter() - t0
    d = json.load(open(out))
    r = subprocess.run([binary, "eval-program", "--fit", out, "--data", val_csv], check=True,
                       capture_output=True, text=True)
    return wall, np.array([float(v) for v in r.stdout.split()]), d["program"], d["length"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--budgets", default="300x20,1000x40")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "fits"))
    ap.add_argument("--engines", default="normfit-gplearn,normfit-lm-front,gplearn,pyoperon",
                    help="comma-separated: " + ", ".join(list(NORMFIT) + ["gplearn", "pyoperon",
                                                                       "pyoperon-lm5"]))
    args = ap.parse_args()
    budgets = [tuple(int(v) for v in b.split("x")) for b in args.budgets.split(",")]
    engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    subprocess.check_call(["cargo", "build", "--release", "--quiet"], cwd=ROOT)
    binary = os.path.join(ROOT, "target", "release", "normfit")
    Xtr, ttr, _, _ = read(os.path.join(ROOT, "data", "train_full.csv"))
    Xva, tva, cva, a2va = read(os.path.join(ROOT, "data", "validation.csv"))
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        train_csv, val_csv = os.path.join(tmp, "train.csv"), os.path.join(tmp, "val.csv")
        write_task(train_csv, Xtr, ttr)
        write_task(val_csv, Xva, tva)
        for pop, gens in budgets:
            for seed in range(args.seeds):
                for engine in engines:
                    if engine in NORMFIT:
                        wall, tp, prog, length = run_normfit(binary, train_csv, val_csv, pop, gens,
                                                             seed, engine, tmp)
                    elif engine == "gplearn":
                        from gplearn.genetic import SymbolicRegressor
                        est = SymbolicRegressor(population_size=pop, generations=gens, metric="mse",
                                                parsimony_coefficient=PARSIMONY, random_state=seed)
                        t0 = time.perf_counter()
                        est.fit(Xtr, ttr)
                        wall = time.perf_counter() - t0
                        with np.errstate(all="ignore"):
                            tp = est.predict(Xva)
                        prog, length = str(est._program), int(est._program.length_)
                    else:
                        from pyoperon.sklearn import SymbolicRegressor
                        # pyoperon's default: linear scaling, no local search; pyoperon-lm5: 5
                        # Levenberg-Marquardt iterations per individual.
                        extra = {"optimizer_iterations": 5} if engine == "pyoperon-lm5" else {}
                        est = SymbolicRegressor(allowed_symbols="add,sub,mul,div,constant,variable",
                                                population_size=pop, generations=gens,
                                                random_state=seed, n_threads=1, **extra)
                        t0 = time.perf_counter()
                        est.fit(Xtr, ttr)
                        wall = time.perf_counter() - t0
                        tp = est.predict(Xva)
                        prog = est.get_model_string(est.model_, 6)
                        length = int(est.model_.Length)
                    r2, err = scores(tp, cva, a2va)
                    runs.append({"engine": engine, "population_size": pop, "generations": gens,
                                 "seed": seed, "wall_s": wall, "val_r2": r2,
                                 "val_max_energy_error": err, "length": length, "program": prog})
                    print(f"compare: {engine} {pop}x{gens} seed {seed}: {wall:.2f} s, "
                          f"R^2 {r2:.6f}, max energy error {err:.3g}", file=sys.stderr, flush=True)
    res = {"task": "coef on Q in [0.1, 0.9], k in [1, 5], n in [k+1, 1000]; features k, a2, s; "
                   "target coef * s", "runs": runs, "machine": f"{os.cpu_count()} cores"}
    lines = ["# Engines compared on the full domain", "",
             "Validation on 10^4 unseen points; medians over seeds. Single-threaded runs.", "",
             "| engine | budget | wall time (s) | validation R^2 | validation max energy error | best max energy error | length |",
             "|---|---|---|---|---|---|---|"]
    for pop, gens in budgets:
        for engine in engines:
            rs = [r for r in runs if r["engine"] == engine and r["population_size"] == pop
                  and r["generations"] == gens]
            med = lambda k: float(np.median([r[k] for r in rs]))
            lines.append(f"| {engine} | {pop} x {gens} | {med('wall_s'):.2f} | {med('val_r2'):.6f} | "
                         f"{med('val_max_energy_error'):.3g} | "
                         f"{min(r['val_max_energy_error'] for r in rs):.3g} | {med('length'):.0f} |")
    os.makedirs(args.out_dir, exist_ok=True)
    for name, text in (("compare_engines.json", json.dumps(res, indent=1) + "\n"),
                       ("compare_engines.md", "\n".join(lines) + "\n")):
        path = os.path.join(args.out_dir, name)
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
