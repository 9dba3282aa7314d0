"""Models built by running SymPy's own mechanics tests, as installed, up to a given line.

The rules keep SymPy's test models out of the repository: each is built from
the installed ``sympy.physics.mechanics.tests`` source, so it is SymPy's model
whatever its version says.
"""

import inspect
import textwrap


def from_sympy_test(function, last_line: str) -> dict:
    """The names a SymPy test function defines when run up to ``last_line`` (stripped)."""
    lines = textwrap.dedent(inspect.getsource(function)).splitlines()[1:]   # body only
    try:
        end = next(i for i, line in enumerate(lines) if line.strip() == last_line)
    except StopIteration:
        raise LookupError(f"{function.__name__} has no line {last_line!r}") from None
    namespace = dict(vars(inspect.getmodule(function)))
    exec(textwrap.dedent("\n".join(lines[:end + 1])), namespace)
    return namespace


def rolling_disc():
    """SymPy's test_kane ``test_rolling_disc``: ``(KanesMethod, (r, m, g))``, states
    yaw, lean, spin and the disc's angular velocity in the lean frame (u2: spin rate)."""
    from sympy.physics.mechanics.tests import test_kane

    ns = from_sympy_test(test_kane.test_rolling_disc, "KM.kanes_equations(BodyList, ForceList)")
    return ns["KM"], (ns["r"], ns["m"], ns["g"])
