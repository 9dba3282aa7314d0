"""Sweeps and Monte Carlo: many runs of one system in the compiled engine.

:func:`sweep` (behind :meth:`multibody.System.sweep`) takes the values to vary
(constants and initial states), runs every combination or the given samples,
in C threads on this machine or on a Dask cluster, keeps every failure as a
per-run status, and returns an ``xarray.Dataset``.
"""

from .sweep import sweep

__all__ = ["sweep"]
