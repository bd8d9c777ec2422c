#!/usr/bin/env python3
"""Two builds of normfit side by side on the home task's time-limited runs, with more seeds.

The home task is scripts/compare_engines.py's (coef * s from k, a2, s on data/train_full.csv,
validated on data/validation.csv: median validation max energy error). Its table takes medians
over seeds 0-2; a time-limited run's result depends on how many generations fit in the budget,
so a three-seed median of one row can move by an order of magnitude between two runs of the
same build. This script runs chosen rows of that sweep for two binaries (an older build, e.g.
the commit a figure was measured on, and the current one) with the same seeds, alternating the
two builds seed by seed so that both see the same machine load, and reports each row's median
and quartiles per build.

A row is ENGINE:THREADS:BUDGET[:POPULATION] with ENGINE normfit-fast or normfit-accurate (the
flags of compare_engines.py); without POPULATION the preset chooses (the old build: 1000, the
population it ran with). Results go to --out (JSON lines, one per run; a rerun skips the runs
already there) and --out with .md (the table).

Usage: python3 scripts/compare_builds.py --old OLD_BINARY [--new target/release/normfit]
  [--old-label TEXT] [--new-label TEXT] [--seeds 8] [--rows normfit-accurate:2:3,...] [--out fits/measurements/compare_builds.jsonl]
"""
import argparse
import json
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import compare_engines as ce  # noqa: E402

ROOT = ce.ROOT
# The rows of fits/measurements/compare_builds.md.
DEFAULT_ROWS = ("normfit-fast:1:0.05:500,normfit-fast:1:0.2:500,normfit-fast:2:0.2:500,"
                "normfit-accurate:1:1.5,normfit-accurate:1:5,normfit-accurate:1:10,"
                "normfit-accurate:2:3,normfit-accurate:2:7,normfit-accurate:2:14,"
                "normfit-accurate:2:27")


def parse_rows(text):
    rows = []
    for part in text.split(","):
        f = part.split(":")
        if len(f) not in (3, 4) or f[0] not in ce.NORMFIT:
            raise ValueError(f"'{part}' is not ENGINE:THREADS:BUDGET[:POPULATION] with ENGINE "
                             f"one of {', '.join(ce.NORMFIT)}")
        try:
            threads, budget = int(f[1]), float(f[2])
            pop = int(f[3]) if len(f) == 4 else None
        except ValueError:
            raise ValueError(f"'{part}': THREADS and POPULATION integers, BUDGET seconds")
        if not (1 <= threads <= 256 and 0 < budget <= 3600 and (pop is None or 1 <= pop <= 10**7)):
            raise ValueError(f"'{part}': THREADS in [1, 256], BUDGET in (0, 3600] s, "
                             "POPULATION in [1, 10^7]")
        rows.append((f[0], threads, budget, pop))
    return rows


def key(r):
    return (r["engine"], r["threads"], float(r["max_time"]), r["seed"], r["which"])


def markdown(runs, rows, seeds, old, new):
    lines = ["# Two builds on the home task's time-limited runs", "",
             f"Old build: {old}; new build: {new}. Seeds 0 to runs - 1 (at least {seeds}), "
             "the two builds alternating seed by seed; median validation max energy error "
             "(quartiles), scripts/compare_engines.py's task and flags.", "",
             "| engine | threads | --max-time | build | population | runs | median | q25 | q75 | "
             "median generations | median wall (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for engine, threads, budget, _ in rows:
        for which in ("old", "new"):
            rs = [r for r in runs if (r["engine"], r["threads"], float(r["max_time"]),
                                      r["which"]) == (engine, threads, budget, which)]
            if not rs:
                continue
            e = np.array([r["err"] for r in rs])
            pops = sorted({r["pop"] for r in rs})
            lines.append(
                f"| {engine} | {threads} | {budget:g} | {which} | "
                f"{'/'.join(str(p) for p in pops)} | {len(rs)} | {np.median(e):.3g} | "
                f"{np.quantile(e, 0.25):.3g} | {np.quantile(e, 0.75):.3g} | "
                f"{np.median([r['gens'] for r in rs]):.0f} | "
                f"{np.median([r['wall'] for r in rs]):.2f} |")
    return "\n".join(lines) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old", required=True, help="the older build's normfit binary")
    ap.add_argument("--new", default=os.path.join(ROOT, "target", "release", "normfit"))
    ap.add_argument("--old-label", default=None, help="how the table names the old build "
                    "(e.g. its commit)")
    ap.add_argument("--new-label", default=None, help="how the table names the new build")
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--rows", default=DEFAULT_ROWS)
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "compare_builds", "compare_builds.jsonl"),
                    help="the runs, appended (fits/measurements/compare_builds.jsonl refreshes the committed log)")
    a = ap.parse_args()
    if a.seeds < 1 or a.seeds > 1000:
        ap.error("--seeds: an integer in [1, 1000]")
    try:
        rows = parse_rows(a.rows)
    except ValueError as e:
        ap.error(f"--rows: {e}")
    for name, b in (("--old", a.old), ("--new", a.new)):
        if not (os.path.isfile(b) and os.access(b, os.X_OK)):
            ap.error(f"{name}: '{b}' is not an executable normfit binary")
    done = []
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    if os.path.exists(a.out):
        with open(a.out) as f:
            done = [json.loads(line) for line in f if line.strip()]
    have = {key(r) for r in done}
    Xtr, ttr, _, _ = ce.read(os.path.join(ROOT, "data", "train_full.csv"))
    Xva, tva, cva, a2va = ce.read(os.path.join(ROOT, "data", "validation.csv"))
    with tempfile.TemporaryDirectory() as tmp:
        train_csv = os.path.join(tmp, "train.csv")
        val_csv = os.path.join(tmp, "val.csv")
        ce.write_task(train_csv, Xtr, ttr)
        ce.write_task(val_csv, Xva, tva)
        with open(a.out, "a") as out:
            for engine, threads, budget, pop in rows:
                for seed in range(a.seeds):
                    for which, binary in (("old", a.old), ("new", a.new)):
                        if (engine, threads, budget, seed, which) in have:
                            continue
                        r = ce.Runner(binary, tmp, Xtr, ttr, Xva, train_csv, val_csv)
                        r.extra = []
                        p = pop if (pop is not None or which == "new") else 1000
                        wall, tp, _, length, gens, popu = r.run(engine, threads, p, ce.BIG,
                                                                budget, seed)
                        _, err = ce.scores(tp, cva, a2va)
                        rec = {"which": which, "engine": engine, "threads": threads,
                               "max_time": budget, "seed": seed, "wall": wall, "err": err,
                               "gens": gens, "pop": popu, "length": length}
                        out.write(json.dumps(rec) + "\n")
                        out.flush()
                        done.append(rec)
                        print(f"{which} {engine} {threads} thr {budget:g} s seed {seed}: "
                              f"{err:.3g} in {wall:.2f} s", file=sys.stderr)
    md = markdown(done, rows, a.seeds, a.old_label or a.old, a.new_label or a.new)
    with open(os.path.splitext(a.out)[0] + ".md", "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
