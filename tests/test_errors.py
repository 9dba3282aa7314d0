"""Every kind of bad input gets a named error before any integration starts."""

import numpy as np
import pytest
import sympy as sm
import sympy.physics.mechanics as me

from multibody import System
from multibody.errors import (
    EquationsNotFormedError,
    InputError,
    IntegrationError,
    MissingConstantError,
    UnknownSymbolError,
)
from multibody.models import multidof_holonomic


@pytest.fixture
def sys(seed_model):
    return multidof_holonomic(seed_model)


def test_missing_constant_is_named_not_defaulted(sys, seed_model):
    del sys.constants[seed_model.kT]
    with pytest.raises(MissingConstantError, match=r"k_T"):
        sys.integrate()


def test_unknown_constant_key(sys):
    # Kept until the constants are used: it may be a gain of an input set later.
    sys.constants = {**sys.constants, sm.Symbol("zeta"): 1.0}
    with pytest.raises(UnknownSymbolError, match=r"zeta.*once sys.specifieds holds"):
        sys.integrate()
    with pytest.raises(UnknownSymbolError, match=r"'q1'"):    # a state's name: at once
        sys.constants = {**sys.constants, "q1": 1.0}


def test_constants_first_then_the_inputs_that_use_them(seed_model):
    # Issue 17 item 9: System(..., constants={k_p: ...}) was refused because k_p
    # appears only in a specified expression set after it.
    sys = multidof_holonomic(seed_model)
    k_p = sm.Symbol("k_p")
    sys.constants = {**sys.constants, k_p: 3.0, "k_d": 0.5}
    q1, u1 = seed_model.q[0], seed_model.u[0]
    sys.specifieds = {seed_model.F: -k_p * q1 - sm.Symbol("k_d") * u1, seed_model.T: 0.0}
    x = sys.integrate()
    reference = multidof_holonomic(seed_model)
    reference.specifieds = {seed_model.F: -3.0 * q1 - 0.5 * u1, seed_model.T: 0.0}
    np.testing.assert_array_equal(x, reference.integrate())
    assert sys.constants[k_p] == 3.0 and sys.constants["k_d"] == 0.5


def _particle_model(bodies_with_mass: bool = True):
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    m, k = sm.symbols("m k")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", q1 * N.x)
    P.set_vel(N, u1 * N.x)
    Q = O.locatenew("Q", q2 * N.y)           # moves with u2, but nothing is there
    Q.set_vel(N, u2 * N.y)
    kane = me.KanesMethod(N, [q1, q2], [u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
    return kane, [me.Particle("p", P, m)], [(P, -k * q1 * N.x), (Q, -k * q2 * N.y)], (m, k)


def test_a_speed_with_no_inertia_is_named_when_the_system_is_made():
    from multibody.errors import ModelError

    kane, bodies, loads, _ = _particle_model()
    with pytest.raises(ModelError, match=r"singular: u2 has no inertia"):
        System(kane, bodies=bodies, loads=loads)           # formed by multibody
    kane.kanes_equations(bodies, loads)
    with pytest.raises(ModelError, match=r"singular: u2 has no inertia"):
        System(kane)                                       # formed by SymPy
    # A combination: one particle moving with u1 + u2 (M = m [[1, 1], [1, 1]]).
    q1, q2, u1, u2 = me.dynamicsymbols("q1 q2 u1 u2")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", (q1 + q2) * N.x)
    P.set_vel(N, (u1 + u2) * N.x)
    both = me.KanesMethod(N, [q1, q2], [u1, u2], kd_eqs=[q1.diff() - u1, q2.diff() - u2])
    both.kanes_equations([me.Particle("p", P, sm.Symbol("m"))], [])
    with pytest.raises(ModelError, match=r"combination of u1, u2"):
        System(both)
    with pytest.raises(ModelError, match=r"bodies=\[\] is empty.*no speed \(u1\(t\), "
                       r"u2\(t\)\) has inertia.*Particle"):
        System(_particle_model()[0], bodies=[], loads=loads)


def test_an_output_given_as_a_string_says_it_is_not_the_state(sys):
    with pytest.raises(InputError, match=r"outputs\['sq'\] uses q1, which the system does "
                       r"not have \(the string 'q1\*\*2' makes plain symbols\).*q1\(t\)"):
        sys.outputs = {"sq": "q1**2"}
    with pytest.raises(InputError, match=r"uses q1, which the system does not have"):
        sys.outputs = {"sq": sm.Symbol("q1") ** 2}
    sys.outputs = {"sq": "k_T * t"}               # constants and the time are fine


def test_unknown_key_added_in_place_is_caught_at_integrate(sys):
    sys.constants[sm.Symbol("zeta")] = 1.0      # accepted, as PyDy does
    with pytest.raises(UnknownSymbolError, match=r"zeta"):
        sys.integrate()


def test_unknown_initial_condition_key(sys, seed_model):
    with pytest.raises(UnknownSymbolError, match=r"q9"):
        sys.initial_conditions = {me.dynamicsymbols("q9"): 1.0}
    with pytest.raises(UnknownSymbolError, match=r"k"):
        sys.initial_conditions = {seed_model.k: 1.0}


def test_unknown_specified_key(sys, seed_model):
    with pytest.raises(UnknownSymbolError, match=r"G"):
        sys.specifieds = {me.dynamicsymbols("G"): 1.0}
    with pytest.raises(UnknownSymbolError, match=r"G"):
        sys.specifieds = {(seed_model.F, me.dynamicsymbols("G")): np.zeros(2)}


def test_specified_given_twice(sys, seed_model):
    with pytest.raises(InputError, match=r"F\(t\) more than once"):
        sys.specifieds = {seed_model.F: 1.0, (seed_model.F, seed_model.T): np.zeros(2)}


def test_specified_function_without_return(sys, seed_model):
    def forgot(x, t):
        np.sin(t)

    sys.specifieds = {seed_model.F: forgot}
    with pytest.raises(InputError, match=r"F returned None .*lack a return statement"):
        sys.integrate()


def test_boolean_and_string_constants_are_not_numbers(sys, seed_model):
    for value in (True, "1.0"):
        sys.constants[seed_model.g] = value
        with pytest.raises(InputError, match=r"g.*not a number"):
            sys.integrate()
        with pytest.raises(InputError, match=r"g.*not a number"):
            sys.constants = {**sys.constants, seed_model.g: value}


@pytest.mark.parametrize("trace", [True, False])
@pytest.mark.parametrize("returned", ["1", b"1", ["1"], np.array(["1"]), True, np.bool_(False)])
def test_an_input_function_returning_text_or_a_boolean_is_refused(sys, seed_model, trace,
                                                                  returned):
    """As for constants: '1' and True are not numbers, whether the function is traced or not."""
    sys.trace_inputs = trace
    sys.specifieds = {seed_model.F: lambda x, t: returned, seed_model.T: 0.0}
    with pytest.raises(InputError, match=r"the specified input function for F returned "
                                         r".* at t = 0: not a number"):
        sys.integrate()
    sys.specifieds = {seed_model.F: lambda x, t: 1.0, seed_model.T: 0.0}   # a number is fine
    sys.integrate()


def test_specified_function_raising_mid_run_names_the_time(sys, seed_model):
    sys.specifieds = {seed_model.F: lambda x, t: 1.0 if t < 0.5 else 1 / 0}
    with pytest.raises(IntegrationError, match=r"F raised ZeroDivisionError") as failure:
        sys.integrate()
    assert 0.5 <= failure.value.time < 0.6  # the stage at which it raised
    assert isinstance(failure.value.__cause__, ZeroDivisionError)


@pytest.mark.parametrize("times, message", [
    (np.zeros((2, 3)), "1-D"),
    ([], "non-empty"),
    ([0.0, np.nan, 1.0], r"times\[1\] is nan"),
    ([0.0, 1.0, np.inf], r"times\[2\] is inf"),
    ([0.0, 2.0, 1.0], "strictly increasing"),
    ([0.0, 1.0, 1.0], "strictly increasing"),
    ("abc", "array of numbers"),
])
def test_bad_times(sys, times, message):
    with pytest.raises(InputError, match=message):
        sys.times = times


def test_times_not_set(seed_model):
    sys = System(seed_model.kane)
    with pytest.raises(InputError, match="times is not set"):
        sys.integrate()


def test_non_finite_initial_condition(sys, seed_model):
    with pytest.raises(InputError, match=r"q2"):
        sys.initial_conditions = {seed_model.q[1]: np.nan}
    sys.initial_conditions[seed_model.q[1]] = np.inf
    with pytest.raises(InputError, match=r"q2.*not finite"):
        sys.integrate()


def test_non_numeric_constant(sys, seed_model):
    sys.constants[seed_model.g] = "down"
    with pytest.raises(InputError, match=r"g.*not a number"):
        sys.integrate()


@pytest.mark.parametrize("value, message", [
    (lambda x, t: np.zeros(3), r"F, T returned shape \(3,\)"),
    (lambda x, t: np.array([np.nan, 1.0]), r"F, T returned \[nan, 1.0\]"),
    (lambda x, t: 1 / 0, r"F, T failed"),
    (np.zeros(3), r"3 value\(s\) for F, T"),
    ("strong", "not a number"),
    ("2.0", "not a number"),            # text that NumPy would read as a number
    (b"2", "not a number"),
    (["1.0", "2.0"], "not a number"),
    (True, "not a number"),
])
def test_bad_specified_values(sys, seed_model, value, message):
    sys.specifieds = {(seed_model.F, seed_model.T): value}
    with pytest.raises(InputError, match=message):
        sys.integrate()


@pytest.mark.parametrize("backend", ["c", "numpy"])
def test_specified_callable_going_bad_mid_run_names_the_time(seed_model, backend):
    sys = multidof_holonomic(seed_model)
    sys.backend = backend
    sys.specifieds = {seed_model.F: lambda x, t: np.nan if t > 3.0 else 0.0}
    with pytest.raises(IntegrationError, match=r"F returned \[?nan") as failure:
        sys.integrate()
    assert 2.99 < failure.value.time < 3.1  # the last good step or the failing one


def test_symbol_in_an_input_expression_is_a_constant_to_give(sys, seed_model):
    sys.specifieds = {seed_model.F: sm.Symbol("omega") * me.dynamicsymbols._t}
    assert sm.Symbol("omega") in sys.constants_symbols
    with pytest.raises(MissingConstantError, match=r"omega"):
        sys.integrate()


def test_input_expression_with_another_function_of_time(sys, seed_model):
    sys.specifieds = {seed_model.F: me.dynamicsymbols("G") * 2}
    with pytest.raises(InputError, match=r"G\(t\).*no other function of time"):
        sys.integrate()


def test_expression_with_a_derivative(sys, seed_model):
    sys.specifieds = {seed_model.F: seed_model.q[0].diff()}
    with pytest.raises(InputError, match=r"derivative Derivative\(q1\(t\), t\)"):
        sys.integrate()


def test_an_impulse_in_an_input_is_refused(sys, seed_model):
    t = me.dynamicsymbols._t
    sys.specifieds = {seed_model.F: sm.DiracDelta(t - 1)}
    with pytest.raises(InputError, match="contains an impulse"):
        sys.integrate()


def test_a_jump_whose_rate_the_equations_need_is_refused():
    """A base that steps, y = Heaviside(t - 1), through a damper: y' is an impulse.

    The C engine dropped it (v stayed near 0 where it jumps by c/m = 0.5) and the
    NumPy engine crashed; both now say what to give instead.
    """
    from multibody import System

    t = me.dynamicsymbols._t
    x, v, y = me.dynamicsymbols("x v y")
    m, c, k = sm.symbols("m c k")
    N = me.ReferenceFrame("N")
    P = me.Point("O").locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, m)],
                         [(P, (-k * (x - y) - c * (v - y.diff(t))) * N.x)])
    for backend in ("c", "numpy"):
        sys = System(kane, constants={m: 1, c: 0.5, k: 4}, times=[0, 0.999, 1.001],
                     specifieds={y: sm.Heaviside(t - 1)}, backend=backend)
        with pytest.raises(InputError, match=r"y_d, an impulse there \(DiracDelta\(t - 1\)\)"):
            sys.integrate()
        # the same step as a Piecewise: SymPy's branch-by-branch derivative is 0
        for step in (sm.Piecewise((0, t < 1), (1, True)), sm.floor(t), sm.Mod(t, 1)):
            sys.specifieds = {y: step}
            with pytest.raises(InputError, match="does not differentiate a Piecewise"):
                sys.integrate()
        sys.specifieds = {y: sm.Piecewise((0, t < 1), (1, True)), y.diff(t): 0.0}
        assert sys.integrate().shape == (3, 2)          # its rate given: taken as given


def test_equations_not_formed():
    q, u = me.dynamicsymbols("q u")
    N = me.ReferenceFrame("N")
    kane = me.KanesMethod(N, [q], [u], kd_eqs=[q.diff() - u])
    with pytest.raises(EquationsNotFormedError, match="kanes_equations"):
        System(kane)
    with pytest.raises(EquationsNotFormedError, match="form_lagranges_equations"):
        System(me.LagrangesMethod(q.diff() ** 2, [q]))
    O = me.Point("O")
    with pytest.raises(EquationsNotFormedError, match="form_eoms"):
        System(me.System(N, O))
    with pytest.raises(TypeError, match="KanesMethod"):
        System("not a method")


def test_bad_options(sys):
    with pytest.raises(InputError, match="euler"):
        sys.integrate(method="euler")
    with pytest.raises(InputError, match="rtol"):
        sys.integrate(rtol=-1.0)
    with pytest.raises(InputError, match="max_step"):
        sys.integrate(max_step=0.0)


def test_integration_failure_says_when():
    # x' = x**2 from x(0) = 1 blows up at t = 1.
    x, v = me.dynamicsymbols("x v")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - x ** 2])
    kane.kanes_equations([me.Particle("p", P, 1)], [])
    sys = System(kane, initial_conditions={x: 1.0}, times=np.linspace(0, 2, 5))
    with pytest.raises(IntegrationError) as failure:
        sys.integrate()
    assert 0.99 < failure.value.time < 1.001  # numerically, the blow-up is near t = 1
    assert "t = 0.99" in str(failure.value) or "t = 1" in str(failure.value)


def test_non_finite_derivative_says_when():
    # x' = sqrt(1 - t) is nan past t = 1.
    x, v = me.dynamicsymbols("x v")
    t = me.dynamicsymbols._t
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - sm.sqrt(1 - t)])
    kane.kanes_equations([me.Particle("p", P, 1)], [])
    sys = System(kane, times=np.linspace(0, 2, 5))
    with (np.errstate(invalid="ignore"),
          pytest.raises(IntegrationError, match="not finite") as failure):
        sys.integrate()
    assert 0.99 < failure.value.time < 1.1
