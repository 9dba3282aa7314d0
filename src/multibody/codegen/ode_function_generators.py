"""PyDy's ``pydy.codegen.ode_function_generators.generate_ode_function``, from the matrices.

PyDy's documentation simulates with it::

    from multibody.codegen.ode_function_generators import generate_ode_function
    rhs = generate_ode_function(kane.forcing_full, q, u, constants,
                                mass_matrix=kane.mass_matrix_full,
                                generator='cython', linear_sys_solver='sympy')
    x = odeint(rhs, x0, t, args=(dict(zip(constants, values)),))

The equations may come in PyDy's three forms: ``x' = F`` (``right_hand_side``
only), ``M x' = F`` (the full mass matrix, over ``x = [q, u]``) and
``M u' = F`` with ``q' = G`` (the mass matrix of the speeds and
``coordinate_derivatives``). The function returned is multibody's
:class:`~multibody.codegen.ode_function.ODEFunction`: ``rhs(x, t, r, p)``
(``rhs(x, t, p)`` without ``specifieds``) with PyDy's argument forms, backed
by the compiled C engine ('cython') or NumPy ('lambdify').
"""

from __future__ import annotations

import sympy as sm
import sympy.physics.mechanics as me

from ..equations import EquationsOfMotion
from .ode_function import ODEFunction, make_ode_function

__all__ = ["generate_ode_function"]


def generate_ode_function(right_hand_side, coordinates, speeds, constants=(),
                          mass_matrix=None, coordinate_derivatives=None, specifieds=None,
                          linear_sys_solver="numpy", constants_arg_type=None,
                          specifieds_arg_type=None, time_first: bool = False,
                          generator: str = "lambdify", cse: bool = True,
                          force_c_contiguous: bool | None = None, prefix: str = "pydy_codegen",
                          tmp_dir=None, verbose: bool = False) -> ODEFunction:
    """A function ``rhs(x, t, [r,] p)`` evaluating ``x'``, as PyDy's of this name makes.

    Parameters
    ----------
    right_hand_side : sympy.Matrix, shape (n, 1)
        ``F`` of ``x' = F``, ``M x' = F`` or ``M u' = F``.
    coordinates, speeds : sequence of functions of time
        ``q`` and ``u``, in the order of the rows; ``x = [q, u]``.
    constants : sequence (or set) of sympy.Symbol
        Every constant of the equations, in the order of ``p`` as an array
        (more are allowed).
    mass_matrix : sympy.Matrix, optional
        The full mass matrix (n x n, over ``x``), or with
        ``coordinate_derivatives`` the one of the speeds.
    coordinate_derivatives : sympy.Matrix, optional
        ``G`` of ``q' = G``.
    specifieds : sequence of functions of time, optional
        Every specified input, in the order of ``r`` as an array.
    linear_sys_solver : {'numpy', 'scipy', 'sympy', 'sympy:<method>'}
        Every PyDy choice is accepted, for either generator, but the solve is
        always numerical here (Cholesky or LU with partial pivoting in the
        compiled code, LAPACK with 'lambdify'), where PyDy's 'sympy' solves
        symbolically: the results agree to rounding, a different numerical
        path (see :func:`multibody.codegen.ode_function.check_linear_solver`).
    constants_arg_type, specifieds_arg_type, time_first :
        As in PyDy (:class:`~multibody.codegen.ode_function.ODEFunction`).
    generator : {'lambdify', 'cython', 'c', 'numpy', 'auto'}
        'cython' (or 'c'): multibody's compiled C engine (no Cython needed);
        'lambdify' (or 'numpy'): its NumPy engine.
    cse, verbose : bool
        Accepted for PyDy's code: common subexpressions are always shared.
    force_c_contiguous, prefix, tmp_dir :
        As for :meth:`multibody.System.generate_ode_function`.

    Returns
    -------
    multibody.codegen.ode_function.ODEFunction
        Its docstring lists the order of ``x``, ``r`` and ``p``.

    Raises
    ------
    ValueError
        If the matrices' shapes do not fit the coordinates and speeds, the
        equations contain a constant not in ``constants`` or a function of
        time not in ``specifieds`` (each named), or for an unknown solver.
    NotImplementedError
        For an unknown generator.

    Examples
    --------
    >>> import numpy as np, sympy as sm, sympy.physics.mechanics as me
    >>> q, u = me.dynamicsymbols('q u')
    >>> m, k = sm.symbols('m k')
    >>> rhs = generate_ode_function(sm.Matrix([-k * q]), [q], [u], [m, k],
    ...                             mass_matrix=sm.Matrix([m]),
    ...                             coordinate_derivatives=sm.Matrix([u]))
    >>> rhs(np.array([1.0, 0.0]), 0.0, np.array([2.0, 8.0]))    # m u' = -k q
    array([ 0., -4.])
    """
    q, u = tuple(coordinates), tuple(speeds)
    constants = tuple(constants)   # PyDy takes a set too (its order is then p's)
    inputs = () if specifieds is None else tuple(specifieds)
    equations = _equations(sm.Matrix(right_hand_side), q, u, mass_matrix, coordinate_derivatives)
    _check_symbols(equations, constants, inputs, specifieds is None)
    options = {"generator": generator, "constants_arg_type": constants_arg_type,
               "specifieds_arg_type": specifieds_arg_type, "time_first": time_first,
               "force_c_contiguous": force_c_contiguous, "linear_sys_solver": linear_sys_solver}
    return make_ode_function(equations, constants, inputs, generator, constants_arg_type,
                             specifieds_arg_type if inputs else None, time_first, tmp_dir,
                             prefix, linear_sys_solver, force_c_contiguous, options)


def _equations(rhs: sm.Matrix, q: tuple, u: tuple, mass_matrix,
               coordinate_derivatives) -> EquationsOfMotion:
    """PyDy's three forms as multibody's one: ``q' = k``, ``M w' = f``."""
    n_q, n = len(q), len(q) + len(u)
    if coordinate_derivatives is not None:         # M(q) u' = F, q' = G
        if mass_matrix is None:
            raise ValueError("coordinate_derivatives needs the mass_matrix of the speeds")
        kinematics, mass = sm.Matrix(coordinate_derivatives), sm.Matrix(mass_matrix)
        _check_shape("mass_matrix", mass, (len(u), len(u)))
        _check_shape("right_hand_side", rhs, (len(u), 1))
        _check_shape("coordinate_derivatives", kinematics, (n_q, 1))
        return EquationsOfMotion(q, u, kinematics, mass, rhs)
    _check_shape("right_hand_side", rhs, (n, 1))
    if mass_matrix is None:                        # x' = F: every row is explicit
        return EquationsOfMotion(q + u, (), rhs, sm.zeros(0, 0), sm.zeros(0, 1))
    mass = sm.Matrix(mass_matrix)                  # M x' = F over x = [q, u]
    _check_shape("mass_matrix", mass, (n, n))
    if mass[:n_q, :n_q] == sm.eye(n_q) and mass[:n_q, n_q:].is_zero_matrix \
            and mass[n_q:, :n_q].is_zero_matrix:
        # Kane's mass_matrix_full with q' = u-style kinematics: the dynamics
        # are the speeds' block only (a smaller solve).
        return EquationsOfMotion(q, u, rhs[:n_q, :], mass[n_q:, n_q:], rhs[n_q:, :])
    return EquationsOfMotion((), q + u, sm.zeros(0, 1), mass, rhs)


def _check_shape(name: str, matrix: sm.Matrix, shape: tuple) -> None:
    if matrix.shape != shape:
        raise ValueError(f"{name} has shape {matrix.shape}; the coordinates and speeds "
                         f"given need {shape}")


def _check_symbols(equations: EquationsOfMotion, constants: tuple, specifieds: tuple,
                   none_given: bool) -> None:
    """Name what the equations contain and the arguments do not give."""
    missing = [c for c in equations.constants if c not in set(constants)]
    if missing:
        raise ValueError("the equations contain the constant(s) "
                         f"{', '.join(map(str, missing))}, which constants does not list")
    states = set(equations.states)
    for name, given in (("coordinates", equations.coordinates), ("speeds", equations.speeds)):
        for s in given:
            if not isinstance(s, (sm.Function, sm.Derivative)) or not s.has(me.dynamicsymbols._t):
                raise ValueError(f"{name} must be functions of time; {s} is not")
    missing = [r for r in equations.specifieds if r not in set(specifieds)]
    if missing:
        where = ("give them as specifieds=[...]" if none_given
                 else "add them to specifieds")
        raise ValueError(f"the equations contain {', '.join(map(str, missing))}, functions of "
                         f"time that are neither coordinates nor speeds: {where}")
    clash = [r for r in specifieds if r in states]
    if clash:
        raise ValueError(f"specifieds lists the state(s) {', '.join(map(str, clash))}")
