"""multibody.dag gives SymPy's answers (free symbols, atoms, xreplace), each node walked once."""

import sympy as sm
import sympy.physics.mechanics as me
from sympy.core.function import AppliedUndef
from sympy.physics.mechanics import models as sympy_models

from multibody import dag
from multibody.formulation import equations_of_motion


def _lagrange_pendulum():
    q = me.dynamicsymbols("q")
    m, g, l = sm.symbols("m g l")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", l * (sm.cos(q) * N.x + sm.sin(q) * N.y))
    P.set_vel(N, P.pos_from(O).dt(N))
    bob = me.Particle("bob", P, m)
    bob.potential_energy = -m * g * l * sm.cos(q)
    lagrange = me.LagrangesMethod(me.Lagrangian(N, bob), [q])
    lagrange.form_lagranges_equations()
    return lagrange


def _cases():
    for method in (sympy_models.n_link_pendulum_on_cart(3, True, True),
                   sympy_models.multi_mass_spring_damper(2, True, True), _lagrange_pendulum()):
        eom = equations_of_motion(method)
        yield eom, list(eom.expressions()) + eom.constraint_expressions()


def test_free_symbols_and_atoms_are_sympys():
    t = sm.Symbol("t")
    bound = sm.Integral(t * sm.Symbol("a"), (t, 0, 1)) + sm.Lambda(t, t + sm.Symbol("b"))(1)
    for _, exprs in [*_cases(), (None, [bound, bound * sm.Symbol("c")])]:
        assert dag.free_symbols(exprs) == set().union(*(e.free_symbols for e in exprs))
        for types in ((AppliedUndef,), (sm.Derivative,), (sm.sin, sm.cos)):
            assert dag.atoms(exprs, *types) == set().union(*(e.atoms(*types) for e in exprs))


def test_xreplace_all_is_xreplace_on_shared_subexpressions():
    for eom, exprs in _cases():
        rule = eom._plain_rule     # Lagrange's speeds Derivative(q, t) replaced whole, top-down
        assert dag.xreplace_all(exprs, rule) == [e.xreplace(rule) for e in exprs]
    x, y = sm.symbols("x y")
    shared = sm.sin(x) + y
    assert dag.xreplace_all([shared * x, shared**2], {shared: y}) == [x * y, y**2]


def _canonical(expr):
    """``expr`` with every node made again by SymPy (its sums and products sorted)."""
    if not expr.args:
        return expr
    return expr.func(*[_canonical(a) for a in expr.args])


def test_xreplace_all_renaming_is_xreplace_up_to_the_order_of_terms():
    """The plain symbols' renaming skips SymPy's flatten: the same expressions once sorted."""
    for eom, exprs in _cases():
        rule = eom._plain_rule
        renamed = dag.xreplace_all(exprs, rule, renaming=True)
        assert [_canonical(e) for e in renamed] == [e.xreplace(rule) for e in exprs]
    # a child that changes kind (sqrt(q**2) of a real symbol is Abs) goes through SymPy
    q, m = me.dynamicsymbols("q"), sm.Symbol("m")
    x = sm.Symbol("x", real=True)
    renamed = dag.xreplace_all([m * sm.sqrt(q**2) + q], {q: x}, renaming=True)
    assert renamed[0].args[0] == m * sm.Abs(x) and _canonical(renamed[0]) == m * sm.Abs(x) + x
