"""Functions made in Python belong to the estimator that uses them (as in gplearn): two of one
name never answer for each other, and what a callable raises reaches the caller."""
import pickle

import numpy as np
import pytest

from normfit import SymbolicRegressor, make_function
from normfit._estimator import _Program

SMALL = dict(population_size=60, generations=3, random_state=0)


def data(n=80, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.uniform(0.5, 2.0, size=(n, 2))
    return X, X[:, 0] * 3.0 + X[:, 1]


def scaled(c):
    def f(x):
        return c * x
    return f


def test_two_same_named_functions_in_two_estimators_each_predict_with_their_own():
    X, y = data()
    first = make_function(function=scaled(2.0), name="scale", arity=1)
    second = make_function(function=scaled(-7.0), name="scale", arity=1)
    a = SymbolicRegressor(function_set=("add", "mul", first), **SMALL).fit(X, y)
    pa, sa = a.predict(X), a.score(X, y)
    # The program text is the same whatever the body is: compare the bodies' own predictions.
    text = "scale(X0)"
    pa_prog = _Program(text, text, 2, 1, 0.0, 0.0, None, 2, functions={"scale": first})
    np.testing.assert_array_equal(pa_prog.execute(X), 2.0 * X[:, 0])
    b = SymbolicRegressor(function_set=("add", "mul", second), **SMALL).fit(X, y)
    # Fitting the second estimator leaves the first one's predictions and score as they were.
    np.testing.assert_array_equal(a.predict(X), pa)
    assert a.score(X, y) == sa
    np.testing.assert_array_equal(pa_prog.execute(X), 2.0 * X[:, 0])
    pb_prog = _Program(text, text, 2, 1, 0.0, 0.0, None, 2,
                                   functions={"scale": second})
    np.testing.assert_array_equal(pb_prog.execute(X), -7.0 * X[:, 0])
    # Each one's nodes are its own function objects.
    prog = _Program(text, text, 2, 1, 0.0, 0.0, None, 2, functions={"scale": first})
    assert prog.program[0] is first


def test_a_pickled_estimator_keeps_its_own_function_after_another_of_that_name():
    X, y = data()
    mine = make_function(function=np.sin, name="wave", arity=1)
    est = SymbolicRegressor(function_set=("add", "mul", mine), **SMALL).fit(X, y)
    before = est.predict(X)
    blob = pickle.dumps(est)
    make_function(function=np.cos, name="wave", arity=1)._engine_id()
    back = pickle.loads(blob)
    np.testing.assert_array_equal(back.predict(X), before)


def test_one_function_set_with_two_functions_of_one_name_is_refused():
    X, y = data()
    f = make_function(function=scaled(2.0), name="twice", arity=1)
    g = make_function(function=scaled(3.0), name="twice", arity=1)
    with pytest.raises(ValueError, match="two functions named 'twice'"):
        SymbolicRegressor(function_set=("add", f, g), **SMALL).fit(X, y)


class Boom(RuntimeError):
    pass


def test_a_callable_that_raises_makes_fit_raise_its_exception():
    X, y = data()
    state = {"armed": False}

    def fragile(x):
        if state["armed"]:  # after make_function's own checks
            raise Boom("the user's function failed")
        return x

    f = make_function(function=fragile, name="fragile", arity=1)
    state["armed"] = True
    est = SymbolicRegressor(function_set=("add", "mul", f), **SMALL)
    with pytest.raises(Boom, match="the user's function failed"):
        est.fit(X, y)
    assert not hasattr(est, "_program")


def test_system_exit_raised_by_a_callable_reaches_the_caller():
    X, y = data()
    state = {"armed": False}

    def leave(x):
        if state["armed"]:
            raise SystemExit(3)
        return x

    f = make_function(function=leave, name="leave", arity=1)
    state["armed"] = True
    with pytest.raises(SystemExit):
        SymbolicRegressor(function_set=("add", f), **SMALL).fit(X, y)


def test_keyboard_interrupt_raised_by_a_callable_reaches_the_caller_and_keeps_no_program():
    X, y = data()
    state = {"armed": False}

    def stop(x):
        if state["armed"]:
            raise KeyboardInterrupt
        return x

    f = make_function(function=stop, name="stop", arity=1)
    state["armed"] = True
    est = SymbolicRegressor(function_set=("add", f), **SMALL)
    with pytest.raises(KeyboardInterrupt):
        est.fit(X, y)
    assert not hasattr(est, "_program")


def test_a_result_of_the_wrong_shape_is_an_error_naming_the_function():
    X, y = data()

    def short(x):
        return x[:10] if len(x) != 10 else x  # passes make_function's 10-row check only

    f = make_function(function=short, name="short", arity=1)
    with pytest.raises(ValueError, match=r"function short: returned an array of shape \[10\]"):
        SymbolicRegressor(function_set=("add", "mul", f), **SMALL).fit(X, y)


def test_predict_raises_what_the_callable_raises():
    X, y = data()
    state = {"fail": False}

    def switch(x):
        if state["fail"]:
            raise Boom("now it fails")
        return x

    f = make_function(function=switch, name="switch", arity=1)
    text = "switch(X0)"
    prog = _Program(text, text, 2, 1, 0.0, 0.0, None, 2, functions={"switch": f})
    np.testing.assert_array_equal(prog.execute(X), X[:, 0])
    state["fail"] = True
    with pytest.raises(Boom):
        prog.execute(X)
    state["fail"] = False
    np.testing.assert_array_equal(prog.execute(X), X[:, 0])


def test_a_target_whose_variance_overflows_is_refused_as_the_cli_refuses_it():
    X, y = data()
    with pytest.raises(ValueError, match=r"column 'y'.*variance is finite"):
        SymbolicRegressor(**SMALL).fit(X, y * 1e200)
