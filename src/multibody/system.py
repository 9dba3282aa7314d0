"""The user's object: a formed model and its numbers, each verb handed to the package that owns it.

:class:`System` keeps the equations and what the user sets (constants,
specifieds, initial conditions, times, outputs, backend), checked by
:mod:`multibody.model_numbers` (its private state and pickling:
:mod:`multibody.system_state`); a run is :mod:`multibody.integrators.simulation`'s,
a sweep :mod:`multibody.ensemble`'s, the analyses :mod:`multibody.analysis`'s
and PyDy's ODE-function API :mod:`multibody.pydy_api`'s.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from . import model_numbers as numbers
from . import pydy_api, system_state
from .codegen import Engine
from .codegen.backends import check_backend
from .equations import EquationsOfMotion, symbol_name
from .inputs import InputPlan
from .integrators import DEFAULT_MAX_STEPS, simulation
from .keys import SymbolSet, names_of
from .results import Trajectory

if TYPE_CHECKING:
    import xarray as xr

    from .analysis import LinearModel
    from .optimize import IdentificationResult, OptimalControlProblem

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
    formulation : {'auto', 'articulated', 'dense'}, default 'auto'
        Only for a model multibody forms: the dense mass matrix and forcing,
        or the accelerations by the O(n) articulated-body recursion (trees
        of joints, no constraints), or (``'auto'``) the recursion for big
        trees (:func:`multibody.formulation.form_equations`).

    Attributes
    ----------
    trace_inputs : bool, default True
        Compile input functions ``f(x, t)`` that are plain elementwise NumPy
        math into the generated code (see :mod:`multibody.codegen.tracing`);
        such a function is then called a few times when :meth:`integrate`
        starts and not at each step. Set it to False to have every input
        function called back at each step.

    Notes
    -----
    The parameters are in PyDy's order. The dictionaries are the System's own
    (copied from what you give, never shared with your dict) and live:
    ``sys.initial_conditions[q1] = 5.0`` takes effect at the next
    :meth:`integrate`. Their keys are the system's symbols, or their names as
    :attr:`results` uses them (``'q1'``, ``'k'``). A dictionary you assign is
    checked at once (but a constant that only an input expression or output
    set later will use is checked when the constants are used); an item you
    write into one is checked, with the others, before every integration (as
    PyDy does). A mass matrix singular at every state (a speed with no
    inertia) is a :class:`~multibody.errors.ModelError` naming the speed.
    Setting an attribute the System does not have (``sys.initial_condition =
    ...``) is an ``AttributeError``, never silently ignored.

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

    # Its private state, made by multibody.system_state.set_up (other modules read it).
    _backend: str
    _eom_method: Any
    _equations: EquationsOfMotion          # of the model and its compliant contacts
    _formed: EquationsOfMotion             # the model's own
    _compliant: tuple
    _contact_outputs: tuple
    _forming: tuple
    _engines: dict[tuple, Engine]
    _analysis: dict
    _results: Trajectory | None
    _times: np.ndarray | None
    _ode_solver: Callable | None
    _evaluate_ode_function: pydy_api.ODEFunction | None
    _states_set: frozenset
    _specifieds_set: frozenset
    _equations_with: dict
    _contacts: list
    _contact_list: list

    def __init__(self, eom_method: Any, constants: Mapping | None = None,
                 specifieds: Mapping | None = None, ode_solver: Callable | None = None,
                 initial_conditions: Mapping | None = None, times: Any = None,
                 backend: str = "auto", outputs: Mapping | None = None, *, bodies: Any = None,
                 loads: Any = None, formulation: str = "auto") -> None:
        system_state.set_up(self, eom_method, backend, bodies, loads, formulation)
        if ode_solver is not None:
            self.ode_solver = ode_solver
        # Specifieds and outputs first: the symbols of their expressions are
        # constants too.
        self.specifieds = {} if specifieds is None else specifieds
        self.outputs = numbers.default_outputs(self._equations, outputs)
        self.constants = {} if constants is None else constants
        self.initial_conditions = {} if initial_conditions is None else initial_conditions
        if times is not None:
            self.times = times

    def __setattr__(self, name: str, value: Any) -> None:
        if not (name.startswith("_") or hasattr(type(self), name)):
            system_state.check_new_attribute(self, System, name)
        object.__setattr__(self, name, value)

    def __getstate__(self) -> dict:
        return system_state.getstate(self)

    def __setstate__(self, state: dict) -> None:
        system_state.setstate(self, state)

    # -- what the equations determine -------------------------------------------------

    @property
    def eom_method(self) -> Any:
        """The SymPy object the equations were taken from.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> type(sys.eom_method).__name__
        'KanesMethod'
        """
        return self._eom_method

    @property
    def equations(self) -> EquationsOfMotion:
        """The equations of motion in the form the numerical code uses.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.equations.states
        (x(t), v(t))
        """
        return self._equations

    @property
    def coordinates(self) -> list:
        """Generalized coordinates, in the eom_method's order.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.coordinates
        [x(t)]
        """
        return list(self._equations.coordinates)

    @property
    def speeds(self) -> list:
        """Generalized speeds, in the eom_method's order.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.speeds
        [v(t)]
        """
        return list(self._equations.speeds)

    @property
    def states(self) -> list:
        """Coordinates then speeds: the columns of :meth:`integrate`'s result.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.states
        [x(t), v(t)]
        """
        return list(self._equations.states)

    @property
    def constants_symbols(self) -> SymbolSet:
        """Every constant of the system: a set, iterated sorted by name.

        Those in the equations (the constraints included: a four-bar's ground
        link), those in the SymPy expressions among the :attr:`specifieds`
        (a feedback gain) and those in the :attr:`outputs`: all need a value.
        It compares with sets like PyDy's, and iterates (and indexes) in the
        same order in every process.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> list(sys.constants_symbols)
        [c, k, m]
        """
        return numbers.constants_symbols(self)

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

    @property
    def specifieds_symbols(self) -> SymbolSet:
        """Every specified input in the equations (a set, sorted by name).

        The functions of time that are not states, and the time derivatives
        of one the equations contain (a prescribed angle with its rates).

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> list(sys.specifieds_symbols)
        [F(t)]
        """
        return SymbolSet(self._equations.specifieds)

    # -- what the user sets ------------------------------------------------------------

    @property
    def backend(self) -> str:
        """Which engine integrates: 'auto' (compiled C if a compiler works), 'c' or 'numpy'.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.backend
        'auto'
        """
        return self._backend

    @backend.setter
    def backend(self, value: str) -> None:
        self._backend = check_backend(value)

    @property
    def constants(self) -> dict:
        """``{constant symbol: value}``; every constant needs one to integrate.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.constants['k'] = 9.0          # by name or by symbol
        >>> sorted(sys.constants.values())
        [0.0, 1.0, 9.0]
        """
        return self._constants

    @constants.setter
    def constants(self, value: Mapping) -> None:
        self._constants = numbers.checked_dict(self, value, "constants")

    @property
    def initial_conditions(self) -> dict:
        """``{state: value}``; missing states start at 0.0.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.initial_conditions
        {x(t): 1.0, v(t): 0.0}
        """
        return self._initial_conditions

    @initial_conditions.setter
    def initial_conditions(self, value: Mapping) -> None:
        self._initial_conditions = numbers.checked_dict(self, value, "initial_conditions")

    @property
    def specifieds(self) -> dict:
        """Specified inputs (see :mod:`multibody.inputs`); missing ones are 0.0.

        PyDy's older form ``{'symbols': [...], 'values': ...}`` is taken too.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.specifieds
        {F(t): 0.0}
        """
        return self._specifieds

    @specifieds.setter
    def specifieds(self, value: Mapping) -> None:
        self._specifieds = numbers.checked_specifieds(self, value)

    @property
    def outputs(self) -> dict:
        """``{name: expression}`` evaluated along every trajectory (``results[name]``).

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.outputs = {'energy': (sys.states[1]**2 + 4 * sys.states[0]**2) / 2}
        >>> list(sys.outputs)
        ['energy']
        """
        return self._outputs

    @outputs.setter
    def outputs(self, value: Mapping) -> None:
        self._outputs = numbers.checked_outputs(self._equations, value)

    @property
    def contacts(self) -> list:
        """The contacts every run takes, a list: :class:`~multibody.contact.Impact` and
        :class:`~multibody.contact.Contact`.

        ``sys.contacts = [Impact(P, plane=(O, N.z), restitution=0.8)]``
        (:mod:`multibody.contact`). A compliant :class:`~multibody.contact.Contact`'s
        loads join ``f`` (:func:`multibody.contact.compliant.with_contacts`) and its
        penetration, forces and powers join the :attr:`outputs`; an
        :class:`~multibody.contact.Impact` is a jump the run makes where its gap
        closes. One appended to the list is taken in at the next run.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.contacts                 # none: a free spring
        []
        """
        return self._contact_list

    @contacts.setter
    def contacts(self, value: Iterable) -> None:
        from .contact import attach

        attach.assign(self, value)

    def _sync_contacts(self) -> None:
        """The equations and the impact laws brought up to :attr:`contacts` (appends too)."""
        from .contact import attach

        attach.sync(self)

    @property
    def times(self) -> np.ndarray:
        """Output times: 1-D, finite, strictly increasing (a read-only array).

        Set a new array to change them: ``sys.times = np.linspace(0, 5, 100)``.
        Until then it is empty, and :meth:`integrate` says to set it.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.times[[0, -1]]
        array([ 0., 10.])
        """
        return numbers.NoTimes() if self._times is None else self._times  # type: ignore[return-value]

    @times.setter
    def times(self, value: Any) -> None:
        self._times = numbers.checked_times(value)

    @property
    def ode_solver(self) -> Callable:
        """The ``odeint``-style solver :meth:`integrate` uses, if you chose one.

        By default multibody integrates with its own compiled loops and this
        is ``scipy.integrate.odeint``, the solver :meth:`integrate` falls back
        to when it is given that solver's own options
        (``integrate(full_output=True)``). Set a callable
        ``solver(f, x0, t, args=(...), **options)`` to integrate with it
        instead, as PyDy does: ``f`` is :attr:`evaluate_ode_function`.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.ode_solver.__name__
        'odeint'
        """
        return pydy_api.default_ode_solver() if self._ode_solver is None else self._ode_solver

    @ode_solver.setter
    def ode_solver(self, value: Callable | None) -> None:
        self._ode_solver = pydy_api.checked_ode_solver(value)

    @property
    def evaluate_ode_function(self) -> pydy_api.ODEFunction | None:
        """The right-hand side :meth:`generate_ode_function` made, or None.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> sys.evaluate_ode_function is None     # until generate_ode_function()
        True
        """
        return self._evaluate_ode_function

    # -- numbers (multibody.integrators.simulation; an odeint-style solver: pydy_api) ----

    def integrate(self, method: str = "auto", rtol: float | None = None,
                  atol: float | None = None, max_step: float | None = None,
                  max_steps: int | None = DEFAULT_MAX_STEPS, progress: bool = True,
                  events: Any = None, **solver_options: Any) -> np.ndarray:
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

        Raises
        ------
        MissingConstantError, UnknownSymbolError, InputError, ConstraintError
            For bad input, before any integration.
        IntegrationError
            If the integration fails; it says at what time, and carries the
            states up to then.
        KeyboardInterrupt
            On Ctrl-C, within a fraction of a second, even inside the compiled loop.

        Notes
        -----
        For a constrained system, dependent states not in
        :attr:`initial_conditions` are solved from the constraints first
        (see :meth:`consistent_initial_conditions`); given ones that violate
        a constraint by more than 1e-8 are a
        :class:`~multibody.errors.ConstraintError`.

        Examples
        --------
        The mass on a spring (m = 1, k = 4, from x = 1 at rest) is ``x = cos 2t``:

        >>> import numpy as np
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> x = sys.integrate()
        >>> x.shape                                    # times x (x, v)
        (201, 2)
        >>> bool(np.allclose(x[:, 0], np.cos(2 * sys.times), atol=1e-7))
        True
        """
        # Each run's results are handed over whole, once made: a thread reading
        # them meanwhile finds the last run's, never none or half of them. A
        # failure (of any check too) clears them: they must not look current.
        try:
            if self._ode_solver is not None or solver_options:
                result, self._results = pydy_api.integrate_odeint_style(
                    self, method, rtol, atol, max_step, max_steps, events, solver_options)
                return result
            states, self._results = simulation.integrate(self, method, rtol, atol, max_step,
                                                         max_steps, progress, events)
            return states
        except BaseException:
            self._results = None
            raise

    def sweep(self, parameters: Mapping, grid: bool = True, client: Any = None,
              n_jobs: int | None = None, progress: bool | None = None, output: str = "full",
              connect_timeout: float = 10.0, **integration: Any) -> xr.Dataset:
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
            ``method``, ``rtol``, ``atol``, ``max_step``, ``max_steps`` and
            ``events``, as for :meth:`integrate`.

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
            With ``events`` or impacts in :attr:`contacts`, every run's events
            too, as one table along ``event`` (``event_run``, ``event_name``,
            ``event_time``, ``event_contact``, ``event_impulse``,
            ``event_states``; :func:`multibody.ensemble.events_table` makes it
            a DataFrame), and ``stop_event``, ``stop_time`` per run (a
            terminal event ends its run: NaN after it).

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

        return sweep(self, parameters, grid=grid, client=client, n_jobs=n_jobs,
                     progress=progress, output=output, connect_timeout=connect_timeout,
                     **integration)

    def generate_ode_function(self, **options: Any) -> pydy_api.ODEFunction:
        """Make :attr:`evaluate_ode_function`: the right-hand side with PyDy's signature.

        ``rhs(x, t, r, p)`` (``rhs(x, t, p)`` without specified inputs), taking
        the inputs and constants as arrays, dicts or (inputs) a function; see
        :func:`multibody.pydy_api.ode_function` for the options
        (``generator='lambdify'`` or ``'cython'``, ``constants_arg_type``,
        ``specifieds_arg_type``, ...). It is what an :attr:`ode_solver`
        integrates; multibody's own :meth:`integrate` does not need it.

        Parameters
        ----------
        **options
            PyDy's options of ``generate_ode_function``: ``generator``,
            ``constants_arg_type``, ``specifieds_arg_type``, ``time_first``,
            ``linear_sys_solver``.

        Returns
        -------
        callable
            Also kept as :attr:`evaluate_ode_function`.

        Examples
        --------
        >>> import numpy as np
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()                 # constants c, k, m; input F
        >>> rhs = sys.generate_ode_function()
        >>> rhs(np.array([1.0, 0.0]), 0.0, np.array([0.0]), np.array([0.0, 4.0, 1.0]))
        array([ 0., -4.])
        """
        self._evaluate_ode_function = pydy_api.system_ode_function(self, **options)
        return self._evaluate_ode_function

    def evaluate_ode(self) -> np.ndarray:
        """The right-hand side at the initial conditions and the first of :attr:`times`.

        Returns
        -------
        numpy.ndarray
            ``dx/dt``, in :attr:`states` order.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> mass_spring_damper().evaluate_ode()           # x = 1, v = 0, k = 4
        array([ 0., -4.])
        """
        return simulation.rhs_at_start(self)

    def rhs(self, x: Any, t: float = 0.0) -> np.ndarray:
        """``dx/dt`` at state ``x`` and time ``t`` with the current constants and inputs.

        Parameters
        ----------
        x : array_like
            The state, in :attr:`states` order.
        t : float, default 0.0
            The time (for inputs that depend on it).

        Returns
        -------
        numpy.ndarray
            ``dx/dt``, in :attr:`states` order.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> mass_spring_damper().rhs([1.0, 0.0])
        array([ 0., -4.])
        """
        return simulation.rhs(self, x, t)

    @property
    def results(self) -> Trajectory:
        """The :class:`~multibody.results.Trajectory` of the last :meth:`integrate`.

        Replaced whole when a run ends (read from another thread during a
        run, it is the previous run's); a run that fails clears it.

        Raises
        ------
        RuntimeError
            Before the first :meth:`integrate`.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper()
        >>> _ = sys.integrate()
        >>> sys.results.message
        'integrated to t = 10'
        """
        if self._results is None:
            raise RuntimeError("there are no results yet: call integrate() first")
        return self._results

    def _prepare(self, warn: bool = False
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, InputPlan, Engine]:
        """Every number checked, the run planned (:func:`.simulation.prepare`)."""
        return simulation.prepare(self, warn)

    def _start_plan(self) -> tuple[InputPlan, EquationsOfMotion, np.ndarray, np.ndarray]:
        """The run's plan at the start (:func:`.simulation.start_plan`)."""
        return simulation.start_plan(self)

    # -- analysis (multibody.analysis) -----------------------------------------------

    def linearize(self, operating_point: Mapping | None = None) -> LinearModel:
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

        Raises
        ------
        UnknownSymbolError, InputError
            For a key that is no state or specified, a value that is not a
            finite number, or a point where the mass matrix is singular.
        ConstraintError, ConvergenceError
            For given dependent states that violate the constraints, or
            constraints that cannot be solved there.

        Notes
        -----
        The Jacobians are exact and compiled (forward-mode derivatives of the
        generated code, see :mod:`multibody.analysis.linear`); the specified
        inputs are the model's inputs, held at their operating values in ``A``
        (open loop: a feedback law given in :attr:`specifieds` is not in ``A``;
        with ``u = -K x`` the closed loop is ``A - B K``).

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

        Parameters
        ----------
        guess : dict, optional
            ``{dependent coordinate (symbol or name): value}``: where Newton starts,
            near the assembly you want.

        Returns
        -------
        dict
            ``{state: value}`` for every state, on the constraints.

        Raises
        ------
        ConvergenceError
            If Newton does not converge from the guess (it names the constraint).
        ConstraintError
            If the constraints cannot be solved for the dependent states there.

        Examples
        --------
        The four-bar's crank at 2 rad turning at 1.5 rad/s; the coupler and the rocker
        (``q2``, ``q3``) and their rates follow from the loop's closure:

        >>> from multibody.models import four_bar
        >>> sys = four_bar()
        >>> sys.initial_conditions = {'q1': 2.0, 'u1': 1.5}
        >>> state = sys.consistent_initial_conditions(guess={'q2': 0.3, 'q3': 1.8})
        >>> {str(s): round(v, 3) for s, v in state.items()}
        {'q1(t)': 2.0, 'q2(t)': 0.509, 'q3(t)': 1.895, 'u1(t)': 1.5, 'u2(t)': 0.053, 'u3(t)': 0.608}
        """
        from .analysis import consistent_initial_conditions

        return consistent_initial_conditions(self, guess)

    # A run reaches the constraints through these: multibody.integrators does not
    # import multibody.analysis.
    def _initial_state(self, x0: np.ndarray, t0: float) -> np.ndarray:
        from .analysis import initial_state

        return initial_state(self, x0, t0)

    def _residuals(self, times: np.ndarray, states: np.ndarray
                   ) -> tuple[np.ndarray | None, tuple]:
        from .analysis.points import constraint_residuals

        return constraint_residuals(self, times, states)

    # -- design (multibody.optimize) ---------------------------------------------------

    def optimal_control(self, controls: Mapping | Sequence, duration: float | tuple,
                        nodes: int, objective: Any, initial: Mapping | None = None,
                        final: Mapping | None = None, bounds: Mapping | None = None,
                        path_constraints: Iterable | None = None,
                        free_constants: Mapping | None = None,
                        method: str | None = None) -> OptimalControlProblem:
        """The controls that drive this system best: a direct collocation problem.

        The equations are collocated in their implicit form (``M u' = f`` and
        the kinematical equations) at ``nodes`` points over ``duration``; the
        constraints, their sparse Jacobian and the exact sparse Hessian of the
        Lagrangian are generated as C and compiled once. See
        :func:`multibody.optimize.optimal_control` for every parameter.

        Parameters
        ----------
        controls : dict or sequence
            Specified symbols to find, ``{F: (lo, hi)}`` or ``[F, ...]``.
        duration : float or (float, float)
            The duration, or its bounds for a free one.
        nodes : int
            Nodes, both ends included.
        objective : sympy expression or 'time'
            ``Integral(g, t)``, an expression of the final state, their sum,
            or ``'time'``.
        initial, final, bounds : dict, optional
            States (and controls, for ``bounds``) fixed or bounded at the
            start, at the end, over the whole motion.
        path_constraints : sequence, optional
            Inequalities that hold at every node.
        free_constants : dict, optional
            ``{constant: (lo, hi)}`` to find as well.
        method : str, optional
            ``'hermite_simpson'`` (default), ``'trapezoid'``, ``'midpoint'``,
            ``'backward_euler'``.

        Returns
        -------
        multibody.optimize.OptimalControlProblem
            ``solve(guess=None, **options)`` gives the controls, states,
            objective and a :class:`~multibody.results.Trajectory`.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper(c=0.0, k=0.0)     # a unit mass, free
        >>> x, v = sys.states; F = sys.specifieds_symbols[0]
        >>> problem = sys.optimal_control([F], 2.0, 21, sm.Integral(F**2, me.dynamicsymbols._t),
        ...                               initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> round(problem.solve(solver='scipy').objective, 6)   # 12 D**2 / T**3
        1.5
        """
        from .optimize import optimal_control

        return optimal_control(self, controls, duration, nodes, objective, initial, final,
                               bounds, path_constraints, free_constants, method)

    def identify(self, unknowns: Mapping, data: Any, times: Any, guess: Mapping | None = None,
                 **options: Any) -> IdentificationResult:
        """Constants (and initial states) fitted to measured states or outputs.

        Single shooting: SciPy's ``least_squares`` on :meth:`integrate` of a
        copy of this system (``segments=N``: multiple shooting first); standard
        errors from ``(JᵀJ)⁻¹ σ²``. See :func:`multibody.optimize.identify` for
        every parameter.

        Parameters
        ----------
        unknowns : dict
            ``{constant or state: (lo, hi)}``; a state stands for its initial value.
        data : dict, pandas.DataFrame or numpy.ndarray
            ``{state or output: samples}`` or ``times x states``; NaN is missing.
        times : array_like
            The sample times, strictly increasing.
        guess : dict, optional
            Starting values (default: the system's own, if within bounds).
        **options
            ``start``, ``weights``, ``segments`` and ``least_squares``'s own
            keywords, as :func:`multibody.optimize.identify` takes them.

        Returns
        -------
        multibody.optimize.IdentificationResult
            ``constants``, ``initial_conditions``, ``standard_errors``,
            ``residuals``, ``success``, ...

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> sys = mass_spring_damper(c=0.4, k=4.0)
        >>> x = sys.integrate()[:, 0]
        >>> fit = sys.identify({'k': (0.1, 20.0), 'x': (0.0, 2.0)}, {'x': x}, sys.times,
        ...                    guess={'k': 2.0, 'x': 0.5})
        >>> [round(v, 6) for v in fit.values.values()]
        [4.0, 1.0]
        """
        from .optimize import identify

        return identify(self, unknowns, data, times, guess, **options)

    def __repr__(self) -> str:
        states = ", ".join(symbol_name(s) for s in self._equations.states)  # in their order
        return (f"System(states={states}; "
                f"constants={names_of(self.constants_symbols)}; "
                f"specifieds={names_of(self._equations.specifieds) or 'none'})")
