"""The exceptions multibody raises, one per kind of mistake.

Each names the offending symbol or value, and every check on user input runs
before any integration starts.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np

__all__ = [
    "EquationsNotFormedError",
    "ModelError",
    "MissingConstantError",
    "UnknownSymbolError",
    "InputError",
    "InputTypeError",
    "IntegrationError",
    "UnspecifiedInputWarning",
    "ConstraintError",
    "ConvergenceError",
    "outside_multibody",
]


class EquationsNotFormedError(ValueError):
    """The eom_method was given before its equations of motion were formed.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody import System
    >>> x = me.dynamicsymbols('x')
    >>> L = me.LagrangesMethod(sm.Symbol('m') / 2 * x.diff() ** 2, [x])
    >>> System(L)
    Traceback (most recent call last):
    ...
    multibody.errors.EquationsNotFormedError: the LagrangesMethod has no equations ...
    """


class ModelError(ValueError):
    """The model's description is unusable: it names the body, load, point or frame.

    Raised when multibody forms the equations itself (an unformed KanesMethod
    or sympy System), before any code is generated: a mass centre or loaded
    point with no velocity, a frame not oriented relative to the inertial
    frame, a KanesMethod without kinematic equations.

    Examples
    --------
    A KanesMethod with no bodies: no speed has inertia.

    >>> import sympy.physics.mechanics as me
    >>> from multibody import System
    >>> x, v = me.dynamicsymbols('x v')
    >>> N = me.ReferenceFrame('N'); O = me.Point('O'); O.set_vel(N, 0)
    >>> P = O.locatenew('P', x * N.x); P.set_vel(N, v * N.x)
    >>> kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    >>> System(kane, bodies=[], loads=[(P, -x * N.x)])
    Traceback (most recent call last):
    ...
    multibody.errors.ModelError: bodies=[] is empty: with no body, no speed (v(t)) has inertia ...
    """


class MissingConstantError(ValueError):
    """A constant in the equations has no numerical value.

    multibody never defaults a constant (PyDy silently uses 1.0): a forgotten
    mass or length is an error, not a simulation of some other system.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> sys.constants = {'m': 1.0}
    >>> sys.integrate()
    Traceback (most recent call last):
    ...
    multibody.errors.MissingConstantError: no value for the constant(s) c, k: ...
    """


class UnknownSymbolError(ValueError):
    """A key of constants, initial_conditions or specifieds is not one of the system's.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> sys.initial_conditions = {'y': 1.0}
    Traceback (most recent call last):
    ...
    multibody.errors.UnknownSymbolError: initial_conditions has the key 'y', which names none ...
    """


class InputError(ValueError):
    """A value the user gave (times, an initial condition, a specified input) is unusable.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> sys.times = [1.0, 0.0]
    Traceback (most recent call last):
    ...
    multibody.errors.InputError: times must be strictly increasing: times[0] = 1 and times[1] = 0
    """


class InputTypeError(InputError, TypeError):
    """A value of the wrong kind altogether (``sys.times = 4``): a TypeError, as in PyDy.

    Examples
    --------
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> sys.times = 4
    Traceback (most recent call last):
    ...
    multibody.errors.InputTypeError: times must be an array of output times, not the number 4: ...
    """


class IntegrationError(RuntimeError):
    """The integration failed; ``time`` is where it stopped.

    Nothing computed before the failure is lost: ``times`` and ``states``
    hold the output times the integrator had passed and the states there
    (empty arrays when the engine could not say).

    Parameters
    ----------
    message : str
        What went wrong.
    time : float
        The time at which the integrator stopped.
    times, states : numpy.ndarray, optional
        The partial trajectory up to the failure: shapes ``(k,)`` and
        ``(k, n_states)``.

    Examples
    --------
    >>> import numpy as np
    >>> error = IntegrationError("step size underflow", 1.5, np.array([0.0, 1.0]),
    ...                          np.zeros((2, 3)))
    >>> str(error), error.states.shape
    ('integration failed at t = 1.5: step size underflow', (2, 3))
    """

    def __init__(self, message: str, time: float, times: np.ndarray | None = None,
                 states: np.ndarray | None = None) -> None:
        super().__init__(f"integration failed at t = {time:.9g}: {message}")
        self.message = message
        self.time = time
        self.times = times
        self.states = states

    def with_partial(self, times: np.ndarray | None,
                     states: np.ndarray | None) -> IntegrationError:
        """This error carrying the partial trajectory, unless it has one already.

        Parameters
        ----------
        times : numpy.ndarray or None
            The output times passed, ``(k,)``.
        states : numpy.ndarray or None
            The states there, ``(k, n_states)``.

        Returns
        -------
        IntegrationError
            This error (changed in place).

        Examples
        --------
        >>> import numpy as np
        >>> error = IntegrationError("step size underflow", 1.5).with_partial(
        ...     np.array([0.0, 1.0]), np.zeros((2, 3)))
        >>> error.times
        array([0., 1.])
        """
        if self.times is None:
            self.times, self.states = times, states
        return self


class UnspecifiedInputWarning(UserWarning):
    """A specified input of the system was not given, so it is 0.0 (as in PyDy).

    Usually deliberate (no torque), but a parameter made by mistake with
    ``dynamicsymbols`` (a ``k(t)``) then silently removes a spring. Silence
    it with ``warnings.simplefilter('ignore', UnspecifiedInputWarning)``, or
    give the input: ``sys.specifieds[T] = 0.0``.

    Examples
    --------
    >>> import warnings
    >>> warnings.simplefilter('ignore', UnspecifiedInputWarning)
    >>> warnings.resetwarnings()
    """


class ConstraintError(InputError):
    """Given states violate the system's constraints, or cannot be made to satisfy them.

    The message names the constraint, its residual and what to do (leave the
    dependent state out to have it solved, or call
    ``System.consistent_initial_conditions()``).

    Examples
    --------
    >>> from multibody.models import four_bar
    >>> sys = four_bar()
    >>> sys.initial_conditions = {'q1': 1.0, 'q2': 0.0, 'q3': 0.0}
    >>> sys.consistent_initial_conditions()
    Traceback (most recent call last):
    ...
    multibody.errors.ConstraintError: the configuration constraints cannot be solved for q2, q3 ...
    """


class ConvergenceError(RuntimeError):
    """An iterative solve (constraints, an equilibrium) did not converge.

    Parameters
    ----------
    message : str
        What was solved, from where, and how far it got.
    residual : numpy.ndarray, optional
        The residual where the iteration stopped.
    state : dict, optional
        ``{state: value}`` where it stopped.

    Examples
    --------
    >>> error = ConvergenceError("Newton did not converge", state={'q2': 0.1})
    >>> error.state
    {'q2': 0.1}
    """

    def __init__(self, message: str, residual: np.ndarray | None = None,
                 state: dict[Any, float] | None = None) -> None:
        super().__init__(message)
        self.residual = residual
        self.state = state


def outside_multibody() -> int:
    """The ``stacklevel`` at which a warning names the first caller outside multibody.

    The user's line that made the System, integrated it or asked for the
    equations, however many of multibody's functions are between: a warning
    filter or its once-per-line display is the user's, and moving code between
    multibody's modules never moves the warning. ``warnings.warn(message,
    Category, stacklevel=outside_multibody())``.

    Returns
    -------
    int
        The ``stacklevel`` for ``warnings.warn``, called from multibody.

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.warn("a note", UserWarning, stacklevel=outside_multibody())
    >>> str(caught[0].message)
    'a note'
    """
    frame, level = sys._getframe(1), 1      # 1: the function that warns
    while frame.f_back is not None and \
            frame.f_globals.get("__name__", "").partition(".")[0] == "multibody":
        frame, level = frame.f_back, level + 1
    return level
