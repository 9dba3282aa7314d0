"""A parameter study and a Monte Carlo of the seed system with System.sweep.

    .venv/bin/python examples/sweep_seed.py [--client local]

1. A grid over the spring stiffness and damping: the largest swing of the
   compound pendulum for each pair, from the Dataset unstacked into one
   dimension per parameter.
2. A Monte Carlo over uncertain masses and stiffness (samples drawn with
   NumPy): the spread of the pendulum angle, written to the repository's
   docs/sweep-spread.png (wherever it is run from; ``--out`` elsewhere).

With ``--client local`` both run on a Dask LocalCluster on this machine
(``--client tcp://host:8786`` for a real cluster): the same call, the same
results.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from multibody.models import multidof_holonomic

#: The guides' figure (docs/sweep-spread.png): beside this file, not where it is run from.
DEFAULT_OUT = Path(__file__).resolve().parent.parent / "docs" / "sweep-spread.png"


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--client", default=None, help="'local' or a scheduler address")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = parser.parse_args(argv)
    sys = multidof_holonomic()

    # 1. A parameter study: 9 x 3 runs.
    ds = sys.sweep({"k": np.linspace(40.0, 80.0, 9), "c": [5.0, 10.0, 20.0]},
                   client=args.client)
    grid = ds.set_index(run=ds.attrs["parameters"]).unstack("run")   # dims time, k, c
    swing = np.rad2deg(np.abs(grid["q2"]).max("time"))
    print("largest |q2| [deg] for k = 40..80 N/m (rows) and c = 5, 10, 20 N s/m:")
    print(np.round(swing.values, 1))

    # 2. A Monte Carlo: 1000 samples of the masses and the stiffness.
    rng = np.random.default_rng(0)
    n = 1000
    samples = {"m_a": rng.normal(1.0, 0.1, n), "m_b": rng.normal(2.0, 0.2, n),
               "k": rng.normal(60.0, 6.0, n)}
    ds = sys.sweep(samples, grid=False, client=args.client)
    assert set(ds["status"].values) == {"ok"}
    q2 = np.rad2deg(ds["q2"])
    low, high = q2.quantile([0.05, 0.95], dim="run")
    fig, ax = plt.subplots(figsize=(7, 3.2))
    ax.fill_between(ds["time"], low, high, alpha=0.35, label="5 to 95 % of the runs")
    ax.plot(ds["time"], q2.median("run"), label="median")
    ax.set_xlabel("Time [s]")
    ax.set_ylabel("$q_2$ [deg]")
    ax.set_title(f"Seed system, {n} samples of $m_a$, $m_b$ and $k$")
    ax.legend(loc="upper right")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=100, bbox_inches="tight")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
