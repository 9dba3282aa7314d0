"""The exceptions multibody raises, one per kind of mistake.

Each names the offending symbol or value, and every check on user input runs
before any integration starts.
"""

from __future__ import annotations

__all__ = [
    "EquationsNotFormedError",
    "ModelError",
    "MissingConstantError",
    "UnknownSymbolError",
    "InputError",
    "IntegrationError",
]


class EquationsNotFormedError(ValueError):
    """The eom_method was given before its equations of motion were formed."""


class ModelError(ValueError):
    """The model's description is unusable: it names the body, load, point or frame.

    Raised when multibody forms the equations itself (an unformed KanesMethod
    or sympy System), before any code is generated: a mass centre or loaded
    point with no velocity, a frame not oriented relative to the inertial
    frame, a KanesMethod without kinematic equations.
    """


class MissingConstantError(ValueError):
    """A constant in the equations has no numerical value.

    multibody never defaults a constant (PyDy silently uses 1.0): a forgotten
    mass or length is an error, not a simulation of some other system.
    """


class UnknownSymbolError(ValueError):
    """A key of constants, initial_conditions or specifieds is not one of the system's."""


class InputError(ValueError):
    """A value the user gave (times, an initial condition, a specified input) is unusable."""


class IntegrationError(RuntimeError):
    """The integration failed; ``time`` is where it stopped.

    Parameters
    ----------
    message : str
        What went wrong.
    time : float
        The time at which the integrator stopped.
    """

    def __init__(self, message: str, time: float):
        super().__init__(f"integration failed at t = {time:.9g}: {message}")
        self.time = time
