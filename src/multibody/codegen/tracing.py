"""The input tracer's old address: :mod:`multibody.tracing`, which the inputs use.

Tracing turns a user's input function into SymPy expressions before any code
is generated, and needs nothing of code generation, so it lives beside
:mod:`multibody.inputs` (below it); its public names stay importable from here.
"""

from ..tracing import MAX_RETRACES, N_RECHECK, N_SAMPLES, RTOL, trace_callable

__all__ = ["MAX_RETRACES", "N_RECHECK", "N_SAMPLES", "RTOL", "trace_callable"]
