"""normfit's front against pyoperon's, side by side: error against operations on points no fit
trained on (issue 45).

For a problem (a training CSV, its features and target, and a held-out CSV), each seed runs
`normfit fit --preset front --max-time T --n-jobs 1` and pyoperon 0.6.2's
`SymbolicRegressor(objectives=["r2", "length"], max_length=60, max_time=T,
population_size=1000, optimizer_iterations=10, n_threads=1)` (its other parameters its defaults,
but for its caps on generations and evaluations, raised so that the time is its budget as it is
normfit's; on the DFG neither cap binds at 300 s: it runs about 68 generations in the time) at
the same time (two processes,
one thread each: on the 2-core machine they run side by side, under the same load). Every member
of both fronts is then evaluated on the held-out points, and for each budget of operations the
table gives the smallest largest absolute error among the members within it.

Operations count the program as evaluated, the same way for both: one per function node and one
per weighted variable (normfit's record gives `ops`; for Operon, each function node and each
variable whose weight is not 1), linear scaling's add and multiply included.

Problems by name:
  dfg-A, dfg-B   data/grid_dfg.csv (ggx-dfg, Schlick), six inputs; held out: 200 random points
                 (`normfit grid --family ggx-dfg --random 200 --seed 31 --derived`)
  albedo-E       data/grid_albedo.csv (ggx-albedo), five inputs; held out likewise (seed 31)
  dfgc-A, dfgc-B the split sum under the height-correlated Smith term (Filament's): its default grid
                 (`normfit grid --family ggx-dfg --visibility smith-correlated --derived`, made on
                 the fly), the same six inputs; held out likewise (seed 31). Problems kept for the
                 check: no setting was chosen on them.
or any CSV: --data F --features a,b --target y --test G.

Writes target/compare_front/<problem>.json and .md (the table). Needs
scripts/requirements-compare.txt (pyoperon).

  python3 scripts/compare_front.py --problem dfg-B --time 300 --seeds 1
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from scriptlib import ROOT, normfit_binary  # noqa: E402

BUDGETS = [10, 16, 20, 26, 31, 36]
DFG = "n_dot_v,roughness,alpha,one_minus_mu,one_minus_mu_5,alpha_share"
ALBEDO = "mu,roughness,alpha,one_minus_mu,alpha_share"
# name: (training CSV, or None to make the family's default grid; features; target; family;
# the family's extra grid arguments)
PROBLEMS = {
    "dfg-A": ("data/grid_dfg.csv", DFG, "A", "ggx-dfg", []),
    "dfg-B": ("data/grid_dfg.csv", DFG, "B", "ggx-dfg", []),
    "albedo-E": ("data/grid_albedo.csv", ALBEDO, "E", "ggx-albedo", []),
    "dfgc-A": (None, DFG, "A", "ggx-dfg", ["--visibility", "smith-correlated"]),
    "dfgc-B": (None, DFG, "B", "ggx-dfg", ["--visibility", "smith-correlated"]),
}
HELD_OUT_SEED = 31


def read_csv(path):
    with open(path) as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names, data


def columns(path, features, target):
    names, data = read_csv(path)
    x = np.column_stack([data[:, names.index(f)] for f in features])
    return x, data[:, names.index(target)]


# gplearn's functions as normfit evaluates them (protected division and square root).
def _div(a, b):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(b) > 0.001, np.divide(a, b), 1.0)


def _log(a):
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(a) > 0.001, np.log(np.abs(a)), 0.0)


FUNCS = {
    "add": np.add, "sub": np.subtract, "mul": np.multiply, "div": _div,
    "sqrt": lambda a: np.sqrt(np.abs(a)), "log": _log, "neg": np.negative,
    "abs": np.abs, "max": np.maximum, "min": np.minimum,
    "inv": lambda a: _div(1.0, a),
}


def eval_gplearn(program, features, x):
    env = dict(FUNCS)
    env.update({f: x[:, j] for j, f in enumerate(features)})
    with np.errstate(all="ignore"):
        v = eval(program, {"__builtins__": {}}, env)  # noqa: S307 (our own record's program)
    return np.broadcast_to(np.asarray(v, dtype=float), (x.shape[0],))


def run_pyoperon(args):
    """The pyoperon side (run in its own process): its front's held-out predictions and ops."""
    from pyoperon.sklearn import SymbolicRegressor
    features = args.features.split(",")
    x, y = columns(args.data, features, args.target)
    xt, _ = columns(args.test, features, args.target)
    # The settings; the others are pyoperon's defaults, but for its generation and
    # evaluation caps (1000, 10^6), raised so that the time is the budget, as normfit's.
    est = SymbolicRegressor(objectives=["r2", "length"], max_length=60,
                            max_time=int(args.time), population_size=1000,
                            optimizer_iterations=10, n_threads=1,
                            allowed_symbols="add,sub,mul,div,sqrt,constant,variable",
                            generations=10**7, max_evaluations=10**13,
                            random_state=args.seed)
    t0 = time.perf_counter()
    est.fit(x, y)
    wall = time.perf_counter() - t0
    members = []
    for m in est.pareto_front_:
        tree = m["tree"]
        ops = 0
        for n in tree.Nodes:
            if n.IsVariable:
                ops += 1 if n.Value != 1.0 else 0
            elif n.Arity > 0:
                ops += 1
        pred = np.asarray(est.evaluate_model(tree, xt), dtype=float)
        members.append({"ops": ops, "length": int(m["length"]), "model": m["model"],
                        "mse_train": float(m["mean_squared_error"]), "pred": pred.tolist()})
    with open(args.pyoperon_out, "w") as fh:
        json.dump({"members": members, "generations": int(est.stats_["generations"]),
                   "wall_s": wall}, fh)


def best_within(members, err_key):
    """For each budget, the smallest held-out error of a member within it (None: no member)."""
    out = {}
    for b in BUDGETS:
        errs = [m[err_key] for m in members if m["ops"] <= b and np.isfinite(m[err_key])]
        out[b] = min(errs) if errs else None
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--problem", default="dfg-B")
    ap.add_argument("--data")
    ap.add_argument("--features")
    ap.add_argument("--target")
    ap.add_argument("--test")
    ap.add_argument("--time", type=float, default=300.0)
    ap.add_argument("--seeds", type=int, default=1, help="seeds 1..N, one run of each engine")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "compare_front"))
    ap.add_argument("--normfit-args", default="",
                    help="more `normfit fit` flags after the preset's (e.g. a setting tried)")
    ap.add_argument("--pyoperon-worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--seed", type=int, default=1, help=argparse.SUPPRESS)
    ap.add_argument("--pyoperon-out", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.pyoperon_worker:
        run_pyoperon(args)
        return
    if not (args.time > 0 and args.seeds >= 1):
        raise SystemExit("compare_front: --time > 0 and --seeds >= 1")
    os.makedirs(args.out, exist_ok=True)
    exe = normfit_binary()
    if args.data:
        if not (args.features and args.target and args.test):
            raise SystemExit("compare_front: --data needs --features, --target and --test")
        data, feats, target, family, extra = args.data, args.features, args.target, None, []
        name = args.problem
    else:
        if args.problem not in PROBLEMS:
            raise SystemExit(f"compare_front: --problem: one of {', '.join(PROBLEMS)}")
        data, feats, target, family, extra = PROBLEMS[args.problem]
        name = args.problem
    tmp = tempfile.mkdtemp(prefix="compare_front_")
    if family is not None and data is None:
        data = os.path.join(tmp, "train.csv")
        with open(data, "w") as fh:
            subprocess.run([exe, "grid", "--family", family, *extra, "--derived"], stdout=fh,
                           check=True)
    elif family is not None:
        data = os.path.join(ROOT, data)
    test = args.test
    if test is None:
        test = os.path.join(tmp, "held_out.csv")
        with open(test, "w") as fh:
            subprocess.run([exe, "grid", "--family", family, *extra, "--random", "200",
                            "--seed", str(HELD_OUT_SEED), "--derived"], stdout=fh, check=True)
    features = feats.split(",")
    xt, yt = columns(test, features, target)
    rows = []
    for seed in range(1, args.seeds + 1):
        rec = os.path.join(tmp, f"normfit_{seed}.json")
        pyo = os.path.join(tmp, f"pyoperon_{seed}.json")
        print(f"seed {seed}: normfit and pyoperon, {args.time:g} s each, side by side",
              file=sys.stderr)
        nf = subprocess.Popen([exe, "fit", "--data", data, "--features", feats, "--target",
                               target, "--preset", "front", "--function-set",
                               "add,sub,mul,div,sqrt", "--max-time", repr(args.time),
                               "--n-jobs", "1", "--random-state", str(seed), "--out", rec,
                               *shlex.split(args.normfit_args)],
                              stdout=subprocess.DEVNULL,
                              stderr=open(os.path.join(tmp, f"normfit_{seed}.log"), "w"))
        po = subprocess.Popen([sys.executable, __file__, "--pyoperon-worker", "--data", data,
                               "--features", feats, "--target", target, "--test", test,
                               "--time", repr(args.time), "--seed", str(seed),
                               "--pyoperon-out", pyo])
        if nf.wait() != 0 or po.wait() != 0:
            raise SystemExit(f"compare_front: a run failed (normfit {nf.returncode}, "
                             f"pyoperon {po.returncode})")
        with open(rec) as fh:
            record = json.load(fh)
        normfit = []
        for m in record["front"]:
            pred = eval_gplearn(m["program"], record["features"], xt)
            normfit.append({"ops": m["ops"], "length": m["length"], "program": m["program"],
                            "max_err": float(np.max(np.abs(pred - yt)))})
        with open(pyo) as fh:
            p = json.load(fh)
        operon = []
        for m in p["members"]:
            pred = np.asarray(m.pop("pred"))
            m["max_err"] = float(np.max(np.abs(pred - yt)))
            operon.append(m)
        rows.append({"seed": seed, "normfit": best_within(normfit, "max_err"),
                     "pyoperon": best_within(operon, "max_err"),
                     "normfit_front": normfit, "pyoperon_front": operon,
                     "normfit_generations": record["generations_run"],
                     "normfit_wall_s": record["wall_s"],
                     "pyoperon_generations": p["generations"], "pyoperon_wall_s": p["wall_s"]})
    fmt = lambda v: "-" if v is None else f"{v:.3g}"  # noqa: E731
    med = lambda vals: None if any(v is None for v in vals) else float(np.median(vals))  # noqa: E731
    lines = [f"# normfit's front against pyoperon's: {name}", "",
             f"{args.time:g} s each, one thread each, side by side, seeds 1..{args.seeds}; "
             f"largest absolute error on {len(yt)} held-out points ({os.path.basename(test)}), "
             "smallest among the front members within the budget (median over seeds).", "",
             "| at most | normfit | pyoperon | ratio (pyoperon / normfit) |", "|---|---|---|---|"]
    summary = {}
    for b in BUDGETS:
        n = med([r["normfit"][b] for r in rows])
        o = med([r["pyoperon"][b] for r in rows])
        summary[b] = {"normfit": n, "pyoperon": o}
        ratio = "-" if n is None or o is None or n == 0 else f"{o / n:.2f}"
        lines.append(f"| {b} ops | {fmt(n)} | {fmt(o)} | {ratio} |")
    out = {"problem": name, "time_s": args.time, "seeds": args.seeds, "held_out": len(yt),
           "budgets": BUDGETS, "summary": summary, "runs": rows}
    base = os.path.join(args.out, name)
    with open(base + ".json", "w") as fh:
        json.dump(out, fh, indent=1)
    with open(base + ".md", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
