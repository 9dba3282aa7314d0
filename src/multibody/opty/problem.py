"""opty 1.5's ``Problem``: implicit equations collocated, compiled to C, solved by IPOPT.

The user's equations ``f(x', x, r, p, t) = 0`` (a SymPy Matrix) are
discretized as opty does (backward Euler or the midpoint rule between
neighbouring nodes), cut into :class:`multibody.optimize.collocation.Block`
s — one per interval, one for the instance constraints, one per node for a
symbolic objective — and compiled with their sparse Jacobian and exact
Hessian by :func:`multibody.optimize.c_problem.compile_blocks`. The free
vector has opty's layout: each state over the nodes, each unknown input
trajectory over the nodes, the unknown parameters (sorted by name), and the
node time interval last when it is a symbol.

Examples
--------
>>> import sympy as sm
>>> t = sm.symbols('t')
>>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
>>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
>>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 11, 0.1,
...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)), time_symbol=t)
>>> prob.num_free, prob.collocator.unknown_input_trajectories
(33, (f(t),))
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import sympy as sm
import sympy.physics.mechanics as me

from ..optimize.c_problem import CompiledBlocks, compile_blocks, sparsity
from ..optimize.collocation import Block
from ..optimize.solvers import IPOPT_STATUS, fast_options, worth_retrying
from .guess import linear_initial_guess
from .utils import create_objective_function, integrand_of, method_name, quadrature_weights

__all__ = ["Problem", "ConstraintCollocator", "OptyInputError"]


class OptyInputError(ValueError):
    """A problem opty's API cannot take, said in words.

    Examples
    --------
    >>> import sympy as sm
    >>> t = sm.symbols('t')
    >>> x = sm.Function('x')
    >>> Problem(lambda z: 0.0, lambda z: z * 0, sm.Matrix([x(t).diff(t)]), (x(t),), 1, 0.1,
    ...         time_symbol=t)
    Traceback (most recent call last):
    ...
    multibody.opty.problem.OptyInputError: num_nodes must be an integer of 2 or more, not 1
    """


def _sorted(symbols: Any) -> tuple:
    return tuple(sorted(symbols, key=str))


def _functions_of(expr: sm.Basic, t: sm.Symbol) -> set:
    """The applied functions of time alone, ``x(t)``, in ``expr``."""
    return {f for f in expr.atoms(sm.Function)
            if isinstance(f, sm.core.function.AppliedUndef) and f.args == (t,)}


class ConstraintCollocator:
    """What opty's ``Problem.collocator`` tells: the symbols, sizes and the layout.

    Made by :class:`Problem`, from its parameters of the same names.

    Parameters
    ----------
    equations_of_motion : sympy.Matrix
        ``f(x', x, r, p, t) = 0``.
    state_symbols : sequence
        The states.
    num_nodes : int
        The number of nodes.
    node_time_interval : float or sympy.Symbol
        The interval (a symbol when it is free).
    known_parameter_map, known_trajectory_map : dict
        The constants and inputs given.
    instance_constraints : sequence
        Expressions of states at given times.
    time_symbol : sympy.Symbol
        The time.
    integration_method : str
        ``'backward euler'`` or ``'midpoint'``.

    Attributes
    ----------
    eom : sympy.Matrix
        The equations, ``f(x', x, r, p, t) = 0``.
    state_symbols, known_input_trajectories, unknown_input_trajectories : tuple
        The states, the inputs given by ``known_trajectory_map`` and the
        others (free, sorted by name).
    known_parameters, unknown_parameters : tuple
        The constants given by ``known_parameter_map`` and the free ones.
    num_states, num_nodes, num_free, num_constraints : int
    node_time_interval : float or sympy.Symbol
    time_symbol : sympy.Symbol
    integration_method : str

    Raises
    ------
    OptyInputError
        For equations that are not a SymPy Matrix (one per state), states
        that are not functions of time, ``num_nodes`` below 2, an interval
        that is not positive, known trajectories of the wrong shape, or
        instance constraints off the nodes.

    Examples
    --------
    >>> import sympy as sm
    >>> t = sm.symbols('t')
    >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
    >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
    >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
    ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
    ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
    >>> c = prob.collocator
    >>> c.num_states, c.num_nodes, c.unknown_input_trajectories
    (2, 5, (f(t),))
    """

    def __init__(self, equations_of_motion: Any, state_symbols: Sequence, num_nodes: int,
                 node_time_interval: Any, known_parameter_map: Mapping,
                 known_trajectory_map: Mapping, instance_constraints: Sequence,
                 time_symbol: sm.Symbol, integration_method: str) -> None:
        self.time_symbol = t = time_symbol
        self.integration_method = method_name(integration_method)
        if not isinstance(equations_of_motion, sm.MatrixBase):
            try:
                equations_of_motion = sm.Matrix(equations_of_motion)
            except (TypeError, ValueError, sm.SympifyError):
                raise OptyInputError("equations_of_motion must be a SymPy Matrix (a column "
                                     "of expressions f(x', x, r, p, t) = 0)") from None
        self.eom = sm.Matrix(equations_of_motion).reshape(len(equations_of_motion), 1)
        self.state_symbols = tuple(state_symbols)
        self.num_states = len(self.state_symbols)
        for s in self.state_symbols:
            if not (isinstance(s, sm.core.function.AppliedUndef) and s.args == (t,)):
                raise OptyInputError(f"the state {s} is not a function of the time symbol "
                                     f"{t} alone, like x({t})")
        if self.eom.shape[0] != self.num_states:
            raise OptyInputError(f"there are {self.eom.shape[0]} equations of motion for "
                                 f"{self.num_states} states: opty needs as many of each")
        if not isinstance(num_nodes, (int, np.integer)) or num_nodes < 2:
            raise OptyInputError(f"num_nodes must be an integer of 2 or more, not {num_nodes!r}")
        self.num_nodes = int(num_nodes)
        if isinstance(node_time_interval, sm.Symbol):
            self.node_time_interval: Any = node_time_interval
        else:
            try:
                value = float(node_time_interval)
            except (TypeError, ValueError):
                raise OptyInputError("node_time_interval must be a positive number or a SymPy "
                                     f"Symbol, not {node_time_interval!r}") from None
            if not value > 0:
                raise OptyInputError(f"node_time_interval must be positive, not {value}")
            self.node_time_interval = value
        self.known_parameter_map = dict(known_parameter_map)
        self.known_trajectory_map = dict(known_trajectory_map)
        for s, v in self.known_trajectory_map.items():
            arr = np.asarray(v, dtype=float)
            if arr.shape != (self.num_nodes,):
                raise OptyInputError(f"known_trajectory_map[{s}] has shape {arr.shape}; it must "
                                     f"have one value per node, ({self.num_nodes},)")
            if not np.all(np.isfinite(arr)):
                raise OptyInputError(f"known_trajectory_map[{s}] has NaN or infinite values")
            self.known_trajectory_map[s] = arr
        functions = _functions_of(self.eom, t) - set(self.state_symbols)
        unknown_known = set(self.known_trajectory_map) - functions
        if unknown_known:
            raise OptyInputError("known_trajectory_map has trajectories the equations do not "
                                 f"have: {sorted(map(str, unknown_known))}")
        self.known_input_trajectories = _sorted(self.known_trajectory_map)
        self.unknown_input_trajectories = _sorted(functions - set(self.known_trajectory_map))
        self.input_trajectories = self.known_input_trajectories + self.unknown_input_trajectories
        derivatives = {d.expr for d in self.eom.atoms(sm.Derivative)}
        if derivatives - set(self.state_symbols):
            raise OptyInputError("the equations take time derivatives of what is not a state: "
                                 f"{sorted(map(str, derivatives - set(self.state_symbols)))}")
        constants = set(self.eom.free_symbols) - {t}
        if isinstance(self.node_time_interval, sm.Symbol):
            constants.discard(self.node_time_interval)
        bad = set(self.known_parameter_map) - constants
        if bad:
            raise OptyInputError("known_parameter_map has symbols the equations do not have: "
                                 f"{sorted(map(str, bad))}")
        for s, v in self.known_parameter_map.items():
            if not math.isfinite(float(v)):
                raise OptyInputError(f"known_parameter_map[{s}] = {v} is not a finite number")
        self.known_parameters = _sorted(self.known_parameter_map)
        self.unknown_parameters = _sorted(constants - set(self.known_parameter_map))
        n, q, N = self.num_states, len(self.unknown_input_trajectories), self.num_nodes
        self.num_unknown_input_trajectories = q
        self.num_free = (n + q) * N + len(self.unknown_parameters) + \
            (1 if isinstance(self.node_time_interval, sm.Symbol) else 0)
        self.instance_constraints = tuple(sm.sympify(c) for c in instance_constraints)
        self.num_instance_constraints = len(self.instance_constraints)
        self.num_constraints = n * (N - 1) + self.num_instance_constraints

    @property
    def free_duration(self) -> bool:
        """Whether the node time interval is a free variable.

        Examples
        --------
        >>> import sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> c = prob.collocator
        >>> c.free_duration
        False
        """
        return isinstance(self.node_time_interval, sm.Symbol)

    def trajectory_index(self, symbol: Any) -> int:
        """Where the trajectory ``symbol`` starts in the free vector.

        Parameters
        ----------
        symbol : sympy expression
            A state or an unknown input trajectory.

        Returns
        -------
        int
            The index of its first node.

        Raises
        ------
        OptyInputError
            For another symbol.

        Examples
        --------
        >>> import sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> c = prob.collocator
        >>> c.trajectory_index(f(t))        # after x's and v's 5 nodes each
        10
        """
        order = self.state_symbols + self.unknown_input_trajectories
        if symbol not in order:
            raise OptyInputError(f"{symbol} is neither a state nor an unknown input trajectory")
        return order.index(symbol) * self.num_nodes

    def node_of(self, argument: Any, what: Any) -> int:
        """The node at time ``argument`` (a number, or a multiple of a free interval).

        Parameters
        ----------
        argument : number or sympy expression
            The time.
        what : object
            The instance constraint, for the messages.

        Returns
        -------
        int
            The node's index.

        Raises
        ------
        OptyInputError
            For a time that is not at a node.

        Examples
        --------
        >>> import sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> c = prob.collocator
        >>> c.node_of(0.5, x(0.5))
        2
        """
        h = self.node_time_interval
        arg = sm.sympify(argument)
        if self.free_duration:
            ratio = sm.simplify(arg / h)
            if arg == 0:
                ratio = sm.S.Zero
            if not ratio.is_number:
                raise OptyInputError(f"the instance constraint {what}: with a free interval "
                                     f"{h} its times must be multiples of it, like x(0*{h}) or "
                                     f"x((num_nodes - 1)*{h}), not {arg}")
            position = float(ratio)
        else:
            if not arg.is_number:
                raise OptyInputError(f"the instance constraint {what}: its time {arg} is not "
                                     "a number")
            position = float(arg) / float(h)
        node = round(position)
        if abs(position - node) > 1e-6 * max(1.0, abs(position)) or \
                not 0 <= node < self.num_nodes:
            raise OptyInputError(f"the instance constraint {what}: time {arg} is not at a node "
                                 f"(nodes 0 to {self.num_nodes - 1})")
        return node


class Problem:
    """opty 1.5's ``Problem``: a direct-collocation optimal control problem for IPOPT.

    Parameters
    ----------
    obj : callable or sympy.Expr
        ``obj(free)`` or ``obj(problem, free)`` → float; or a SymPy
        ``Integral(g, t)`` (then ``obj_grad`` is ignored and both come from
        :func:`~multibody.opty.utils.create_objective_function`, and the
        exact Hessian includes the objective).
    obj_grad : callable or None
        ``obj_grad(free)`` or ``obj_grad(problem, free)`` → ndarray.
    equations_of_motion : sympy.Matrix
        ``f(x', x, r, p, t) = 0``, first order, implicit.
    state_symbols : sequence
        The states ``x(t)``.
    num_nodes : int
        The number of nodes.
    node_time_interval : float or sympy.Symbol
        A symbol makes the interval (and so the duration) free.
    known_parameter_map : dict, optional
        ``{p: value}``; the other constants are free.
    known_trajectory_map : dict, optional
        ``{r(t): array over the nodes}``; the other inputs are free.
    instance_constraints : sequence, optional
        Expressions ``= 0`` of states at given times: ``x(0.0)``,
        ``x(duration) - 1``, with a free interval ``x(0*h)``,
        ``x((num_nodes - 1)*h)``.
    time_symbol : sympy.Symbol, optional
        Default ``dynamicsymbols._t``.
    tmp_dir : str, optional
        Accepted and unused (opty's build directory).
    integration_method : {'backward euler', 'midpoint'}
        The collocation scheme.
    parallel : bool, default False
        Accepted and unused.
    bounds : dict, optional
        ``{symbol: (lo, hi)}`` for states, unknown inputs, unknown
        parameters and a free interval.
    show_compile_output : bool, default False
        Accepted and unused.
    backend : str
        Accepted; there is one (compiled C) path.
    eom_bounds : dict, optional
        ``{index of an equation: (lo, hi)}``: that equation's defects must lie
        in ``[lo, hi]`` at every interval instead of being 0 (opty's; for
        path constraints written as equations, ``{3: (0.0, np.inf)}``).
    **unsupported
        Any other of opty's keywords: a ``TypeError`` names them.

    Raises
    ------
    TypeError
        For an unsupported keyword.
    OptyInputError
        For bad bounds or ``eom_bounds``, an objective of other symbols,
        and the input :class:`ConstraintCollocator` refuses.

    Examples
    --------
    See the module's example.
    """

    INF = 10e19

    def __init__(self, obj: Any, obj_grad: Callable | None, equations_of_motion: Any,
                 state_symbols: Sequence, num_nodes: int, node_time_interval: Any,
                 known_parameter_map: Mapping | None = None,
                 known_trajectory_map: Mapping | None = None,
                 instance_constraints: Sequence | None = None,
                 time_symbol: sm.Symbol | None = None, tmp_dir: Any = None,
                 integration_method: str = "backward euler", parallel: bool = False,
                 bounds: Mapping | None = None, show_compile_output: bool = False,
                 backend: str = "cython", eom_bounds: Mapping | None = None,
                 **unsupported: Any) -> None:
        if unsupported:
            raise TypeError(f"Problem() got arguments multibody.opty does not support: "
                            f"{', '.join(sorted(unsupported))}")
        t = me.dynamicsymbols._t if time_symbol is None else time_symbol
        self.collocator = ConstraintCollocator(
            equations_of_motion, state_symbols, num_nodes, node_time_interval,
            known_parameter_map or {}, known_trajectory_map or {}, instance_constraints or (),
            t, integration_method)
        c = self.collocator
        self.num_free = c.num_free
        self.num_constraints = c.num_constraints
        self.bounds = dict(bounds or {})
        self._check_eom_bounds(eom_bounds)
        self.obj_value: list[float] = []
        self._options: dict[str, Any] = {}
        self._symbolic_integrand: sm.Expr | None = None
        if isinstance(obj, sm.Basic):
            self._symbolic_integrand = integrand_of(obj, t)
            o, g = create_objective_function(
                obj, c.state_symbols, c.unknown_input_trajectories, c.unknown_parameters,
                c.num_nodes, c.node_time_interval, c.integration_method, t)
            self._obj, self._obj_grad = o, g
        else:
            if not callable(obj) or not callable(obj_grad):
                raise OptyInputError("obj and obj_grad must be functions of the free vector "
                                     "(or obj a SymPy Integral and obj_grad None)")
            self._obj, self._obj_grad = self._bind(obj), self._bind(obj_grad)
        self._build()
        self._bounds()

    def _check_eom_bounds(self, eom_bounds: Mapping | None) -> None:
        """opty's ``eom_bounds``, checked; the constraints' bounds (opty's row order)."""
        c = self.collocator
        n_eom, N = c.eom.shape[0], c.num_nodes
        self.eom_bounds = None if eom_bounds is None else dict(eom_bounds)
        lower = np.zeros(self.num_constraints)
        upper = np.zeros(self.num_constraints)
        wrong = [k for k in (eom_bounds or {}) if k not in range(n_eom)]
        if wrong:
            raise OptyInputError(f"Keys {wrong} in eom_bounds do not correspond to equations "
                                 f"of motion (there are {n_eom}: give indices 0 to "
                                 f"{n_eom - 1})")
        for k, pair in (eom_bounds or {}).items():
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError):
                raise OptyInputError(f"eom_bounds[{k}] must be a pair (lower, upper), not "
                                     f"{pair!r}") from None
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise OptyInputError(f"eom_bounds[{k}] = ({lo}, {hi}): the lower bound must "
                                     "not exceed the upper")
            lower[k * (N - 1):(k + 1) * (N - 1)] = lo
            upper[k * (N - 1):(k + 1) * (N - 1)] = hi
        self._con_lower, self._con_upper = lower, upper

    def _bind(self, f: Callable) -> Callable:
        """``f(free)`` as it is, ``f(problem, free)`` with this problem bound."""
        try:
            n = len(inspect.signature(f).parameters)
        except (TypeError, ValueError):
            n = 1
        return (lambda free: f(self, free)) if n == 2 else f

    # --- the blocks ----------------------------------------------------------------

    def _build(self) -> None:
        c = self.collocator
        t, n = c.time_symbol, c.num_states
        known_r, unknown_r = c.known_input_trajectories, c.unknown_input_trajectories
        p_free = c.unknown_parameters
        free_h = c.free_duration
        h = c.node_time_interval if free_h else sm.Symbol("h_interval", real=True,
                                                           positive=True)
        hvar = (h,) if free_h else ()
        hpar = () if free_h else (h,)

        def point(label: str) -> tuple[tuple, tuple, tuple]:
            x = tuple(sm.symbols(f"x{label}_0:{n}", real=True))
            r = tuple(sm.symbols(f"r{label}_0:{len(unknown_r)}", real=True)) if unknown_r else ()
            k = tuple(sm.symbols(f"k{label}_0:{len(known_r)}", real=True)) if known_r else ()
            return x, r, k

        xa, ra, ka = point("a")
        xb, rb, kb = point("b")
        s = sm.Symbol("node", real=True)   # the time of the interval's end is s * h
        half = sm.Rational(1, 2)
        if c.integration_method == "backward euler":
            xe, re, ke, te = xb, rb, kb, s * h
        else:
            xe = tuple(half * (a + b) for a, b in zip(xa, xb))
            re = tuple(half * (a + b) for a, b in zip(ra, rb))
            ke = tuple(half * (a + b) for a, b in zip(ka, kb))
            te = (s - half) * h
        rule: dict = {sm.Derivative(x, t): (b - a) / h
                      for x, a, b in zip(c.state_symbols, xa, xb)}
        rule.update(zip(c.state_symbols, xe))
        rule.update(zip(unknown_r, re))
        rule.update(zip(known_r, ke))
        defects = [e.subs(rule).subs(t, te) for e in c.eom]
        blocks = [Block("interval", (*xa, *ra, *xb, *rb, *p_free, *hvar),
                        (*ka, *kb, s, *hpar), tuple(defects), sm.S.Zero)]
        self._interval_index = self._interval_instances()
        # The instance constraints: one block, one instance, on the free entries they read.
        entries: dict[int, sm.Symbol] = {}
        replaced = []
        for con in c.instance_constraints:
            rule_i: dict = {}
            for f in con.atoms(sm.Function):
                if not isinstance(f, sm.core.function.AppliedUndef) or f.args == (t,):
                    continue
                base = f.func(t)
                if base not in c.state_symbols + unknown_r:
                    raise OptyInputError(f"the instance constraint {con}: {f} is neither a "
                                         "state nor an unknown input trajectory at a time")
                j = c.trajectory_index(base) + c.node_of(f.args[0], con)
                entries.setdefault(j, sm.Symbol(f"v_{j}", real=True))
                rule_i[f] = entries[j]
            e = con.xreplace(rule_i)
            left = _functions_of(e, t)
            if left:
                raise OptyInputError(f"the instance constraint {con} has {sorted(map(str, left))} "
                                     "at no particular time: give each a time, like x(0.0)")
            extra = e.free_symbols - set(entries.values()) - set(p_free) - set(hvar) \
                - set(c.known_parameters)
            if extra:
                raise OptyInputError(f"the instance constraint {con} has unknown symbols "
                                     f"{sorted(map(str, extra))}")
            replaced.append(e)
        self._instance_cols = np.array(sorted(entries), dtype=np.intp)
        self._has_instance = bool(replaced)
        glob = self._global_index()
        if replaced:
            blocks.append(Block("instance", (*(entries[j] for j in sorted(entries)),
                                             *p_free, *hvar), hpar, tuple(replaced), sm.S.Zero))
        # A symbolic objective goes into the C too (its exact Hessian with it).
        self._has_objective = self._symbolic_integrand is not None
        if self._symbolic_integrand is not None:
            x, r, k = point("")
            w = sm.Symbol("weight", real=True)
            g = self._symbolic_integrand.xreplace(
                {**dict(zip(c.state_symbols, x)), **dict(zip(unknown_r, r)),
                 **dict(zip(known_r, k))}).subs(t, s * h)
            if _functions_of(g, t):
                raise OptyInputError(f"the objective has trajectories that are not in the "
                                     f"problem: {sorted(map(str, _functions_of(g, t)))}")
            blocks.append(Block("objective", (*x, *r, *p_free, *hvar), (*k, w, s, *hpar), (),
                                w * h * g))
        self.blocks = blocks
        known = c.known_parameters
        self._constants = np.array([float(c.known_parameter_map[p]) for p in known])
        self.compiled: CompiledBlocks = compile_blocks(blocks, known)
        self._instances = self._instance_arrays(glob)
        self._sparsity()

    def _interval_instances(self) -> np.ndarray:
        c = self.collocator
        n, q, N = c.num_states, c.num_unknown_input_trajectories, c.num_nodes
        nodes = np.arange(N)
        rows = [j * N + nodes for j in range(n + q)]        # (n + q, N) indices
        per_node = np.array(rows).T                           # (N, n + q)
        return np.hstack([per_node[:-1], per_node[1:]])

    def _global_index(self) -> np.ndarray:
        c = self.collocator
        start = (c.num_states + c.num_unknown_input_trajectories) * c.num_nodes
        return np.arange(start, c.num_free)

    def _instance_arrays(self, glob: np.ndarray) -> dict:
        c = self.collocator
        N = c.num_nodes
        hpar = [] if c.free_duration else [float(c.node_time_interval)]
        known = np.array([c.known_trajectory_map[s] for s in c.known_input_trajectories]
                         ).reshape(len(c.known_input_trajectories), N).T
        idx = np.hstack([self._interval_index, np.tile(glob, (N - 1, 1))])
        par = np.column_stack([known[:-1], known[1:], np.arange(1, N),
                               np.tile(hpar, (N - 1, 1))])
        out = {"interval": (idx, par)}
        if self._has_instance:
            out["instance"] = (np.concatenate([self._instance_cols, glob])[None, :],
                               np.array([hpar or [0.0]]))
        if self._has_objective:
            per_node = np.array([j * N + np.arange(N) for j in
                                 range(c.num_states + c.num_unknown_input_trajectories)]).T
            w = quadrature_weights(N, c.integration_method)
            out["objective"] = (np.hstack([per_node, np.tile(glob, (N, 1))]),
                                np.column_stack([known, w, np.arange(N),
                                                 np.tile(hpar, (N, 1))]))
        return {k: (np.ascontiguousarray(i, dtype=np.intp), np.ascontiguousarray(p, dtype=float))
                for k, (i, p) in out.items()}

    def _sparsity(self) -> None:
        layout = sparsity(self._instances, self.compiled.structures, self.num_free)
        assert layout.n_constraints == self.num_constraints
        self._slices, self._shapes = layout.rows, layout.shapes
        self._jac_rows, self._jac_cols = layout.jacobian_rows, layout.jacobian_cols
        self._hess_rows, self._hess_cols = layout.hessian_rows, layout.hessian_cols
        self._h_inverse = layout.hessian_inverse

    def _bounds(self) -> None:
        c = self.collocator
        lower = np.full(self.num_free, -self.INF)
        upper = np.full(self.num_free, self.INF)
        params = list(c.unknown_parameters) + ([c.node_time_interval] if c.free_duration else [])
        start = (c.num_states + c.num_unknown_input_trajectories) * c.num_nodes
        for symbol, pair in self.bounds.items():
            try:
                lo, hi = (float(v) for v in pair)
            except (TypeError, ValueError):
                raise OptyInputError(f"bounds[{symbol}] must be a pair (lower, upper), "
                                     f"not {pair!r}") from None
            if math.isnan(lo) or math.isnan(hi) or lo > hi:
                raise OptyInputError(f"bounds[{symbol}] = ({lo}, {hi}): the lower bound must "
                                     "not exceed the upper")
            if symbol in c.state_symbols + c.unknown_input_trajectories:
                j = c.trajectory_index(symbol)
                where = slice(j, j + c.num_nodes)
            elif symbol in params:
                k = start + params.index(symbol)
                where = slice(k, k + 1)
            else:
                raise OptyInputError(f"bounds has {symbol}, which is not a state, an unknown "
                                     "input trajectory, an unknown parameter or a free interval")
            lower[where], upper[where] = lo, hi
        self.lower_bound, self.upper_bound = lower, upper

    # --- the nonlinear program -----------------------------------------------------

    def _each(self, free: np.ndarray) -> Any:
        z = np.ascontiguousarray(free, dtype=float)
        if z.shape != (self.num_free,):
            raise OptyInputError(f"the free vector has shape {z.shape}; this problem has "
                                 f"{self.num_free} free values")
        for name, (index, params) in self._instances.items():
            yield name, np.ascontiguousarray(z[index]), params

    def obj(self, free: np.ndarray) -> float:
        """The objective at ``free``.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.

        Returns
        -------
        float
            ``J(free)``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.obj(z)                 # f = 1 at the nodes of the guess
        1.0
        """
        return float(self._obj(free))

    def gradient(self, free: np.ndarray) -> np.ndarray:
        """The objective's gradient at ``free``.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.

        Returns
        -------
        numpy.ndarray
            ``(num_free,)``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.gradient(z).shape
        (15,)
        """
        return np.asarray(self._obj_grad(free), dtype=float)

    def con(self, free: np.ndarray) -> np.ndarray:
        """The constraints at ``free``: the defects interval by interval, then the instances.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.

        Returns
        -------
        numpy.ndarray
            ``(num_constraints,)``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.con(z).shape           # 2 equations x 4 intervals, 4 instances
        (12,)
        """
        out = np.empty(self.num_constraints)
        for name, V, P in self._each(free):
            if name == "objective":
                continue
            values, _ = self.compiled.evaluate(name, V, P, self._constants)
            out[self._slices[name]] = values.T.ravel() if name == "interval" else values.ravel()
        return out

    def constraints(self, free: np.ndarray) -> np.ndarray:
        """cyipopt's name of :meth:`con`.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.

        Returns
        -------
        numpy.ndarray
            ``(num_constraints,)``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> np.array_equal(prob.constraints(z), prob.con(z))
        True
        """
        return self.con(free)

    def jacobianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows and columns of the constraints' Jacobian's nonzeros.

        Returns
        -------
        tuple of numpy.ndarray
            ``(rows, cols)``, in the order of :meth:`jacobian`'s values.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> rows, cols = prob.jacobianstructure()
        >>> rows.shape
        (28,)
        """
        return self._con_rows(), self._jac_cols

    def _con_rows(self) -> np.ndarray:
        # Rows in opty's order: equation by equation over the intervals, then the instances.
        rows = self._jac_rows.copy()
        s = self._slices["interval"]
        n_int, nc = self._shapes["interval"]
        inside = (rows >= s.start) & (rows < s.stop)
        local = rows[inside] - s.start
        rows[inside] = s.start + (local % nc) * n_int + local // nc
        return rows

    def jacobian(self, free: np.ndarray) -> np.ndarray:
        """The constraints' Jacobian's nonzeros at :meth:`jacobianstructure`.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.

        Returns
        -------
        numpy.ndarray
            The nonzeros, in :meth:`jacobianstructure`'s order.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.jacobian(z).shape
        (28,)
        """
        values = []
        for name, V, P in self._each(free):
            if name == "objective":
                continue
            values.append(self.compiled.jacobian(name, V, P, self._constants)[0].ravel())
        return np.concatenate(values) if values else np.zeros(0)

    def hessianstructure(self) -> tuple[np.ndarray, np.ndarray]:
        """The rows and columns (lower triangle) of the Lagrangian's Hessian.

        Returns
        -------
        tuple of numpy.ndarray
            ``(rows, cols)``, in the order of :meth:`hessian`'s values.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> rows, cols = prob.hessianstructure()
        >>> bool((rows >= cols).all())
        True
        """
        return self._hess_rows, self._hess_cols

    def hessian(self, free: np.ndarray, lagrange: np.ndarray, obj_factor: float) -> np.ndarray:
        """``σ ∇²J + Σ λ_i ∇²c_i`` (J's part only when the objective is symbolic).

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.
        lagrange : numpy.ndarray
            ``λ``, one per constraint.
        obj_factor : float
            ``σ``.

        Returns
        -------
        numpy.ndarray
            The nonzeros, in :meth:`hessianstructure`'s order.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.hessian(z, np.zeros(prob.num_constraints), 1.0).shape
        (5,)
        """
        lam = np.asarray(lagrange, dtype=float)
        values = []
        for name, V, P in self._each(free):
            n_inst, nc = self._shapes[name]
            if name == "interval":   # opty's row order back to the blocks'
                lam_b = np.ascontiguousarray(lam[self._slices[name]].reshape(nc, n_inst).T)
            elif nc:
                lam_b = np.ascontiguousarray(lam[self._slices[name]].reshape(n_inst, nc))
            else:
                lam_b = np.zeros(n_inst)
            values.append(self.compiled.hessian(name, V, P, self._constants, lam_b,
                                                obj_factor).ravel())
        every = np.concatenate(values) if values else np.zeros(0)
        return np.bincount(self._h_inverse, weights=every, minlength=self._hess_rows.size)

    def objective(self, free: np.ndarray) -> float:
        """cyipopt's name of :meth:`obj`.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``): the states node by node, the
            unknown inputs, the unknown parameters, a free interval.

        Returns
        -------
        float
            ``J(free)``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.objective(z)
        1.0
        """
        return self.obj(free)

    def intermediate(self, alg_mod: int, iter_count: int, obj_value: float,
                     *args: Any) -> bool:
        """Records the objective per iteration (for :meth:`plot_objective_value`).

        Parameters
        ----------
        alg_mod : int
            IPOPT's algorithm mode.
        iter_count : int
            The iteration.
        obj_value : float
            The objective there.
        *args
            IPOPT's other figures of the iteration (ignored).

        Returns
        -------
        bool
            True: go on.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.intermediate(0, 0, 1.0)
        True
        """
        self.obj_value.append(float(obj_value))
        return True

    # --- opty's methods ------------------------------------------------------------

    def add_option(self, name: str, value: Any) -> None:
        """An IPOPT option for :meth:`solve` (``'tol'``, ``'max_iter'``, ...).

        Parameters
        ----------
        name : str
            IPOPT's name of the option.
        value : str, int or float
            Its value.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.add_option('max_iter', 500)
        """
        self._options[str(name)] = value

    def solve(self, free: np.ndarray, lagrange: Any = (), zl: Any = (), zu: Any = (),
              respect_bounds: bool = False) -> tuple[np.ndarray, dict]:
        """Solve from the guess ``free``; returns ``(solution, info)`` as cyipopt does.

        ``info`` has ``x``, ``g``, ``obj_val``, ``mult_g``, ``mult_x_L``,
        ``mult_x_U``, ``status`` and ``status_msg`` (bytes). With the exact
        Hessian (a symbolic objective) IPOPT runs with
        :data:`multibody.optimize.solvers.IPOPT_FAST` unless
        :meth:`add_option` set those options, and once more with IPOPT's own
        values if that run fails.

        Parameters
        ----------
        free : numpy.ndarray
            The initial guess (``num_free``).
        lagrange, zl, zu : sequence of float, optional
            Starting multipliers of the constraints and of the lower and
            upper bounds (cyipopt's).
        respect_bounds : bool, default False
            Check the guess against the bounds first (:meth:`check_bounds_conflict`).

        Returns
        -------
        solution : numpy.ndarray
            The free values found.
        info : dict
            IPOPT's report, as above.

        Raises
        ------
        ImportError
            Without cyipopt.
        OptyInputError
            For a guess of the wrong shape, a guess outside the bounds with
            ``respect_bounds``, or an exact Hessian asked for without a
            symbolic objective.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> solution, info = prob.solve(z)            # doctest: +SKIP
        """
        try:
            import cyipopt
        except ImportError:
            raise ImportError("multibody.opty needs IPOPT: pip install 'multibody[optimize]' "
                              "(or pip install cyipopt-wheels)") from None
        z0 = np.asarray(free, dtype=float)
        if z0.shape != (self.num_free,):
            raise OptyInputError(f"the initial guess has shape {z0.shape}; this problem has "
                                 f"{self.num_free} free values (Problem.num_free)")
        if respect_bounds:
            self.check_bounds_conflict(z0)
        # An exact Hessian when all of it is known (a symbolic objective), else
        # opty's default, IPOPT's limited-memory approximation.
        settings: dict[str, Any] = {"print_level": 0, "sb": "yes", "hessian_approximation":
                                    "exact" if self._has_objective else "limited-memory"}
        settings.update(self._options)
        if settings["hessian_approximation"] == "exact" and not self._has_objective:
            raise OptyInputError("hessian_approximation='exact' needs a symbolic objective "
                                 "(pass obj as a SymPy Integral): obj_grad has no Hessian")
        # multibody.optimize's options with the exact Hessian, and IPOPT's own
        # once more if a run fails with them (optimize.solvers).
        fast = fast_options(settings)
        self.solve_seconds = 0.0
        for extra in (fast, {}) if fast else ({},):
            nlp = cyipopt.Problem(n=self.num_free, m=self.num_constraints, problem_obj=self,
                                  lb=self.lower_bound, ub=self.upper_bound,
                                  cl=self._con_lower, cu=self._con_upper)
            for name, value in {**settings, **extra}.items():
                nlp.add_option(name, value)
            self.obj_value = []
            start = time.perf_counter()
            x, info = nlp.solve(z0, lagrange=list(lagrange), zl=list(zl), zu=list(zu))
            self.solve_seconds += time.perf_counter() - start
            if int(info["status"]) in (0, 1) or not worth_retrying(int(info["status"])):
                break
        info = dict(info)
        status = int(info["status"])
        if not isinstance(info.get("status_msg"), bytes):
            info["status_msg"] = IPOPT_STATUS.get(status, f"IPOPT status {status}").encode()
        return np.asarray(x), info

    def create_linear_initial_guess(self, end_time: float = 1.0) -> np.ndarray:
        """opty's guess: the states in straight lines between their instance values.

        Unknown inputs, parameters and a free interval with bounds in the
        middle of them; a free interval without, ``end_time / (num_nodes -
        1)``; the rest 0 (see :mod:`multibody.opty.guess`).

        Parameters
        ----------
        end_time : float, default 1.0
            The duration a free interval without bounds is guessed from.

        Returns
        -------
        numpy.ndarray
            The guess (``num_free``).

        Examples
        --------
        >>> import sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> prob.create_linear_initial_guess().reshape(3, 5).tolist()[::2]
        [[0.0, 0.25, 0.5, 0.75, 1.0], [1.0, 1.0, 1.0, 1.0, 1.0]]
        """
        return linear_initial_guess(self.collocator, self.bounds, end_time)

    def check_bounds_conflict(self, free: np.ndarray) -> None:
        """opty's check: a ValueError naming the free values of ``free`` outside their bounds.

        (Reversed bounds and ``eom_bounds`` are refused when the problem is made.)

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``).

        Raises
        ------
        OptyInputError
            A ValueError, for values outside their bounds or of the wrong shape.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.check_bounds_conflict(z)              # f = 1 is within (-2, 4)
        >>> prob.check_bounds_conflict(np.full(15, 10.0))
        Traceback (most recent call last):
        ...
        multibody.opty.problem.OptyInputError: The initial guesses for [f(t)] are in conflict ...
        """
        z = np.asarray(free, dtype=float)
        if z.shape != (self.num_free,):
            raise OptyInputError(f"the initial guess has shape {z.shape}; this problem has "
                                 f"{self.num_free} free values (Problem.num_free)")
        outside = [s for s in self.bounds
                   if ((z[self._where(s)] < self.lower_bound[self._where(s)]) |
                       (z[self._where(s)] > self.upper_bound[self._where(s)])).any()]
        if outside:
            raise OptyInputError(f"The initial guesses for {outside} are in conflict with "
                                 "their bounds.")

    def time_vector(self, solution: np.ndarray | None = None, start_time: float = 0.0
                    ) -> np.ndarray:
        """The times of the nodes (a free interval's value taken from ``solution``).

        Parameters
        ----------
        solution : numpy.ndarray, optional
            The free values; needed when the interval is free.
        start_time : float, default 0.0
            The first node's time.

        Returns
        -------
        numpy.ndarray
            ``(num_nodes,)``.

        Raises
        ------
        OptyInputError
            For a free interval without ``solution``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.time_vector()
        array([0.  , 0.25, 0.5 , 0.75, 1.  ])
        """
        c = self.collocator
        if c.free_duration:
            if solution is None:
                raise OptyInputError("the node time interval is free: pass the solution to "
                                     "time_vector(solution=...)")
            h = float(np.asarray(solution)[-1])
        else:
            h = float(c.node_time_interval)
        return start_time + h * np.arange(c.num_nodes)

    def parse_free(self, free: np.ndarray) -> tuple:
        """``(states (n, N), unknown inputs (q, N), unknown parameters[, interval])``.

        One unknown input comes back as a 1-D array, as in opty.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``).

        Returns
        -------
        tuple
            ``(states, unknown inputs, unknown parameters)``, and the
            interval when it is free.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> states, inputs, parameters = prob.parse_free(z)
        >>> states.shape, inputs.shape, parameters.shape
        ((2, 5), (5,), (0,))
        """
        c = self.collocator
        z = np.asarray(free, dtype=float)
        n, q, N = c.num_states, c.num_unknown_input_trajectories, c.num_nodes
        states = z[:n * N].reshape(n, N)
        inputs = z[n * N:(n + q) * N].reshape(q, N)
        r: np.ndarray = inputs[0] if q == 1 else inputs
        params = z[(n + q) * N:(n + q) * N + len(c.unknown_parameters)]
        if c.free_duration:
            return states, r, params, float(z[-1])
        return states, r, params

    def extract_values(self, free: np.ndarray, *symbols: Any) -> Any:
        """The values of trajectories or free parameters in ``free``, one after another.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``).
        *symbols : sympy expression
            States, unknown inputs or unknown parameters.

        Returns
        -------
        numpy.ndarray or float
            Their values concatenated (a float for one parameter).

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.extract_values(z, x(t))
        array([0.  , 0.25, 0.5 , 0.75, 1.  ])
        """
        pieces = [np.atleast_1d(np.asarray(free)[self._where(s)]) for s in symbols]
        out = np.concatenate(pieces)
        return float(out[0]) if out.size == 1 and len(symbols) == 1 and \
            self._where(symbols[0]).stop - self._where(symbols[0]).start == 1 else out

    def fill_free(self, free: np.ndarray, values: Any, *symbols: Any) -> np.ndarray:
        """Put ``values`` into ``free`` at ``symbols`` (in place); returns ``free``.

        Parameters
        ----------
        free : numpy.ndarray
            The free values (``num_free``).
        values : array_like
            Their values, concatenated in the order of ``symbols``.
        *symbols : sympy expression
            States, unknown inputs or unknown parameters.

        Returns
        -------
        numpy.ndarray
            ``free``.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> prob.fill_free(z, np.zeros(5), f(t))[10:]
        array([0., 0., 0., 0., 0.])
        """
        values = np.atleast_1d(np.asarray(values, dtype=float))
        k = 0
        for s in symbols:
            where = self._where(s)
            size = where.stop - where.start
            free[where] = values[k:k + size]
            k += size
        return free

    def _where(self, symbol: Any) -> slice:
        c = self.collocator
        if symbol in c.state_symbols + c.unknown_input_trajectories:
            j = c.trajectory_index(symbol)
            return slice(j, j + c.num_nodes)
        params = list(c.unknown_parameters) + ([c.node_time_interval] if c.free_duration else [])
        if symbol in params:
            k = (c.num_states + c.num_unknown_input_trajectories) * c.num_nodes + \
                params.index(symbol)
            return slice(k, k + 1)
        raise OptyInputError(f"{symbol} is not among the problem's free values")

    # --- figures -------------------------------------------------------------------

    def plot_trajectories(self, vector: np.ndarray, axes: Any = None) -> Any:
        """The states and the inputs (known and unknown) over time, one axis each.

        Parameters
        ----------
        vector : numpy.ndarray
            The free values (``num_free``).
        axes : array of matplotlib Axes, optional
            Where to draw, one per curve; default new ones.

        Returns
        -------
        numpy.ndarray
            The axes.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> len(prob.plot_trajectories(z))             # x, v and f
        3
        """
        import matplotlib.pyplot as plt

        c = self.collocator
        parsed = self.parse_free(vector)
        t = self.time_vector(vector)
        curves = [(str(s), parsed[0][i]) for i, s in enumerate(c.state_symbols)]
        curves += [(str(s), c.known_trajectory_map[s]) for s in c.known_input_trajectories]
        r = np.atleast_2d(parsed[1])
        curves += [(str(s), r[i]) for i, s in enumerate(c.unknown_input_trajectories)]
        if axes is None:
            _, axes = plt.subplots(len(curves), 1, sharex=True, squeeze=False,
                                   figsize=(6.4, max(2.0, 1.6 * len(curves))))
            axes = axes.ravel()
        for ax, (label, y) in zip(axes, curves):
            ax.plot(t, y)
            ax.set_ylabel(label)
        axes[-1].set_xlabel("Time")
        return axes

    def plot_constraint_violations(self, vector: np.ndarray, axes: Any = None,
                                   subplots: bool = False) -> Any:
        """The defects of each equation over the intervals, and the instance constraints.

        Parameters
        ----------
        vector : numpy.ndarray
            The free values (``num_free``).
        axes : array of matplotlib Axes, optional
            Where to draw; default new ones.
        subplots : bool, default False
            One axis per equation, instead of one for all.

        Returns
        -------
        numpy.ndarray
            The axes.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> len(prob.plot_constraint_violations(z))    # the defects, the instances
        2
        """
        import matplotlib.pyplot as plt

        c = self.collocator
        con = self.con(vector)
        n, N = c.num_states, c.num_nodes
        defects = con[:n * (N - 1)].reshape(n, N - 1)
        rows = (n if subplots else 1) + (1 if c.num_instance_constraints else 0)
        if axes is None:
            _, axes = plt.subplots(rows, 1, squeeze=False, figsize=(6.4, 1.8 * rows + 1))
            axes = axes.ravel()
        t = self.time_vector(vector)[1:]
        for i in range(n):
            ax = axes[i if subplots else 0]
            ax.plot(t, defects[i], label=f"equation {i}")
            ax.set_ylabel("defect")
        if not subplots and n:
            axes[0].legend()
        if c.num_instance_constraints:
            axes[-1].bar(range(c.num_instance_constraints), con[n * (N - 1):])
            axes[-1].set_xticks(range(c.num_instance_constraints))
            axes[-1].set_xticklabels([str(e) for e in c.instance_constraints], rotation=30,
                                     fontsize="small")
            axes[-1].set_ylabel("instance")
        return axes

    def plot_objective_value(self) -> Any:
        """The objective at each IPOPT iteration of the last :meth:`solve`.

        Returns
        -------
        matplotlib.axes.Axes
            The axis drawn on.

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> ax = prob.plot_objective_value()           # empty before a solve
        """
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
        ax.set_title("Objective value")
        ax.plot(self.obj_value)
        ax.set_xlabel("Iteration")
        return ax

    def plot_jacobian_sparsity(self) -> Any:
        """Where the constraints' Jacobian is not zero.

        Returns
        -------
        matplotlib.axes.Axes
            The axis drawn on (a spy plot).

        Examples
        --------
        >>> import numpy as np, sympy as sm
        >>> t = sm.symbols('t')
        >>> x, v, f = sm.symbols('x, v, f', cls=sm.Function)
        >>> eom = sm.Matrix([x(t).diff(t) - v(t), v(t).diff(t) - f(t)])
        >>> prob = Problem(sm.Integral(f(t)**2, t), None, eom, (x(t), v(t)), 5, 0.25,
        ...                instance_constraints=(x(0.0), v(0.0), x(1.0) - 1, v(1.0)),
        ...                time_symbol=t, bounds={f(t): (-2.0, 4.0)})
        >>> z = prob.create_linear_initial_guess()
        >>> ax = prob.plot_jacobian_sparsity()
        """
        import matplotlib.pyplot as plt

        rows, cols = self.jacobianstructure()
        _, ax = plt.subplots()
        ax.plot(cols, rows, ",k")
        ax.set_xlim(0, self.num_free)
        ax.set_ylim(self.num_constraints, 0)
        ax.set_title("Jacobian sparsity")
        return ax

    def __repr__(self) -> str:
        c = self.collocator
        return (f"Problem({c.num_states} states, {c.num_nodes} nodes, {self.num_free} free, "
                f"{self.num_constraints} constraints, {c.integration_method})")
