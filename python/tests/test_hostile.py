"""Hostile input to the Python package: every bad parameter gets a ValueError that
names it and what it takes; feature names are checked as the CLI checks a CSV header; what
``save`` writes, the CLI takes (or ``save`` says at once what it will not serve). (Ctrl-C is
in test_estimator.py.)"""
import os
import subprocess
import warnings

import numpy as np
import pytest

from conftest import ROOT, binary
from normfit import SymbolicRegressor

SMALL = dict(population_size=50, generations=2, random_state=0)


def data(n=60, seed=0):
    rng = np.random.RandomState(seed)
    X = np.column_stack([rng.uniform(5, 50, n), rng.uniform(1, 4, n), rng.uniform(0.2, 0.8, n)])
    return X, X[:, 0] / (X[:, 1] + X[:, 2])


@pytest.mark.parametrize("name, value, takes", [
    ("const_range", (float("nan"), 1.0), "finite"),
    ("const_range", (-1e308, 1e308), "difference is finite"),
    ("population_size", -5, "whole number"),
    ("population_size", 2.5, "whole number"),
    ("generations", "many", "whole number"),
    ("polish", True, "dict"),
    ("warm_start", "yes", "True or False"),
    ("max_time", float("inf"), "finite"),
    ("stopping_criteria", float("nan"), "finite"),
    ("tournament_size", 0, "1"),
    ("max_samples", 2.0, "max_samples"),
    ("p_crossover", "0.9", "number"),
    ("init_depth", (2, "x"), "init_depth"),
    ("linear_scaling", 1, "True or False"),
])
def test_a_bad_parameter_is_named_with_what_it_takes(name, value, takes):
    X, y = data()
    with pytest.raises(ValueError) as e:
        SymbolicRegressor(**{**SMALL, name: value}).fit(X, y)
    msg = str(e.value)
    assert name in msg, msg
    assert takes in msg, msg
    # One line, never serde's position in the engine's JSON.
    assert "line 1 column" not in msg and "\n" not in msg


def test_a_metric_of_the_wrong_type_gets_gplearns_words():
    X, y = data()
    with pytest.raises(ValueError, match="Unsupported metric"):
        SymbolicRegressor(**SMALL, metric=object()).fit(X, y)


@pytest.mark.parametrize("names, why", [
    (["a b", "k", "Q"], "not a word"),
    (["add", "k", "Q"], "function name"),
    (["n", "n", "Q"], "twice"),
    (["", "k", "Q"], "empty"),
    (["1x", "k", "Q"], "digit"),
    (["X1", "X0", "Q"], "X"),
])
def test_feature_names_are_checked_as_the_cli_checks_a_header(names, why):
    X, y = data()
    with pytest.raises(ValueError) as e:
        SymbolicRegressor(**SMALL, feature_names=names).fit(X, y)
    assert "feature_names" in str(e.value) and why in str(e.value), str(e.value)


def cli(*args):
    return subprocess.run([binary(), *args], cwd=ROOT, capture_output=True, text=True)


def test_what_save_writes_with_the_columns_meaning_every_coefficient_command_takes(tmp_path):
    X, y = data()
    est = SymbolicRegressor(**SMALL).fit(X, y)
    rec = str(tmp_path / "fit.json")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        est.save(rec, target="coef", features=("n", "k", "Q"))
    for args in (["score", "--fit", rec], ["formula", "--fit", rec, "--allow-diff"],
                 ["codegen", "--fits", rec, "--out", str(tmp_path / "c.rs")],
                 ["report", "--fits", rec, "--out", str(tmp_path / "r")]):
        o = cli(*args)
        assert o.returncode == 0, (args, o.stderr)
    # A record of plain columns: save says at once that it serves score and eval-program only.
    plain = str(tmp_path / "plain.json")
    with pytest.warns(UserWarning, match="score"):
        est.save(plain)
    assert cli("score", "--fit", plain).returncode == 0
    with pytest.raises(ValueError, match="features"):
        est.save(plain, features=("n", "k"))


def test_save_refuses_a_record_every_consumer_would_refuse(tmp_path):
    X, y = data()
    X[:, 2] += 1.5  # Q outside (0, 1)
    est = SymbolicRegressor(**SMALL, feature_names=["n", "k", "Q"]).fit(X, y)
    with pytest.raises(ValueError, match=r"domain\.Q.*0 < lo <= hi < 1"):
        est.save(str(tmp_path / "q.json"))
    assert not (tmp_path / "q.json").exists()
