"""The estimator: scikit-learn's interface over the Rust engine (``normfit._core``).

Parameters are gplearn 0.4.3's, by name and default; the defaults come from the engine's one
parameter list (``normfit::gp::Params``), except ``n_jobs`` (gplearn's 1) and ``low_memory``
(accepted; the engine keeps only the current generation anyway). The same ``random_state`` gives
gplearn's program, and the same program as ``normfit fit`` on the same data, for any ``n_jobs``.
"""
import inspect
import json
import os

import numpy as np
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils import check_random_state
from sklearn.utils.validation import _check_sample_weight, check_is_fitted, validate_data

from . import _core

_DEFAULTS = json.loads(_core.defaults())
# gplearn's defaults where the Python interface differs from the engine's parameter list.
_DEFAULTS["n_jobs"] = 1
_DEFAULTS["low_memory"] = False
_TUPLES = ("const_range", "init_depth", "function_set")
# gplearn's order of parameters, then normfit's own.
_GPLEARN = ["population_size", "generations", "tournament_size", "stopping_criteria",
            "const_range", "init_depth", "init_method", "function_set", "metric",
            "parsimony_coefficient", "p_crossover", "p_subtree_mutation", "p_hoist_mutation",
            "p_point_mutation", "p_point_replace", "max_samples", "feature_names", "warm_start",
            "low_memory", "n_jobs", "verbose", "random_state"]
_OWN = [k for k in _DEFAULTS if k not in _GPLEARN]


# gplearn's words for a parameter of the wrong shape.
_SHAPE_ERRORS = {
    "const_range": "const_range should be a tuple with length two, or None.",
    "init_depth": "init_depth should be a tuple with length two.",
    "function_set": "invalid type %s found in `function_set`.",
}


def _default(name):
    v = _DEFAULTS[name]
    return tuple(v) if name in _TUPLES and v is not None else v


class _Program:
    """The fitted program, as gplearn's ``_Program`` prints and executes."""

    def __init__(self, text, named, length, depth, raw_fitness, fitness, oob_fitness,
                 n_features):
        self._text, self._named, self._n = text, named, n_features
        self.length_, self.depth_ = length, depth
        self.raw_fitness_, self.fitness_, self.oob_fitness_ = raw_fitness, fitness, oob_fitness

    def __str__(self):
        return self._named

    def __repr__(self):
        return self._named

    def execute(self, X):
        X = np.ascontiguousarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self._n:
            raise ValueError("X must have %d columns" % self._n)
        out = _core.execute(self._text, self._n, memoryview(X.reshape(-1)), X.shape[0])
        return np.frombuffer(out, dtype=np.float64).copy()


class SymbolicRegressor(RegressorMixin, BaseEstimator):
    """gplearn's SymbolicRegressor, natively (see gplearn's documentation for each parameter).

    After ``fit``: ``_program`` (printing in gplearn's syntax, with ``length_``, ``depth_``,
    ``raw_fitness_``, ``fitness_``, ``oob_fitness_``, ``execute(X)``), ``run_details_`` (gplearn's
    keys), ``n_features_in_``.
    """

    def __init__(self, **params):
        unknown = set(params) - set(_DEFAULTS)
        if unknown:
            raise TypeError("SymbolicRegressor got unexpected keyword argument(s): %s"
                            % ", ".join(sorted(unknown)))
        for name in _GPLEARN + _OWN:
            setattr(self, name, params.get(name, _default(name)))

    # scikit-learn reads the parameters from the signature: gplearn's, with the engine's defaults.
    __init__.__signature__ = inspect.Signature(
        [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
        + [inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, default=_default(n))
           for n in _GPLEARN + _OWN])

    def _settings(self, n_features):
        """The parameters as the engine's JSON (gplearn's names), with gplearn's own type
        checks; the engine validates the values."""
        s = {name: getattr(self, name) for name in _GPLEARN + _OWN if name != "low_memory"}
        for name, length in (("const_range", 2), ("init_depth", 2), ("function_set", None)):
            v = s[name]
            if v is None and name == "const_range":
                continue
            if isinstance(v, str) or not hasattr(v, "__len__") or \
                    (length is not None and len(v) != length):
                msg = _SHAPE_ERRORS[name]
                raise ValueError(msg % type(v) if "%s" in msg else msg)
            s[name] = list(v)
        for f in s["function_set"]:
            if not isinstance(f, str):
                raise ValueError(_SHAPE_ERRORS["function_set"] % type(f))
        if s["random_state"] is not None:
            # gplearn takes a seed or a RandomState: the engine takes the seed drawn from it.
            rs = s["random_state"]
            s["random_state"] = int(rs) if isinstance(rs, (int, np.integer)) else \
                int(check_random_state(rs).randint(np.iinfo(np.int32).max))
        s = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in s.items()}
        if self.feature_names is not None:
            names = list(self.feature_names)
            if len(names) != n_features:
                raise ValueError("The supplied `feature_names` has different length to "
                                 "n_features. Expected %d, got %d." % (n_features, len(names)))
            for f in names:
                if not isinstance(f, str):
                    raise ValueError("invalid type %s found in `feature_names`." % type(f))
            s["feature_names"] = names
        return s

    def fit(self, X, y, sample_weight=None):
        X, y = validate_data(self, X, y, y_numeric=True)
        X = np.ascontiguousarray(X, dtype=np.float64)
        y = np.ascontiguousarray(y, dtype=np.float64)
        w = None
        if sample_weight is not None:
            w = np.ascontiguousarray(_check_sample_weight(sample_weight, X), dtype=np.float64)
        settings = self._settings(X.shape[1])
        engine = getattr(self, "_engine", None) if self.warm_start else None
        if engine is None:
            engine = _core.Engine()
        interrupted = engine.fit(memoryview(X.reshape(-1)), X.shape[0], X.shape[1],
                                 memoryview(y), None if w is None else memoryview(w),
                                 json.dumps(settings))
        self._engine = engine
        self._take(json.loads(engine.result()), X.shape[1])
        self._train = (X, y, w)
        if interrupted:
            raise _core.interrupted()
        return self

    def _take(self, r, n_features):
        self._program = _Program(r["program"], r["program_named"], r["length"], r["depth"],
                                 r["raw_fitness"], r["fitness"], r["oob_fitness"], n_features)
        self.run_details_ = {k: list(v) for k, v in r["run_details"].items()}

    def predict(self, X):
        check_is_fitted(self, "_program")
        X = validate_data(self, X, reset=False)
        return self._program.execute(X)

    def __str__(self):
        if not hasattr(self, "_program"):
            return self.__repr__()
        return str(self._program)

    def __getstate__(self):
        # The engine's population is not pickled (as gplearn with low_memory): the program,
        # the settings and the run details are.
        state = self.__dict__.copy()
        state.pop("_engine", None)
        state.pop("_train", None)
        return state

    def save(self, path, target="y"):
        """Writes the fit record to ``path`` and its training data beside it
        (``<stem>.data.csv``), so that ``normfit report``, ``codegen``, ``score`` take it. The
        columns are the ``feature_names`` (``n, k, Q`` for the CLI's coefficient commands)."""
        check_is_fitted(self, "_program")
        if getattr(self, "_engine", None) is None or getattr(self, "_train", None) is None:
            raise ValueError("save needs the estimator as fitted in this process")
        X, y, w = self._train
        names = list(self.feature_names) if self.feature_names is not None else \
            ["X%d" % i for i in range(X.shape[1])]
        path = os.fspath(path)
        stem, _ = os.path.splitext(path)
        data = stem + ".data.csv"
        self._engine.save(memoryview(X.reshape(-1)), X.shape[0], memoryview(y),
                          None if w is None else memoryview(w), names, target, path, data)


def load(path):
    """A fitted estimator from a fit record (``normfit fit``'s or ``save``'s): it predicts and
    prints as the record's program; it cannot warm-start (the record holds no population)."""
    text, plain = _core.load(os.fspath(path))
    rec = json.loads(text)
    settings = dict(rec["settings"])
    est = SymbolicRegressor(**{k: (tuple(v) if k in _TUPLES and v is not None else v)
                               for k, v in settings.items() if k in _DEFAULTS})
    n = len(rec["features"])
    named = rec["program"]
    log = rec.get("log", [])
    est._program = _Program(plain, named, rec["length"], rec["depth"], rec["raw_fitness"],
                            None, rec.get("oob_fitness"), n)
    est.run_details_ = {
        "generation": [g["gen"] for g in log],
        "average_length": [g["avg_length"] for g in log],
        "average_fitness": [g["avg_fitness"] for g in log],
        "best_length": [g["best_length"] for g in log],
        "best_fitness": [g["best_fitness"] for g in log],
        "best_oob_fitness": [g.get("best_oob_fitness") for g in log],
        "generation_time": [g["generation_time"] for g in log],
    }
    est.n_features_in_ = n
    return est


def coef(n, k, Q):
    """coef(n, k, Q), exact, elementwise over arrays (broadcast)."""
    n, k, Q = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (n, k, Q)))
    shape = n.shape
    flat = [np.ascontiguousarray(v.reshape(-1)) for v in (n, k, Q)]
    out = _core.coef(*(memoryview(v) for v in flat))
    return np.frombuffer(out, dtype=np.float64).copy().reshape(shape)


def grid(range="low"):
    """The paper's training grid of ``range`` ('low': Q in [0.1, 0.4]; 'high': [0.5, 0.9]) as a
    dict of arrays ``n, k, Q, coef``."""
    cols = _core.grid(range)
    return {name: np.frombuffer(c, dtype=np.float64).copy()
            for name, c in zip(("n", "k", "Q", "coef"), cols)}
