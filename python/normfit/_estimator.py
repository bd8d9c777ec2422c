"""The estimator: scikit-learn's interface over the Rust engine (``normfit._core``).

Parameters are gplearn 0.4.3's, by name and default; the defaults come from the engine's one
parameter list (``normfit::gp::Params``), except ``n_jobs`` (gplearn's 1) and ``low_memory``
(accepted; the engine keeps only the current generation anyway). The same ``random_state`` gives
gplearn's program, and the same program as ``normfit fit`` on the same data, for any ``n_jobs``.
"""
import inspect
import json
import os
import warnings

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
# Parameters of the Python interface alone: a preset (applied to the engine's parameters).
_PY = ["preset"]
_DEFAULTS["preset"] = None


# gplearn's words for a parameter of the wrong shape.
_SHAPE_ERRORS = {
    "const_range": "const_range should be a tuple with length two, or None.",
    "init_depth": "init_depth should be a tuple with length two.",
    "function_set": "invalid type %s found in `function_set`.",
}


def _same(a, b):
    """Whether a parameter is at its default (tuples and lists compare by value)."""
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return list(a) == list(b)
    return type(a) is type(b) and a == b if not (a is None or b is None) else a is b


def _check_finite(name, value, whole=None):
    """Numbers in parameters must be finite (JSON, the engine's format, has no NaN or inf)."""
    whole = value if whole is None else whole
    if isinstance(value, float) and not np.isfinite(value):
        raise ValueError("%s takes finite numbers, got %r" % (name, whole))
    if isinstance(value, (list, tuple)):
        for v in value:
            _check_finite(name, v.item() if isinstance(v, np.generic) else v, whole)
    if isinstance(value, dict):
        for v in value.values():
            _check_finite(name, v, whole)


def _default(name):
    v = _DEFAULTS[name]
    return tuple(v) if name in _TUPLES and v is not None else v


class _Function:
    """A function of a program (gplearn's ``_Function``): ``name``, ``arity`` and, for one made
    by :func:`make_function`, the callable."""

    def __init__(self, function, name, arity):
        self.function, self.name, self.arity = function, name, arity
        self._id = None

    def _engine_id(self):
        """Its engine function, registered on first use: one per object (two objects under one
        name are two functions; each estimator parses its programs with its own)."""
        if self._id is None:
            self._id = _core.register_function(self.name, self.arity, self.function)
        return self._id

    def __getstate__(self):
        # The engine id belongs to this process: an unpickled function registers anew.
        state = self.__dict__.copy()
        state["_id"] = None
        return state

    def __call__(self, *args):
        if self.function is None:
            raise TypeError("a built-in function of normfit's engine: evaluate programs with "
                            "execute(X)")
        return self.function(*args)

    def __repr__(self):
        return self.name


_BUILTINS = {}


def _builtin(name, arity):
    if name not in _BUILTINS:
        _BUILTINS[name] = _Function(None, name, arity)
    return _BUILTINS[name]


class _Fitness:
    """A fitness metric made by :func:`make_fitness` (gplearn's ``_Fitness``)."""

    def __init__(self, function, greater_is_better, name=None):
        self.function, self.greater_is_better = function, greater_is_better
        self.name = name or "make_fitness_%x" % id(function)
        self.sign = 1 if greater_is_better else -1

    def __call__(self, *args):
        return self.function(*args)

    def __repr__(self):
        return self.name


def make_function(*, function, name, arity, wrap=True):
    """A function for ``function_set`` from a Python callable (gplearn's ``make_function``):
    called with ``arity`` float64 arrays (one value per row), it returns one array of the same
    shape. The engine calls it over blocks of rows with the GIL held (slower than the built-in
    functions, but it works); programs that use it are not constant-optimized (no derivative),
    and records that hold it serve no CLI command (``save`` refuses them). gplearn's checks
    apply: the arity matches, the result is an array of the input's shape, finite for zeros
    and negatives (``wrap`` is accepted; the engine already protects the search from a
    non-finite value, which scores worst)."""
    if not isinstance(arity, int):
        raise ValueError("arity must be an int, got %s" % type(arity))
    if not isinstance(function, np.ufunc) and function.__code__.co_argcount != arity:
        raise ValueError("arity %d does not match required number of function arguments of %d."
                         % (arity, function.__code__.co_argcount))
    if not isinstance(name, str):
        raise ValueError("name must be a string, got %s" % type(name))
    if not isinstance(wrap, bool):
        raise ValueError("wrap must be an bool, got %s" % type(wrap))
    args = [np.ones(10) for _ in range(arity)]
    try:
        out = function(*args)
    except (ValueError, TypeError):
        raise ValueError("supplied function %s does not support arity of %d." % (name, arity))
    if not hasattr(out, "shape"):
        raise ValueError("supplied function %s does not return a numpy array." % name)
    if out.shape != (10,):
        raise ValueError("supplied function %s does not return same shape as input vectors."
                         % name)
    with np.errstate(all="ignore"):
        if not np.all(np.isfinite(function(*[np.zeros(10) for _ in range(arity)]))):
            raise ValueError("supplied function %s does not have closure against zeros in "
                             "argument vectors." % name)
        if not np.all(np.isfinite(function(*[-1 * np.ones(10) for _ in range(arity)]))):
            raise ValueError("supplied function %s does not have closure against negatives in "
                             "argument vectors." % name)
    return _Function(function, name, arity)


def make_fitness(*, function, greater_is_better, wrap=True):
    """A fitness metric for ``metric`` from ``function(y, y_pred, sample_weight)`` returning a
    number (gplearn's ``make_fitness``). A non-finite value scores worst."""
    if not isinstance(greater_is_better, bool):
        raise ValueError("greater_is_better must be bool, got %s" % type(greater_is_better))
    if not isinstance(wrap, bool):
        raise ValueError("wrap must be an bool, got %s" % type(wrap))
    if function.__code__.co_argcount != 3:
        raise ValueError("function requires 3 arguments (y, y_pred, w), got %d."
                         % function.__code__.co_argcount)
    import numbers
    if not isinstance(function(np.array([1, 1]), np.array([2, 2]), np.array([1, 1])),
                      numbers.Number):
        raise ValueError("function must return a numeric.")
    return _Fitness(function, greater_is_better)


class _Program:
    """A program as gplearn's ``_Program`` prints, executes and describes it: ``program`` (its
    nodes: functions as ``_Function``, features as ints, constants as floats), ``parents``
    (how it was made: gplearn's dict, ``None`` in the first generation), ``get_subtree``,
    ``export_graphviz``."""

    def __init__(self, text, named, length, depth, raw_fitness, fitness, oob_fitness,
                 n_features, parents=None, feature_names=None, functions=None):
        self._text, self._named, self._n = text, named, n_features
        self.length_, self.depth_ = length, depth
        self.raw_fitness_, self.fitness_, self.oob_fitness_ = raw_fitness, fitness, oob_fitness
        self.parents = parents
        self.feature_names = feature_names
        self._functions = functions or {}

    def _ids(self):
        return [f._engine_id() for f in self._functions.values()]

    def __str__(self):
        return self._named

    def __repr__(self):
        return self._named

    @property
    def program(self):
        out = []
        for kind, name, v in _core.nodes(self._text, self._ids()):
            if kind == "f":
                out.append(self._functions.get(name) or _builtin(name, int(v)))
            elif kind == "x":
                out.append(int(v))
            else:
                out.append(float(v))
        return out

    def get_subtree(self, random_state, program=None):
        """gplearn's ``get_subtree``: a start node drawn with weight 0.9 for functions and 0.1
        for terminals, and the end of its subtree (``start, end``)."""
        if program is None:
            program = self.program
        probs = np.array([0.9 if isinstance(node, _Function) else 0.1 for node in program])
        probs = np.cumsum(probs / probs.sum())
        start = np.searchsorted(probs, random_state.uniform())
        stack = 1
        end = start
        while stack > end - start:
            node = program[end]
            if isinstance(node, _Function):
                stack += node.arity
            end += 1
        return start, end

    def export_graphviz(self, fade_nodes=None):
        """The program as a Graphviz ``digraph`` (gplearn's ``export_graphviz``): functions
        ``#136ed4``, terminals ``#60a6f6``, the ``fade_nodes`` grey."""
        terminals = []
        fade_nodes = fade_nodes or []
        output = "digraph program {\nnode [style=filled]\n"
        program = self.program
        for i, node in enumerate(program):
            fill = "#cecece"
            if isinstance(node, _Function):
                if i not in fade_nodes:
                    fill = "#136ed4"
                terminals.append([node.arity, i])
                output += '%d [label="%s", fillcolor="%s"] ;\n' % (i, node.name, fill)
                continue
            if i not in fade_nodes:
                fill = "#60a6f6"
            if isinstance(node, int):
                label = ("X%s" % node if self.feature_names is None
                         else self.feature_names[node])
            else:
                label = "%.3f" % node
            output += '%d [label="%s", fillcolor="%s"] ;\n' % (i, label, fill)
            if i == 0:
                return output + "}"
            terminals[-1][0] -= 1
            terminals[-1].append(i)
            while terminals[-1][0] == 0:
                output += "%d -> %d ;\n" % (terminals[-1][1], terminals[-1][-1])
                terminals[-1].pop()
                if len(terminals[-1]) == 2:
                    parent = terminals[-1][-1]
                    terminals.pop()
                    if not terminals:
                        return output + "}"
                    terminals[-1].append(parent)
                    terminals[-1][0] -= 1
        return output + "}"

    def execute(self, X):
        X = np.ascontiguousarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != self._n:
            raise ValueError("X must have %d columns" % self._n)
        out = _core.execute(self._text, self._n, memoryview(X.reshape(-1)), X.shape[0],
                           self._ids())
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
        for name in _GPLEARN + _OWN + _PY:
            setattr(self, name, params.get(name, _default(name)))

    # scikit-learn reads the parameters from the signature: gplearn's, with the engine's defaults.
    __init__.__signature__ = inspect.Signature(
        [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
        + [inspect.Parameter(n, inspect.Parameter.KEYWORD_ONLY, default=_default(n))
           for n in _GPLEARN + _OWN + _PY])

    def _settings(self, n_features):
        """The parameters as the engine's JSON (gplearn's names), with gplearn's own type
        checks; the engine validates the values."""
        s = {name: getattr(self, name) for name in _GPLEARN + _OWN if name != "low_memory"}
        # Functions made in Python are the estimator's own: each is registered with the engine
        # once and parsed in this estimator's scope (engine ids in self._custom's order).
        # Metrics made in Python are registered by name.
        self._custom = {}
        fs = s["function_set"]
        if not isinstance(fs, str) and hasattr(fs, "__len__"):
            names = []
            for f in fs:
                if isinstance(f, _Function) and f.function is not None:
                    if f.name in self._custom and self._custom[f.name] is not f:
                        raise ValueError("function_set: two functions named %r" % f.name)
                    f._engine_id()
                    self._custom[f.name] = f
                    names.append(f.name)
                else:
                    names.append(f)
            s["function_set"] = names
        if isinstance(s["metric"], _Fitness):
            m = s["metric"]
            _core.register_metric(m.name, m.greater_is_better, m.function)
            s["metric"] = m.name
        elif not isinstance(s["metric"], str):
            raise ValueError("Unsupported metric: %s" % (s["metric"],))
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
        for k, v in s.items():
            _check_finite(k, v)
        if self.preset is not None:
            s = self._with_preset(s)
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

    def _with_preset(self, s):
        """The preset's settings where a keyword is at its default (an explicit keyword wins,
        as on the command line; one set to its default value counts as not given)."""
        if self.preset not in ("fast", "accurate", "front"):
            raise ValueError("preset must be 'fast', 'accurate', 'front' or None, got %r"
                             % (self.preset,))
        base = {k: v for k, v in s.items() if k in ("max_time",)}
        given = self.generations != _default("generations")
        p = json.loads(_core.preset(self.preset, json.dumps(base), given))
        out = dict(s)
        for k, v in p.items():
            if k in out and _same(getattr(self, k, None), _default(k)):
                out[k] = v
            elif k not in _DEFAULTS:
                # A step with no keyword of its own (front's nsga2, the weighted variables):
                # the preset's, as on the command line.
                out[k] = v
        return out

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
        ids = [f._engine_id() for f in self._custom.values()]
        interrupted = engine.fit(_training(X, y, w), json.dumps(settings), ids)
        self._engine = engine
        self._take(json.loads(engine.result()), X.shape[1])
        self._train = (X, y, w)
        if interrupted:
            raise _core.interrupted()
        return self

    def _take(self, r, n_features):
        names = list(self.feature_names) if self.feature_names is not None else None
        custom = getattr(self, "_custom", {})
        self._program = _Program(r["program"], r["program_named"], r["length"], r["depth"],
                                 r["raw_fitness"], r["fitness"], r["oob_fitness"], n_features,
                                 r.get("parents"), names, custom)
        self.run_details_ = {k: list(v) for k, v in r["run_details"].items()}
        # gplearn's _programs: one list per generation; as with gplearn's low_memory, only the
        # last generation's programs are kept (the earlier entries are None).
        last = [_Program(q["program"], q["program_named"], q["length"], q["depth"],
                         q["raw_fitness"], q["fitness"], q["oob_fitness"], n_features,
                         q.get("parents"), names, custom) for q in r.get("population", [])]
        gens = len(self.run_details_["generation"])
        self._programs = [None] * max(gens - 1, 0) + [last]
        self._front = r.get("front") or []
        self._chosen = r.get("chosen")

    @property
    def equations_(self):
        """The Pareto front (``preset="front"``, or ``pareto=True``), smallest first, as PySR's
        ``equations_``: one row per member with ``ops`` (operations as evaluated, scaling and
        variable weights included), ``length`` (nodes), ``loss`` (raw fitness on the training
        rows, the metric's), ``max_residual`` (largest training residual where the front was
        polished, else None), ``equation`` (gplearn syntax, in the feature names) and
        ``chosen`` (whether it is the fitted program). A pandas DataFrame where pandas is
        installed, else a list of dicts."""
        check_is_fitted(self, "_program")
        rows = [{"ops": m["ops"], "length": m["length"], "loss": m["raw_fitness"],
                 "max_residual": m.get("max_residual"), "equation": m["program_named"],
                 "chosen": i == self._chosen} for i, m in enumerate(self._front)]
        try:
            import pandas as pd
        except ImportError:
            return rows
        return pd.DataFrame(rows, columns=["ops", "length", "loss", "max_residual",
                                           "equation", "chosen"])

    def sympy(self, index=None):
        """The fitted program (or front member ``index`` of ``equations_``) as a sympy
        expression in the feature names (``X0, X1, ...`` without them). gplearn's protected
        functions are written as what they compute inside their safe range: ``div(a, b)`` as
        ``a / b`` (the program returns 1 where ``|b| <= 0.001``), ``sqrt(a)`` as
        ``sqrt(Abs(a))``, ``log(a)`` as ``log(Abs(a))``. Needs sympy."""
        import sympy
        check_is_fitted(self, "_program")
        if index is None:
            text = str(self._program)
        else:
            if not (isinstance(index, (int, np.integer)) and 0 <= index < len(self._front)):
                raise ValueError("index: a row of equations_, 0 <= index < %d, got %r"
                                 % (len(self._front), index))
            text = self._front[index]["program_named"]
        return _to_sympy(sympy, text)

    def latex(self, index=None):
        """``sympy.latex`` of :meth:`sympy` (needs sympy)."""
        import sympy
        return sympy.latex(self.sympy(index))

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

    def save(self, path, target="y", features=None):
        """Writes the fit record to ``path`` and its training data beside it
        (``<stem>.data.csv``), so that ``normfit report``, ``codegen``, ``score`` take it. The
        columns are ``features`` (what each column of ``X`` means, such as ``("n", "k", "Q")``),
        else the ``feature_names``, else ``X0, X1, ...``. The CLI's coefficient commands
        (``coef --fit``, ``codegen``, ``report``, ``formula``) need the columns ``n, k, Q``; a
        record with other columns serves ``score`` and ``eval-program`` only, and ``save`` warns
        so at once."""
        check_is_fitted(self, "_program")
        if getattr(self, "_engine", None) is None or getattr(self, "_train", None) is None:
            raise ValueError("save needs the estimator as fitted in this process")
        if getattr(self, "_custom", None) or isinstance(self.metric, _Fitness):
            raise ValueError("save: a fit with a function or metric made in Python "
                             "(make_function, make_fitness) serves no CLI command")
        X, y, w = self._train
        if features is not None:
            if isinstance(features, str) or not hasattr(features, "__len__"):
                raise ValueError("save: features must be a sequence of %d names, got %r"
                                 % (X.shape[1], features))
            names = list(features)
            if len(names) != X.shape[1]:
                raise ValueError("save: features must name the %d features, got %d names"
                                 % (X.shape[1], len(names)))
            if self.feature_names is not None and names != list(self.feature_names):
                raise ValueError("save: features %r differ from the fit's feature_names %r"
                                 % (names, list(self.feature_names)))
        elif self.feature_names is not None:
            names = list(self.feature_names)
        else:
            names = ["X%d" % i for i in range(X.shape[1])]
        for f in names:
            if not isinstance(f, str):
                raise ValueError("save: invalid type %s found in `features`." % type(f))
        if sorted(names) != ["Q", "k", "n"]:
            warnings.warn("normfit: the record's columns are %s, not n, k, Q: it serves "
                          "`normfit score` and `eval-program` only (pass "
                          "features=(\"n\", \"k\", \"Q\") when the columns mean those)"
                          % ", ".join(names), stacklevel=2)
        path = os.fspath(path)
        stem, _ = os.path.splitext(path)
        data = stem + ".data.csv"
        self._engine.save(_training(X, y, w), names, target, path, data)


def _to_sympy(sympy, text):
    """A gplearn-syntax program as a sympy expression (see ``SymbolicRegressor.sympy``)."""
    import ast
    funcs = {
        "add": lambda a, b: a + b, "sub": lambda a, b: a - b, "mul": lambda a, b: a * b,
        "div": lambda a, b: a / b, "sqrt": lambda a: sympy.sqrt(sympy.Abs(a)),
        "log": lambda a: sympy.log(sympy.Abs(a)), "neg": lambda a: -a,
        "inv": lambda a: 1 / a, "abs": sympy.Abs, "max": sympy.Max, "min": sympy.Min,
        "sin": sympy.sin, "cos": sympy.cos, "tan": sympy.tan, "exp": sympy.exp,
    }

    def conv(node):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) \
                and node.func.id in funcs and not node.keywords:
            return funcs[node.func.id](*[conv(a) for a in node.args])
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)):
            return sympy.Float(repr(float(node.value)))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -conv(node.operand)
        if isinstance(node, ast.Name):
            return sympy.Symbol(node.id)
        raise ValueError("program: no sympy form for %r" % ast.dump(node)[:60])

    return conv(ast.parse(text, mode="eval").body)


def _training(X, y, w):
    """The training data as the engine takes it: X row-major with its shape, y, w or None."""
    return (memoryview(X.reshape(-1)), X.shape[0], X.shape[1], memoryview(y),
            None if w is None else memoryview(w))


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
    """The paper's training grid of ``range`` ('low': Q in [0.1, 0.4]; 'high': [0.5, 0.9]) as
    ``(X, y)``, as ``fit`` takes them: ``X`` the columns ``n, k, Q`` (one row per point), ``y``
    the coefficient."""
    cols = [np.frombuffer(c, dtype=np.float64).copy() for c in _core.grid(range)]
    return np.column_stack(cols[:3]), cols[3]
