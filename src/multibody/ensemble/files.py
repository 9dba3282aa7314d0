"""A sweep's Dataset on disk (netCDF) and its summary figure."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

from ..atomic import atomic_path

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


def save_netcdf(dataset, path: str | PathLike) -> Path:
    """Write ``dataset`` as netCDF (SciPy's writer: no extra library needed).

    netCDF attributes cannot be lists of strings: ``parameters`` is written
    as one string, names separated by spaces.
    """
    out = dataset.copy()
    out.attrs = {k: (" ".join(v) if isinstance(v, (list, tuple)) and v and
                     isinstance(v[0], str) else v) for k, v in dataset.attrs.items()}
    out["status"] = out["status"].astype(str)
    path = Path(path)
    with atomic_path(path) as temporary:    # a crash or a full disk leaves the old file
        out.to_netcdf(temporary, engine="scipy")
    return path


def plot_final_states(dataset, path: str | PathLike) -> Path:
    """The final value of each coordinate against the first swept parameter.

    One line per combination of the other swept values (a grid), or points
    (samples). Written to ``path`` (PNG).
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
    for ax, name in zip(axes[:, 0], shown):
        x, y = final[first].values, final[name].values
        if dataset.attrs.get("grid") and len(parameters) > 1:
            others = np.column_stack([final[p].values for p in parameters[1:]])
            for combination in np.unique(others, axis=0):
                rows = np.all(others == combination, axis=1)
                label = ", ".join(f"{p}={v:g}" for p, v in zip(parameters[1:], combination))
                ax.plot(x[rows], y[rows], marker=".", label=label)
            if len(np.unique(others, axis=0)) <= 8:
                ax.legend(fontsize="small")
        else:
            ax.plot(x, y, "." if not dataset.attrs.get("grid") else ".-")
        ax.set_ylabel(f"{name} at the end")
    axes[-1, 0].set_xlabel(first)
    fig.tight_layout()
    path = Path(path)
    try:
        with atomic_path(path) as temporary:
            fig.savefig(temporary, dpi=120)
    finally:
        plt.close(fig)
    return path
