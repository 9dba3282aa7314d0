"""The C that runs a model library, handed in by its runner: codegen never imports it.

A model library is the generated model (``mb_rhs_k``, ``mb_jac_k``,
``mb_constants_of``, ...) and ``solve.c``, compiled in one translation unit
with the loops that step it, so that the compiler inlines the model into
them. Those loops belong to :mod:`multibody.integrators`, which builds on
this package; so it hands them in (:func:`use_runtime`, when it is
imported: importing :mod:`multibody` imports it) and
:class:`~multibody.codegen.c_engine.CEngine` compiles whatever runtime is
in use. With none, a library holds the model alone.

Examples
--------
>>> from multibody.codegen.runtime import current_runtime
>>> import multibody                      # its integrators hand their loops in
>>> current_runtime().name
'multibody.integrators'
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["CRuntime", "current_runtime", "use_runtime"]


@dataclass(frozen=True)
class CRuntime:
    """C compiled into every model library after the model and ``solve.c``.

    Parameters
    ----------
    name : str
        Part of the cache key (the text itself is in the package's digest).
    source : callable
        ``source() -> str``: the C, read when a library is built (never on a
        warm start).
    bind : callable
        ``bind(lib)``: declares the ctypes signatures of the runtime's
        functions on a loaded library.
    """

    name: str
    source: Callable[[], str]
    bind: Callable[[ctypes.CDLL], None]


_RUNTIME: list[CRuntime] = []


def use_runtime(runtime: CRuntime) -> None:
    """Compile ``runtime`` into the model libraries built from now on."""
    _RUNTIME[:] = [runtime]


def current_runtime() -> CRuntime | None:
    """The runtime in use, or None (libraries of the model alone)."""
    return _RUNTIME[0] if _RUNTIME else None
