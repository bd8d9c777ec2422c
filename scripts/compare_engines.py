#!/usr/bin/env python3
"""normfit against gplearn and pyoperon on one task: coef over the full domain, error against time.

Task: Q in [0.1, 0.9], real k in [1, 5], real n in [k+1, 1000]. Features k, a2 = a^2, s = 1/a^2
(the derived per-material quantities of `normfit grid --derived`); target t = coef * s = coef / a^2,
so that plain squared error on t is squared relative error on coef (pyoperon takes no sample
weights) and every engine sees the same problem. Training: data/train_full.csv (1500 random
points); validation: data/validation.csv (10^4 other random points). For each engine, budget and
seed: wall time of the fit, validation R^2 of coef and validation max energy error
= max |coef_fit / coef - 1| (= max |coef_fit * 2 pi * Int - 1|).

Engines:
  normfit-gplearn   normfit in gplearn-mirror mode (parsimony 1e-6)
  normfit-lm-front  --optimize-constants (probability 0.1, 10 iterations), front member <= 35 nodes
  normfit-lm-all5   --optimize-constants with probability 1 and 5 iterations
  normfit-ls        --linear-scaling (parsimony 1e-9)
  normfit-fast      --preset fast (linear scaling, at most 40 nodes, a short minimax polish of
                    the best final program)
  normfit-accurate  --preset accurate (its own population: 400 under an 8 s budget, else 1000;
                    linear scaling, weighted variables, LM on every offspring, at most 40 nodes,
                    the minimax polish of 4 final programs)
  Both add --polish-relative: the error measured is relative (|coef_fit / coef - 1| =
  |t_fit / t - 1|), so the polish minimizes the largest relative residual; the search itself
  sees the same data and target as pyoperon's.
  gplearn           gplearn 0.4.3 SymbolicRegressor, the settings of normfit-gplearn
  pyoperon          pyoperon 0.6.2 SymbolicRegressor (add, sub, mul, div; its defaults: linear
                    scaling, no local search)
  pyoperon-lm5      pyoperon with 5 Levenberg-Marquardt iterations per individual
  best_full         the committed fits/best_full.json (not rerun: its recorded wall time)

The default run reproduces issue 14's table (every engine above but gplearn and the two presets
at 1000 x 40, one thread) and the budget sweep: time-limited normfit runs (`--max-time`) against pyoperon at several
budgets, with and without its local search, on 1 and on 2 threads (normfit `--n-jobs`, pyoperon
`n_threads`), several seeds. It then checks the goal: at every pyoperon budget, the best normfit
search reaches pyoperon's median error in at most half its median wall time, with the thread count
the same. Writes compare_engines.json and compare_engines.md into --out-dir (default target/compare_engines;
--out-dir fits/measurements refreshes the committed ones);
`normfit report --paper` draws error against wall time with one curve per engine and thread count.
Takes about 20 minutes on a 2-core machine (8 seeds: a time-limited run's result depends on
how many generations fit in its budget, and three seeds left medians decided by seed luck); run
it on an otherwise idle machine.

Usage: python3 scripts/compare_engines.py [--seeds 8] [--no-table] [--no-sweep]
  [--budgets 1000x40] [--engines LIST] [--out-dir DIR]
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

# The scripts' shared helpers, found beside this file however it is loaded.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scriptlib import ROOT, normfit_binary, write_json  # noqa: E402
PARSIMONY = 1e-6

# normfit's configurations: the flags beyond the common ones.
NORMFIT = {
    "normfit-gplearn": ["--parsimony-coefficient", repr(PARSIMONY)],
    "normfit-lm-front": ["--optimize-constants", "--parsimony-coefficient", "1e-8",
                         "--pareto-max-length", "35"],
    "normfit-lm-all5": ["--optimize-constants", "--optimize-probability", "1",
                        "--optimize-iterations", "5", "--parsimony-coefficient", "1e-8"],
    "normfit-ls": ["--linear-scaling", "--parsimony-coefficient", "1e-9"],
    "normfit-fast": ["--preset", "fast", "--polish-relative"],
    "normfit-accurate": ["--preset", "accurate", "--polish-relative"],
}
PYOPERON = {"pyoperon": {}, "pyoperon-lm5": {"optimizer_iterations": 5}}
ENGINES = list(NORMFIT) + ["gplearn"] + list(PYOPERON) + ["best_full"]
# The table's engines (the presets run in the sweep, so that each engine is one curve).
TABLE_ENGINES = ["normfit-gplearn", "normfit-lm-front", "normfit-lm-all5", "normfit-ls",
                 "pyoperon", "pyoperon-lm5", "best_full"]

# The sweep, by thread count: normfit engines with a population (None: the preset's) and time
# limits (seconds); pyoperon engines with budgets (population, generations).
BIG = 1_000_000  # generations of a time-limited run: the time limit ends it
SWEEP = {
    1: {"normfit-fast": (500, [0.01, 0.02, 0.05, 0.1, 0.2, 0.4]),
        "normfit-accurate": (None, [0.5, 1, 1.5, 2, 3, 5, 10]),
        "pyoperon": [(250, 20), (500, 30), (1000, 40), (1000, 100)],
        "pyoperon-lm5": [(1000, 5), (1000, 10), (1000, 20), (1000, 40)]},
    2: {"normfit-fast": (500, [0.1, 0.2]),
        "normfit-accurate": (None, [3, 7, 14, 27]),
        "pyoperon": [(1000, 40)],
        "pyoperon-lm5": [(1000, 40)]},
}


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


def predict_record(binary, record, val_csv):
    r = subprocess.run([binary, "eval-program", "--fit", record, "--data", val_csv], check=True,
                       capture_output=True, text=True)
    return np.array([float(v) for v in r.stdout.split()])


class Runner:
    def __init__(self, binary, tmp, Xtr, ttr, Xva, train_csv, val_csv):
        self.binary, self.tmp = binary, tmp
        self.Xtr, self.ttr, self.Xva = Xtr, ttr, Xva
        self.train_csv, self.val_csv = train_csv, val_csv

    def run(self, engine, threads, pop, gens, max_time, seed):
        """(wall_s, t predicted on the validation rows, program, length, generations run,
        population)."""
        if engine in NORMFIT:
            out = os.path.join(self.tmp, f"nf_{engine}_{threads}_{pop}_{gens}_{max_time}_{seed}.json")
            args = [self.binary, "fit", "--data", self.train_csv, "--features", "k,a2,s",
                    "--target", "t", "--metric", "mse", "--generations", str(gens),
                    "--random-state", str(seed), "--verbose", "0", "--n-jobs", str(threads),
                    "--out", out] + NORMFIT[engine] + self.extra
            if pop is not None:
                args += ["--population-size", str(pop)]
            if max_time is not None:
                args += ["--max-time", repr(float(max_time))]
            t0 = time.perf_counter()
            subprocess.run(args, check=True, capture_output=True)
            wall = time.perf_counter() - t0
            d = json.load(open(out))
            return (wall, predict_record(self.binary, out, self.val_csv), d["program"],
                    d["length"], d["generations_run"], d["settings"]["population_size"])
        if engine == "best_full":
            path = os.path.join(ROOT, "fits", "best_full.json")
            d = json.load(open(path))
            # Its target is coef itself: the validation file has that column.
            coef = predict_record(self.binary, path, self.val_source)
            return (d["wall_s"], coef * self.Xva[:, 2], d["program"], d["length"],
                    d["generations_run"], d["settings"]["population_size"])
        if engine == "gplearn":
            from gplearn.genetic import SymbolicRegressor
            est = SymbolicRegressor(population_size=pop, generations=gens, metric="mse",
                                    parsimony_coefficient=PARSIMONY, random_state=seed,
                                    n_jobs=threads)
            t0 = time.perf_counter()
            est.fit(self.Xtr, self.ttr)
            wall = time.perf_counter() - t0
            with np.errstate(all="ignore"):
                tp = est.predict(self.Xva)
            return wall, tp, str(est._program), int(est._program.length_), gens, pop
        from pyoperon.sklearn import SymbolicRegressor
        est = SymbolicRegressor(allowed_symbols="add,sub,mul,div,constant,variable",
                                population_size=pop, generations=gens, random_state=seed,
                                n_threads=threads, **PYOPERON[engine])
        t0 = time.perf_counter()
        est.fit(self.Xtr, self.ttr)
        wall = time.perf_counter() - t0
        return (wall, est.predict(self.Xva), est.get_model_string(est.model_, 6),
                int(est.model_.Length), gens, pop)


def budget_text(g):
    if g["engine"] == "best_full":
        return f"{g['population_size']} x {g['generations']} (committed record)"
    if g["max_time"] is not None:
        return f"{g['population_size']}, --max-time {g['max_time']:g}"
    return f"{g['population_size']} x {g['generations']}"


def groups_of(runs):
    keys = []
    for r in runs:
        key = (r["engine"], r["threads"], r["population_size"], r["generations"], r["max_time"])
        if key not in keys:
            keys.append(key)
    out = []
    for key in keys:
        rs = [r for r in runs if (r["engine"], r["threads"], r["population_size"],
                                  r["generations"], r["max_time"]) == key]
        med = lambda k: float(np.median([r[k] for r in rs]))
        out.append({"engine": key[0], "threads": key[1], "population_size": key[2],
                    "generations": key[3], "max_time": key[4], "runs": len(rs),
                    "wall_s": med("wall_s"), "val_r2": med("val_r2"),
                    "val_max_energy_error": med("val_max_energy_error"),
                    "best": min(r["val_max_energy_error"] for r in rs), "length": med("length"),
                    "generations_run": med("generations_run"),
                    "parts": sorted({r["part"] for r in rs})})
    return out


def dominance(groups):
    """For each pyoperon group: normfit's best median error within half its median wall time."""
    rows = []
    for p in groups:
        if not p["engine"].startswith("pyoperon"):
            continue
        cands = [g for g in groups if g["engine"].startswith("normfit") and g["threads"] ==
                 p["threads"] and g["wall_s"] <= p["wall_s"] / 2]
        best = min(cands, key=lambda g: g["val_max_energy_error"], default=None)
        rows.append({"engine": p["engine"], "threads": p["threads"], "budget": budget_text(p),
                     "wall_s": p["wall_s"], "val_max_energy_error": p["val_max_energy_error"],
                     "normfit": None if best is None else {
                         "engine": best["engine"], "budget": budget_text(best),
                         "wall_s": best["wall_s"],
                         "val_max_energy_error": best["val_max_energy_error"]},
                     "ahead": best is not None and
                              best["val_max_energy_error"] <= p["val_max_energy_error"]})
    return rows


def goals(groups):
    """Issue 14's three figures: the best normfit median error within each time and threads."""
    out = []
    for target, seconds, threads in ((1e-2, 0.3, 1), (5e-4, 14, 1), (1e-4, 30, 2)):
        cands = [g for g in groups if g["engine"].startswith("normfit") and g["threads"] ==
                 threads and g["wall_s"] <= seconds]
        best = min(cands, key=lambda g: g["val_max_energy_error"], default=None)
        out.append({"target": target, "seconds": seconds, "threads": threads,
                    "normfit": None if best is None else {
                        "engine": best["engine"], "budget": budget_text(best),
                        "wall_s": best["wall_s"],
                        "val_max_energy_error": best["val_max_energy_error"]},
                    "met": best is not None and (best["val_max_energy_error"] < target
                                                 if target == 1e-4 else
                                                 best["val_max_energy_error"] <= target)})
    return out


def markdown(res):
    lines = ["# Engines compared on the full domain", "", res["task"] + ".", "",
             f"Machine: {res['machine']}. "
             + ("Validation on 10^4 unseen points" if not res.get("sample", "").startswith("fresh")
                else f"Data: {res['sample']}") +
             f"; medians over seeds {res['seeds']}; wall time of the fit (normfit's including "
             "its process start).", "",
             "| engine | threads | budget | runs | wall time (s) | validation R^2 | "
             "validation max energy error | best of the runs | length | generations |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for g in sorted(res["groups"], key=lambda g: (g["threads"], g["engine"], g["wall_s"])):
        lines.append(f"| {g['engine']} | {g['threads']} | {budget_text(g)} | {g['runs']} | "
                     f"{g['wall_s']:.2f} | {g['val_r2']:.6f} | {g['val_max_energy_error']:.3g} | "
                     f"{g['best']:.3g} | {g['length']:.0f} | {g['generations_run']:.0f} |")
    if res["dominance"]:
        lines += ["", "## At every pyoperon budget: normfit within half its time", "",
                  "| pyoperon | threads | budget | wall (s) | error | normfit's best within half "
                  "the time | its wall (s) | its error | ahead |", "|---|---|---|---|---|---|---|---|---|"]
        for d in res["dominance"]:
            n = d["normfit"]
            lines.append(f"| {d['engine']} | {d['threads']} | {d['budget']} | {d['wall_s']:.2f} | "
                         f"{d['val_max_energy_error']:.3g} | "
                         + (f"{n['engine']} ({n['budget']}) | {n['wall_s']:.2f} | "
                            f"{n['val_max_energy_error']:.3g} | " if n else "none that fast | | | ")
                         + ("yes" if d["ahead"] else "**no**") + " |")
    lines += ["", "## Issue 14's figures", "", "| goal | normfit's best | met |", "|---|---|---|"]
    for g in res["goals"]:
        n = g["normfit"]
        goal = (f"{'<' if g['target'] == 1e-4 else '<='} {g['target']:g} in <= {g['seconds']:g} s, "
                f"{g['threads']} thread{'s' if g['threads'] > 1 else ''}")
        best = (f"{n['val_max_energy_error']:.3g} in {n['wall_s']:.2f} s ({n['engine']}, "
                f"{n['budget']})" if n else "no run that fast")
        lines.append(f"| {goal} | {best} | {'yes' if g['met'] else '**no**'} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--budgets", default="1000x40", help="the table's budgets")
    ap.add_argument("--engines", default=",".join(TABLE_ENGINES),
                    help="the table's engines, comma-separated: " + ", ".join(ENGINES))
    ap.add_argument("--no-table", action="store_true", help="skip the table's runs")
    ap.add_argument("--no-sweep", action="store_true", help="skip the budget sweep")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "compare_engines"),
                    help="where the JSON and markdown go (fits refreshes the committed ones)")
    ap.add_argument("--fresh", type=int, default=None, metavar="SEED",
                    help="a fresh sample of the task instead of the committed files: 800 "
                         "training points (normfit grid --random, seed SEED) and 3000 validation "
                         "points (seed SEED + 1)")
    ap.add_argument("--times", default=None,
                    help="with --no-table: only these normfit --max-time budgets (comma-separated)")
    ap.add_argument("--threads", default=None, help="only these thread counts (comma-separated)")
    ap.add_argument("--extra", default="", help="flags appended to every normfit run (for "
                    "developing settings)")
    args = ap.parse_args()
    if args.seeds < 1:
        ap.error("--seeds: at least 1")
    budgets = [tuple(int(v) for v in b.split("x")) for b in args.budgets.split(",")]
    engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    for e in engines:
        if e not in ENGINES:
            ap.error(f"--engines: unknown engine {e!r}; one of {', '.join(ENGINES)}")
    # (part, engine, threads, population, generations, max_time), without repeats.
    specs = []
    def add(*spec):
        if not any(s[1:] == spec[1:] for s in specs):
            specs.append(spec)
    if not args.no_table:
        for pop, gens in budgets:
            for e in engines:
                add("table", e, 1, pop, gens, None)
    only_times = [float(t) for t in args.times.split(",")] if args.times else None
    only_threads = [int(t) for t in args.threads.split(",")] if args.threads else None
    if not args.no_sweep:
        for threads, sweep in SWEEP.items():
            if only_threads and threads not in only_threads:
                continue
            for e, plan in sweep.items():
                if only_times and e not in engines:
                    continue
                if e in NORMFIT:
                    pop, times = plan
                    for t in times:
                        if only_times is None or t in only_times:
                            add("sweep", e, threads, pop, BIG, t)
                else:
                    for pop, gens in plan:
                        add("sweep", e, threads, pop, gens, None)
    binary = normfit_binary()
    train_path = os.path.join(ROOT, "data", "train_full.csv")
    val_path = os.path.join(ROOT, "data", "validation.csv")
    fresh_dir = tempfile.mkdtemp(prefix="normfit-fresh-") if args.fresh is not None else None
    if fresh_dir:
        train_path, val_path = (os.path.join(fresh_dir, f) for f in ("train.csv", "val.csv"))
        for path, count, seed in ((train_path, 800, args.fresh), (val_path, 3000, args.fresh + 1)):
            subprocess.run([binary, "grid", "--random", str(count), "--seed", str(seed),
                            "--derived", "--out", path], check=True, capture_output=True)
    Xtr, ttr, _, _ = read(train_path)
    Xva, tva, cva, a2va = read(val_path)
    runs = []
    with tempfile.TemporaryDirectory() as tmp:
        train_csv, val_csv = os.path.join(tmp, "train.csv"), os.path.join(tmp, "val.csv")
        write_task(train_csv, Xtr, ttr)
        write_task(val_csv, Xva, tva)
        runner = Runner(binary, tmp, Xtr, ttr, Xva, train_csv, val_csv)
        runner.val_source = val_path
        runner.extra = args.extra.split()
        # Seeds outermost, so that a slow spell of the machine touches every engine alike.
        for seed in range(args.seeds):
            for i, (part, engine, threads, pop, gens, max_time) in enumerate(specs):
                if engine == "best_full" and seed > 0:
                    continue
                wall, tp, prog, length, gens_run, pop = runner.run(engine, threads, pop, gens,
                                                                   max_time, seed)
                r2, err = scores(tp, cva, a2va)
                if engine == "best_full":
                    # The committed record's own settings, not the spec's placeholders.
                    rec = json.load(open(os.path.join(ROOT, "fits", "best_full.json")))
                    threads = rec["threads"]
                    pop = rec["settings"]["population_size"]
                    gens = rec["settings"]["generations"]
                runs.append({"part": part, "engine": engine, "threads": threads,
                             "population_size": pop, "generations": gens, "max_time": max_time,
                             "seed": seed, "wall_s": wall, "val_r2": r2,
                             "val_max_energy_error": err, "length": length,
                             "generations_run": gens_run, "program": prog})
                limit = f", --max-time {max_time:g}" if max_time is not None else f" x {gens}"
                print(f"compare [{seed * len(specs) + i + 1}/{args.seeds * len(specs)}]: {engine}, "
                      f"{threads} thread(s), {pop}{limit}, seed {seed}: {wall:.2f} s, "
                      f"R^2 {r2:.6f}, max energy error {err:.3g}", file=sys.stderr, flush=True)
    groups = groups_of(runs)
    res = {"task": "coef on Q in [0.1, 0.9], k in [1, 5], n in [k+1, 1000]; features k, a2, s; "
                   "target coef * s", "machine": f"{os.cpu_count()} cores",
           "seeds": f"0-{args.seeds - 1}", "runs": runs, "groups": groups,
           "dominance": dominance(groups), "goals": goals(groups),
           "sample": ("committed: data/train_full.csv (1500), data/validation.csv (10^4)"
                      if args.fresh is None else
                      f"fresh: 800 training points (seed {args.fresh}), 3000 validation points "
                      f"(seed {args.fresh + 1})")}
    md = markdown(res)
    os.makedirs(args.out_dir, exist_ok=True)
    write_json(os.path.join(args.out_dir, "compare_engines.json"), "compare_engines", res)
    for name, text in (("compare_engines.md", md),):
        path = os.path.join(args.out_dir, name)
        fd, tmp_path = tempfile.mkstemp(dir=args.out_dir, prefix="." + name + ".")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp_path, 0o644)
        os.replace(tmp_path, path)
    print(md)


if __name__ == "__main__":
    main()
