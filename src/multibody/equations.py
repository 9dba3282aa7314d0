"""The equations of motion in the one form all the numerical code reads, whoever formed them.

A :class:`sympy.physics.mechanics.KanesMethod` after ``kanes_equations()``, a
:class:`~sympy.physics.mechanics.LagrangesMethod` after
``form_lagranges_equations()``, a :class:`sympy.physics.mechanics.System`
after ``form_eoms()`` and multibody's own forming all describe the same thing
numerically:

.. math::

    \\dot q = k(q, u, p, r, t), \\qquad
    M(q, u, p, r, t) \\begin{bmatrix} \\dot u \\\\ \\lambda \\end{bmatrix}
        = f(q, u, p, r, t)

with coordinates ``q``, speeds ``u``, constants ``p``, specified inputs ``r``
and, for Lagrange's method with constraints, multipliers ``lambda`` that are
solved for and dropped. :class:`EquationsOfMotion` is that one form, which is
all the numerical code needs. Who makes it is not this module's business: it
imports none of its formers: :func:`multibody.formulation.equations_of_motion`
brings each kind of model into it (taking what SymPy formed, or forming it).

Constrained systems also carry their constraints, which the integration
alone does not enforce (it integrates their time derivatives):

.. math::

    f_c(q, p, r, t) = 0 \\quad (l \\text{ configuration constraints}), \\qquad
    f_v(q, u, p, r, t) = 0 \\quad (m \\text{ velocity constraints, linear in } u)

with the dependent coordinates and speeds they determine, as Kane's method
names them (``q_dependent``, ``u_dependent``). For Lagrange's method the
velocity constraints are the time derivatives of the holonomic ones followed
by the nonholonomic ones, and which states are dependent is chosen where
the constraints are solved (:mod:`multibody.analysis.constraints`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef

from . import dag

__all__ = ["EquationsOfMotion", "symbol_name"]


def symbol_name(symbol: sm.Expr) -> str:
    """The plain name of a symbol, coordinate, speed or specified.

    ``q1(t)`` gives ``'q1'``; a time derivative ``Derivative(q1(t), t)`` (a
    speed of Lagrange's method) gives ``'q1_d'``.

    Examples
    --------
    >>> import sympy.physics.mechanics as me
    >>> q1 = me.dynamicsymbols('q1')
    >>> symbol_name(q1), symbol_name(q1.diff())
    ('q1', 'q1_d')
    """
    if isinstance(symbol, sm.Derivative):
        order = sum(count for _, count in symbol.variable_count)
        return symbol_name(symbol.expr) + "_" + "d" * order
    if isinstance(symbol, AppliedUndef):
        return symbol.func.__name__
    return str(symbol)


def _sorted(symbols) -> tuple:
    # default_sort_key orders by class and printed name: the same in every
    # process whatever PYTHONHASHSEED is, unlike set iteration.
    return tuple(sorted(symbols, key=sm.default_sort_key))


@dataclass(frozen=True)
class EquationsOfMotion:
    """Explicit kinematics and the mass-matrix form of the dynamics.

    Parameters
    ----------
    coordinates : tuple of sympy.Expr
        Generalized coordinates ``q``, functions of time.
    speeds : tuple of sympy.Expr
        Generalized speeds ``u`` (for Lagrange's method, ``q'``).
    kinematics : sympy.Matrix
        ``q'`` solved explicitly, one row per coordinate.
    mass_matrix : sympy.Matrix
        Square ``M`` of the dynamic unknowns ``[u', lambda]``.
    forcing : sympy.Matrix
        Right-hand side ``f``, same rows as ``mass_matrix``.
    time : sympy.Symbol
        The independent variable.
    program : tuple of (sympy.Symbol, sympy.Expr), optional
        Intermediate assignments ``(z_i, expr_i)`` in order, each ``expr_i``
        in the model's symbols and earlier ``z_j``; ``kinematics``,
        ``mass_matrix`` and ``forcing`` may refer to the ``z_i``. Empty for
        equations formed by SymPy; multibody's own forming
        (:mod:`multibody.formulation`) fills it, so big models never become
        one giant expression. Code generators print it statement by statement.

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> q, u = me.dynamicsymbols('q u')
    >>> m, k = sm.symbols('m k')
    >>> N = me.ReferenceFrame('N')
    >>> O = me.Point('O'); O.set_vel(N, 0)
    >>> P = O.locatenew('P', q * N.x); P.set_vel(N, u * N.x)
    >>> kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    >>> _ = kane.kanes_equations([me.Particle('p', P, m)], [(P, -k * q * N.x)])
    >>> from multibody.formulation import equations_of_motion
    >>> eom = equations_of_motion(kane)
    >>> eom.states, eom.constants
    ((q(t), u(t)), (k, m))
    """

    coordinates: tuple
    speeds: tuple
    kinematics: sm.Matrix
    mass_matrix: sm.Matrix
    forcing: sm.Matrix
    time: sm.Symbol = me.dynamicsymbols._t
    program: tuple = ()
    #: Constants beyond those the equations contain (a gain in an input
    #: expression, the numbers taken out of one): they are passed in ``p`` too.
    extra_constants: tuple = ()
    #: ``f_c(q) = 0``, one row per configuration (holonomic) constraint.
    configuration_constraints: sm.Matrix = field(default_factory=sm.ImmutableMatrix)
    #: ``f_v(q, u) = 0``, one row per velocity constraint (linear in the speeds).
    velocity_constraints: sm.Matrix = field(default_factory=sm.ImmutableMatrix)
    #: The coordinates the configuration constraints determine (Kane's
    #: ``q_dependent``); None when the method does not say (Lagrange's).
    dependent_coordinates: tuple | None = ()
    #: The speeds the velocity constraints determine (Kane's ``u_dependent``);
    #: None when the method does not say.
    dependent_speeds: tuple | None = ()
    #: ``(name, expression)`` of the noncontributing forces Kane's auxiliary
    #: speeds expose (:func:`multibody.outputs.auxiliary_reactions`); the
    #: auxiliary speeds themselves are zero and appear nowhere else.
    reactions: tuple = ()
    #: Kane's auxiliary speeds (``u_auxiliary``): zero, in no equation.
    auxiliary_speeds: tuple = ()

    def with_constants(self, extra) -> EquationsOfMotion:
        """These equations with ``extra`` constants in ``p`` as well.

        What was already worked out about the equations (their symbols,
        angles) is kept, not computed again.

        Examples
        --------
        >>> from multibody.models import mass_spring_damper
        >>> import sympy as sm
        >>> eom = mass_spring_damper().equations
        >>> eom.with_constants([sm.Symbol('k_p')]).constants
        (c, k, k_p, m)
        """
        new = replace(self, extra_constants=tuple(extra))
        for name in ("_free", "angle_coordinates", "intermediates"):
            if name in self.__dict__:
                new.__dict__[name] = self.__dict__[name]
        return new

    @property
    def states(self) -> tuple:
        """Coordinates followed by speeds: the order of every state vector."""
        return self.coordinates + self.speeds

    @property
    def constrained(self) -> bool:
        """Whether there are configuration or velocity constraints."""
        return bool(len(self.configuration_constraints) or len(self.velocity_constraints))

    def constraint_expressions(self) -> list[sm.Expr]:
        """Every constraint: configuration ones, then velocity ones."""
        return list(self.configuration_constraints) + list(self.velocity_constraints)

    @property
    def n_extra(self) -> int:
        """How many dynamic unknowns beyond ``u'`` (Lagrange multipliers)."""
        return self.mass_matrix.shape[0] - len(self.speeds)

    def expressions(self) -> list[sm.Expr]:
        """Every scalar expression: kinematics, then ``M`` row-major, then ``f``."""
        # flat(): list(Matrix) reads entry by entry (7 s for a 1001 x 1001 M).
        return list(self.kinematics) + self.mass_matrix.flat() + list(self.forcing)

    @cached_property
    def intermediates(self) -> frozenset:
        """The symbols ``z_i`` the ``program`` assigns."""
        return frozenset(symbol for symbol, _ in self.program)

    def _all_expressions(self):
        yield from (expr for _, expr in self.program)
        yield from self.expressions()

    @cached_property
    def _free(self) -> tuple[tuple, tuple]:
        states = set(self.states)
        inner = set().union(*(s.atoms(AppliedUndef) for s in states)) if states else set()
        rates = {s.diff(self.time) for s in self.coordinates}
        specifieds = set()
        # A constraint's constants are the system's too (a four-bar's ground
        # link appears in its loop closure only, not in M or f). Walked as a
        # DAG (multibody.dag): SymPy's tree walks took seconds on the bicycle.
        exprs = [*self._all_expressions(), *self.constraint_expressions()]
        every = dag.nodes(exprs)
        constants = dag.free_symbols(exprs)
        for derivative in (n for n in every if isinstance(n, sm.Derivative)):
            if derivative in states or derivative in rates:
                continue
            if derivative.expr in inner or derivative.variables != (
                    self.time,) * len(derivative.variables):
                raise ValueError(
                    f"the equations contain {derivative}, a derivative of a state that "
                    "is neither a speed nor a coordinate rate")
            # A prescribed motion: beta(t) with beta' and beta'' (PyDy issue #339).
            specifieds.add(derivative)
        for function in (n for n in every if isinstance(n, AppliedUndef)):
            if function not in states and function not in inner:
                specifieds.add(function)
        constants.discard(self.time)
        constants -= self.intermediates
        return _sorted(constants), _sorted(specifieds)

    @cached_property
    def constants(self) -> tuple:
        """Constant symbols ``p`` (with :attr:`extra_constants`), sorted by name."""
        if not self.extra_constants:
            return self._free[0]
        return _sorted(set(self._free[0]) | set(self.extra_constants))

    @property
    def specifieds(self) -> tuple:
        """Specified inputs ``r``, sorted by name.

        The functions of time that are not states, and their time derivatives
        where the equations contain them (a prescribed angle ``beta`` with
        ``beta'`` and ``beta''``).
        """
        return self._free[1]

    @cached_property
    def angle_coordinates(self) -> tuple:
        """Coordinates that appear as the argument of a trigonometric function.

        These are taken to be angles (radians); the others lengths. Plots use
        this to show angles in degrees.
        """
        found = set()
        for trig in dag.atoms(self._all_expressions(), sm.sin, sm.cos, sm.tan):
            found |= trig.args[0].atoms(AppliedUndef) & set(self.coordinates)
        return tuple(q for q in self.coordinates if q in found)

    @cached_property
    def plain_symbols(self) -> dict:
        """The plain symbols of code generation.

        ``{'x': states, 'p': constants, 'r': specifieds, 't': time}``: real
        symbols ``x_i``, ``p_j``, ``r_k`` and ``t`` in the orders of
        :attr:`states`, :attr:`constants` and :attr:`specifieds`.
        """
        return {
            "x": list(sm.symbols(f"x_0:{len(self.states)}", real=True)),
            "p": list(sm.symbols(f"p_0:{len(self.constants)}", real=True)),
            "r": list(sm.symbols(f"r_0:{len(self.specifieds)}", real=True)),
            "t": sm.Symbol("t", real=True),
        }

    @cached_property
    def _plain_rule(self) -> dict:
        plain = self.plain_symbols
        # xreplace matches top-down, so Lagrange's speeds Derivative(q, t)
        # are replaced whole before q inside them is reached.
        rule = dict(zip(self.states, plain["x"]))
        rule.update(zip(self.constants, plain["p"]))
        rule.update(zip(self.specifieds, plain["r"]))
        rule[self.time] = plain["t"]
        return rule

    def to_plain(self, expr: sm.Expr) -> sm.Expr:
        """``expr`` in the :attr:`plain_symbols` (states, constants, inputs, time)."""
        return sm.sympify(expr).xreplace(self._plain_rule)

    def plain(self) -> list[sm.Expr]:
        """:meth:`expressions` in the :attr:`plain_symbols`, ready for code generation."""
        return dag.xreplace_all(self.expressions(), self._plain_rule, renaming=True)

    def plain_program(self) -> list[tuple[sm.Symbol, sm.Expr]]:
        """``program`` in the :attr:`plain_symbols` (the ``z_i`` stay)."""
        plain = dag.xreplace_all([expr for _, expr in self.program], self._plain_rule,
                                 renaming=True)
        return [(symbol, expr) for (symbol, _), expr in zip(self.program, plain)]
