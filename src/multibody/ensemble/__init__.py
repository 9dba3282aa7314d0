"""Sweeps and Monte Carlo: many runs of one system in the compiled engine.

:func:`sweep` (behind :meth:`multibody.System.sweep`) takes the values to vary
(constants and initial states), runs every combination or the given samples,
in C threads on this machine or on a Dask cluster, keeps every failure as a
per-run status, and returns an ``xarray.Dataset``; with events or impacts,
each run goes through the hybrid segment loop (:mod:`.hybrid_runs`) and its
events are a table in the Dataset (:func:`events_table`).

It owns the sweep: the table of runs (:mod:`.parameters`), the runs on this
machine (:mod:`.local`) or a cluster (:mod:`.distributed`), those that jump
(:mod:`.hybrid_runs`), and the files made
from the Dataset (:mod:`.files`). It takes the System as an argument and may
import what a run is made of (:mod:`multibody.integrators`,
:mod:`multibody.codegen`, :mod:`multibody.analysis` for the dependent states,
:mod:`multibody.outputs`), never :mod:`multibody.system` nor the package
``multibody`` itself (which imports the System, which sweeps through here).
"""

from .hybrid_runs import events_table
from .sweep import sweep

__all__ = ["events_table", "sweep"]
