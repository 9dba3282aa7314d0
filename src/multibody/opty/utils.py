"""opty's helpers: an objective and its gradient from a SymPy ``Integral``.

``create_objective_function`` has opty's signature (``opty.utils``): it
turns ``Integral(g(x, r, p), t)`` (or ``g`` alone) into two functions of
opty's free vector, the quadrature over the nodes that opty uses with each
integration method (``'backward euler'``: ``h Σ_{i≥1} g_i``;
``'midpoint'``: ``h Σ (g_i + g_{i+1})/2``).

Examples
--------
>>> import numpy as np, sympy as sm
>>> t = sm.symbols('t')
>>> x, u = sm.symbols('x, u', cls=sm.Function)
>>> obj, grad = create_objective_function(sm.Integral(u(t)**2, t), (x(t),), (u(t),),
...                                       (), 3, 0.5, time_symbol=t)
>>> float(obj(np.array([0.0, 0.0, 0.0, 1.0, 2.0, 3.0])))   # 0.5 * (4 + 9)
6.5
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

__all__ = ["create_objective_function", "parse_free", "integrand_of", "quadrature_weights",
           "method_name"]

#: opty's spelling of its two methods, and the spellings accepted for them.
_METHODS = {"backward euler": "backward euler", "backward_euler": "backward euler",
            "midpoint": "midpoint"}


def method_name(integration_method: str) -> str:
    """opty's name of an integration method (``'backward euler'`` or ``'midpoint'``).

    Parameters
    ----------
    integration_method : str
        The name, in any case.

    Returns
    -------
    str
        ``'backward euler'`` or ``'midpoint'``.

    Raises
    ------
    ValueError
        For another method.

    Examples
    --------
    >>> method_name('Midpoint')
    'midpoint'
    """
    try:
        return _METHODS[str(integration_method).lower()]
    except KeyError:
        raise ValueError(f"integration_method {integration_method!r} is not one of opty's: "
                         "'backward euler' or 'midpoint'") from None


def quadrature_weights(num_nodes: int, integration_method: str) -> np.ndarray:
    """The weight of each node's integrand, in units of the node time interval.

    Parameters
    ----------
    num_nodes : int
        The number of nodes.
    integration_method : str
        ``'backward euler'`` (each interval's end) or ``'midpoint'`` (the trapezoid).

    Returns
    -------
    numpy.ndarray
        ``(num_nodes,)``.

    Raises
    ------
    ValueError
        For another method.

    Examples
    --------
    >>> quadrature_weights(4, 'backward euler'), quadrature_weights(4, 'midpoint')
    (array([0., 1., 1., 1.]), array([0.5, 1. , 1. , 0.5]))
    """
    w = np.ones(num_nodes)
    if method_name(integration_method) == "backward euler":
        w[0] = 0.0
    else:
        w[0] = w[-1] = 0.5
    return w


def integrand_of(objective: Any, time_symbol: sm.Symbol) -> sm.Expr:
    """The integrand of ``Integral(g, t)`` over time (or ``g`` itself).

    Parameters
    ----------
    objective : sympy.Expr
        ``Integral(g, t)`` or ``g``.
    time_symbol : sympy.Symbol
        The time.

    Returns
    -------
    sympy.Expr
        ``g``.

    Raises
    ------
    ValueError
        For an integral over something else, with limits, or inside a larger expression.

    Examples
    --------
    >>> import sympy as sm
    >>> t, f = sm.Symbol('t'), sm.Function('f')
    >>> integrand_of(sm.Integral(f(t) ** 2, t), t)
    f(t)**2
    """
    objective = sm.sympify(objective)
    if isinstance(objective, sm.Integral):
        limits = objective.limits
        if len(limits) != 1 or limits[0][0] != time_symbol or len(limits[0]) != 1:
            raise ValueError(f"the objective {objective} must be an indefinite integral over "
                             f"the time symbol {time_symbol} alone, Integral(g, {time_symbol})")
        return sm.sympify(objective.function)
    if objective.has(sm.Integral):
        raise ValueError(f"the objective {objective}: only a whole Integral(g, t) is supported")
    return objective


def create_objective_function(objective: Any, state_symbols: Sequence, input_symbols: Sequence,
                              unknown_symbols: Sequence, num_nodes: int,
                              node_time_interval: float | sm.Symbol,
                              integration_method: str = "backward euler",
                              time_symbol: sm.Symbol | None = None
                              ) -> tuple[Callable[[np.ndarray], float],
                                         Callable[[np.ndarray], np.ndarray]]:
    """opty's objective and gradient functions of the free vector, from SymPy.

    Parameters
    ----------
    objective : sympy.Expr
        ``Integral(g, t)``, or the integrand ``g``, of the states, the unknown
        inputs and the unknown parameters.
    state_symbols, input_symbols, unknown_symbols : sequence
        The states, the unknown input trajectories and the unknown parameters,
        in the order of the free vector (opty's layout: states node by node,
        then the inputs, then the parameters, then a free interval).
    num_nodes : int
        The number of nodes.
    node_time_interval : float or sympy.Symbol
        The interval between nodes; a symbol when it is free (the last entry of
        the free vector).
    integration_method : {'backward euler', 'midpoint'}
        Sets the quadrature.
    time_symbol : sympy.Symbol, optional
        The time symbol (default ``dynamicsymbols._t``).

    Returns
    -------
    obj : callable
        ``obj(free) -> float``.
    obj_grad : callable
        ``obj_grad(free) -> ndarray``.

    Raises
    ------
    ValueError
        For an objective with symbols that are neither states, unknown
        inputs nor unknown parameters, or not of the form above.

    Examples
    --------
    >>> import numpy as np, sympy as sm
    >>> t = sm.Symbol('t')
    >>> x, f = sm.Function('x')(t), sm.Function('f')(t)
    >>> obj, obj_grad = create_objective_function(sm.Integral(f ** 2, t), (x,), (f,), (), 3,
    ...                                           0.5, time_symbol=t)
    >>> obj(np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]))    # 0.5 * (0 + 1 + 1)
    1.0
    """
    t = me.dynamicsymbols._t if time_symbol is None else time_symbol
    g = integrand_of(objective, t)
    states, inputs = list(state_symbols), list(input_symbols)
    unknowns = [s for s in unknown_symbols if s != node_time_interval]
    free_h = isinstance(node_time_interval, sm.Symbol)
    n, q, N = len(states), len(inputs), int(num_nodes)
    trajectories = states + inputs
    plain = sm.symbols(f"z_0:{len(trajectories)}", real=True) if trajectories else ()
    g_plain = g.xreplace(dict(zip(trajectories, plain)))
    extra = set(g_plain.free_symbols) - set(plain) - set(unknowns) - {t}
    if extra:
        raise ValueError(f"the objective has symbols that are neither states, unknown inputs "
                         f"nor unknown parameters: {sorted(map(str, extra))}")
    args = (*plain, *unknowns)
    value = sm.lambdify(args, g_plain, "numpy")
    derivs = [sm.lambdify(args, sm.diff(g_plain, a), "numpy") for a in args]
    w = quadrature_weights(N, integration_method)
    n_traj = (n + q) * N

    def split(free: np.ndarray) -> tuple[list, float]:
        free = np.asarray(free, dtype=float)
        values = [free[i * N:(i + 1) * N] for i in range(n + q)]
        values += list(free[n_traj:n_traj + len(unknowns)])
        h = float(free[-1]) if free_h else float(node_time_interval)
        return values, h

    def obj(free: np.ndarray) -> float:
        values, h = split(free)
        return float(h * np.sum(w * np.broadcast_to(value(*values), (N,))))

    def obj_grad(free: np.ndarray) -> np.ndarray:
        values, h = split(free)
        grad = np.zeros(np.asarray(free).shape[0])
        for i, d in enumerate(derivs):
            di = h * w * np.broadcast_to(d(*values), (N,))
            if i < n + q:
                grad[i * N:(i + 1) * N] = di
            else:
                grad[n_traj + i - n - q] = di.sum()
        if free_h:
            grad[-1] = float(np.sum(w * np.broadcast_to(value(*values), (N,))))
        return grad

    return obj, obj_grad


def parse_free(free: np.ndarray, n: int, q: int, N: int, variable_duration: bool = False
               ) -> tuple:
    """opty's ``utils.parse_free``: the free vector in pieces.

    Parameters
    ----------
    free : numpy.ndarray
        The free vector.
    n : int
        The number of states.
    q : int
        The number of unknown input trajectories.
    N : int
        The number of nodes.
    variable_duration : bool, default False
        Whether the last entry is a free node time interval.

    Returns
    -------
    tuple
        ``(states (n, N), unknown inputs (q, N), unknown parameters)``, and
        the node time interval last when ``variable_duration``; one unknown
        input comes back 1-D, as in opty.

    Examples
    --------
    >>> x, r, p = parse_free(np.arange(7.0), 1, 1, 3)
    >>> x.tolist(), r.tolist(), p.tolist()
    ([[0.0, 1.0, 2.0]], [3.0, 4.0, 5.0], [6.0])
    """
    z = np.asarray(free, dtype=float)
    states = z[:n * N].reshape(n, N)
    inputs = z[n * N:(n + q) * N].reshape(q, N)
    r: np.ndarray = inputs[0] if q == 1 else inputs
    end = z.shape[0] - 1 if variable_duration else z.shape[0]
    params = z[(n + q) * N:end]
    if variable_duration:
        return states, r, params, float(z[-1])
    return states, r, params
