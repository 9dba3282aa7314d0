"""The user's object: a formed model, its numbers, and ``integrate()``."""

from __future__ import annotations

import difflib
import warnings
from collections.abc import Mapping

import numpy as np
import sympy as sm

from .codegen import Engine, build_engine
from .codegen.engine import check_backend
from .equations import EquationsOfMotion, equations_of_motion
from .errors import InputError, MissingConstantError, UnspecifiedInputWarning
from .events import EventRun, expression_templates, prepare_events
from .inputs import InputPlan, check_keys, expression_symbols, resolve_inputs
from .integrators import IntegrationOptions
from .keys import SymbolDict, names_of, resolve_key
from .outputs import OutputDict, evaluate_along, output_symbols
from .results import Trajectory

__all__ = ["System"]


class System:
    """Simulate equations of motion formed with ``sympy.physics.mechanics``.

    Parameters
    ----------
    eom_method : KanesMethod, LagrangesMethod or sympy.physics.mechanics.System
        With its equations formed: after ``kanes_equations()``,
        ``form_lagranges_equations()`` or ``form_eoms()``.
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
        uses is a constant of the system.

    The dictionaries are the System's own (copied from what you give, never
    shared with your dict) and live: ``sys.initial_conditions[q1] = 5.0``
    takes effect at the next :meth:`integrate`. Their keys are the system's
    symbols, or their names as :attr:`results` uses them (``'q1'``, ``'k'``);
    every write is checked, so a key that is not the system's, or a value
    that is not a finite number, fails on the line that writes it. Setting an
    attribute the System does not have (``sys.initial_condition = ...``) is
    an ``AttributeError``, never silently ignored.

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
                 specifieds: Mapping | None = None,
                 initial_conditions: Mapping | None = None, times=None,
                 backend: str = "auto", outputs: Mapping | None = None):
        self._backend = check_backend(backend)
        self._eom_method = eom_method
        self._equations = equations_of_motion(eom_method)
        self._engines: dict[tuple, Engine] = {}
        self._analysis: dict = {}   # compiled constraint, linearization, output functions
        self._results: Trajectory | None = None
        self._times = None
        # Specifieds and outputs first: the symbols of their expressions are
        # constants too.
        self.specifieds = {} if specifieds is None else specifieds
        self.outputs = {} if outputs is None else outputs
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
        public = [n for n in dir(type(self)) if not n.startswith("_")]
        close = difflib.get_close_matches(name, public, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise AttributeError(
            f"System has no attribute {name!r}{hint} (setting it would change nothing)")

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
    def constants_symbols(self) -> list:
        """Every constant of the system, sorted by name.

        Those in the equations (the constraints included: a four-bar's ground
        link), those in the SymPy expressions among the :attr:`specifieds`
        (a feedback gain) and those in the :attr:`outputs`: all need a value.
        """
        extra = self._input_constants()
        if not extra:
            return list(self._equations.constants)
        return sorted(set(self._equations.constants) | extra, key=sm.default_sort_key)

    @property
    def specifieds_symbols(self) -> list:
        """Every specified input in the equations, sorted by name."""
        return list(self._equations.specifieds)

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
        self._constants = self._symbol_dict(value, "constants", lambda: self.constants_symbols,
                                            _INPUT_CONSTANT_HINT)

    @property
    def initial_conditions(self) -> dict:
        """``{state: value}``; missing states start at 0.0."""
        return self._initial_conditions

    @initial_conditions.setter
    def initial_conditions(self, value: Mapping):
        self._initial_conditions = self._symbol_dict(value, "initial_conditions",
                                                     lambda: self._equations.states)

    @property
    def specifieds(self) -> dict:
        """Specified inputs (see :mod:`multibody.inputs`); missing ones are 0.0."""
        return self._specifieds

    @specifieds.setter
    def specifieds(self, value: Mapping):
        if not isinstance(value, Mapping):
            raise InputError(f"specifieds must be a dict, not {type(value).__name__}")
        symbols = self._equations.specifieds

        def resolve(key):
            if isinstance(key, tuple):
                return tuple(resolve_key(k, symbols, "specifieds") for k in key)
            return resolve_key(key, symbols, "specifieds")

        specifieds = SymbolDict(resolve, lambda symbol, v: v, value)
        check_keys(specifieds, symbols)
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
        """
        return self._times

    @times.setter
    def times(self, value):
        self._times = _checked_times(value)

    # -- numbers -----------------------------------------------------------------------

    def integrate(self, method: str = "auto", rtol: float = 1e-9, atol: float = 1e-9,
                  max_step: float = np.inf, events=None) -> np.ndarray:
        """Integrate from ``times[0]`` and return the states at ``times``.

        Parameters
        ----------
        method : str, default 'auto'
            'auto' takes Dormand-Prince 8(5,3) ('DOP853') for tight tolerances
            (rtol < 1e-7, as the default is) and Dormand-Prince 5(4) ('RK45')
            otherwise; both run in compiled code. See
            :data:`multibody.integrators.METHODS` for the others ('RK23',
            'LSODA', 'BDF', 'Radau').
        rtol, atol : float, default 1e-9
            Relative and absolute tolerance of the local error.
        max_step : float, default inf
            Largest step allowed.
        events : list of multibody.Event, optional
            Zero crossings to locate (:mod:`multibody.events`): in
            ``results.events``; a terminal one ends the run.

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), len(states))`` (with a terminal event, the
            rows of the times up to it). Also kept, with the times, the
            outputs, the constraint residuals and the events, as
            :attr:`results`.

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
            If the integration fails; it says at what time.
        """
        options = IntegrationOptions(method, rtol, atol, max_step)
        event_list = prepare_events(events, self._equations, tuple(self.constants_symbols))
        times, p, x0, plan, engine = self._prepare()
        if plan.missing:
            warnings.warn(
                f"no value for the specified input(s) {names_of(plan.missing)}: they are "
                "0.0. Give them in sys.specifieds (0.0 too, to silence this warning)",
                UnspecifiedInputWarning, stacklevel=2)
        functions, run = None, None
        if event_list or self._outputs:
            templates, values = expression_templates(event_list)
            functions = self._trajectory_functions(engine, plan, templates, list(values))
            if event_list:
                run = EventRun(event_list, functions, np.array(list(values.values())),
                               tuple(self._equations.states))
                run.check(float(times[0]), x0)
        # A failure must not leave the previous run's results looking current.
        self._results = None
        states = engine.integrate(times, x0, p, plan, options, events=run)
        self._results = self._trajectory(times[:len(states)], states, plan, engine, p,
                                         functions, run)
        return states

    def _trajectory(self, times, states, plan, engine, p, functions, run) -> Trajectory:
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
                          run.stopped if run is not None else None)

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
        inputs are the model's inputs, held at their operating values in ``A``.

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
            :attr:`specifieds` at the starting point).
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
        """The :class:`~multibody.results.Trajectory` of the last :meth:`integrate`."""
        if self._results is None:
            raise RuntimeError("there are no results yet: call integrate() first")
        return self._results

    # -- checks ------------------------------------------------------------------------

    def _prepare(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, InputPlan, Engine]:
        """Check everything the user set, in one place, before any work."""
        if self._times is None:
            raise InputError("times is not set: give the output times, e.g. "
                             "sys.times = np.linspace(0.0, 10.0, 500)")
        x0 = np.array([self._initial_conditions.get(s, 0.0) for s in self._equations.states],
                      dtype=float)
        if self._equations.constrained:
            # Dependent states solved (or checked) before anything is compiled.
            from .analysis import initial_state

            x0 = initial_state(self, x0, float(self._times[0]))
        plan, engine, p = self._inputs_and_engine(x0, float(self._times[0]),
                                                  float(self._times[-1]))
        return self._times, p, x0, plan, engine

    def _inputs_and_engine(self, x0: np.ndarray, t0: float, t_end: float | None):
        """The input plan at ``(x0, t0)``, the engine for it and its parameter vector."""
        constants = self.constants_symbols
        # Keys are checked when written, but the constants of the system change
        # with the input expressions (a gain no longer used).
        allowed = set(constants)
        for key in self._constants:
            if key not in allowed:
                resolve_key(key, constants, "constants")
        missing = [s for s in constants if s not in self._constants]
        if missing:
            raise MissingConstantError(
                f"no value for the constant(s) {names_of(missing)}: set "
                "sys.constants[symbol] = value (there is no default)")
        eom = self._equations
        plan = resolve_inputs(self._specifieds, eom.specifieds, eom.states, tuple(constants),
                              eom.time, x0, t0, self.trace_inputs, t_end)
        engine = self._engine(plan)
        values = {**plan.parameters, **self._constants}
        p = np.array([values[s] for s in engine.equations.constants], dtype=float)
        return plan, engine, p

    def _input_constants(self) -> set:
        """Constant symbols that only the input expressions and the outputs use."""
        time = self._equations.time
        found = expression_symbols(self._specifieds, time)
        if getattr(self, "_outputs", None):
            found |= output_symbols(self._outputs, time)
        return found - set(self._equations.constants)

    def _engine(self, plan: InputPlan) -> Engine:
        # Keyed by what is compiled: the input expressions with their numbers
        # taken out (plan.parameters), so new numbers reuse the engine.
        extra = tuple(sorted(self._input_constants() | set(plan.parameters),
                             key=sm.default_sort_key))
        key = (self._backend, extra, frozenset(plan.expressions.items()))
        if key not in self._engines:
            equations = self._equations.with_constants(extra) if extra else self._equations
            self._engines[key] = build_engine(equations, plan.expressions, self._backend)
        return self._engines[key]

    def _symbol_dict(self, value, what: str, allowed, hint: str = "") -> SymbolDict:
        """A checked copy of the user's ``value`` (never the user's dict itself)."""
        if not isinstance(value, Mapping):
            raise InputError(f"{what} must be a dict, not {type(value).__name__}")
        return SymbolDict(lambda key: resolve_key(key, allowed(), what, hint),
                          lambda symbol, number: _checked_number(what, symbol, number), value)

    def __repr__(self) -> str:
        return (f"System(states={_names(self._equations.states)}; "
                f"constants={_names(self._equations.constants)}; "
                f"specifieds={_names(self._equations.specifieds) or 'none'})")


_INPUT_CONSTANT_HINT = (". A constant used only in a specified input expression (a gain) "
                        "becomes one once sys.specifieds holds that expression (one used "
                        "only in an output, once sys.outputs holds it)")


def _names(symbols) -> str:
    return names_of(symbols)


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


def _checked_times(value) -> np.ndarray:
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
