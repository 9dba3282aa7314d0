"""The user's object: a formed model, its numbers, and ``integrate()``."""

from __future__ import annotations

import difflib
import warnings
from collections.abc import Mapping

import numpy as np
import sympy as sm

from . import pydy_api
from .codegen import Engine, build_engine
from .codegen.engine import check_backend
from .equations import EquationsOfMotion, equations_of_motion, symbol_name
from .errors import (InputError, InputTypeError, MissingConstantError, ModelError,
                     UnknownSymbolError, UnspecifiedInputWarning)
from .events import EventRun, expression_templates, prepare_events
from .inputs import InputPlan, check_keys, expression_symbols, resolve_inputs
from .integrators import DEFAULT_MAX_STEPS, IntegrationOptions
from .mass_matrix import check_mass_matrix
from .keys import SymbolDict, SymbolSet, names_of, resolve_key
from .outputs import OutputDict, evaluate_along, output_symbols
from .results import Trajectory

__all__ = ["System"]


class System:
    """Simulate equations of motion formed with ``sympy.physics.mechanics``.

    Parameters
    ----------
    eom_method : KanesMethod, LagrangesMethod or sympy.physics.mechanics.System
        With its equations formed (after ``kanes_equations()``,
        ``form_lagranges_equations()`` or ``form_eoms()``): they are used as
        they are. Or a KanesMethod or sympy System *not* formed yet:
        multibody then forms Kane's equations itself, far faster than SymPy
        for big models (:mod:`multibody.formulation`).
    constants : dict, optional
        ``{symbol: value}`` for every constant of the system: those in the
        equations and those in input expressions (a gain ``k_p`` in
        ``{F: -k_p * x}``). None may be missing when you integrate: there
        is no default value.
    specifieds : dict, optional
        Specified inputs, in any of the forms of :mod:`multibody.inputs`:
        constants, arrays for tuples of symbols, callables ``f(x, t)``,
        SymPy expressions. A specified that is not given is 0.0, with an
        :class:`~multibody.errors.UnspecifiedInputWarning` at each
        :meth:`integrate`.
    ode_solver : callable, optional
        A solver with ``scipy.integrate.odeint``'s signature to use instead
        of multibody's integrators (PyDy's way; see :attr:`ode_solver`).
    initial_conditions : dict, optional
        ``{state: value}``; a state that is not given starts at 0.0.
    times : array_like, optional
        Strictly increasing, finite output times; the first is the start.
    backend : {'auto', 'c', 'numpy'}, default 'auto'
        How the equations become numbers: generated C ('c'), NumPy
        ('numpy'), or C when a compiler works, else NumPy with a warning.
    outputs : dict, optional
        ``{name: sympy expression}`` evaluated along every trajectory (see
        :mod:`multibody.outputs`): of the states, their derivatives, the
        specified inputs, constants and time. A constant only an output
        uses is a constant of the system. The constraint forces of Kane's
        auxiliary speeds are outputs from the start (:attr:`reactions`).
    bodies, loads : list, optional
        Only with a KanesMethod not formed yet: what ``kanes_equations(bodies,
        loads)`` would take (default: those given to the KanesMethod).

    The parameters are in PyDy's order. The dictionaries are the System's own
    (copied from what you give, never shared with your dict) and live:
    ``sys.initial_conditions[q1] = 5.0`` takes effect at the next
    :meth:`integrate`. Their keys are the system's symbols, or their names as
    :attr:`results` uses them (``'q1'``, ``'k'``). A dictionary you assign is
    checked at once (but a constant that only an input expression or output
    set later will use is checked when the constants are used); an item you
    write into one is checked, with the others, before every integration (as
    PyDy does). A mass matrix singular at every state (a speed with no
    inertia) is a :class:`~multibody.errors.ModelError` naming the speed. Setting an attribute the System
    does not have (``sys.initial_condition = ...``) is an ``AttributeError``,
    never silently ignored.

    Attributes
    ----------
    trace_inputs : bool, default True
        Compile input functions ``f(x, t)`` that are plain elementwise NumPy
        math into the generated code (see :mod:`multibody.codegen.tracing`);
        such a function is then called a few times when :meth:`integrate`
        starts and not at each step. Set it to False to have every input
        function called back at each step.

    Examples
    --------
    >>> import numpy as np, sympy as sm, sympy.physics.mechanics as me
    >>> x, v = me.dynamicsymbols('x v')
    >>> m, k = sm.symbols('m k')
    >>> N = me.ReferenceFrame('N')
    >>> O = me.Point('O'); O.set_vel(N, 0)
    >>> P = O.locatenew('P', x * N.x); P.set_vel(N, v * N.x)
    >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    >>> _ = kane.kanes_equations([me.Particle('p', P, m)], [(P, -k * x * N.x)])
    >>> sys = System(kane, constants={m: 1.0, k: 4.0},
    ...              initial_conditions={x: 1.0}, times=np.linspace(0, np.pi, 3))
    >>> sys.states
    [x(t), v(t)]
    >>> np.round(sys.integrate()[:, 0], 6)        # x = cos(2 t)
    array([ 1., -1.,  1.])
    """

    trace_inputs: bool = True

    def __init__(self, eom_method, constants: Mapping | None = None,
                 specifieds: Mapping | None = None, ode_solver=None,
                 initial_conditions: Mapping | None = None, times=None,
                 backend: str = "auto", outputs: Mapping | None = None, *, bodies=None,
                 loads=None):
        self._backend = check_backend(backend)
        self._eom_method = eom_method
        self._equations = equations_of_motion(eom_method, bodies, loads)
        _require_distinct_names(self._equations.states)
        check_mass_matrix(self._equations)    # a speed with no inertia: said now, by name
        self._engines: dict[tuple, Engine] = {}
        self._analysis: dict = {}   # compiled constraint, linearization, output functions
        self._results: Trajectory | None = None
        self._times = None
        self._ode_solver = None
        self._evaluate_ode_function = None
        self._states_set = frozenset(self._equations.states)
        self._specifieds_set = frozenset(self._equations.specifieds)
        self._input_constants_of: tuple = (None, frozenset())
        self._constants_symbols: tuple = (False, None)
        self._checked_stamps: dict = {}
        self._equations_with: dict = {}   # extra constants -> the equations with them
        if ode_solver is not None:
            self.ode_solver = ode_solver
        # Specifieds and outputs first: the symbols of their expressions are
        # constants too.
        self.specifieds = {} if specifieds is None else specifieds
        reactions = self._reaction_outputs()
        if outputs is None or (reactions and isinstance(outputs, Mapping)):
            outputs = {**reactions, **(outputs or {})}
        self.outputs = outputs
        self.constants = {} if constants is None else constants
        self.initial_conditions = {} if initial_conditions is None else initial_conditions
        if times is not None:
            self.times = times

    def __setattr__(self, name: str, value) -> None:
        # A misspelt attribute (sys.initial_condition = ...) would otherwise be
        # kept and ignored: the simulation would silently run without it.
        if name.startswith("_") or hasattr(type(self), name):
            object.__setattr__(self, name, value)
            return
        public = [n for n in dir(System) if not n.startswith("_")]
        close = difflib.get_close_matches(name, public, n=1)
        # A subclass may add attributes of its own, but not near-misses of System's.
        if type(self) is not System and not close:
            object.__setattr__(self, name, value)
            return
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise AttributeError(
            f"System has no attribute {name!r}{hint} (setting it would change nothing)")

    def __getstate__(self) -> dict:
        # Compiled engines hold ctypes handles, which do not pickle: they are
        # rebuilt (or loaded from the cache) after unpickling.
        state = dict(self.__dict__)
        for name in ("_engines", "_evaluate_ode_function", "_analysis"):
            state.pop(name, None)
        state["_specifieds_order"] = getattr(self._specifieds, "symbols_order", None)
        for name in ("_constants", "_initial_conditions", "_specifieds", "_outputs"):
            state[name] = dict(state[name])
        state["_checked_stamps"] = {}
        state["_input_constants_of"] = (None, frozenset())
        state["_constants_symbols"] = (False, None)
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._engines, self._analysis = {}, {}
        self._evaluate_ode_function = None
        self._outputs = OutputDict(self._equations, state["_outputs"])
        if self._times is not None:
            self._times = _checked_times(self._times)   # read-only again (pickles drop it)
        order = self.__dict__.pop("_specifieds_order", None)
        if order is not None:        # PyDy's {'symbols': ..., 'values': ...}, as it was given
            items = dict(state["_specifieds"])
            self._specifieds = pydy_api.SymbolsValues(self._specified_key, order,
                                                      items.pop(tuple(order)))
            self._specifieds.update(items)
        else:
            self._specifieds = SymbolDict(self._specified_key, state["_specifieds"])
        self._constants = self._checked_dict(state["_constants"], "constants")
        self._initial_conditions = self._checked_dict(state["_initial_conditions"],
                                                      "initial_conditions")

    # -- what the equations determine -------------------------------------------------

    @property
    def eom_method(self):
        """The SymPy object the equations were taken from."""
        return self._eom_method

    @property
    def equations(self) -> EquationsOfMotion:
        """The equations of motion in the form the numerical code uses."""
        return self._equations

    @property
    def coordinates(self) -> list:
        """Generalized coordinates, in the eom_method's order."""
        return list(self._equations.coordinates)

    @property
    def speeds(self) -> list:
        """Generalized speeds, in the eom_method's order."""
        return list(self._equations.speeds)

    @property
    def states(self) -> list:
        """Coordinates then speeds: the columns of :meth:`integrate`'s result."""
        return list(self._equations.states)

    @property
    def constants_symbols(self) -> SymbolSet:
        """Every constant of the system: a set, iterated sorted by name.

        Those in the equations (the constraints included: a four-bar's ground
        link), those in the SymPy expressions among the :attr:`specifieds`
        (a feedback gain) and those in the :attr:`outputs`: all need a value.
        It compares with sets like PyDy's, and iterates (and indexes) in the
        same order in every process.
        """
        self._input_constants()
        if self._constants_symbols[0] != self._input_constants_of[0]:
            self._constants_symbols = (self._input_constants_of[0], SymbolSet(
                set(self._equations.constants) | self._input_constants_of[1]))
        return self._constants_symbols[1]

    @property
    def reactions(self) -> dict:
        """``{name: expression}``: the constraint forces Kane's auxiliary speeds expose.

        A ``KanesMethod(..., u_auxiliary=[...])``'s auxiliary equations solved
        for the unknown forces of its loads, or the generalized reaction along
        each auxiliary speed (:func:`multibody.outputs.auxiliary_reactions`).
        They start among the :attr:`outputs` (``sys.results['R']``), unless
        one needs a constant the motion does not: add it to the outputs once
        that constant is given. The auxiliary speeds themselves are zero.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> mass_spring_damper().reactions            # no auxiliary speeds
        {}
        """
        return dict(self._equations.reactions)

    def _reaction_outputs(self) -> dict:
        # A reaction needing a constant the equations lack (a load along an
        # auxiliary direction only) would make that constant required to
        # integrate a model that ran without it: not by default.
        constants = set(self._equations.constants) | {self._equations.time}
        return {name: expr for name, expr in self._equations.reactions
                if expr.free_symbols <= constants}

    @property
    def specifieds_symbols(self) -> SymbolSet:
        """Every specified input in the equations (a set, sorted by name).

        The functions of time that are not states, and the time derivatives
        of one the equations contain (a prescribed angle with its rates).
        """
        return SymbolSet(self._equations.specifieds)

    # -- what the user sets ------------------------------------------------------------

    @property
    def backend(self) -> str:
        """Which engine integrates: 'auto' (compiled C if a compiler works), 'c' or 'numpy'."""
        return self._backend

    @backend.setter
    def backend(self, value: str):
        self._backend = check_backend(value)

    @property
    def constants(self) -> dict:
        """``{constant symbol: value}``; every constant needs one to integrate."""
        return self._constants

    @constants.setter
    def constants(self, value: Mapping):
        self._constants = self._checked_dict(value, "constants")

    @property
    def initial_conditions(self) -> dict:
        """``{state: value}``; missing states start at 0.0."""
        return self._initial_conditions

    @initial_conditions.setter
    def initial_conditions(self, value: Mapping):
        self._initial_conditions = self._checked_dict(value, "initial_conditions")

    @property
    def specifieds(self) -> dict:
        """Specified inputs (see :mod:`multibody.inputs`); missing ones are 0.0.

        PyDy's older form ``{'symbols': [...], 'values': ...}`` is taken too.
        """
        return self._specifieds

    @specifieds.setter
    def specifieds(self, value: Mapping):
        if not isinstance(value, Mapping):
            raise InputError(f"specifieds must be a dict, not {type(value).__name__}")
        pydy_api.check_symbols_values(value, self._equations.specifieds)
        if pydy_api.is_symbols_values(value):
            specifieds = pydy_api.SymbolsValues(self._specified_key, value["symbols"],
                                                value["values"])
        else:
            specifieds = SymbolDict(self._specified_key, value)
        self._check_specified_keys(specifieds)
        self._specifieds = specifieds

    @property
    def outputs(self) -> dict:
        """``{name: expression}`` evaluated along every trajectory (``results[name]``)."""
        return self._outputs

    @outputs.setter
    def outputs(self, value: Mapping):
        if not isinstance(value, Mapping):
            raise InputError(f"outputs must be a dict, not {type(value).__name__}")
        self._outputs = OutputDict(self._equations, value)

    @property
    def times(self) -> np.ndarray:
        """Output times: 1-D, finite, strictly increasing (a read-only array).

        Set a new array to change them: ``sys.times = np.linspace(0, 5, 100)``.
        Until then it is empty, and :meth:`integrate` says to set it.
        """
        return _NoTimes() if self._times is None else self._times

    @times.setter
    def times(self, value):
        self._times = _checked_times(value)

    @property
    def ode_solver(self):
        """The ``odeint``-style solver :meth:`integrate` uses, if you chose one.

        By default multibody integrates with its own compiled loops and this
        is ``scipy.integrate.odeint``, the solver :meth:`integrate` falls back
        to when it is given that solver's own options
        (``integrate(full_output=True)``). Set a callable
        ``solver(f, x0, t, args=(...), **options)`` to integrate with it
        instead, as PyDy does: ``f`` is :attr:`evaluate_ode_function`.
        """
        if self._ode_solver is not None:
            return self._ode_solver
        from scipy.integrate import odeint

        return odeint

    @ode_solver.setter
    def ode_solver(self, value):
        if value is None:            # back to multibody's own integrators
            self._ode_solver = None
            return
        if not callable(value):
            raise InputError(f"ode_solver must be a function like scipy.integrate.odeint, "
                             f"not {value!r}")
        self._ode_solver = value

    @property
    def evaluate_ode_function(self):
        """The right-hand side :meth:`generate_ode_function` made, or None."""
        return self._evaluate_ode_function

    # -- numbers -----------------------------------------------------------------------

    def integrate(self, method: str = "auto", rtol: float | None = None,
                  atol: float | None = None, max_step: float | None = None,
                  max_steps: int | None = DEFAULT_MAX_STEPS, progress: bool = True,
                  events=None, **solver_options) -> np.ndarray:
        """Integrate from ``times[0]`` and return the states at ``times``.

        Parameters
        ----------
        method : str, default 'auto'
            'auto' takes Dormand-Prince 8(5,3) ('DOP853') for tight tolerances
            (rtol < 1e-7, as the default is) and Dormand-Prince 5(4) ('RK45')
            otherwise, and goes on with 'Radau' (implicit, for stiff systems)
            if the problem turns out stiff; all three run in compiled code.
            See :data:`multibody.integrators.METHODS` for the others ('RK23',
            'LSODA', 'BDF', 'scipy-Radau').
        rtol, atol : float, default 1e-9
            Relative and absolute tolerance of the local error.
        max_step : float, default inf
            Largest step allowed.
        max_steps : int or None, default 200_000
            Attempted steps allowed before the run fails with the time reached
            and the step size (None: no limit).
        progress : bool, default True
            A progress bar for runs that take over a second.
        events : list of multibody.Event, optional
            Zero crossings to locate (:mod:`multibody.events`): in
            ``results.events``; a terminal one ends the run.
        **solver_options
            Options of an ``odeint``-style solver (PyDy's way): with them, or
            with an :attr:`ode_solver` you set, that solver integrates
            :attr:`evaluate_ode_function` and its result is returned as it
            is (``integrate(full_output=True)`` gives odeint's info dict too).

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), len(states))`` (with a terminal event, the
            rows of the times up to it). Also kept, with the times, the
            outputs, the constraint residuals, the events and what the
            integrator did (``results.stats``: methods, steps, evaluations,
            Jacobians, wall time), as :attr:`results`.

        For a constrained system, dependent states not in
        :attr:`initial_conditions` are solved from the constraints first
        (see :meth:`consistent_initial_conditions`); given ones that violate
        a constraint by more than 1e-8 are a
        :class:`~multibody.errors.ConstraintError`.

        Raises
        ------
        MissingConstantError, UnknownSymbolError, InputError, ConstraintError
            For bad input, before any integration.
        IntegrationError
            If the integration fails; it says at what time, and carries the
            states up to then.
        KeyboardInterrupt
            On Ctrl-C, within a fraction of a second, even inside the compiled loop.
        """
        # Each run's results are handed over whole, once made: a thread reading
        # them meanwhile finds the last run's, never none or half of them. A
        # failure (of any check too) clears them: they must not look current.
        try:
            if self._ode_solver is not None or solver_options:
                if max_steps != DEFAULT_MAX_STEPS or events:
                    raise InputError("max_steps= and events= are for multibody's integrators; "
                                     "an odeint-style solver takes its own options (odeint: "
                                     "mxstep=)")
                result, self._results = self._integrate_with_solver(method, rtol, atol,
                                                                    max_step, solver_options)
                return result
            given = {"rtol": rtol, "atol": atol, "max_step": max_step}
            options = IntegrationOptions(method,
                                         **{k: v for k, v in given.items() if v is not None},
                                         max_steps=max_steps, progress=progress)
            event_list = prepare_events(events, self._equations, tuple(self.constants_symbols))
            times, p, x0, plan, engine = self._prepare(warn_level=3)
            functions, run = None, None
            if event_list or self._outputs:
                templates, values = expression_templates(event_list)
                functions = self._trajectory_functions(engine, plan, templates, list(values))
                if event_list:
                    run = EventRun(event_list, functions, np.array(list(values.values())),
                                   tuple(self._equations.states))
                    run.check(float(times[0]), x0)
            report: list = []
            from .integrators.run import run as run_engine

            states = run_engine(engine, times, x0, p, plan, options, events=run, stats=report)
            self._results = self._trajectory(times[:len(states)], states, plan, engine, p,
                                             functions, run, report[-1] if report else None)
            return states
        except BaseException:
            self._results = None
            raise

    def _keep(self, times: np.ndarray, states: np.ndarray) -> Trajectory:
        """Results of a run made by an odeint-style solver (no events there)."""
        plan, equations, p, _ = self._start_plan()
        engine = self._engine(plan, equations)
        functions = None
        if self._outputs:
            functions = self._trajectory_functions(engine, plan, [], [])
        return self._trajectory(times, np.asarray(states, dtype=float), plan, engine, p,
                                functions, None)

    def _integrate_with_solver(self, method, rtol, atol, max_step, options: dict):
        if method != "auto" or max_step is not None:
            raise InputError(
                "method= and max_step= choose multibody's integrators; an odeint-style "
                "solver (ode_solver, or its options such as full_output) takes its own "
                "options, e.g. integrate(rtol=1e-10, hmax=0.01)")
        options.update({k: v for k, v in (("rtol", rtol), ("atol", atol)) if v is not None})
        if self._ode_solver is None:
            pydy_api.check_solver_options(self.ode_solver, options)
        self._prepare(warn_level=4)  # every check, before the solver runs
        result = pydy_api.integrate_with_solver(self, self.ode_solver, **options)
        states = result[0] if isinstance(result, tuple) else result
        kept = None                          # a result of another shape: no results
        if np.shape(states) == (len(self._times), len(self._equations.states)):
            kept = self._keep(self._times, np.asarray(states))
        return result, kept

    def sweep(self, parameters: Mapping, grid: bool = True, client=None,
              n_jobs: int | None = None, progress: bool | None = None, output: str = "full",
              connect_timeout: float = 10.0, **integration):
        """Integrate once per set of values of some constants and initial states.

        Parameters
        ----------
        parameters : dict
            ``{constant or state (symbol or name): 1-D array}``; a state's
            values are its initial values. Everything not swept is the
            system as it is (constants, initial conditions, specifieds, times).
        grid : bool, default True
            Every combination of the arrays; False: the arrays side by side
            (equal lengths: the Monte Carlo form, samples drawn with NumPy).
        client : dask.distributed.Client, str or None
            Run on a Dask cluster (a client, a scheduler address, or
            ``'local'`` for a ``LocalCluster`` on this machine); the result is
            the same. Default: threads on this machine.
        n_jobs : int, optional
            Threads on this machine (default: every core).
        progress : bool, optional
            One progress bar (default: in a terminal or notebook only).
        output : {'full', 'final'}
            Every output time, or only the final state of each run.
        connect_timeout : float, default 10
            Seconds a scheduler's address has to answer as a Dask scheduler
            (an address that accepts and never answers is a ConnectionError
            by then, naming it and the deadline).
        **integration
            ``method``, ``rtol``, ``atol``, ``max_step``, ``max_steps``, as for
            :meth:`integrate` (no ``events``: sweep an output instead).

        Returns
        -------
        xarray.Dataset
            Dims ``('run', 'time')`` (``('run',)`` for ``output='final'``): one
            variable per state (named as in :attr:`results`), the swept values
            as coordinates on ``run`` (a constant by its name, a state's
            initial value as ``initial_<name>``), ``status`` per run (``'ok'`` or why and
            when it failed; a failed run never stops the others; its values
            past the failure are NaN), and the method, tolerances and model
            hash in ``attrs``. A grid unstacks into one dimension per
            parameter: ``ds.set_index(run=ds.attrs['parameters']).unstack('run')``.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> ds = sys.sweep({'k': [1.0, 4.0], 'x': [0.5, 1.0]}, progress=False)
        >>> ds['x'].shape, list(ds['status'].values)
        ((4, 201), ['ok', 'ok', 'ok', 'ok'])
        >>> grid = ds.set_index(run=ds.attrs['parameters']).unstack('run')
        >>> grid['v'].dims                 # a swept state's coordinate is initial_<name>
        ('time', 'k', 'initial_x')
        """
        from .ensemble import sweep

        if self._ode_solver is not None:
            raise InputError("sweep() runs multibody's own integrators, but this System has "
                             "an ode_solver set: set sys.ode_solver = None to sweep, or loop "
                             "over integrate() to use that solver")
        return sweep(self, parameters, grid=grid, client=client, n_jobs=n_jobs,
                     progress=progress, output=output, connect_timeout=connect_timeout,
                     **integration)

    def generate_ode_function(self, **options):
        """Make :attr:`evaluate_ode_function`: the right-hand side with PyDy's signature.

        ``rhs(x, t, r, p)`` (``rhs(x, t, p)`` without specified inputs), taking
        the inputs and constants as arrays, dicts or (inputs) a function; see
        :func:`multibody.pydy_api.ode_function` for the options
        (``generator='lambdify'`` or ``'cython'``, ``constants_arg_type``,
        ``specifieds_arg_type``, ...). It is what an :attr:`ode_solver`
        integrates; multibody's own :meth:`integrate` does not need it.

        Returns
        -------
        callable
            Also kept as :attr:`evaluate_ode_function`.
        """
        for name in ("specified", "specifieds"):
            if name in options:
                raise InputError(f"generate_ode_function takes no {name}=: the System's "
                                 "specifieds are used")
        self._evaluate_ode_function = pydy_api.ode_function(self, **options)
        return self._evaluate_ode_function

    def evaluate_ode(self) -> np.ndarray:
        """The right-hand side at the initial conditions and the first of :attr:`times`.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> mass_spring_damper().evaluate_ode()           # x = 1, v = 0, k = 4
        array([ 0., -4.])
        """
        times, p, x0, plan, engine = self._prepare(warn_level=3)
        return engine.rhs(times[0], x0, p, plan.values(x0, times[0]))

    def _trajectory(self, times, states, plan, engine, p, functions, run,
                    stats=None) -> Trajectory:
        """The results of a run: states, outputs and constraint residuals along it, events."""
        outputs = {}
        if self._outputs:
            values = evaluate_along(functions, engine, times, states, p, plan,
                                    functions.needs_derivatives)
            outputs = {name: _read_only(values[:, i].copy())
                       for i, name in enumerate(self._outputs)}
        residuals, names = None, ()
        solver = self._constraint_solver()
        if solver is not None:
            p_eq = self._constants_of(self._equations.constants)
            residuals = _read_only(solver.residuals_along(
                times, states, p_eq, lambda t, x: self._input_vector(x, t)))
            names = tuple(solver.names())
        # The results keep their own copy: editing the returned array leaves them be.
        return Trajectory(times, _read_only(states.copy()), tuple(self._equations.states),
                          dict(self._constants), self._equations.coordinates,
                          self._equations.angle_coordinates, outputs, residuals, names,
                          run.to_dataframe() if run is not None else None,
                          run.stopped if run is not None else None, stats)

    def rhs(self, x, t: float = 0.0) -> np.ndarray:
        """``dx/dt`` at state ``x`` and time ``t`` with the current constants and inputs.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> mass_spring_damper().rhs([1.0, 0.0])
        array([ 0., -4.])
        """
        x = np.asarray(x, dtype=float)
        if x.shape != (len(self._equations.states),):
            raise InputError(
                f"x must have shape ({len(self._equations.states)},), not {x.shape}")
        t_end = None if self._times is None else float(self._times[-1])
        plan, engine, p = self._inputs_and_engine(x, float(t), t_end)
        return engine.rhs(t, x, p, plan.values(x, t))

    # -- analysis (multibody.analysis) -----------------------------------------------

    def linearize(self, operating_point: Mapping | None = None):
        """The linear model ``x' = A x + B r`` about ``operating_point``.

        Parameters
        ----------
        operating_point : dict, optional
            ``{state or specified: value}`` (symbols or names). States not
            given come from :attr:`initial_conditions` (else 0.0), specified
            inputs from :attr:`specifieds` evaluated there; dependent states
            not given are solved from the constraints. It may be a steady
            motion, not only an equilibrium.

        Returns
        -------
        multibody.analysis.LinearModel
            ``A``, ``B``, ``states``, ``inputs``; ``eigenvalues()``,
            ``modes()``, ``to_statespace()``, ``lqr(Q, R)``. For a
            constrained system, in the independent states (as sympy's
            ``Linearizer``).

        The Jacobians are exact and compiled (forward-mode derivatives of the
        generated code, see :mod:`multibody.analysis.linear`); the specified
        inputs are the model's inputs, held at their operating values in ``A``
        (open loop: a feedback law given in :attr:`specifieds` is not in ``A``;
        with ``u = -K x`` the closed loop is ``A - B K``).

        Raises
        ------
        UnknownSymbolError, InputError
            For a key that is no state or specified, a value that is not a
            finite number, or a point where the mass matrix is singular.
        ConstraintError, ConvergenceError
            For given dependent states that violate the constraints, or
            constraints that cannot be solved there.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> lin = mass_spring_damper(c=0.5, k=4.0).linearize({'x': 0.0, 'v': 0.0})
        >>> lin.A, lin.B
        (array([[ 0. ,  1. ],
               [-4. , -0.5]]), array([[0.],
               [1.]]))
        """
        from .analysis import linearize

        return linearize(self, operating_point)

    def equilibrium(self, guess: Mapping | None = None, fixed: Mapping | None = None,
                    tol: float = 1e-10) -> dict:
        """A state where the speeds stop changing: every independent ``u'`` is zero.

        Parameters
        ----------
        guess : dict, optional
            Starting values of coordinates (default :attr:`initial_conditions`).
        fixed : dict, optional
            States held at given values (the speeds are zero unless given
            here: a steady motion) and values of specified inputs (default:
            :attr:`specifieds`, evaluated at each iterate and the first time,
            so a feedback law such as ``F = -k_p q`` holds at the answer).
        tol : float, default 1e-10
            Largest ``|u'|`` accepted.

        Returns
        -------
        dict
            ``{state: value}`` for every state.

        Raises
        ------
        ConvergenceError
            If no equilibrium is found from the guess; with the residual.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper(k=4.0)
        >>> sys.specifieds['F'] = 2.0                   # k x = F
        >>> sys.equilibrium()
        {x(t): 0.5, v(t): 0.0}
        """
        from .analysis import equilibrium

        return equilibrium(self, guess, fixed, tol)

    def consistent_initial_conditions(self, guess: Mapping | None = None) -> dict:
        """Every state, with the dependent ones solved from the constraints.

        The independent states are those of :attr:`initial_conditions`
        (0.0 if not given); the dependent coordinates are solved from the
        configuration constraints by Newton (to 1e-12) from ``guess``, else
        their values in :attr:`initial_conditions`, else 0.0; the dependent
        speeds from the velocity constraints. Assign the result to use it:
        ``sys.initial_conditions = sys.consistent_initial_conditions()``.

        Raises
        ------
        ConvergenceError
            If Newton does not converge from the guess (it names the constraint).
        ConstraintError
            If the constraints cannot be solved for the dependent states there.
        """
        from .analysis import consistent_initial_conditions

        return consistent_initial_conditions(self, guess)

    def _constraint_solver(self):
        """The system's :class:`~multibody.analysis.ConstraintSolver`, or None if unconstrained."""
        if not self._equations.constrained:
            return None
        key = ("constraints", self._backend)
        if key not in self._analysis:
            from .analysis import ConstraintSolver
            from .codegen.functions import constraint_functions

            self._analysis[key] = ConstraintSolver(
                self._equations, constraint_functions(self._equations, self._backend))
        return self._analysis[key]

    def _linear_functions(self):
        key = ("linear", self._backend)
        if key not in self._analysis:
            from .codegen.functions import linear_functions

            self._analysis[key] = linear_functions(self._equations, self._backend)
        return self._analysis[key]

    def _trajectory_functions(self, engine: Engine, plan: InputPlan, events: list,
                              parameters: list):
        """Outputs and event functions compiled beside ``engine`` (same ``p`` and ``r``)."""
        from .codegen.c_engine import CEngine
        from .codegen.functions import trajectory_functions

        outputs = tuple(self._outputs.items())
        key = ("trajectory", id(engine), outputs, tuple(events))
        if key not in self._analysis:
            functions = trajectory_functions(
                engine.equations, plan.expressions, [e for _, e in outputs], list(events),
                parameters, compiled=isinstance(engine, CEngine))
            functions.needs_derivatives = any(
                e.atoms(sm.Derivative) - set(self._equations.states) for _, e in outputs)
            self._analysis[key] = (engine, functions)  # the engine kept alive with its id
        return self._analysis[key][1]

    def _constants_of(self, symbols) -> np.ndarray:
        from .analysis.points import constants_vector

        return constants_vector(self, symbols)

    def _input_vector(self, x: np.ndarray, t: float) -> np.ndarray:
        """Every specified input at ``(x, t)`` (expressions evaluated too)."""
        from .analysis.points import input_values

        return input_values(self, x, t)

    @property
    def results(self) -> Trajectory:
        """The :class:`~multibody.results.Trajectory` of the last :meth:`integrate`.

        Replaced whole when a run ends (read from another thread during a
        run, it is the previous run's); a run that fails clears it.
        """
        if self._results is None:
            raise RuntimeError("there are no results yet: call integrate() first")
        return self._results

    # -- checks ------------------------------------------------------------------------

    def _prepare(self, warn_level: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, InputPlan, Engine]:
        """Check everything the user set, in one place, before any work.

        With ``warn_level`` (the caller's ``stacklevel``), an input left at 0.0
        is warned about there.
        """
        plan, equations, p, x0 = self._start_plan()
        if warn_level is not None and plan.missing:
            warnings.warn(
                f"no value for the specified input(s) {names_of(plan.missing)}: they are "
                "0.0. Give them in sys.specifieds (0.0 too, to silence this warning)",
                UnspecifiedInputWarning, stacklevel=warn_level)
        return self._times, p, x0, plan, self._engine(plan, equations)

    def _inputs_and_engine(self, x0: np.ndarray, t0: float, t_end: float | None):
        """The input plan at ``(x0, t0)``, the engine for it and its parameter vector."""
        plan, equations, p = self._plan(x0, t0, t_end)
        return plan, self._engine(plan, equations), p

    def _plan(self, x0: np.ndarray, t0: float, t_end: float | None):
        """The input plan at ``(x0, t0)``, the equations the code computes, and ``p``.

        The equations have every constant of the system and the numbers taken
        out of the input expressions (:attr:`EquationsOfMotion.extra_constants`);
        ``p`` is their values, in their order. What any generated code (C, or
        the viewer's JavaScript) needs.

        Every dictionary is checked again first: items written into them are
        checked only here (and the constants of the system change with the
        input expressions).
        """
        self._check_specified_keys(self._specifieds)
        for what in ("constants", "initial_conditions"):
            self._recheck(what)
        constants = tuple(self.constants_symbols)
        missing = [s for s in constants if not dict.__contains__(self._constants, s)]
        if missing:
            raise MissingConstantError(
                f"no value for the constant(s) {names_of(missing)}: set "
                "sys.constants[symbol] = value (there is no default)")
        eom = self._equations
        plan = resolve_inputs(self._specifieds, eom.specifieds, eom.states, constants,
                              eom.time, x0, t0, self.trace_inputs, t_end)
        extra = frozenset(self._input_constants_of[1]) | frozenset(plan.parameters)
        if extra not in self._equations_with:
            self._equations_with[extra] = (eom.with_constants(
                sorted(extra, key=sm.default_sort_key)) if extra else eom)
        equations = self._equations_with[extra]
        values = {**plan.parameters, **self._constants}
        p = np.array([dict.__getitem__(values, s) for s in equations.constants], dtype=float)
        return plan, equations, p

    def _start_plan(self):
        """:meth:`_plan` at the initial conditions and the first time, and the initial state."""
        if self._times is None:
            raise InputError("times is not set: give the output times, e.g. "
                             "sys.times = np.linspace(0.0, 10.0, 500)")
        self._recheck("initial_conditions")
        given = self._initial_conditions
        x0 = np.array([dict.get(given, s, 0.0) for s in self._equations.states], dtype=float)
        if self._equations.constrained:
            # Dependent states not given are solved from the constraints (the given
            # ones checked), before anything is compiled.
            from .analysis import initial_state

            x0 = initial_state(self, x0, float(self._times[0]))
        return (*self._plan(x0, float(self._times[0]), float(self._times[-1])), x0)

    def _input_constants(self) -> set:
        """Constant symbols that only the input expressions and the outputs use."""
        stamp = (self._specifieds.stamp, self._outputs.stamp if hasattr(self, "_outputs")
                 else None)
        if self._input_constants_of[0] != stamp:
            time = self._equations.time
            found = expression_symbols(self._specifieds, time)
            if getattr(self, "_outputs", None):
                found |= output_symbols(self._outputs, time)
            self._input_constants_of = (stamp, frozenset(found - set(self._equations.constants)))
        return set(self._input_constants_of[1])

    def _engine(self, plan: InputPlan, equations: EquationsOfMotion) -> Engine:
        # Keyed by what is compiled: the input expressions with their numbers
        # taken out (plan.parameters), so new numbers reuse the engine.
        key = (self._backend, equations.extra_constants, frozenset(plan.expressions.items()))
        if key not in self._engines:
            self._engines[key] = build_engine(equations, plan.expressions, self._backend)
        return self._engines[key]

    def _allowed(self, what: str):
        if what == "constants":
            return self.constants_symbols
        return self._states_set

    def _checked_dict(self, value, what: str) -> SymbolDict:
        """A checked copy of ``value`` (never the user's dict itself).

        Raises
        ------
        UnknownSymbolError
            For a key that is not one of the system's (saying what differs
            when it only looks like one). A symbol given twice (by name and as
            itself) takes the later value.
        InputError
            For a value that is not a finite number.
        """
        if not isinstance(value, Mapping):
            raise InputError(f"{what} must be a dict, not {type(value).__name__}")
        hint = _INPUT_CONSTANT_HINT if what == "constants" else ""
        checked = SymbolDict(lambda key: resolve_key(key, self._allowed(what), what, hint))
        pending = self._check_items(checked, value.items(), what, defer=what == "constants")
        if not pending:   # else checked again, with every input expression, when used
            self._checked_stamps[what] = (checked.stamp, self._input_constants_of[0])
        else:
            self._checked_stamps.pop(what, None)
        return checked

    def _check_items(self, target: SymbolDict, items, what: str, defer: bool = False) -> bool:
        """Fill ``target`` with ``items``, keys resolved to symbols and values checked.

        With ``defer``, a key that is no constant yet but may become one (a
        gain of a specified expression set later: "constants first, then
        inputs") is kept as given, and True returned: it is checked when the
        constants are used. One that looks like a state or input is refused now.
        """
        allowed = self._allowed(what)
        hint = _INPUT_CONSTANT_HINT if what == "constants" else ""
        pending = False
        for key, number in list(items):
            # Given twice (as the symbol and by name, {**defaults, **changes}): the
            # later one counts, as in any dict.
            try:
                symbol = resolve_key(key, allowed, what, hint)
            except UnknownSymbolError:
                if not (defer and self._may_become_constant(key)):
                    raise
                symbol, pending = key, True
            dict.__setitem__(target, symbol, _checked_number(what, symbol, number))
        return pending

    def _may_become_constant(self, key) -> bool:
        """Whether ``key`` could be a constant of an input expression or output set later."""
        if isinstance(key, str):
            name = key
        elif isinstance(key, sm.Symbol) and not isinstance(key, sm.Dummy):
            name = key.name
        else:
            return False
        eom = self._equations
        taken = {symbol_name(s) for s in (*eom.states, *eom.specifieds, *eom.constants)}
        return name not in taken and name != str(eom.time)

    def _recheck(self, what: str) -> None:
        """Check the items of the System's own dict ``what`` again, in place.

        In place, so a reference the user holds stays the System's dict.
        Skipped when nothing was written into it (and, for the constants, the
        input expressions that add constants did not change) since it was
        last checked.
        """
        target = getattr(self, f"_{what}")
        self._input_constants()   # brings the stamp of the input expressions up to date
        stamp = (target.stamp, self._input_constants_of[0])
        if self._checked_stamps.get(what) == stamp:
            return
        items = list(dict.items(target))
        dict.clear(target)
        try:
            self._check_items(target, items, what)
        except Exception:
            dict.clear(target)
            dict.update(target, items)   # nothing the user wrote is lost
            raise
        self._checked_stamps[what] = stamp

    def _specified_key(self, key):
        symbols = self._specifieds_set
        if isinstance(key, tuple):
            return tuple(self._specified_key(k) for k in key)
        return resolve_key(key, symbols, "specifieds", self._auxiliary_hint(key))

    def _auxiliary_hint(self, key) -> str:
        for speed in self._equations.auxiliary_speeds:
            if key == speed or key == symbol_name(speed):
                return (f"; {symbol_name(speed)} is an auxiliary speed, zero in the motion "
                        "(what it exposes, a constraint force, is in sys.reactions)")
        return ""

    def _check_specified_keys(self, specifieds: SymbolDict) -> None:
        if self._checked_stamps.get("specifieds") == specifieds.stamp:
            return
        for key in specifieds:   # names were resolved when written; what is left is wrong
            self._specified_key(key)
        check_keys(specifieds, self._specifieds_set)
        self._check_expression_symbols(specifieds)
        self._checked_stamps["specifieds"] = specifieds.stamp

    def _check_expression_symbols(self, specifieds) -> None:
        """InputError for a constant in an input expression that looks like a state or input.

        ``{F: -3 * Symbol('x')}`` meant the state ``x(t)``: taken as a new
        constant ``x``, giving it a value would run the wrong physics.
        """
        eom = self._equations
        names = {symbol_name(s): s for s in (*eom.states, *eom.specifieds)}
        names[str(eom.time)] = eom.time
        for key, value in specifieds.items():
            for symbol in expression_symbols({key: value}, eom.time):
                twin = names.get(symbol_name(symbol))
                if twin is not None and twin != symbol:
                    what = ", ".join(symbol_name(k) for k in _group(key))
                    raise InputError(
                        f"the expression given for {what} uses the constant "
                        f"{sm.srepr(symbol)}, but the system's {symbol_name(twin)} is "
                        f"{'the time' if twin == eom.time else 'the function of time'} "
                        f"{twin}: use that (a constant of that name would run other physics)")

    def __repr__(self) -> str:
        states = ", ".join(symbol_name(s) for s in self._equations.states)  # in their order
        return (f"System(states={states}; "
                f"constants={names_of(self.constants_symbols)}; "
                f"specifieds={names_of(self._equations.specifieds) or 'none'})")


_INPUT_CONSTANT_HINT = (". A constant used only in a specified input expression (a gain) "
                        "becomes one once sys.specifieds holds that expression (one used "
                        "only in an output, once sys.outputs holds it)")


def _group(key) -> tuple:
    return key if isinstance(key, tuple) else (key,)


def _checked_number(what: str, symbol, number):
    """``number`` if it is a finite real number, else an InputError naming ``symbol``."""
    if isinstance(number, (bool, np.bool_, str, bytes)):
        raise InputError(f"{what}[{symbol}] is {number!r}: not a number")
    try:
        value = float(number)
    except (TypeError, ValueError) as error:
        raise InputError(f"{what}[{symbol}] is {number!r}: not a number") from error
    if not np.isfinite(value):
        raise InputError(f"{what}[{symbol}] is {value}: not finite")
    return number


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class _NoTimes(list):
    """``times`` before it is set: empty, equal to ``[]`` as in PyDy, and not to be filled."""

    def _refuse(self, *args, **kwargs):
        raise InputError("times is not set: assign the output times, e.g. "
                         "sys.times = np.linspace(0.0, 10.0, 500)")

    append = extend = insert = __setitem__ = __iadd__ = _refuse


def _checked_times(value) -> np.ndarray:
    if np.ndim(value) == 0 and not isinstance(value, str):
        raise InputTypeError(f"times must be an array of output times, not the number "
                             f"{value!r}: e.g. sys.times = np.linspace(0.0, {value!r}, 500)")
    try:
        times = np.array(value, dtype=float)
    except (TypeError, ValueError) as error:
        raise InputError(f"times must be an array of numbers, not {value!r}") from error
    if times.ndim != 1 or times.size == 0:
        raise InputError(f"times must be a non-empty 1-D array, not shape {times.shape}")
    if not np.all(np.isfinite(times)):
        bad = np.flatnonzero(~np.isfinite(times))[0]
        raise InputError(f"times[{bad}] is {times[bad]}: not finite")
    steps = np.diff(times)
    if np.any(steps <= 0):
        bad = int(np.flatnonzero(steps <= 0)[0])
        raise InputError(
            f"times must be strictly increasing: times[{bad}] = {times[bad]:g} and "
            f"times[{bad + 1}] = {times[bad + 1]:g}")
    return _read_only(times)


def _require_distinct_names(states) -> None:
    """Each state has a name of its own: the results' columns, the CSV and sweeps use them."""
    by_name: dict = {}
    for state in states:
        by_name.setdefault(symbol_name(state), []).append(state)
    clashes = {name: found for name, found in by_name.items() if len(found) > 1}
    if clashes:
        name, found = next(iter(clashes.items()))
        raise ModelError(
            f"the states {' and '.join(map(str, found))} are both named {name!r} in the "
            "results (their columns, the CSV, a sweep's variables): rename one of the "
            "symbols" + (" (they differ only in their assumptions)"
                         if len({str(s) for s in found}) == 1 else ""))
