"""The rest of gplearn's surface: presets, make_function, make_fitness, _programs,
_program.program, parents, get_subtree, export_graphviz; checked against gplearn where it has
the same thing."""
import numpy as np
import pytest
from sklearn.base import clone

import normfit
from normfit import SymbolicRegressor, make_fitness, make_function

SMALL = dict(population_size=200, generations=6, random_state=0)


def data(n=200, seed=0):
    rng = np.random.RandomState(seed)
    X = rng.uniform(1, 2, (n, 2))
    return X, X[:, 0] ** 2 + X[:, 1]


def test_a_preset_is_a_keyword_that_explicit_keywords_override():
    X, y = data()
    est = SymbolicRegressor(preset="fast", random_state=0, generations=5).fit(X, y)
    assert est.get_params()["preset"] == "fast"
    c = clone(est)
    assert c.get_params() == est.get_params()
    s = est._settings(2)
    # fast's settings where the keywords are at their defaults; the explicit ones win.
    assert s["linear_scaling"] is True and s["max_length"] == 40 and s["generations"] == 5
    s = SymbolicRegressor(preset="accurate", max_length=25)._settings(2)
    assert s["max_length"] == 25 and s["optimize_constants"] is not None
    # Under a short budget, accurate's smaller population; an explicit one wins.
    assert s["population_size"] == 1000
    assert SymbolicRegressor(preset="accurate", max_time=2)._settings(2)["population_size"] == 400
    assert SymbolicRegressor(preset="accurate", max_time=2, population_size=300)._settings(2)[
        "population_size"] == 300
    # With max_time and no explicit generations a preset searches until the time is spent.
    s = SymbolicRegressor(preset="fast", max_time=0.5)._settings(2)
    assert s["generations"] == 10_000_000
    est = SymbolicRegressor(preset="fast", max_time=0.3, random_state=0).fit(X, y)
    assert est.score(X, y) > 0.99
    with pytest.raises(ValueError, match="preset"):
        SymbolicRegressor(preset="quick").fit(X, y)
    est.set_params(preset=None)
    assert est._settings(2)["linear_scaling"] is False


def test_make_function_adds_a_python_callable_and_checks_it_as_gplearn_does():
    X, y = data()
    cube = make_function(function=lambda x: x ** 3, name="cube", arity=1)
    est = SymbolicRegressor(function_set=("add", "mul", cube), **SMALL).fit(X, y)
    assert est.score(X, y) > 0.5
    assert all(f.name in ("add", "mul", "cube") for f in est._program.program
               if hasattr(f, "arity"))
    # Programs over it evaluate: a program that uses it predicts as numpy does.
    text = "cube(X0)"
    p = normfit._estimator._Program(text, text, 2, 1, 0.0, 0.0, None, 2, functions={"cube": cube})
    np.testing.assert_allclose(p.execute(X), X[:, 0] ** 3)
    with pytest.raises(ValueError, match="arity 2 does not match"):
        make_function(function=lambda x: x, name="f", arity=2)
    with pytest.raises(ValueError, match="closure against zeros"):
        make_function(function=lambda x: 1 / x, name="f", arity=1)
    with pytest.raises(ValueError, match="does not return a numpy array"):
        make_function(function=lambda x: 1.0, name="f", arity=1)
    with pytest.raises(ValueError, match="save"):
        est.save("/tmp/normfit-custom.json")


def test_a_function_named_exp_is_accepted_as_gplearn_accepts_it():
    # gplearn has no exp of its own, so scripts often make one; normfit's opt-in exp must not
    # refuse the name, and the program must run the script's callable.
    X, y = data()
    calls = []
    def protected_exp(x):
        calls.append(1)
        with np.errstate(over="ignore"):
            return np.where(x < 100, np.exp(np.minimum(x, 100)), 0.0)
    exp = make_function(function=protected_exp, name="exp", arity=1)
    est = SymbolicRegressor(function_set=("add", "mul", exp), **SMALL).fit(X, y)
    assert np.all(np.isfinite(est.predict(X)))
    assert calls
    # gplearn's own names stay refused (a program prints and parses by name).
    with pytest.raises(ValueError, match="name"):
        SymbolicRegressor(function_set=(make_function(function=lambda x, z: x + z, name="add",
                                                      arity=2),), **SMALL).fit(X, y)


def test_make_fitness_is_a_metric_and_its_direction_counts():
    X, y = data()
    neg_mse = make_fitness(function=lambda y, p, w: -np.average((y - p) ** 2, weights=w),
                           greater_is_better=True)
    est = SymbolicRegressor(metric=neg_mse, **SMALL).fit(X, y)
    assert est._program.raw_fitness_ <= 0 and est.score(X, y) > 0.5
    # The best program is the one a plain mse search scores best (same streams, same ranking).
    ref = SymbolicRegressor(metric="mse", **SMALL).fit(X, y)
    assert str(est._program) == str(ref._program)
    with pytest.raises(ValueError, match="3 arguments"):
        make_fitness(function=lambda y, p: 0.0, greater_is_better=False)
    with pytest.raises(ValueError, match="must return a numeric"):
        make_fitness(function=lambda y, p, w: "x", greater_is_better=False)


def test_programs_parents_and_subtrees_as_gplearn_has_them():
    X, y = data()
    est = SymbolicRegressor(**SMALL).fit(X, y)
    assert len(est._programs) == 6 and est._programs[0] is None
    last = est._programs[-1]
    assert len(last) == 200
    assert any(str(p) == str(est._program) for p in last)
    methods = {p.parents["method"] for p in last}
    assert "Crossover" in methods and methods <= {"Crossover", "Subtree Mutation",
                                                  "Hoist Mutation", "Point Mutation",
                                                  "Reproduction"}
    cross = next(p for p in last if p.parents["method"] == "Crossover")
    assert {"parent_idx", "parent_nodes", "donor_idx", "donor_nodes"} <= set(cross.parents)
    prog = est._program.program
    assert all(isinstance(n, (int, float)) or hasattr(n, "arity") for n in prog)
    start, end = est._program.get_subtree(np.random.RandomState(3))
    assert 0 <= start < end <= len(prog)


def test_export_graphviz_matches_gplearns():
    from gplearn._program import _Program as GProgram
    from gplearn.functions import _function_map
    X, y = data()
    est = SymbolicRegressor(**SMALL).fit(X, y)
    ours = est._program
    nodes = [(_function_map[n.name] if hasattr(n, "arity") else n) for n in ours.program]
    theirs = GProgram(function_set=[_function_map[f] for f in ("add", "sub", "mul", "div")],
                      arities={2: [_function_map[f] for f in ("add", "sub", "mul", "div")]},
                      init_depth=(2, 6), init_method="half and half", n_features=2,
                      const_range=(-1, 1), metric=None, p_point_replace=0.05,
                      parsimony_coefficient=0.001, random_state=np.random.RandomState(0),
                      program=nodes)
    assert ours.export_graphviz() == theirs.export_graphviz()
    assert ours.export_graphviz(fade_nodes=[0]) == theirs.export_graphviz(fade_nodes=[0])
    rs = [np.random.RandomState(5), np.random.RandomState(5)]
    assert ours.get_subtree(rs[0]) == theirs.get_subtree(rs[1])
