"""Which engine a backend name builds: the registry of engines, apart from their base class.

Examples
--------
>>> BACKENDS
('auto', 'c', 'numpy')
"""

from __future__ import annotations

import sympy as sm

from ..equations import EquationsOfMotion
from .engine import Engine

__all__ = ["BACKENDS", "build_engine", "check_backend"]


#: The backends :func:`~multibody.codegen.backends.build_engine` (and
#: ``System(backend=...)``) accepts.
BACKENDS = ("auto", "c", "numpy")


def check_backend(backend: str) -> str:
    """``backend`` if it is one of :data:`BACKENDS`, else a clear ValueError."""
    if backend not in BACKENDS:
        raise ValueError(f"backend {backend!r} is not one of: "
                         + ", ".join(repr(b) for b in BACKENDS))
    return backend


def build_engine(equations: EquationsOfMotion, expressions: dict[int, sm.Expr],
                 backend: str = "auto") -> Engine:
    """Build the engine named ``backend`` for ``equations``.

    Parameters
    ----------
    equations : EquationsOfMotion
    expressions : dict
        Input expressions to compile in, ``{slot: expr}``.
    backend : {'auto', 'c', 'numpy'}
        'c': generated C, compiled and cached
        (:class:`~multibody.codegen.c_engine.CEngine`); 'numpy': lambdify
        (:class:`~multibody.codegen.numpy_engine.NumpyEngine`); 'auto': C if
        a C compiler works, else NumPy with one warning.

    Raises
    ------
    ValueError
        For an unknown ``backend``.
    CompilerNotFoundError
        For 'c' without a compiler.
    CompilerError
        If the compiler rejects the generated code (never silently ignored).

    Examples
    --------
    >>> import sympy as sm, sympy.physics.mechanics as me
    >>> from multibody.models import mass_spring_damper
    >>> sys = mass_spring_damper()
    >>> engine = build_engine(sys.equations, {}, backend="numpy")
    >>> type(engine).__name__
    'NumpyEngine'
    """
    check_backend(backend)
    if backend in ("c", "auto"):
        from .c_engine import CEngine
        from .compile import compiler_search, find_compiler

        compiler = find_compiler()
        if compiler is not None or backend == "c":
            return CEngine(equations, expressions, compiler)
        import warnings

        from ..errors import outside_multibody

        warnings.warn(
            f"multibody: no working C compiler ({compiler_search()}), so the slower NumPy "
            "engine is used", RuntimeWarning, stacklevel=outside_multibody())
    from .numpy_engine import NumpyEngine
    return NumpyEngine(equations, expressions)

