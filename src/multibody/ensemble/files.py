"""A sweep's Dataset on disk (netCDF) and its summary figure."""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..atomic import atomic_path

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["save_netcdf", "plot_final_states", "parse_values"]


def parse_values(text: str) -> np.ndarray:
    """``'40:80:9'`` (start:stop:count), ``'5,10,20'`` or ``'3'`` as an array.

    Examples
    --------
    >>> parse_values('40:80:5').tolist(), parse_values('5,10').tolist()
    ([40.0, 50.0, 60.0, 70.0, 80.0], [5.0, 10.0])
    """
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            if int(count) < 1:
                raise ValueError
            return np.linspace(float(start), float(stop), int(count))
        return np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(f"{text!r} is not start:stop:count (40:80:9) or a list (5,10,20) "
                         "of numbers") from None


def save_netcdf(dataset: xr.Dataset, path: str | PathLike) -> Path:
    """Write ``dataset`` as netCDF (SciPy's writer: no extra library needed).

    netCDF attributes cannot be lists of strings: ``parameters`` is written
    as one string, names separated by spaces.
    """
    out = dataset.copy()
    out.attrs = {k: (" ".join(v) if isinstance(v, (list, tuple)) and v and
                     isinstance(v[0], str) else v) for k, v in dataset.attrs.items()}
    # Strings (status, and an event sweep's names) as fixed-width text: netCDF has no objects.
    out = out.assign({name: out[name].astype(str) for name in out.data_vars
                      if out[name].dtype == object})
    out = out.assign_coords({name: out[name].astype(str) for name in out.coords
                             if out[name].dtype == object})
    path = Path(path)
    with atomic_path(path) as temporary:    # a crash or a full disk leaves the old file
        out.to_netcdf(temporary, engine="scipy")
    return path


def plot_final_states(dataset: xr.Dataset, path: str | PathLike) -> Path:
    """The final value of each coordinate against the first swept parameter.

    One line per combination of the other swept values (a grid), or points
    (samples), with one legend for the figure, to the right of the axes:
    which combination each line is (in colours of a sequential map beyond
    ten), or what the points are. Written to ``path`` (PNG).
    """
    import matplotlib.pyplot as plt

    parameters = list(dataset.attrs["parameters"])
    if isinstance(dataset.attrs["coordinate_names"], str):        # read back from netCDF
        raise ValueError("plot_final_states takes the Dataset sweep() returned")
    first = parameters[0]
    final = dataset.isel(time=-1) if "time" in dataset.dims else dataset
    shown = list(dataset.attrs["coordinate_names"])
    fig, axes = plt.subplots(len(shown), 1, sharex=True, squeeze=False,
                             figsize=(6.4, 1.2 + 1.6 * len(shown)))
    grid = bool(dataset.attrs.get("grid"))
    others = (np.column_stack([final[p].values for p in parameters[1:]])
              if grid and len(parameters) > 1 else None)
    combinations: np.ndarray | list = np.unique(others, axis=0) if others is not None else []
    # the default cycle repeats after ten colours: beyond, a sequential map
    colors = (plt.get_cmap("viridis")(np.linspace(0.0, 0.9, len(combinations)))
              if len(combinations) > 10 else [f"C{i}" for i in range(len(combinations))])
    for ax, name in zip(axes[:, 0], shown):
        x, y = final[first].values, final[name].values
        if others is not None:
            for combination, color in zip(combinations, colors):
                rows = np.all(others == combination, axis=1)
                label = ", ".join(f"{p}={v:g}" for p, v in zip(parameters[1:], combination))
                ax.plot(x[rows], y[rows], marker=".", color=color, label=label)
        else:
            label = (f"{len(x)} runs" if grid else
                     f"{len(x)} samples of {', '.join(parameters)}")
            ax.plot(x, y, ".-" if grid else ".", label=label)
        ax.set_ylabel(f"{name} at the end")
    axes[-1, 0].set_xlabel(first)
    handles, labels = axes[0, 0].get_legend_handles_labels()   # the same lines in each
    fig.tight_layout()
    legend = fig.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.0, 0.98),
                        fontsize="small", ncol=-(-len(labels) // 24))
    path = Path(path)
    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=120, bbox_inches="tight", bbox_extra_artists=[legend])
    finally:
        plt.close(fig)
    return path
