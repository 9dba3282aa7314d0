"""PyDy's ``pydy.codegen.ode_function_generators`` has no counterpart here: this says so.

PyDy users who generated a right-hand side from the matrices directly
(``generate_ode_function(rhs, coordinates, speeds, constants, mass_matrix=...)``)
get it from the System instead, with the same argument forms::

    from multibody import System
    rhs = System(kane).generate_ode_function(generator='cython',
                                             specifieds_arg_type='function')
"""

raise ImportError(
    "multibody has no pydy.codegen.ode_function_generators: make a System from the "
    "KanesMethod, LagrangesMethod or sympy System and call its generate_ode_function("
    "generator=..., constants_arg_type=..., specifieds_arg_type=...), which returns "
    "PyDy's rhs(x, t, r, p)")
