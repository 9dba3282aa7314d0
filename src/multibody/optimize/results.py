"""The result of an optimal control problem, and its re-simulation with ``integrate()``.

Examples
--------
>>> r = OptimalControlResult(objective=1.0, times=np.array([0.0, 1.0]),
...     states=np.zeros((2, 1)), controls={}, constants={}, success=True,
...     message='solved', iterations=3, trajectory=None)
>>> r.success, r.iterations
(True, 3)
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..results import Trajectory
from ..tabulated import Tabulated

__all__ = ["OptimalControlResult", "control_function"]


def control_function(times: np.ndarray, values: np.ndarray, midpoints: np.ndarray | None = None,
                     method: str = "trapezoid") -> Tabulated:
    """The controls as a function ``(x, t)`` of time, as the collocation sees them.

    ``values`` is ``(nodes, controls)``. Backward Euler holds each interval's
    end value over it (its equations see only that one), the midpoint rule
    the mean of its two ends; the trapezoid is piecewise linear; with
    Hermite–Simpson's midpoints (``midpoints``, one row per interval), the
    quadratic through each interval's three values. A
    :class:`~multibody.tabulated.Tabulated`, so that a live page plays it too.

    Examples
    --------
    >>> f = control_function(np.array([0.0, 1.0, 2.0]), np.array([[0.0], [2.0], [4.0]]),
    ...                      method='backward_euler')
    >>> float(f(None, 0.5)), float(f(None, 1.5))
    (2.0, 4.0)
    """
    values = np.asarray(values, dtype=float)
    if method in ("backward_euler", "midpoint"):
        held = values[1:] if method == "backward_euler" else 0.5 * (values[1:] + values[:-1])
        return Tabulated(times, held, kind="hold")
    if midpoints is None:
        return Tabulated(times, values, kind="linear")
    return Tabulated(times, values, kind="quadratic", midpoints=midpoints)


@dataclass
class OptimalControlResult:
    """What :meth:`~multibody.optimize.OptimalControlProblem.solve` found.

    Made by :meth:`of`; the parameters are its attributes.

    Parameters
    ----------
    objective : float
        The objective at the solution.
    times : numpy.ndarray
        The node times, ``(nodes,)``.
    states : numpy.ndarray
        The states at the nodes, ``(nodes, states)``.
    controls : dict
        ``{control symbol: values at the nodes}``.
    constants : dict
        The free constants found.
    success : bool
        Whether the solver converged (IPOPT's status 0 or 1).
    message : str
        The solver's status in words.
    iterations : int
        The solver's iterations.
    trajectory : multibody.results.Trajectory
        The states at the nodes as the familiar trajectory.
    duration : float, default 0.0
        The duration (found, if it was free).
    status : int, default 0
        The solver's status code.
    solver : str, default ''
        Which solver ran (``'ipopt'`` or ``'scipy'``).
    seconds : float, default 0.0
        The solver's wall time.
    max_violation : float, default 0.0
        The largest constraint violation at the solution.
    objective_history : list
        The objective per iteration.
    problem : OptimalControlProblem, optional
        The problem solved.
    variables : numpy.ndarray, optional
        The variable vector found (``problem.n_variables``).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody import System
    >>> from multibody.optimize import optimal_control
    >>> x, v, F = me.dynamicsymbols('x v F')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
    >>> P.set_vel(N, v * N.x)
    >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
    >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
    ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
    ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
    >>> result = problem.solve(solver='scipy')
    >>> result.success, round(result.objective, 6), result.times.shape
    (True, 12.0, (11,))
    """

    objective: float
    times: np.ndarray
    states: np.ndarray
    controls: dict
    constants: dict
    success: bool
    message: str
    iterations: int
    trajectory: Trajectory | None
    duration: float = 0.0
    status: int = 0
    solver: str = ""
    seconds: float = 0.0
    max_violation: float = 0.0
    objective_history: list = field(default_factory=list)
    problem: Any = field(default=None, repr=False)
    variables: np.ndarray | None = field(default=None, repr=False)

    @classmethod
    def of(cls, problem: Any, outcome: Any) -> OptimalControlResult:
        """The result of ``problem`` from a solver's ``outcome``.

        Parameters
        ----------
        problem : OptimalControlProblem
            The problem solved.
        outcome : multibody.optimize.solvers.Outcome
            What the solver returned: ``z``, its status and iterations.

        Returns
        -------
        OptimalControlResult
            The states, controls, constants and duration at the nodes.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> result = problem.solve(solver='scipy')
        >>> from multibody.optimize.solvers import solve_nlp
        >>> outcome = solve_nlp(problem, result.variables, 'scipy', {})
        >>> again = OptimalControlResult.of(problem, outcome)
        >>> round(again.objective, 6)
        12.0
        """
        parts = problem.unpack(outcome.z)
        nodes = problem.node_points
        T = parts["duration"]
        times = problem.tau[nodes] * T
        states = parts["states"][nodes]
        controls = {c: parts["controls"][nodes, j] for j, c in enumerate(problem.controls)}
        g = problem.constraints(outcome.z)
        violation = np.maximum(problem.constraint_lower - g, 0) + \
            np.maximum(g - problem.constraint_upper, 0)
        eom = problem.equations
        # The numbers the problem was built with (the system's may have changed since).
        constants = dict(zip(eom.constants, problem.constant_values.tolist()))
        constants.update(parts["constants"])
        trajectory = Trajectory(times=times, states=states, symbols=tuple(eom.states),
                                constants=constants, coordinates=tuple(eom.coordinates),
                                angles=tuple(eom.angle_coordinates))
        return cls(objective=float(problem.objective(outcome.z)), times=times, states=states,
                   controls=controls, constants=dict(parts["constants"]),
                   success=outcome.success, message=outcome.message,
                   iterations=outcome.iterations, trajectory=trajectory, duration=T,
                   status=outcome.status, solver=outcome.solver, seconds=outcome.seconds,
                   max_violation=float(violation.max()) if violation.size else 0.0,
                   objective_history=list(outcome.objective_history), problem=problem,
                   variables=np.asarray(outcome.z))

    def control_function(self) -> Tabulated:
        """The found controls as a function ``(x, t)``, for ``System.specifieds``.

        A :class:`~multibody.tabulated.Tabulated` interpolated as the method
        sees the controls (:func:`control_function`): a live page plays it.

        Returns
        -------
        multibody.Tabulated
            Of the controls found, one column per control.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> result = problem.solve(solver='scipy')
        >>> result.control_function()
        Tabulated(quadratic, 11 times in [0, 1])
        """
        problem = self.problem
        values = np.column_stack([self.controls[c] for c in problem.controls])
        mids = None
        if problem.scheme.midpoints:
            assert self.variables is not None
            parts = problem.unpack(self.variables)
            mids = parts["controls"][1::2]
        return control_function(self.times, values, mids, problem.method)

    def played_system(self, samples: int | None = None) -> Any:
        """A copy of the system playing the found controls from the found start.

        Its specifieds are the known inputs as the problem used them and the
        controls found (:meth:`control_function`), its constants have the free
        constants found, its initial conditions are the found start and its
        times the nodes (or ``samples`` evenly spaced times over the
        duration). The user's system is left as it is. ``integrate()`` it
        (what :meth:`simulate` does), or show it: ``Scene(N, O, *frames,
        system=result.played_system(301))`` draws the motion the found
        controls make, and its live page (``save_html(path, live=True)``)
        plays them when a slider re-simulates.

        Parameters
        ----------
        samples : int, optional
            Output times evenly spaced over the duration; default the nodes.

        Returns
        -------
        multibody.System
            The copy.

        Examples
        --------
        See :func:`multibody.models.problems.scene`.
        """
        # A copy (engines come back from the cache): the user's system is left as it is.
        system = copy.copy(self.problem.system)
        controls = self.problem.controls
        key = controls[0] if len(controls) == 1 else tuple(controls)
        assert self.trajectory is not None
        system.constants = {**system.constants, **self.trajectory.constants}
        # The known inputs as the problem used them (0.0 where none was given, functions
        # as their traced expressions, tables and time-only functions as given), and the
        # controls found.
        specifieds: dict = dict(self.problem.known_inputs)
        specifieds.update(self.problem.known_functions)
        specifieds[key] = self.control_function()
        system.specifieds = specifieds
        system.initial_conditions = dict(zip(self.problem.states, self.states[0]))
        system.times = self.times if samples is None else np.linspace(0.0, self.duration,
                                                                      samples)
        return system

    def simulate(self, rtol: float = 1e-10, atol: float = 1e-10, samples: int | None = None
                 ) -> Trajectory:
        """The found controls played into ``system.integrate()`` from the found start.

        It runs on a copy of the system (:meth:`played_system`, whose own
        settings are left as they are), with the free constants found. The gap between
        this and ``states`` is how far the discretization is from the true motion
        (see :meth:`gap`).

        Parameters
        ----------
        rtol, atol : float, default 1e-10
            The integration's tolerances.
        samples : int, optional
            As for :meth:`played_system`.

        Returns
        -------
        multibody.results.Trajectory
            The simulated motion.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> result = problem.solve(solver='scipy')
        >>> result.simulate().states.shape          # at the 11 nodes
        (11, 2)
        """
        system = self.played_system(samples)
        system.integrate(rtol=rtol, atol=atol, progress=False)
        return system.results

    def gap(self, **options: Any) -> float:
        """The largest difference between the re-simulated and the found states at the nodes.

        Parameters
        ----------
        **options
            As for :meth:`simulate` (``rtol``, ``atol``).

        Returns
        -------
        float
            ``max |simulated - found|`` over the nodes and states.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> result = problem.solve(solver='scipy')
        >>> result.gap() < 1e-6           # Hermite-Simpson is exact for this motion
        True
        """
        simulated = self.simulate(**options)
        return float(np.abs(simulated.states - self.states).max())

    def violations(self) -> dict[str, np.ndarray]:
        """How far each kind of constraint is from its bounds, per instance.

        ``{'interval': (intervals, defects), 'point': (points, ...), 'start': ...}``
        as the problem lays its blocks out (0 where a constraint holds).

        Returns
        -------
        dict
            ``{block name: (instances, constraints) array}``.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> result = problem.solve(solver='scipy')
        >>> {name: off.shape for name, off in result.violations().items()}
        {'interval': (10, 4), 'point': (21, 1)}
        """
        problem = self.problem
        assert self.variables is not None
        g = problem.constraints(self.variables)
        off = np.maximum(problem.constraint_lower - g, 0) + \
            np.maximum(g - problem.constraint_upper, 0)
        return {name: off[problem._row_slices[name]].reshape(problem._lam_shapes[name])
                for name in problem._row_slices if problem._lam_shapes[name][1]}

    def plot(self) -> Any:
        """A figure of the states and controls over time, the constraint violations
        along the motion and the objective per iteration (opty's four plots in one).

        Returns
        -------
        matplotlib.figure.Figure
            Four axes: states, controls, violations, objective.

        Examples
        --------
        >>> import sympy as sm, sympy.physics.mechanics as me
        >>> from multibody import System
        >>> from multibody.optimize import optimal_control
        >>> x, v, F = me.dynamicsymbols('x v F')
        >>> N = me.ReferenceFrame('N'); O = me.Point('O'); P = O.locatenew('P', x * N.x)
        >>> P.set_vel(N, v * N.x)
        >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
        >>> _ = kane.kanes_equations([me.Particle('p', P, 1)], [(P, F * N.x)])
        >>> problem = optimal_control(System(kane), {F: (-10, 10)}, 1.0, 11,
        ...                           sm.Integral(F ** 2, me.dynamicsymbols._t),
        ...                           initial={x: 0, v: 0}, final={x: 1, v: 0})
        >>> result = problem.solve(solver='scipy')
        >>> fig = result.plot()
        >>> len(fig.axes)
        4
        """
        import matplotlib.pyplot as plt

        problem = self.problem
        fig, axes = plt.subplots(2, 2, figsize=(11, 7), constrained_layout=True)
        ax = axes[0, 0]
        for i, symbol in enumerate(problem.states):
            ax.plot(self.times, self.states[:, i], label=str(symbol))
        ax.set(xlabel="time", title="states")
        ax.legend(fontsize="small")
        ax = axes[0, 1]
        for symbol, values in self.controls.items():
            ax.plot(self.times, values, label=str(symbol))
        ax.set(xlabel="time", title="controls")
        ax.legend(fontsize="small")
        ax = axes[1, 0]
        for name, values in self.violations().items():
            ax.semilogy(np.maximum(np.abs(values).max(axis=1), 1e-17), ".", label=name)
        ax.set(xlabel="instance (interval or point)", title="constraint violation")
        ax.legend(fontsize="small")
        ax = axes[1, 1]
        if self.objective_history:
            ax.plot(self.objective_history)
        ax.set(xlabel="iteration", title="objective")
        fig.suptitle(f"{problem.method}, {problem.nodes} nodes: {self.message}",
                     fontsize="medium")
        return fig

    def __repr__(self) -> str:
        return (f"<OptimalControlResult objective={self.objective:.10g}, "
                f"success={self.success}, {self.iterations} iterations: {self.message}>")
