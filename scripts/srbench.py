#!/usr/bin/env python3
"""normfit's search away from home: the Feynman problems of AI Feynman / SRBench, side by side with
pyoperon and gplearn.

Problems: data/feynman_equations.csv, the 100 equations of the AI Feynman database (Udrescu and
Tegmark 2020, "FeynmanEquations.csv" of https://space.mit.edu/home/tegmark/aifeynman.html, as
mirrored in florianBachinger/FeynmanEquations-Python; SRBench's Feynman problems are these), with
their variable ranges. Kept: the 88 that the function set add, sub, mul, div, sqrt, sin, cos, log
can express (integer powers by products, half-integer ones by sqrt; exp, arcsin and tanh
excluded, or exp kept with --exp, which gives every engine exp). They are split once, before any
tuning, by their position in the file: the **held-out** problems (even positions) are the ones the
committed table reports; the **tuning** problems (odd positions) are the only ones normfit's
settings were developed on. Say which set a figure comes from.

Data (SRBench's protocol): each variable uniform on its range, 1000 training and 1000 test rows
per (problem, seed); with --noise, Gaussian noise of 1% of the target's RMS on the training
target only (SRBench's target noise 0.01). Solved: test R^2 > 0.999 (SRBench's accuracy
criterion). Symbolic recovery (sympy, constants rounded to 3 significant digits): the model minus
the formula simplifies to 0, or their ratio to a constant; a check that takes over 2 s counts as
not recovered, and only models with test R^2 > 0.99 are checked (a model that is the formula has
R^2 near 1: every engine here fits the target's scale).

Engines (one thread each, function set as above):
  pyoperon           pyoperon 0.6.2, population 1000 x 20 generations, otherwise its defaults
                     (no local search); wall time W
  normfit-fast       normfit --preset fast --max-time W/2 (W of the same problem, seed and noise,
                     measured just before in the same job)
  pyoperon-lm        pyoperon with 5 Levenberg-Marquardt iterations per individual, max_time 10 s
  normfit-accurate   normfit --preset accurate --max-time 10
  normfit-gplearn    normfit in gplearn mode, 1000 x 20 (reference)
  gplearn            gplearn 0.4.3, 1000 x 20 (seed 0 only by default: it is slow)
and the second points of each curve (solution rate against wall time): pyoperon-10 (10
generations), normfit-fast-quarter (--max-time W/4), pyoperon-lm-5 and normfit-accurate-5 (5 s).

Jobs run on Dask: by default an in-process local cluster of --workers single-threaded worker
processes (one job per worker, so timings stay fair); --scheduler ADDRESS uses a running cluster.
Results are appended to <out-dir>/results.jsonl as they finish (their symbolic recovery added
when it has been computed), and a run resumes from the jobs
already there (delete the file to start over); progress goes to stderr. Then the summary:
<out-dir>/srbench.json and srbench.md (solution rate, median test R^2, median wall time, median
model length, symbolic recovery, the budget check wall / --max-time), which `normfit report
--paper` draws (solution rate against wall time, one curve per engine).

Usage: python3 scripts/srbench.py [--problems held-out|tuning|all] [--seeds 3] [--noise 10]
  [--engines LIST] [--workers 2] [--scheduler ADDRESS] [--out-dir target/srbench] [--exp]
  [--limit N] [--summary-only]
The default reproduces the committed table (held-out problems, seeds 0-2, 10 of them also with
noise): about an hour on 2 cores. The full list with ten seeds is hours: give it a cluster.
Needs scripts/requirements-compare.txt (pyoperon, gplearn, dask, sympy).
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

# The scripts' shared helpers, found beside this file however it is loaded.
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scriptlib import ROOT, normfit_binary, write_csv, write_json  # noqa: E402
FUNCTIONS = "add,sub,mul,div,sqrt,sin,cos,log"
ENGINES = ["pyoperon", "pyoperon-10", "normfit-fast", "normfit-fast-quarter", "pyoperon-lm",
           "pyoperon-lm-5", "normfit-accurate", "normfit-accurate-5", "normfit-gplearn", "gplearn"]
# An engine's family (one curve of the chart): the engines that differ only in budget.
FAMILY = {"pyoperon-10": "pyoperon", "normfit-fast-quarter": "normfit-fast",
          "pyoperon-lm-5": "pyoperon-lm", "normfit-accurate-5": "normfit-accurate"}
SOLVED = 0.999
ROWS = 1000


# --------------------------------------------------------------------------- problems

def _sympy_locals(names):
    import sympy as sp
    loc = {nm: sp.Symbol(nm) for nm in names}
    loc.update({"ln": sp.log, "arcsin": sp.asin, "exp": sp.exp, "pi": sp.pi, "sqrt": sp.sqrt,
                "tanh": sp.tanh, "sin": sp.sin, "cos": sp.cos})
    return loc


def expressible(e, exp):
    import sympy as sp
    if e.is_Symbol or e.is_Number or e == sp.pi:
        return True
    if isinstance(e, (sp.Add, sp.Mul)):
        return all(expressible(a, exp) for a in e.args)
    if isinstance(e, sp.Pow):
        b, x = e.args
        return bool(x.is_Rational and x.q in (1, 2)) and expressible(b, exp)
    if isinstance(e, (sp.sin, sp.cos, sp.log)):
        return expressible(e.args[0], exp)
    if isinstance(e, sp.exp):
        return exp and expressible(e.args[0], exp)
    return False


def load_problems(exp=False):
    """Every expressible problem: name, formula, variables and ranges, and its split."""
    import sympy as sp
    out = []
    with open(os.path.join(ROOT, "data", "feynman_equations.csv")) as fh:
        rows = [r for r in csv.DictReader(fh) if r["Filename"]]
    position = 0
    for r in rows:
        n = int(r["# variables"])
        names = [r[f"v{i}_name"] for i in range(1, n + 1)]
        ranges = [(float(r[f"v{i}_low"]), float(r[f"v{i}_high"])) for i in range(1, n + 1)]
        e = sp.sympify(r["Formula"], locals=_sympy_locals(names))
        if not expressible(e, exp):
            continue
        out.append({"name": r["Filename"], "formula": r["Formula"], "vars": names,
                    "ranges": ranges, "split": "held-out" if position % 2 == 0 else "tuning"})
        position += 1
    return out


def make_data(problem, seed, noise):
    import sympy as sp
    names = problem["vars"]
    e = sp.sympify(problem["formula"], locals=_sympy_locals(names))
    f = sp.lambdify([sp.Symbol(nm) for nm in names], e, "numpy")
    rng = np.random.default_rng(1_000_003 * seed + sum(map(ord, problem["name"])))
    X = np.column_stack([rng.uniform(lo, hi, 2 * ROWS) for lo, hi in problem["ranges"]])
    y = np.asarray(f(*X.T), dtype=np.float64) * np.ones(2 * ROWS)
    Xtr, Xte, ytr, yte = X[:ROWS], X[ROWS:], y[:ROWS].copy(), y[ROWS:]
    if noise:
        ytr += rng.normal(0.0, noise * math.sqrt(np.mean(ytr ** 2)), ROWS)
    return Xtr, ytr, Xte, yte


def r2(y, p):
    p = np.asarray(p, dtype=np.float64)
    if p.shape != y.shape or not np.all(np.isfinite(p)):
        return -math.inf
    ss = np.sum((y - np.mean(y)) ** 2)
    return float(1.0 - np.sum((y - p) ** 2) / ss) if ss > 0 else -math.inf


# --------------------------------------------------------------------------- engines

def write_data(path, X, y=None):
    """Features x0, x1, ... and the target y (when given) as a CSV."""
    cols = [f"x{i}" for i in range(X.shape[1])] + (["y"] if y is not None else [])
    rows = X if y is None else np.column_stack([X, y])
    write_csv(path, cols, rows)


def run_normfit(flags, data, seed, exp):
    Xtr, ytr, Xte, _ = data
    with tempfile.TemporaryDirectory() as d:
        tr, te, rec = (os.path.join(d, x) for x in ("train.csv", "test.csv", "fit.json"))
        write_data(tr, Xtr, ytr)
        write_data(te, Xte)
        fs = FUNCTIONS + (",exp" if exp else "")
        cmd = [normfit_binary(), "fit", "--data", tr, "--target", "y", "--function-set", fs,
               "--random-state", str(seed), "--n-jobs", "1", "--verbose", "0", "--out", rec]
        t0 = time.perf_counter()
        p = subprocess.run(cmd + flags, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            return {"error": p.stderr.strip()[-300:], "wall": wall}
        with open(rec) as fh:
            record = json.load(fh)
        q = subprocess.run([normfit_binary(), "eval-program", "--fit", rec, "--data", te],
                           capture_output=True, text=True)
        pred = [float(v) for v in q.stdout.split()] if q.returncode == 0 else []
    return {"wall": wall, "pred": pred, "model": record["program"], "syntax": "gplearn",
            "length": record["length"], "generations": record.get("generations_run"),
            "stopped_by": record.get("stopped_by"), "time": record.get("time")}


def run_pyoperon(data, seed, lm, exp, budget=None):
    from pyoperon.sklearn import SymbolicRegressor
    Xtr, ytr, Xte, _ = data
    symbols = FUNCTIONS + (",exp" if exp else "") + ",constant,variable"
    kw = dict(allowed_symbols=symbols, population_size=1000, random_state=seed, n_threads=1)
    if lm:
        kw.update(optimizer_iterations=5, max_time=budget or 10, generations=10 ** 6,
                  max_evaluations=10 ** 12)
    else:
        kw.update(generations=budget or 20)
    est = SymbolicRegressor(**kw)
    t0 = time.perf_counter()
    est.fit(Xtr, ytr)
    wall = time.perf_counter() - t0
    with np.errstate(all="ignore"):
        pred = est.predict(Xte)
    return {"wall": wall, "pred": [float(v) for v in pred], "syntax": "infix",
            "model": est.get_model_string(est.model_, 6), "length": int(est.model_.Length)}


def run_gplearn(data, seed, exp):
    from gplearn.genetic import SymbolicRegressor
    Xtr, ytr, Xte, _ = data
    fs = FUNCTIONS.split(",")
    if exp:
        from gplearn.functions import make_function
        fs.append(make_function(function=lambda x: np.exp(np.clip(x, -50, 50)), name="exp",
                                arity=1))
    est = SymbolicRegressor(population_size=1000, generations=20, function_set=fs,
                            random_state=seed, n_jobs=1)
    t0 = time.perf_counter()
    est.fit(Xtr, ytr)
    wall = time.perf_counter() - t0
    with np.errstate(all="ignore"):
        pred = est.predict(Xte)
    return {"wall": wall, "pred": [float(v) for v in pred], "model": str(est._program),
            "syntax": "gplearn", "length": int(est._program.length_)}


def job(problem, seed, noise, engines, exp, variants=None):
    """One (problem, seed, noise): every engine asked for, in a fixed order (pyoperon before
    normfit-fast, whose budget is half pyoperon's wall time)."""
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    data = make_data(problem, seed, noise)
    yte = data[3]
    out = []
    budget_w = None
    variants = variants or {}
    for engine in ENGINES + sorted(variants):
        if engine not in engines:
            continue
        if engine in variants:
            # {half}: half of pyoperon's wall time in this job (as normfit-fast's budget).
            half = repr(max(budget_w / 2, 0.01)) if budget_w is not None else "1"
            flags = variants[engine].replace("{half}", half).split()
            r = run_normfit(flags, data, seed, exp)
            if "--max-time" in flags:
                r["max_time"] = float(flags[flags.index("--max-time") + 1])
            pred = r.pop("pred", None)
            r.update({"problem": problem["name"], "split": problem["split"], "seed": seed,
                      "noise": noise, "engine": engine,
                      "test_r2": r2(yte, pred) if pred is not None else -math.inf})
            out.append(r)
            continue
        if engine == "pyoperon":
            r = run_pyoperon(data, seed, False, exp)
            budget_w = r["wall"]
        elif engine == "pyoperon-10":
            r = run_pyoperon(data, seed, False, exp, 10)
        elif engine == "pyoperon-lm":
            r = run_pyoperon(data, seed, True, exp)
        elif engine == "pyoperon-lm-5":
            r = run_pyoperon(data, seed, True, exp, 5)
        elif engine == "gplearn":
            r = run_gplearn(data, seed, exp)
        elif engine in ("normfit-fast", "normfit-fast-quarter"):
            if budget_w is None:
                r = {"error": "normfit-fast needs the pyoperon engine (its budget is W/2)"}
            else:
                max_time = max(budget_w / (2 if engine == "normfit-fast" else 4), 0.01)
                r = run_normfit(["--preset", "fast", "--max-time", repr(max_time)], data, seed,
                                exp)
                r["max_time"] = max_time
        elif engine in ("normfit-accurate", "normfit-accurate-5"):
            t = 10.0 if engine == "normfit-accurate" else 5.0
            r = run_normfit(["--preset", "accurate", "--max-time", repr(t)], data, seed, exp)
            r["max_time"] = t
        else:
            r = run_normfit(["--population-size", "1000", "--generations", "20"], data, seed,
                            exp)
        pred = r.pop("pred", None)
        r.update({"problem": problem["name"], "split": problem["split"], "seed": seed,
                  "noise": noise, "engine": engine,
                  "test_r2": r2(yte, pred) if pred is not None else -math.inf})
        out.append(r)
    return out


# --------------------------------------------------------------------------- symbolic recovery

def to_sympy(model, syntax, names):
    import sympy as sp
    syms = [sp.Symbol(nm) for nm in names]
    if syntax == "infix":
        loc = {f"X{i + 1}": s for i, s in enumerate(syms)}
        loc.update({"sqrt": sp.sqrt, "log": sp.log, "sin": sp.sin, "cos": sp.cos, "exp": sp.exp})
        return sp.sympify(model.replace("^", "**"), locals=loc)
    # gplearn's prefix syntax (protected operations as their plain meaning).
    tokens = model.replace("(", " ( ").replace(")", " ) ").replace(",", " ").split()
    pos = 0
    fn = {"add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
          "div": lambda a, b: a / b, "sqrt": lambda a: sp.sqrt(a), "log": lambda a: sp.log(a),
          "sin": sp.sin, "cos": sp.cos, "exp": sp.exp, "neg": lambda a: -a,
          "inv": lambda a: 1 / a, "abs": sp.Abs}

    def parse():
        nonlocal pos
        t = tokens[pos]
        pos += 1
        if t in fn:
            assert tokens[pos] == "("
            pos += 1
            args = []
            while tokens[pos] != ")":
                args.append(parse())
            pos += 1
            return fn[t](*args)
        if t.startswith("x") and t[1:].isdigit():
            return syms[int(t[1:])]
        if t.startswith("X") and t[1:].isdigit():
            return syms[int(t[1:])]
        return sp.Float(t)

    return parse()


def _recovered(model, syntax, problem, queue):
    import sympy as sp
    try:
        m = to_sympy(model, syntax, problem["vars"])
        m = m.xreplace({f: sp.Float(float(f), 3) for f in m.atoms(sp.Float)})
        truth = sp.sympify(problem["formula"], locals=_sympy_locals(problem["vars"]))
        if sp.simplify(m - truth) == 0:
            queue.put(True)
            return
        ratio = sp.simplify(m / truth)
        queue.put(bool(ratio.is_number and ratio != 0))
    except Exception:
        queue.put(False)


def recovered(row, problem, seconds=2.0):
    """Whether the model is the formula up to a constant factor (sympy, in a child process
    that is killed after `seconds`)."""
    import multiprocessing as mp
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    p = ctx.Process(target=_recovered, args=(row["model"], row["syntax"], problem, q))
    p.start()
    p.join(seconds)
    if p.is_alive():
        p.kill()
        p.join()
        return False
    try:
        return bool(q.get(timeout=0.1))
    except Exception:
        return False


# --------------------------------------------------------------------------- summary

def summarize(rows, problems):
    by_name = {p["name"]: p for p in problems}
    groups = {}
    for r in rows:
        key = (r["split"], r["noise"], r["engine"])
        groups.setdefault(key, []).append(r)
    out = []
    for (split, noise, engine), rs in sorted(groups.items()):
        ok = [r for r in rs if "error" not in r]
        solved = sum(1 for r in ok if r["test_r2"] > SOLVED)
        budget = [r["wall"] / r["max_time"] for r in ok if r.get("max_time")]
        rec = [r for r in ok if r.get("recovered")]
        out.append({
            "split": split, "noise": noise, "engine": engine,
            "family": FAMILY.get(engine, engine), "runs": len(rs),
            "errors": len(rs) - len(ok), "solved": solved,
            "solution_rate": solved / len(rs) if rs else 0.0,
            "median_test_r2": float(np.median([r["test_r2"] for r in ok])) if ok else None,
            "median_wall": float(np.median([r["wall"] for r in ok])) if ok else None,
            "median_length": float(np.median([r["length"] for r in ok])) if ok else None,
            "recovered": len(rec),
            "max_wall_over_budget": max(budget) if budget else None,
            "budget_violations": sum(1 for r in ok if r.get("max_time") and
                                     r["wall"] > max(1.05 * r["max_time"], r["max_time"] + 0.05)),
            "problems": sorted({r["problem"] for r in rs}),
        })
    per_problem = {}
    for r in rows:
        k = (r["split"], r["noise"], r["problem"], r["engine"])
        per_problem.setdefault(k, []).append(r["test_r2"])
    return out, per_problem, by_name


def markdown(summary, per_problem, args):
    lines = ["# normfit on the Feynman problems (`scripts/srbench.py`)", "",
             f"Problems: {args.problems} ({'with exp' if args.exp else 'add, sub, mul, div, sqrt, sin, cos, log'}); "
             f"seeds 0-{args.seeds - 1}; one thread per engine, side by side on Dask workers; solved: "
             f"test R^2 > {SOLVED}. Noise: 1% of the target's RMS on the training target.", "",
             "| split | noise | engine | runs | solved | rate | median test R^2 | median wall (s) | "
             "median length | recovered | wall / budget (max) | over budget |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for g in summary:
        fmt = lambda v, f: "-" if v is None else format(v, f)
        lines.append(
            f"| {g['split']} | {g['noise']:g} | {g['engine']} | {g['runs']} | {g['solved']} | "
            f"{100 * g['solution_rate']:.0f}% | {fmt(g['median_test_r2'], '.5f')} | "
            f"{fmt(g['median_wall'], '.2f')} | {fmt(g['median_length'], '.0f')} | "
            f"{g['recovered']} | {fmt(g['max_wall_over_budget'], '.3f')} | "
            f"{g['budget_violations']} |")
    lines.append("")
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- main

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "),
                                 epilog="The module docstring defines every engine.")
    ap.add_argument("--problems", default="held-out", choices=["held-out", "tuning", "all"],
                    help="which half of the Feynman problems (default: held-out, the reported one)")
    ap.add_argument("--seeds", type=int, default=3, help="seeds per problem and engine")
    ap.add_argument("--noise", type=int, default=10,
                    help="how many of the problems also run with 1%% noise (the first N)")
    ap.add_argument("--engines", default=",".join(ENGINES), help="engines, comma-separated")
    ap.add_argument("--gplearn-seeds", type=int, default=1, help="seeds for gplearn (the slowest)")
    ap.add_argument("--workers", type=int, default=2, help="local single-threaded Dask workers")
    ap.add_argument("--scheduler", default=None,
                    help="a Dask scheduler's address instead of a local cluster")
    ap.add_argument("--out-dir", default=os.path.join(ROOT, "target", "srbench"),
                    help="results.jsonl, srbench.json and srbench.md (default: target/srbench; "
                         "fits/measurements/srbench refreshes the committed table)")
    ap.add_argument("--exp", action="store_true", help="add exp to every engine's functions")
    ap.add_argument("--limit", type=int, default=None, help="only the first N problems")
    ap.add_argument("--only", default=None, help="only these problems (comma-separated names)")
    ap.add_argument("--summary-only", action="store_true")
    ap.add_argument("--variant", action="append", default=[],
                    help="NAME=FLAGS: an extra normfit engine with these fit flags (for "
                         "developing settings on the tuning problems)")
    args = ap.parse_args()
    variants = dict(v.split("=", 1) for v in args.variant)
    engines = [e for e in args.engines.split(",") if e] + sorted(variants)
    bad = [e for e in engines if e not in ENGINES and e not in variants]
    if bad:
        sys.exit(f"srbench: unknown engines {bad}; known: {ENGINES}")
    problems = [p for p in load_problems(args.exp)
                if args.problems == "all" or p["split"] == args.problems]
    if args.only:
        keep = set(args.only.split(","))
        problems = [p for p in problems if p["name"] in keep]
    if args.limit:
        problems = problems[:args.limit]
    os.makedirs(args.out_dir, exist_ok=True)
    path = os.path.join(args.out_dir, "results.jsonl")
    done = []
    if os.path.exists(path):
        with open(path) as fh:
            done = [json.loads(l) for l in fh if l.strip()]
    have = {(r["problem"], r["seed"], r["noise"], r["engine"]) for r in done}
    todo = []
    for i, p in enumerate(problems):
        for seed in range(args.seeds):
            for noise in ([0.0, 0.01] if i < args.noise else [0.0]):
                es = [e for e in engines
                      if (p["name"], seed, noise, e) not in have
                      and not (e == "gplearn" and (seed >= args.gplearn_seeds or noise))]
                needs_w = ("normfit-fast" in es or "normfit-fast-quarter" in es
                           or any("{half}" in variants.get(e, "") for e in es))
                if needs_w and "pyoperon" not in es:
                    es.append("pyoperon")  # fast's budget is measured in the same job
                if es:
                    todo.append((p, seed, noise, es))
    print(f"srbench: {len(problems)} problems, {len(todo)} jobs to run "
          f"({len(done)} results already in {path})", file=sys.stderr, flush=True)
    if todo and not args.summary_only:
        from dask.distributed import Client, LocalCluster, as_completed
        if args.scheduler:
            client = Client(args.scheduler)
        else:
            cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
        futures = [client.submit(job, p, s, n, es, args.exp, variants, pure=False)
                   for p, s, n, es in todo]
        t0 = time.time()
        with open(path, "a") as fh:
            for k, fut in enumerate(as_completed(futures), 1):
                for r in fut.result():
                    key = (r["problem"], r["seed"], r["noise"], r["engine"])
                    if key in have:
                        continue
                    have.add(key)
                    fh.write(json.dumps(r) + "\n")
                    done.append(r)
                fh.flush()
                el = time.time() - t0
                print(f"srbench: {k}/{len(futures)} jobs, {el:.0f} s, about "
                      f"{el / k * (len(futures) - k):.0f} s left", file=sys.stderr, flush=True)
        client.close()
    names = {p["name"] for p in problems}
    rows = [r for r in done if r["problem"] in names and r["seed"] < args.seeds
            and r["engine"] in engines]
    by_name = {p["name"]: p for p in problems}
    # Symbolic recovery only where it can hold: a model that is the formula up to a constant
    # factor has test R^2 near 1 (or, scaled, at least a high one); the rest are not recovered.
    todo = [r for r in rows if "error" not in r and "recovered" not in r]
    for r in todo:
        if not r.get("test_r2", 0.0) > 0.99:
            r["recovered"] = False
    todo = [r for r in todo if "recovered" not in r]
    t0 = time.time()
    for i, r in enumerate(todo):
        r["recovered"] = recovered(r, by_name[r["problem"]])
        if (i + 1) % 50 == 0 or i + 1 == len(todo):
            print(f"srbench: symbolic recovery {i + 1}/{len(todo)}, {time.time() - t0:.0f} s",
                  file=sys.stderr, flush=True)
    if todo:
        # The recovery is kept with the results, so that a resumed run or a new summary does
        # not repeat it (rewritten through a temporary file in the same directory).
        fd, tmp = tempfile.mkstemp(dir=args.out_dir, prefix=".results-", suffix=".jsonl")
        with os.fdopen(fd, "w") as fh:
            for r in done:
                fh.write(json.dumps(r) + "\n")
        os.replace(tmp, path)
    summary, per_problem, _ = summarize(rows, problems)
    out = {"problems": args.problems, "seeds": args.seeds, "exp": args.exp,
           "solved_threshold": SOLVED, "summary": summary,
           "runs": [{k: v for k, v in r.items() if k != "model"} | {"model": r.get("model")}
                    for r in rows]}
    write_json(os.path.join(args.out_dir, "srbench.json"), "srbench", out)
    md = markdown(summary, per_problem, args)
    with open(os.path.join(args.out_dir, "srbench.md"), "w") as fh:
        fh.write(md)
    print(md)


if __name__ == "__main__":
    main()
