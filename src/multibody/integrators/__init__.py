"""Running the compiled model: options, the drivers that step it, and what a run did.

:class:`IntegrationOptions` holds and checks ``method``, ``rtol``, ``atol`` and
``max_step``. :func:`multibody.integrators.run.run` runs an engine once (and
:func:`~multibody.integrators.run.run_block` a block of runs): the compiled
loops (:mod:`.c_run`: the ``mb_run`` struct, Ctrl-C and progress through a
:class:`RunControl`, blocks of runs with the GIL released) or SciPy's solver
classes (:func:`integrate_scipy`: ``scipy.integrate.RK45``, ``BDF``, ...;
stepped directly, not through ``solve_ivp``, to report the time a failure
happened). The loops are C: ``loop.c`` (what they share: the run
description, the stop flag and progress), ``dopri.c`` (RK45, DOP853),
``radau.c`` (Radau IIA), ``driver.c`` (``mb_integrate``), ``batch.c`` (blocks
of runs) and ``lanes.c`` (a block's DOP853 runs four at a time, SIMD across runs);
:mod:`.tableaux` prints their coefficients, and :mod:`.c_runtime` hands
them to :mod:`multibody.codegen`, which compiles them into every model
library. Failures are :class:`~multibody.errors.IntegrationError` with
their messages in :mod:`.failures`; what a run did is an
:class:`IntegrationStats` (``sys.results.stats``). A run with events that
reset the state, or with contacts, goes segment by segment (:mod:`.hybrid`).

This package may import :mod:`multibody.codegen` (the engines it runs),
:mod:`multibody.inputs`, :mod:`multibody.events`, :mod:`multibody.errors`,
:mod:`multibody.progress` and :mod:`multibody.contact` (the contacts' laws
and modes); never ``system``, ``analysis``, ``ensemble``,
``viz``, ``plot`` or ``cli``.
"""

from . import c_runtime  # noqa: F401  (hands the compiled loops to codegen: imported first)
from .c_runtime import RunControl
from .notices import StiffnessWarning
from .options import DEFAULT_MAX_STEPS, METHODS, IntegrationOptions
from .scipy_ivp import integrate_scipy
from .stats import IntegrationStats

__all__ = ["DEFAULT_MAX_STEPS", "METHODS", "IntegrationOptions", "IntegrationStats",
           "RunControl", "StiffnessWarning", "integrate_scipy"]
