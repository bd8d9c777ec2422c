"""normfit's SymbolicRegressor as a scikit-learn estimator and a drop-in for gplearn's."""
import json
import os
import pickle
import signal
import subprocess
import threading
import time

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.estimator_checks import check_estimator

import normfit
from normfit import SymbolicRegressor

from conftest import ROOT, binary
SMALL = dict(population_size=300, generations=8, random_state=0)


def data(n=200, seed=0):
    rng = np.random.RandomState(seed)
    X = rng.uniform(-1, 1, (n, 3))
    return X, X[:, 0] ** 2 + X[:, 1] - 0.5 * X[:, 2]


def test_scikit_learns_estimator_checks_pass():
    # Every check runs (pandas is in scripts/requirements.txt for the pandas-input checks); the
    # one skipped is check_array_api_input (sklearn skips it unless SCIPY_ARRAY_API is set).
    results = check_estimator(SymbolicRegressor(population_size=200, generations=5,
                                                random_state=0), on_fail=None)
    failed = [(r["check_name"], str(r["exception"])) for r in results
              if r["status"] == "failed"]
    skipped = {r["check_name"] for r in results if r["status"] == "skipped"}
    assert failed == []
    assert skipped <= {"check_array_api_input"}
    assert len(results) > 40


def test_the_parameters_are_gplearns_names_and_defaults():
    from gplearn.genetic import SymbolicRegressor as Gplearn
    ours = SymbolicRegressor().get_params()
    theirs = Gplearn().get_params()
    for name, value in theirs.items():
        assert name in ours, name
        assert ours[name] == value, (name, ours[name], value)
    assert ours["linear_scaling"] is False and ours["optimize_constants"] is None


def test_clone_grid_search_and_a_pipeline():
    X, y = data()
    est = SymbolicRegressor(**SMALL)
    c = clone(est)
    assert c.get_params() == est.get_params() and not hasattr(c, "_program")
    gs = GridSearchCV(SymbolicRegressor(population_size=200, generations=5, random_state=0),
                      {"parsimony_coefficient": [0.001, 0.1]}, cv=3).fit(X, y)
    assert gs.best_params_["parsimony_coefficient"] in (0.001, 0.1)
    scores = gs.cv_results_["mean_test_score"]
    assert scores[0] != scores[1]
    pipe = make_pipeline(StandardScaler(), SymbolicRegressor(**SMALL)).fit(X, y)
    Xs = StandardScaler().fit_transform(X)
    direct = SymbolicRegressor(**SMALL).fit(Xs, y)
    np.testing.assert_array_equal(pipe.predict(X), direct.predict(Xs))
    assert pipe.score(X, y) > 0.5


def test_a_fit_gives_gplearns_attributes_and_pickles():
    X, y = data()
    est = SymbolicRegressor(**SMALL).fit(X, y)
    p = est._program
    assert str(p).startswith(("add(", "sub(", "mul(", "div(")) and p.length_ > 1 and p.depth_ >= 1
    assert p.raw_fitness_ > 0 and p.fitness_ >= p.raw_fitness_ and p.oob_fitness_ is None
    assert est.n_features_in_ == 3
    assert set(est.run_details_) == {"generation", "average_length", "average_fitness",
                                     "best_length", "best_fitness", "best_oob_fitness",
                                     "generation_time"}
    assert est.run_details_["generation"] == list(range(8))
    np.testing.assert_array_equal(p.execute(X), est.predict(X))
    back = pickle.loads(pickle.dumps(est))
    np.testing.assert_array_equal(back.predict(X), est.predict(X))
    assert str(back._program) == str(p) and back.get_params() == est.get_params()


def test_any_thread_count_gives_the_same_predictions():
    X, y = data()
    preds = [SymbolicRegressor(n_jobs=j, **SMALL).fit(X, y).predict(X) for j in (1, 2, 3, 8)]
    for q in preds[1:]:
        np.testing.assert_array_equal(q, preds[0])


@pytest.mark.parametrize("bad, message", [
    (dict(function_set=("add", "foo")), "invalid function name foo found in `function_set`."),
    (dict(function_set=("add", 3)), "invalid type"),
    (dict(function_set=()), "No valid functions found in `function_set`."),
    (dict(metric="r2"), "Unsupported metric: r2"),
    (dict(p_crossover=0.99), "should total to 1.0 or less"),
    (dict(init_method="ramped"), "Valid program initializations methods include"),
    (dict(const_range=2.0), "const_range should be a tuple with length two, or None."),
    (dict(const_range=(1.0, 2.0, 3.0)), "const_range should be a tuple with length two"),
    (dict(init_depth=(2, 3, 4)), "init_depth should be a tuple with length two."),
    (dict(init_depth=(6, 2)), "init_depth should be in increasing numerical order"),
    (dict(feature_names=["a", "b"]), "different length to n_features"),
    (dict(feature_names=["a", "b", 3]), "invalid type"),
    (dict(population_size=0), "population_size"),
    (dict(max_samples=1.5), "max_samples"),
])
def test_each_bad_parameter_of_gplearns_list_is_a_value_error(bad, message):
    X, y = data(50)
    with pytest.raises(ValueError) as e:
        SymbolicRegressor(population_size=50, generations=2, **{**bad}).fit(X, y) \
            if "population_size" not in bad else SymbolicRegressor(generations=2, **bad).fit(X, y)
    assert message in str(e.value)


def test_warm_start_continues_and_refuses_fewer_generations():
    X, y = data()
    est = SymbolicRegressor(population_size=300, generations=4, random_state=0, warm_start=True)
    est.fit(X, y)
    est.set_params(generations=8)
    est.fit(X, y)
    full = SymbolicRegressor(population_size=300, generations=8, random_state=0).fit(X, y)
    assert str(est._program) == str(full._program)
    est.set_params(generations=6)
    with pytest.raises(ValueError, match="must be larger or equal to len"):
        est.fit(X, y)


def test_weights_samples_functions_and_stopping_change_the_run():
    X, y = data()
    base = SymbolicRegressor(**SMALL).fit(X, y)
    w = np.where(X[:, 0] > 0, 10.0, 0.1)
    weighted = SymbolicRegressor(**SMALL).fit(X, y, sample_weight=w)
    assert str(weighted._program) != str(base._program)
    sub = SymbolicRegressor(max_samples=0.6, **SMALL).fit(X, y)
    assert sub._program.oob_fitness_ is not None
    assert all(np.isfinite(sub.run_details_["best_oob_fitness"]))
    assert sub.run_details_["best_fitness"] != base.run_details_["best_fitness"]
    fs = SymbolicRegressor(function_set=("add", "mul", "sin"), **SMALL).fit(X, y)
    assert "sin" in str(fs._program) or "div" not in str(fs._program)
    assert str(fs._program) != str(base._program)
    stop = SymbolicRegressor(population_size=300, generations=50, random_state=0,
                             stopping_criteria=0.3).fit(X, y)
    assert len(stop.run_details_["generation"]) < 50
    assert stop.run_details_["best_fitness"][-1] <= 0.3
    assert all(f > 0.3 for f in stop.run_details_["best_fitness"][:-1])


def test_the_same_seed_gives_the_program_of_normfit_fit(tmp_path):
    X, y = data()
    csv = tmp_path / "d.csv"
    with open(csv, "w") as f:
        f.write("a,b,c,y\n")
        for r, v in zip(X, y):
            f.write(",".join(repr(float(x)) for x in r) + "," + repr(float(v)) + "\n")
    out = tmp_path / "fit.json"
    subprocess.run([binary(), "fit", "--data", str(csv), "--population-size", "300",
                    "--generations", "8", "--random-state", "0", "--verbose", "0",
                    "--out", str(out)], check=True, capture_output=True)
    rec = json.load(open(out))
    est = SymbolicRegressor(feature_names=["a", "b", "c"], **SMALL).fit(X, y)
    assert str(est._program) == rec["program"]
    assert est._program.raw_fitness_ == rec["raw_fitness"]


def test_a_saved_record_serves_the_cli_and_loads_back(tmp_path):
    X, y = normfit.grid("low")
    assert X.shape == (260, 3) and y.shape == (260,)
    est = SymbolicRegressor(population_size=300, generations=10, random_state=1,
                            feature_names=["n", "k", "Q"]).fit(X, y)
    path = tmp_path / "py_low.json"
    est.save(path, target="coef")
    assert (tmp_path / "py_low.data.csv").exists()
    o = subprocess.run([binary(), "score", "--fit", str(path), "--json"], capture_output=True,
                       text=True)
    assert o.returncode == 0, o.stderr
    assert json.loads(o.stdout)["results"][0]["raw_fitness"] == pytest.approx(
        est._program.raw_fitness_, rel=1e-12)
    o = subprocess.run([binary(), "codegen", "--fits", str(path), "--out",
                        str(tmp_path / "n.rs")], capture_output=True, text=True)
    assert o.returncode == 0, o.stderr
    back = normfit.load(path)
    np.testing.assert_array_equal(back.predict(X), est.predict(X))
    assert str(back._program) == str(est._program)


def test_coef_is_vectorized_and_matches_the_cli():
    c = normfit.coef([50.0, 2.0], 5.0, 0.5)
    o = subprocess.run([binary(), "coef", "--n", "50", "--k", "5", "--Q", "0.5", "--json"],
                       capture_output=True, text=True, check=True)
    assert c[0] == json.loads(o.stdout)["coef"]
    assert c.shape == (2,) and c[1] > 0
    with pytest.raises(ValueError, match="Q"):
        normfit.coef(50.0, 5.0, 1.5)


@pytest.mark.parametrize("phase", ["search", "polish"])
def test_ctrl_c_stops_a_fit_promptly_keeps_its_best_and_raises(phase):
    rows = 2000 if phase == "search" else 40000
    X, y = data(rows)
    if phase == "search":
        est = SymbolicRegressor(population_size=2000, generations=5000, random_state=0)
    else:
        # A short search, then a polish of a minute or more: the signal comes during the polish.
        # (On 2000 rows this polish converged in about 3 s, racing the signal: the flake.)
        est = SymbolicRegressor(population_size=200, generations=2, random_state=0,
                                polish=dict(candidates=8, rounds=10000, iterations=100))
    # A Ctrl-C handler of its own, even where the test runner inherited SIGINT ignored (a
    # background job of a non-interactive shell).
    sent = []
    done = threading.Event()
    def on_sigint(signum, frame):
        # A Ctrl-C that lands after the fit returned is dropped (the sender may race its end).
        if not done.is_set():
            raise KeyboardInterrupt
    previous = signal.signal(signal.SIGINT, on_sigint)
    def interrupt():
        # Ctrl-C after 3 s, then again every half second until the fit returns: a machine under
        # load may deliver the first one while the fit is still starting, and a person presses
        # again. The budget below (10 s from the first) holds under load; the polish alone would
        # run for minutes.
        if done.wait(3.0):
            return
        while not done.is_set():
            sent.append(time.monotonic())
            os.kill(os.getpid(), signal.SIGINT)
            done.wait(0.5)
    sender = threading.Thread(target=interrupt, daemon=True)
    sender.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            try:
                est.fit(X, y)
            finally:
                done.set()
        after = time.monotonic() - sent[0]
    finally:
        done.set()
        sender.join()
        signal.signal(signal.SIGINT, previous)
    # Ctrl-C during the polish once ran 32 s more and returned without raising.
    assert after < 10.0, after
    n = len(est.run_details_["generation"])
    assert 0 < n < 5000
    if phase == "polish":
        assert n == 2
    assert est.predict(X).shape == (rows,)


def test_the_check_scripts_package_and_cli_paths_agree(tmp_path):
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "check_gplearn", os.path.join(ROOT, "scripts", "check_gplearn.py"))
    cg = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cg)
    grid = os.path.join(ROOT, "data", "grid_low.csv")
    cli = cg.run_ours(binary(), grid, 200, 6, 3, str(tmp_path))
    pkg = cg.run_ours_package(grid, 200, 6, 3, str(tmp_path))
    assert pkg["program"] == cli["program"]
    for key in ("best_fitness", "length", "avg_length", "avg_fitness", "best_fitness_by_gen"):
        assert pkg[key] == cli[key], key


def test_the_polish_is_a_keyword_and_never_worsens_the_largest_residual():
    X, y = data()
    plain = SymbolicRegressor(linear_scaling=True, metric="mse", **SMALL).fit(X, y)
    polished = SymbolicRegressor(linear_scaling=True, metric="mse",
                                 polish={"candidates": 3}, **SMALL).fit(X, y)
    worst = lambda est: np.max(np.abs(est.predict(X) - y))
    assert worst(polished) <= worst(plain)
    assert str(polished._program) != str(plain._program)
    with pytest.raises(ValueError, match="polish_rounds"):
        SymbolicRegressor(polish={"rounds": 0}, **SMALL).fit(X, y)


def test_the_front_preset_gives_a_table_of_members_by_operations_and_the_chosen_one():
    X, y = data()
    est = SymbolicRegressor(preset="front", population_size=200, generations=10,
                            random_state=1).fit(X, y)
    eq = est.equations_
    rows = eq.to_dict("records") if hasattr(eq, "to_dict") else eq
    assert len(rows) >= 3
    ops = [r["ops"] for r in rows]
    assert ops == sorted(ops) and len(set(ops)) == len(ops)
    res = [r["max_residual"] for r in rows]
    assert all(a > b for a, b in zip(res, res[1:])), res
    assert sum(bool(r["chosen"]) for r in rows) == 1
    chosen = next(r for r in rows if r["chosen"])
    assert str(est._program) == chosen["equation"]
    # The sympy form computes what the program computes (no protected division is near its
    # guard on these points: checked by comparing the values).
    import sympy
    expr = est.sympy()
    f = sympy.lambdify([sympy.Symbol("X%d" % i) for i in range(3)], expr, "numpy")
    np.testing.assert_allclose(np.broadcast_to(f(X[:, 0], X[:, 1], X[:, 2]), y.shape),
                               est.predict(X), rtol=1e-9, atol=1e-12)
    assert isinstance(est.latex(0), str) and est.latex(0)
    with pytest.raises(ValueError, match="index"):
        est.sympy(len(rows))
    # gplearn's mode keeps no front.
    plain = SymbolicRegressor(**SMALL).fit(X, y)
    assert len(plain.equations_) == 0
