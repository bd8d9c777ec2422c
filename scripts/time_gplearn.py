#!/usr/bin/env python3
"""Times gplearn's SymbolicRegressor on a grid CSV (its first three columns the features, the
fourth the target) and prints the fit's wall seconds: the gplearn half of `normfit bench
--with-gplearn`, run with the referee's venv (`.venv/bin/python scripts/time_gplearn.py ...`)."""
import argparse
import time

import numpy as np
from gplearn.genetic import SymbolicRegressor


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--population", type=int, required=True, help="population_size")
    ap.add_argument("--generations", type=int, required=True, help="generations")
    ap.add_argument("--csv", required=True, help="grid CSV: n,k,Q,coef with a header row")
    a = ap.parse_args()
    d = np.loadtxt(a.csv, delimiter=",", skiprows=1)
    t = time.perf_counter()
    SymbolicRegressor(
        population_size=a.population, generations=a.generations, random_state=0
    ).fit(d[:, :3], d[:, 3])
    print(time.perf_counter() - t)


if __name__ == "__main__":
    main()
