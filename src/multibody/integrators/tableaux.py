"""Coefficient tables of the compiled Dormand-Prince 8(5,3) integrator, as C.

The C integrators in ``dopri.c`` are our own code; the DOP853 coefficients are
the published ones (Dormand & Prince 1980; Hairer, Norsett & Wanner, *Solving
Ordinary Differential Equations I*, 2nd ed., 1993), about 200 numbers with 30
significant digits. Rather than transcribe them by hand we copied the doubles
of the table SciPy ships for its own DOP853 (a data module, no code) into
:mod:`multibody.integrators._dop853_data` (with SciPy's BSD-3 notice; a test
checks them against the installed SciPy), and print them as C arrays in
front of ``dopri.c``. Vendored, not imported: importing
``scipy.integrate`` took about 0.3 s of every C engine build. The
Dormand-Prince 5(4) coefficients are short rationals written directly in
``dopri.c``.

Examples
--------
>>> text = dop853_tables()
>>> "static const double dp8_a[16][16]" in text
True
"""

from __future__ import annotations

from functools import lru_cache

from . import _dop853_data as k

__all__ = ["dop853_tables"]


def _array(name: str, values: tuple) -> str:
    """``values`` (a tuple of floats, or of equal-length tuples) as a C array."""
    if isinstance(values[0], tuple):
        dims = f"[{len(values)}][{len(values[0])}]"
        body = ",\n    ".join("{" + ", ".join(repr(float(v)) for v in row) + "}"
                              for row in values)
    else:
        dims = f"[{len(values)}]"
        body = ", ".join(repr(float(v)) for v in values)
    return f"static const double {name}{dims} = {{\n    {body}}};\n"


@lru_cache(maxsize=1)
def dop853_tables() -> str:
    """C definitions of ``dp8_c``, ``dp8_a``, ``dp8_b``, ``dp8_e3``, ``dp8_e5``, ``dp8_d``.

    ``repr`` of a float round-trips exactly, so the C doubles equal SciPy's.
    """
    return "".join([
        "/* Dormand-Prince 8(5,3): published coefficients (values via SciPy's table). */\n",
        _array("dp8_c", k.C),
        _array("dp8_a", k.A),
        _array("dp8_b", k.B),
        _array("dp8_e3", k.E3),
        _array("dp8_e5", k.E5),
        _array("dp8_d", k.D),
    ])
