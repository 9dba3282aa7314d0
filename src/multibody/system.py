"""The user's object: a formed model, its numbers, and ``integrate()``."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from .codegen import Engine, build_engine
from .codegen.engine import check_backend
from .equations import EquationsOfMotion, equations_of_motion, symbol_name
from .errors import InputError, MissingConstantError, UnknownSymbolError
from .inputs import InputPlan, check_keys, resolve_inputs
from .integrators import DEFAULT_MAX_STEPS, IntegrationOptions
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
        ``{symbol: value}`` for every constant in the equations. None may be
        missing when you integrate: there is no default value.
    specifieds : dict, optional
        Specified inputs, in any of the forms of :mod:`multibody.inputs`:
        constants, arrays for tuples of symbols, callables ``f(x, t)``,
        SymPy expressions. A specified that is not given is 0.0.
    initial_conditions : dict, optional
        ``{state: value}``; a state that is not given starts at 0.0.
    times : array_like, optional
        Strictly increasing, finite output times; the first is the start.
    backend : {'auto', 'c', 'numpy'}, default 'auto'
        How the equations become numbers: generated C ('c'), NumPy
        ('numpy'), or C when a compiler works, else NumPy with a warning.

    The dictionaries are live: ``sys.initial_conditions[q1] = 5.0`` takes
    effect at the next :meth:`integrate`.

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
                 backend: str = "auto"):
        self._backend = check_backend(backend)
        self._eom_method = eom_method
        self._equations = equations_of_motion(eom_method)
        self._engines: dict[tuple[str, frozenset], Engine] = {}
        self._results: Trajectory | None = None
        self.constants = {} if constants is None else constants
        self.specifieds = {} if specifieds is None else specifieds
        self.initial_conditions = {} if initial_conditions is None else initial_conditions
        self._times = None
        if times is not None:
            self.times = times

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
        """Every constant in the equations, sorted by name."""
        return list(self._equations.constants)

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
        self._constants = self._checked_mapping(value, "constants", self._equations.constants)

    @property
    def initial_conditions(self) -> dict:
        """``{state: value}``; missing states start at 0.0."""
        return self._initial_conditions

    @initial_conditions.setter
    def initial_conditions(self, value: Mapping):
        self._initial_conditions = self._checked_mapping(
            value, "initial_conditions", self._equations.states)

    @property
    def specifieds(self) -> dict:
        """Specified inputs (see :mod:`multibody.inputs`); missing ones are 0.0."""
        return self._specifieds

    @specifieds.setter
    def specifieds(self, value: Mapping):
        if not isinstance(value, Mapping):
            raise InputError(f"specifieds must be a dict, not {type(value).__name__}")
        check_keys(value, self._equations.specifieds)
        # The same dict object is kept so in-place edits reach integrate().
        self._specifieds = value

    @property
    def times(self) -> np.ndarray:
        """Output times: 1-D, finite, strictly increasing."""
        return self._times

    @times.setter
    def times(self, value):
        self._times = _checked_times(value)

    # -- numbers -----------------------------------------------------------------------

    def integrate(self, method: str = "auto", rtol: float = 1e-9, atol: float = 1e-9,
                  max_step: float = np.inf, max_steps: int | None = DEFAULT_MAX_STEPS,
                  progress: bool = True) -> np.ndarray:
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

        Returns
        -------
        numpy.ndarray
            Shape ``(len(times), len(states))``. Also kept, with the times, as
            :attr:`results`.

        Raises
        ------
        MissingConstantError, UnknownSymbolError, InputError
            For bad input, before any integration.
        IntegrationError
            If the integration fails; it says at what time.
        KeyboardInterrupt
            On Ctrl-C, within a fraction of a second, even inside the compiled loop.
        """
        options = IntegrationOptions(method, rtol, atol, max_step, max_steps, progress)
        times, p, x0, plan = self._prepare()
        engine = self._engine(plan)
        states = engine.integrate(times, x0, p, plan, options)
        # The results keep their own copy: editing the returned array leaves them be.
        self._results = Trajectory(times.copy(), states.copy(), tuple(self._equations.states),
                                   dict(self._constants), self._equations.coordinates,
                                   self._equations.angle_coordinates)
        return states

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
        self.constants = self._constants  # may have been edited in place
        p = self._constant_vector()
        t_end = None if self._times is None else float(self._times[-1])
        plan = resolve_inputs(self._specifieds, self._equations.specifieds,
                              self._equations.states, self._equations.constants,
                              self._equations.time, x, t, self.trace_inputs, t_end)
        return self._engine(plan).rhs(t, x, p, plan.values(x, t))

    @property
    def results(self) -> Trajectory:
        """The :class:`~multibody.results.Trajectory` of the last :meth:`integrate`."""
        if self._results is None:
            raise RuntimeError("there are no results yet: call integrate() first")
        return self._results

    # -- checks ------------------------------------------------------------------------

    def _prepare(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, InputPlan]:
        """Check everything the user set, in one place, before any work."""
        if self._times is None:
            raise InputError("times is not set: give the output times, e.g. "
                             "sys.times = np.linspace(0.0, 10.0, 500)")
        # Re-checked here because the dictionaries may have been edited in place
        # (resolve_inputs below checks the specifieds).
        self.constants = self._constants
        self.initial_conditions = self._initial_conditions
        p = self._constant_vector()
        x0 = np.array([self._initial_conditions.get(s, 0.0) for s in self._equations.states],
                      dtype=float)
        plan = resolve_inputs(self._specifieds, self._equations.specifieds,
                              self._equations.states, self._equations.constants,
                              self._equations.time, x0, float(self._times[0]),
                              self.trace_inputs, float(self._times[-1]))
        return self._times, p, x0, plan

    def _constant_vector(self) -> np.ndarray:
        missing = [s for s in self._equations.constants if s not in self._constants]
        if missing:
            raise MissingConstantError(
                f"no value for the constant(s) {_names(missing)}: set "
                "sys.constants[symbol] = value (there is no default)")
        return np.array([self._constants[s] for s in self._equations.constants], dtype=float)

    def _engine(self, plan: InputPlan) -> Engine:
        key = (self._backend, frozenset(plan.expressions.items()))
        if key not in self._engines:
            self._engines[key] = build_engine(self._equations, plan.expressions,
                                              self._backend)
        return self._engines[key]

    @staticmethod
    def _checked_mapping(value, what: str, allowed) -> dict:
        if not isinstance(value, Mapping):
            raise InputError(f"{what} must be a dict, not {type(value).__name__}")
        allowed = set(allowed)
        for key, number in value.items():
            if key not in allowed:
                hint = f" (they are: {_names(allowed)})" if allowed else " (it has none)"
                raise UnknownSymbolError(
                    f"{what} has the key {key!r}, which is not one of this system's "
                    f"{'states' if what == 'initial_conditions' else what}{hint}")
            if isinstance(number, (bool, np.bool_, str, bytes)):
                raise InputError(f"{what}[{key}] is {number!r}: not a number")
            try:
                number = float(number)
            except (TypeError, ValueError) as error:
                raise InputError(f"{what}[{key}] is {number!r}: not a number") from error
            if not np.isfinite(number):
                raise InputError(f"{what}[{key}] is {number}: not finite")
        # The same dict object is kept so in-place edits reach integrate().
        return value if isinstance(value, dict) else dict(value)

    def __repr__(self) -> str:
        return (f"System(states={_names(self._equations.states)}; "
                f"constants={_names(self._equations.constants)}; "
                f"specifieds={_names(self._equations.specifieds) or 'none'})")


def _names(symbols) -> str:
    import sympy as sm

    return ", ".join(symbol_name(s) for s in sorted(symbols, key=sm.default_sort_key))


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
    return times
