"""Coefficient tables of the compiled Dormand-Prince 8(5,3) integrator, as C.

The C integrators in ``dopri.c`` are our own code; the DOP853 coefficients are
the published ones (Dormand & Prince 1980; Hairer, Norsett & Wanner, *Solving
Ordinary Differential Equations I*, 2nd ed., 1993), about 200 numbers with 30
significant digits. Rather than transcribe them by hand we take their values
from the table SciPy ships for its own DOP853 (a data module, no code), and
print them as C arrays in front of ``dopri.c``. The Dormand-Prince 5(4)
coefficients are short rationals written directly in ``dopri.c``.

Examples
--------
>>> text = dop853_tables()
>>> "static const double dp8_a[16][16]" in text
True
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

__all__ = ["dop853_tables"]


def _array(name: str, values: np.ndarray) -> str:
    values = np.asarray(values, dtype=float)
    dims = "".join(f"[{d}]" for d in values.shape)
    if values.ndim == 1:
        body = ", ".join(repr(float(v)) for v in values)
    else:
        body = ",\n    ".join("{" + ", ".join(repr(float(v)) for v in row) + "}"
                              for row in values)
    return f"static const double {name}{dims} = {{\n    {body}}};\n"


@lru_cache(maxsize=1)
def dop853_tables() -> str:
    """C definitions of ``dp8_c``, ``dp8_a``, ``dp8_b``, ``dp8_e3``, ``dp8_e5``, ``dp8_d``.

    ``repr`` of a float round-trips exactly, so the C doubles equal SciPy's.
    """
    from scipy.integrate._ivp import dop853_coefficients as k

    n = k.N_STAGES  # 12
    return "".join([
        "/* Dormand-Prince 8(5,3): published coefficients (values via SciPy's table). */\n",
        _array("dp8_c", k.C[:16]),
        _array("dp8_a", k.A[:16, :16]),
        _array("dp8_b", k.A[n, :n]),
        _array("dp8_e3", k.E3[:n]),
        _array("dp8_e5", k.E5[:n]),
        _array("dp8_d", k.D[:, :16]),
    ])
