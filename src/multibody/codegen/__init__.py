"""From symbolic equations to code that evaluates them: the compiled model.

An :class:`~multibody.codegen.engine.Engine` is the one small interface between
:class:`multibody.System` and the numbers: it evaluates the right-hand side
``dx/dt = f(t, x, p, r)`` (``rhs``, ``direct``; the C engine its Jacobian too).
:func:`build_engine` (:mod:`.backends`) picks one;
:class:`~multibody.codegen.numpy_engine.NumpyEngine` is the portable one, made
with :func:`sympy.lambdify`;
:class:`~multibody.codegen.c_engine.CEngine` the compiled one: generated C
(the printers ``c_printer``, ``program_c``; ``lanes``: the model over several
runs at once, for a sweep), compiled (``compile``), cached on
disk (``cache``, ``fingerprint``), first quickly then optimized (``staged``),
with the integrators' C loops compiled in, which their package hands in
(:mod:`.runtime`). Running an engine is :mod:`multibody.integrators`' job.

This package may import :mod:`multibody.equations`, :mod:`multibody.inputs`,
:mod:`multibody.errors` and :mod:`multibody.dag`; never what builds on it
(``integrators``, ``system``, ``analysis``, ``ensemble``, ``viz``, ``plot``,
``cli``, ``pydy_api``).
"""

from .backends import BACKENDS, build_engine
from .compile import CompilerError
from .engine import Engine

__all__ = ["BACKENDS", "CompilerError", "Engine", "build_engine"]
