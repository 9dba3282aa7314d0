"""Sweeps of runs that need the stiff solver, or that do not end by themselves."""

import signal
import threading
import time
import warnings

import numpy as np
from exact_problems import problems


def test_a_sweep_switches_to_radau_as_integrate_does():
    """Under 'auto', a run that turns stiff goes on with Radau: in a sweep too."""
    problem = problems.stiff_link(t_end=2.0, n_times=21)
    sys = problem.system
    ds = sys.sweep({"k2": [1e8, 4e8]}, progress=False)
    assert list(ds["status"].values) == ["ok", "ok"]
    for run, k2 in enumerate((1e8, 4e8)):
        sys.constants["k2"] = k2
        single = sys.integrate()
        assert "Radau" in next(iter(sys._engines.values())).last_stats["method"]
        np.testing.assert_array_equal(ds["x2"].values[run], single[:, 1])


def test_ctrl_c_stops_a_run_inside_the_compiled_loop():
    """A run that would take hours (RK45 on the stiff link, no step limit) stops on
    Ctrl-C within a fraction of a second, from inside the C loop of a thread."""
    problem = problems.stiff_link(t_end=1e4, n_times=3)
    main = threading.get_ident()
    timer = threading.Timer(0.5, lambda: signal.pthread_kill(main, signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = problem.system.sweep({"k2": [1e8, 2e8, 3e8]}, method="RK45", max_steps=None,
                                  progress=False, n_jobs=2)
    timer.cancel()
    assert time.perf_counter() - start < 5.0
    assert ds.attrs["interrupted"] == 1
    assert set(ds["status"].values) == {"not run (the sweep was stopped)"}
    assert any("the sweep was stopped" in str(w.message) for w in caught)
