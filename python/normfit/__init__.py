"""normfit for Python: a drop-in for gplearn's SymbolicRegressor, native, parallel, deterministic.

    from normfit import SymbolicRegressor      # instead of: from gplearn.genetic import ...

Beyond gplearn: ``coef(n, k, Q)`` (vectorized), ``grid(range)``, fit records (``est.save(path)``
writes a file the ``normfit`` CLI's ``report`` and ``codegen`` take; ``load(path)`` reads one back
as a fitted estimator), and the opt-in search steps as keyword arguments (``linear_scaling``,
``optimize_constants``, ``max_length``, ``max_time``, ``pareto``, ``polish``: a dict such as
``{"candidates": 4, "relative": True}``, the missing keys at their defaults).

The lobe's exact importance sampler: ``Sampler(n, k, Q, use)`` (``sample``, ``pdf``, ``eval``,
``cdf``, ``inverse_cdf``); Mitsuba 3 gets it as a BSDF plugin: ``import normfit.mitsuba``,
``normfit.mitsuba.register()`` (``mitsuba`` is an optional dependency, imported only there).
"""
from ._estimator import SymbolicRegressor, coef, grid, load, make_fitness, make_function
from ._sampling import Sampler, fit_coef, reflected_pdf

__all__ = ["SymbolicRegressor", "Sampler", "coef", "fit_coef", "grid", "load", "make_fitness",
           "make_function", "reflected_pdf"]
