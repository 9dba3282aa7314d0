"""Long runs: a step limit, a stop flag other threads can set, Ctrl-C, progress, compile notices."""

import os
import signal
import threading

import numpy as np
import pytest
from exact_problems import problems

from multibody.codegen import c_engine
from multibody.errors import InputError, IntegrationError
from multibody.integrators import DEFAULT_MAX_STEPS, IntegrationOptions, c_run, progress
from multibody.integrators.c_runtime import RunControl
from multibody.integrators.run import run
from multibody.models import multidof_holonomic


def test_a_run_that_cannot_finish_fails_with_the_time_and_step(seed_model):
    """Issue 8: the seed with c = -50 needed 50 million steps (~70 s) before
    failing; the default step limit stops it after a million."""
    system = multidof_holonomic(seed_model)
    system.constants[seed_model.c] = -50.0
    with pytest.raises(IntegrationError,
                       match=rf"more than {DEFAULT_MAX_STEPS} steps .*step size was") as info:
        system.integrate()
    assert 0.0 < info.value.time < 20.0


@pytest.mark.parametrize("value", [0, -1, 1.5, True, "10"])
def test_bad_max_steps(value):
    with pytest.raises(InputError, match="max_steps"):
        IntegrationOptions(max_steps=value)
    assert IntegrationOptions(max_steps=None).step_limit > 10**18


def test_bad_progress():
    with pytest.raises(InputError, match="progress"):
        IntegrationOptions(progress="yes")


def _engine_args(system):
    times, p, x0, plan, engine = system._prepare()
    return engine, times, x0, p, plan


def test_stop_flag_from_another_thread():
    """The stiff link with RK45 over 1e4 s would take hundreds of millions of steps."""
    problem = problems.stiff_link(t_end=1e4, n_times=3)
    engine, times, x0, p, plan = _engine_args(problem.system)
    control = RunControl()
    options = IntegrationOptions("RK45", max_steps=None, progress=False)
    timer = threading.Timer(0.3, lambda: setattr(control, "stop", 1))
    timer.start()
    with pytest.raises(IntegrationError, match="the run was stopped") as info:
        run(engine, times, x0, p, plan, options, control=control)
    assert 0.0 < info.value.time < 1e4
    assert control.t > 0 and control.steps > 0   # it published its progress


@pytest.mark.filterwarnings("ignore::multibody.integrators.StiffnessWarning")
def test_ctrl_c_stops_the_compiled_loop():
    """SIGINT during the C loop: KeyboardInterrupt, well before the run could
    have finished, and the system works afterwards."""
    problem = problems.stiff_link(t_end=1e4, n_times=3)
    system = problem.system
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        system.integrate(method="RK45", max_steps=None, progress=False)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    short = problems.stiff_link(t_end=0.01, n_times=3)
    assert short.errors(short.system.integrate(method="RK45")).max() < 1e-7


@pytest.mark.filterwarnings("ignore::multibody.integrators.StiffnessWarning")
def test_progress_bar_for_long_runs(monkeypatch, capsys):
    monkeypatch.setattr(progress, "SHOW_AFTER", 0.0)
    monkeypatch.setattr(c_run, "CALL_INTERVAL", 1e-4)
    problem = problems.stiff_link(t_end=0.2, n_times=3)
    problem.system.integrate(method="RK45")
    assert "integrate (RK45)" in capsys.readouterr().err
    problem.system.integrate(method="RK45", progress=False)
    assert capsys.readouterr().err == ""


def test_short_runs_are_quiet(capsys, seed_model):
    multidof_holonomic(seed_model).integrate()
    assert capsys.readouterr().err == ""


def test_slow_jacobian_compile_says_so(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(c_engine, "ANNOUNCE_AFTER", 0.0)
    problem = problems.free_oscillator(np.linspace(0.0, 1.0, 11))
    problem.system.integrate(method="Radau")
    err = capsys.readouterr().err
    assert "compiling the Jacobian of the 2-state model" in err and "compiled" in err


def test_runs_on_worker_threads_release_the_gil_and_stop_by_flag():
    """What a thread-pool sweep will do: compiled runs on worker threads (the
    GIL released, no signal handler touched), each stopped by its own flag."""
    from concurrent.futures import ThreadPoolExecutor

    problem = problems.stiff_link(t_end=1e4, n_times=3)
    engine, times, x0, p, plan = _engine_args(problem.system)
    options = IntegrationOptions("RK45", max_steps=None, progress=False)
    controls = [RunControl(), RunControl()]
    handler = signal.getsignal(signal.SIGINT)

    def run_one(control):
        try:
            run(engine, times, x0, p, plan, options, control=control)
        except IntegrationError as error:
            return str(error)
        return "finished"

    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = [pool.submit(run_one, control) for control in controls]
        spins = 0
        while min(c.steps for c in controls) == 0 or spins < 10_000:
            spins += 1  # Python keeps running here: the workers hold no GIL
        for control in controls:
            control.stop = 1
        results = [f.result(timeout=30) for f in futures]
    assert all("the run was stopped" in r for r in results), results
    assert signal.getsignal(signal.SIGINT) is handler
