"""PyDy's ways of calling a System: ODE functions with PyDy's signatures, and odeint.

Code written for PyDy's ``System`` calls ``generate_ode_function()`` and gets
a right-hand side ``rhs(x, t, r, p)`` (``rhs(x, t, p)`` without specified
inputs) that takes the inputs ``r`` and constants ``p`` in several forms, and
it may give ``System(ode_solver=...)`` a function with ``odeint``'s
signature. :func:`ode_function` makes such a right-hand side from
multibody's engines (the compiled C one, or NumPy for ``'lambdify'``), and
:func:`integrate_with_solver` runs an ``odeint``-style solver with it. This
is the compatibility path; multibody's own ``integrate()`` (loops in C) is
faster and is the default.

The argument forms, as in PyDy:

- ``p``: an array in the order of ``System.constants_symbols``, or a dict
  ``{constant: value}``;
- ``r``: an array in the order of ``System.specifieds_symbols``, a function
  ``r(x, t)`` returning one, or a dict in any of the forms of
  :mod:`multibody.inputs` (numbers, arrays for tuples, ``f(x, t)``, SymPy
  expressions).

Examples
--------
>>> import numpy as np
>>> from multibody.models import mass_spring_damper
>>> sys = mass_spring_damper()          # m x'' = -k x - c v + F
>>> rhs = sys.generate_ode_function()
>>> rhs(np.array([1.0, 0.0]), 0.0, {sys.specifieds_symbols[0]: 2.0},
...     {'m': 1.0, 'c': 0.0, 'k': 4.0})
array([ 0., -2.])
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import sympy as sm

from .codegen.ode_function import (
    GENERATORS,
    SYMPY_METHODS,
    ODEFunction,
    check_linear_solver,
    from_symbols_values,
    is_symbols_values,
    make_ode_function,
)
from .errors import InputError
from .integrators.options import DEFAULT_MAX_STEPS
from .integrators.simulation import keep, prepare, start_plan
from .model_numbers import SymbolsValues, check_symbols_values
from .results import Trajectory

__all__ = ["GENERATORS", "ODEFunction", "ode_function", "make_ode_function",
           "check_linear_solver", "SYMPY_METHODS", "integrate_with_solver",
           "from_symbols_values", "check_symbols_values", "check_solver_options",
           "current_function", "plan_inputs", "is_symbols_values", "SymbolsValues",
           "checked_ode_solver", "default_ode_solver", "integrate_odeint_style",
           "system_ode_function"]


def system_ode_function(system: Any, **options: Any) -> ODEFunction:
    """:meth:`System.generate_ode_function`: :func:`ode_function` with the System's specifieds."""
    for name in ("specified", "specifieds"):
        if name in options:
            raise InputError(f"generate_ode_function takes no {name}=: the System's "
                             "specifieds are used")
    return ode_function(system, **options)


def ode_function(system, generator: str | None = None, constants_arg_type=None,
                 specifieds_arg_type=None, time_first: bool = False, tmp_dir=None,
                 prefix: str = "multibody_codegen", linear_sys_solver="numpy",
                 cse: bool = True, verbose: bool = False, force_c_contiguous=None) -> ODEFunction:
    """A right-hand side with PyDy's signature for ``system``'s equations.

    Parameters
    ----------
    system : multibody.System
    generator : {'lambdify', 'cython', 'c', 'numpy', 'auto'}, optional
        'lambdify' (or 'numpy'): the NumPy engine; 'cython' (or 'c'): the
        compiled C engine; default: the system's ``backend``.
    constants_arg_type : {None, 'array', 'dictionary'}
    specifieds_arg_type : {None, 'array', 'function', 'dictionary'}
        As in PyDy; None tells the forms apart at each call.
    time_first : bool
        ``rhs(t, x, ...)`` instead of ``rhs(x, t, ...)``.
    tmp_dir, prefix : optional
        For 'cython'/'c': a copy of the generated C source (and the compiled
        library) is written to ``tmp_dir`` with names starting with ``prefix``.
    linear_sys_solver : {'numpy', 'scipy', 'sympy', 'sympy:<method>'}
        PyDy's choices, all accepted; see :func:`check_linear_solver` for
        what multibody does with them (it solves ``M u' = f`` numerically
        for each: Cholesky or LU with pivoting in the compiled code, LAPACK
        with NumPy; PyDy's 'sympy' solves it symbolically, so the last
        digits may differ).
    cse, verbose :
        Accepted for PyDy's code: multibody always shares common
        subexpressions and prints nothing.
    force_c_contiguous : bool, optional
        With 'cython'/'c', ``False`` makes the function refuse states that are
        not C-contiguous (as PyDy's Cython function does); by default it takes
        any memory layout.

    Raises
    ------
    NotImplementedError
        For a generator multibody does not have.
    ValueError
        For a linear solver PyDy does not have.
    """
    options = {"generator": generator, "constants_arg_type": constants_arg_type,
               "specifieds_arg_type": specifieds_arg_type, "time_first": time_first,
               "force_c_contiguous": force_c_contiguous, "linear_sys_solver": linear_sys_solver}
    return make_ode_function(system.equations, tuple(system.constants_symbols),
                             specifieds_order(system), generator or system.backend,
                             constants_arg_type, specifieds_arg_type, time_first, tmp_dir,
                             prefix, linear_sys_solver, force_c_contiguous, options)


def specifieds_order(system) -> tuple:
    """The order of ``r`` for a function from :func:`ode_function`: PyDy's.

    That of ``specifieds['symbols']`` where the specifieds were given in
    PyDy's older form and name every input; else ``specifieds_symbols``'.
    """
    order = getattr(system.specifieds, "symbols_order", None)
    symbols = tuple(system.specifieds_symbols)
    if order is not None and sorted(order, key=str) == sorted(symbols, key=str):
        return tuple(order)
    return symbols


def check_solver_options(solver: Callable, options: dict) -> None:
    """TypeError for an option ``solver`` does not take, naming integrate()'s own too.

    ``integrate()`` sends options it does not know to the ``odeint``-style
    solver; a misspelt option of its own (``rtoll``) should say so, not look
    like the solver's error.
    """
    import inspect

    try:
        accepted = inspect.signature(solver).parameters
    except (TypeError, ValueError):
        return
    if any(p.kind is p.VAR_KEYWORD for p in accepted.values()):
        return
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise TypeError(
            f"integrate() got the option(s) {', '.join(unknown)}, which neither multibody's "
            "integrators (method, rtol, atol, max_step) nor the ode_solver "
            f"({getattr(solver, '__name__', solver)}) take")


def current_function(system) -> ODEFunction:
    """The system's ``evaluate_ode_function``, made (again) if it is missing or out of date.

    Out of date: made before the system's constants or specified inputs
    changed (a gain added in an input expression); it is then made again with
    the options it was made with.
    """
    function = system.evaluate_ode_function
    if (function is None or function.constants != tuple(system.constants_symbols)
            or function.specifieds != specifieds_order(system)):
        function = system.generate_ode_function(**(function.options if function else {}))
    return function


def plan_inputs(plan, equations, p: np.ndarray) -> Callable:
    """``r(x, t)``: every specified input's value, as ``integrate()`` computes it.

    The constants and callbacks of the :class:`~multibody.inputs.InputPlan`,
    and its expressions (given as SymPy, traced, or derived: the derivatives
    of a prescribed motion) evaluated with the parameters ``p``.
    """
    slots = sorted(plan.expressions)
    function = None
    if slots:
        plain = equations.plain_symbols
        exprs = [equations.to_plain(plan.expressions[i]) for i in slots]
        function = sm.lambdify((plain["x"], plain["t"], plain["p"]), exprs, "numpy")

    def inputs(x, t):
        r = np.array(plan.values(np.asarray(x, dtype=float), t), dtype=float)
        if function is not None:
            r[slots] = function(x, t, p)
        return r
    return inputs


def integrate_with_solver(system, solver: Callable, **solver_kwargs):
    """Integrate ``system`` with ``solver(f, x0, times, args=...)``, as PyDy does.

    ``f`` is the system's ``evaluate_ode_function`` (made, or made again, if
    missing or out of date), ``args`` the specified inputs as a function
    ``r(x, t)`` giving what ``integrate()`` would (derivatives of prescribed
    motions included; not given ones 0.0) and the constants as a dict. The
    solver's own keyword arguments pass through (``full_output=True`` with
    ``odeint`` returns its info dict too).

    Returns
    -------
    Whatever the solver returns.
    """
    function = current_function(system)
    plan, equations, p, x0 = start_plan(system)
    # In the forms the function was made to take (PyDy's arg types)
    constants: dict | np.ndarray = {c: system.constants[c] for c in system.constants_symbols}
    if function.constants_arg_type == "array":
        constants = np.array([constants[c] for c in function.constants], dtype=float)
    if system.specifieds_symbols:
        inputs: Callable | dict = plan_inputs(plan, equations, p)
        if function.specifieds_arg_type == "dictionary":
            # one function for all of them, in the engine's order of r
            inputs = {tuple(equations.specifieds): inputs}
        elif (function.specifieds_arg_type in (None, "function")
              and function.specifieds != tuple(equations.specifieds)):
            where = [equations.specifieds.index(s) for s in function.specifieds]
            engine_inputs = plan_inputs(plan, equations, p)
            inputs = lambda x, t: engine_inputs(x, t)[where]
        args: tuple = (inputs, constants)
    else:
        args = (constants,)
    return solver(function, list(x0), np.asarray(system.times, dtype=float), args=args,
                  **solver_kwargs)


def default_ode_solver() -> Callable:
    """``scipy.integrate.odeint``: :attr:`System.ode_solver` when none was set."""
    from scipy.integrate import odeint

    return odeint


def checked_ode_solver(value: Any) -> Callable | None:
    """``value`` as :attr:`System.ode_solver`: a callable, or None for multibody's integrators."""
    if value is not None and not callable(value):
        raise InputError(f"ode_solver must be a function like scipy.integrate.odeint, "
                         f"not {value!r}")
    return value


def integrate_odeint_style(system: Any, method: str, rtol: float | None, atol: float | None,
                           max_step: float | None, max_steps: int | None, events: Any,
                           options: dict) -> tuple[Any, Trajectory | None]:
    """:meth:`System.integrate` with an ``odeint``-style solver: its result, and the results.

    The results (a :class:`~multibody.results.Trajectory`) are None when the
    solver returns states of another shape than ``(len(times), len(states))``.
    """
    if getattr(system, "_contacts", None):
        raise InputError(
            "sys.contacts need multibody's integrators, which stop at each impact and start "
            "again from the new state (method='auto', 'RK45', 'DOP853', 'Radau', 'RK23', "
            "'LSODA', 'BDF' or 'scipy-Radau'); an odeint-style solver (ode_solver, or "
            "options such as full_output) cannot take them")
    if max_steps != DEFAULT_MAX_STEPS or events:
        raise InputError("max_steps= and events= are for multibody's integrators; "
                         "an odeint-style solver takes its own options (odeint: "
                         "mxstep=)")
    if method != "auto" or max_step is not None:
        raise InputError(
            "method= and max_step= choose multibody's integrators; an odeint-style "
            "solver (ode_solver, or its options such as full_output) takes its own "
            "options, e.g. integrate(rtol=1e-10, hmax=0.01)")
    options.update({k: v for k, v in (("rtol", rtol), ("atol", atol)) if v is not None})
    if system._ode_solver is None:
        check_solver_options(system.ode_solver, options)
    prepare(system, warn=True)  # every check, before the solver runs
    result = integrate_with_solver(system, system.ode_solver, **options)
    states = result[0] if isinstance(result, tuple) else result
    kept = None                          # a result of another shape: no results
    if np.shape(states) == (len(system.times), len(system.equations.states)):
        kept = keep(system, system.times, np.asarray(states))
    return result, kept
