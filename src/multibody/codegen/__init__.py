"""From symbolic equations to code that evaluates them.

An :class:`~multibody.codegen.engine.Engine` is the one small interface between
:class:`multibody.System` and the numbers: it evaluates the right-hand side
``dx/dt = f(t, x, p, r)`` and integrates it. :func:`build_engine` picks one;
:class:`~multibody.codegen.numpy_engine.NumpyEngine` is the portable one, made
with :func:`sympy.lambdify`;
:class:`~multibody.codegen.c_engine.CEngine` the compiled one (generated C,
cached on disk, integrators in C).
"""

from .compile import CompilerError
from .engine import BACKENDS, Engine, build_engine

__all__ = ["BACKENDS", "CompilerError", "Engine", "build_engine"]
