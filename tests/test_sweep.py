"""Sweeps: each run is integrate()'s run, failures stay per run, threads, Dask, Ctrl-C."""

import contextlib
import os
import signal
import threading
import time

import numpy as np
import pytest
import sympy.physics.mechanics as me

from multibody import System
from multibody.ensemble import local as local_runs
from multibody.errors import InputError, UnknownSymbolError
from multibody.models import mass_spring_damper, multidof_holonomic


@pytest.fixture
def seed(seed_model):
    sys = multidof_holonomic(seed_model)
    sys.times = np.linspace(0.0, 4.0, 81)
    return sys


def _single(sys, values: dict, **options):
    for key, value in values.items():
        if key in ("q1", "u2"):
            sys.initial_conditions[key] = value
        else:
            sys.constants[key] = value
    return sys.integrate(**options)


def test_every_run_is_the_integrate_run(seed):
    base_constants, base_ics = dict(seed.constants), dict(seed.initial_conditions)
    ds = seed.sweep({"k": [40.0, 80.0], "c": [5.0, 10.0, 20.0], "q1": [0.5, 1.5]},
                    progress=False)
    assert ds["q1"].dims == ("run", "time") and ds.sizes == {"run": 12, "time": 81}
    assert list(ds.attrs["parameters"]) == ["k", "c", "initial_q1"]
    assert set(ds["status"].values) == {"ok"}
    assert dict(seed.constants) == base_constants              # the sweep changed nothing
    for run in (0, 5, 11):
        values = {"k": float(ds["k"][run]), "c": float(ds["c"][run]),
                  "q1": float(ds["initial_q1"][run])}
        single = _single(seed, values)
        got = np.column_stack([ds[name][run] for name in seed.results.names])
        np.testing.assert_allclose(got, single, rtol=0, atol=1e-12)
        seed.constants = base_constants
        seed.initial_conditions = base_ics
    grid = ds.set_index(run=ds.attrs["parameters"]).unstack("run")
    assert grid["q2"].dims == ("time", "k", "c", "initial_q1")


def test_monte_carlo_final_states_and_options(seed):
    rng = np.random.default_rng(7)
    masses = {"m_a": rng.uniform(0.8, 1.2, 6), "m_b": rng.uniform(1.8, 2.2, 6)}
    full = seed.sweep(masses, grid=False, progress=False, method="RK45", rtol=1e-7)
    final = seed.sweep(masses, grid=False, progress=False, output="final", method="RK45",
                       rtol=1e-7)
    assert final["q1"].dims == ("run",) and final.attrs["time"] == 4.0
    assert full.attrs["method"] == "RK45" and full.attrs["rtol"] == 1e-7
    for name in ("q1", "u3"):
        np.testing.assert_array_equal(final[name], full[name][:, -1])
    single = _single(seed, {"m_a": masses["m_a"][2], "m_b": masses["m_b"][2]},
                     method="RK45", rtol=1e-7)
    np.testing.assert_allclose(full["q3"][2], single[:, 2], rtol=0, atol=1e-12)


@pytest.mark.parametrize("parameters, grid, error, message", [
    ({"zeta": [1.0]}, True, UnknownSymbolError, "zeta"),
    ({"k": []}, True, InputError, "non-empty 1-D"),
    ({"k": [1.0, np.nan]}, True, InputError, r"k\]\[1\] is nan"),
    ({"k": [1.0, 2.0], "c": [1.0]}, False, InputError, "one length"),
    ({}, True, InputError, "non-empty dict"),
])
def test_bad_parameters_are_refused_before_any_run(seed, parameters, grid, error, message):
    with pytest.raises(error, match=message):
        seed.sweep(parameters, grid=grid, progress=False)


def _blows_up():
    x, v = me.dynamicsymbols("x v")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - x ** 2])
    kane.kanes_equations([me.Particle("p", P, 1)], [])
    return System(kane, initial_conditions={x: 1.0}, times=np.linspace(0, 2, 21))


@pytest.mark.parametrize("method", ["DOP853", "BDF"])
def test_a_failing_run_is_a_status_and_the_others_go_on(method):
    sys = _blows_up()                               # x = x0 / (1 - x0 t): a pole at 1 / x0
    ds = sys.sweep({"x": [0.1, 1.0, 0.2]}, progress=False, method=method)
    status = list(ds["status"].values)
    assert status[0] == status[2] == "ok"
    assert status[1].startswith("integration failed at t = 0.99") or \
        status[1].startswith("integration failed at t = 1")
    assert "the solution grows without bound: x reached" in status[1], status[1]
    x = ds["x"].values
    np.testing.assert_allclose(x[0], 0.1 / (1 - 0.1 * ds["time"]), rtol=1e-6)
    before = ds["time"].values < 0.95
    np.testing.assert_allclose(x[1, before], 1 / (1 - ds["time"].values[before]), rtol=1e-6)
    assert np.all(np.isnan(x[1, ds["time"].values > 1.0]))


def test_callback_inputs_run_in_python_with_the_same_results(seed, seed_model):
    seed.trace_inputs = False                       # the seed's input stays a callback
    ds = seed.sweep({"k": [50.0, 70.0]}, progress=False)
    for run, k in enumerate((50.0, 70.0)):
        single = _single(seed, {"k": k})
        np.testing.assert_allclose(ds["q1"][run], single[:, 0], rtol=0, atol=1e-12)


def test_ctrl_c_keeps_the_finished_runs(seed, interrupt_sweep):
    seed.times = np.linspace(0.0, 20.0, 11)
    interrupt_sweep(local_runs)
    with pytest.warns(RuntimeWarning, match="the sweep was stopped"):
        ds = seed.sweep({"k": np.linspace(40.0, 80.0, 4000)}, n_jobs=2, output="final")
    status = ds["status"].values
    done, not_run = np.sum(status == "ok"), np.sum(status == "not run (the sweep was stopped)")
    assert ds.attrs["interrupted"] == 1 and done > 0 and not_run > 0
    assert done + not_run == len(status)
    assert np.all(np.isnan(ds["q1"].values[status != "ok"]))
    finished = np.flatnonzero(status == "ok")[-1]
    single = _single(seed, {"k": float(ds["k"][finished])})
    np.testing.assert_array_equal(ds["q1"].values[finished], single[-1, 0])


def test_ctrl_c_in_a_python_sweep(seed, interrupt_sweep):
    seed.trace_inputs = False                     # callbacks: runs one after another
    seed.times = np.linspace(0.0, 2.0, 5)
    interrupt_sweep(local_runs)
    with pytest.warns(RuntimeWarning, match="the sweep was stopped"):
        ds = seed.sweep({"k": np.linspace(40.0, 80.0, 200)})
    assert 0 < np.sum(ds["status"].values == "ok") < 200


def test_an_ode_solver_is_refused_by_sweep(seed):
    from scipy.integrate import odeint

    seed.ode_solver = odeint
    with pytest.raises(InputError, match="ode_solver set"):
        seed.sweep({"k": [40.0]})


def test_bad_events_and_unknown_options_are_refused_by_sweep(seed):
    with pytest.raises(InputError, match=r"events must be multibody\.Event objects"):
        seed.sweep({"k": [40.0]}, events=[seed.states[0]])
    with pytest.raises(InputError, match=r"unknown option\(s\) rtl: the integration options "
                                         r"are method, rtol"):
        seed.sweep({"k": [40.0]}, rtl=1e-6)


def test_an_unspecified_input_warns_in_a_sweep(seed):
    seed.specifieds = {}
    with pytest.warns(UserWarning, match="specified input"):
        seed.sweep({"k": [40.0]}, progress=False)


def test_a_dask_cluster_gives_the_same_dataset(seed, dask_client):
    parameters = {"k": np.linspace(40.0, 80.0, 7), "q1": [0.5, 1.0, 1.5]}
    local = seed.sweep(parameters, progress=False)
    remote = seed.sweep(parameters, client=dask_client, progress=False)
    for name in local.data_vars:
        np.testing.assert_array_equal(local[name].values, remote[name].values)
    assert local.attrs == remote.attrs


def test_a_worker_dying_mid_sweep_loses_nothing(seed, dask_client):
    seed.times = np.linspace(0.0, 20.0, 11)
    parameters = {"k": np.linspace(40.0, 80.0, 3000)}
    pids = dask_client.run(os.getpid)              # {worker address: its process}
    address, victim = next(iter(pids.items()))
    killed, done = [], threading.Event()

    def kill():
        # Once the worker holds tasks of the sweep (not at a fixed time: the
        # library is compiled first, and how long that takes varies), kill it.
        deadline = time.monotonic() + 60.0
        while not done.is_set() and time.monotonic() < deadline:
            busy = dask_client.processing(workers=[address]).get(address, [])
            if busy:
                os.kill(victim, signal.SIGKILL)     # mid-sweep; its nanny starts a new one
                killed.append(busy)
                return
            time.sleep(0.02)
    killer = threading.Thread(target=kill, daemon=True)
    killer.start()
    ds = seed.sweep(parameters, client=dask_client, progress=False, output="final")
    done.set()
    killer.join(5.0)
    assert killed, "the worker was never seen holding a task of the sweep before it ended"
    assert set(ds["status"].values) == {"ok"}
    reference = seed.sweep({"k": parameters["k"][::500]}, progress=False, output="final")
    np.testing.assert_array_equal(ds["q1"].values[::500], reference["q1"].values)


def test_an_unreachable_client_is_an_error_before_any_run(seed):
    pytest.importorskip("dask.distributed")
    with pytest.raises(ConnectionError, match=r"no Dask scheduler answers at tcp://127\.0\.0\.1:9 "
                                              r"within the connection deadline of 2 s"):
        seed.sweep({"k": [1.0]}, client="tcp://127.0.0.1:9", progress=False, connect_timeout=2)


def _finishes(call, seconds: float = 60.0):
    """The exception ``call()`` raised (None if none), or a failure if it is still going."""
    box = {}

    def target():
        try:
            call()
        except BaseException as error:              # handed to the test
            box["error"] = error
    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"still connecting after {seconds} s"
    return box.get("error")


@pytest.fixture
def silent_server():
    """127.0.0.1: accepts every connection and never says a word."""
    import socket

    server = socket.create_server(("127.0.0.1", 0))
    held, stop = [], threading.Event()

    def accept():
        server.settimeout(0.1)
        while not stop.is_set():
            with contextlib.suppress(OSError):
                held.append(server.accept()[0])
    thread = threading.Thread(target=accept, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join(5)
    for connection in held:
        connection.close()
    server.close()


@pytest.fixture
def http_server():
    """127.0.0.1: a plain HTTP server (it waits for a request line Dask never sends)."""
    from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer

    server = ThreadingHTTPServer(("127.0.0.1", 0), SimpleHTTPRequestHandler)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()
    thread.join(5)


@pytest.mark.parametrize("server", ["silent_server", "http_server"])
def test_a_scheduler_address_that_never_answers_fails_within_the_deadline(seed, server,
                                                                          request):
    pytest.importorskip("dask.distributed")
    address = request.getfixturevalue(server)
    error = _finishes(lambda: seed.sweep({"k": [40.0]}, client=address, progress=False,
                                         connect_timeout=2))
    assert isinstance(error, ConnectionError), error
    assert address in str(error) and "2 s" in str(error), str(error)


def test_a_scheduler_address_connects_and_a_worker_address_is_refused(seed, dask_client):
    info = dask_client.scheduler_info()
    local = seed.sweep({"k": [40.0, 60.0]}, progress=False, output="final")
    remote = seed.sweep({"k": [40.0, 60.0]}, client=info["address"], progress=False,
                        output="final", connect_timeout=10)
    np.testing.assert_array_equal(remote["q1"].values, local["q1"].values)
    worker = next(iter(info["workers"]))
    with pytest.raises(ConnectionError, match=f"{worker} is a Worker, not a Dask scheduler"):
        seed.sweep({"k": [40.0]}, client=worker, progress=False, connect_timeout=10)
    for bad in (0, -1.0, float("nan"), "5", True):
        with pytest.raises(InputError, match="connect_timeout must be"):
            seed.sweep({"k": [40.0]}, client=info["address"], connect_timeout=bad)


def test_cli_sweep(tmp_path, capsys):
    import xarray as xr

    from multibody.cli import main

    model = tmp_path / "model.py"
    model.write_text("from multibody.models import mass_spring_damper\n"
                     "def build_system():\n    return mass_spring_damper()\n")
    out = tmp_path / "out"
    assert main(["sweep", str(model), "--set", "k=1:4:4", "--set", "c=0,0.5",
                 "--out", str(out)]) == 0
    assert "8 runs" in capsys.readouterr().out
    back = xr.open_dataset(out / "sweep.nc", engine="scipy")
    assert back.sizes["run"] == 8 and back.attrs["parameters"] == "k c"
    # not CF's reserved "coordinates" attribute: x stays a variable when read back
    assert back.attrs["coordinate_names"] == "x" and "x" in back.data_vars
    expected = mass_spring_damper(k=3.0, c=0.5).integrate()
    row = int(np.flatnonzero((back["k"].values == 3.0) & (back["c"].values == 0.5))[0])
    np.testing.assert_allclose(back["x"].values[row], expected[:, 0], rtol=0, atol=1e-12)
    assert (out / "sweep.png").read_bytes()[:4] == b"\x89PNG"
    assert main(["sweep", str(model), "--set", "k=1:4", "--out", str(out)]) == 1
    assert "start:stop:count" in capsys.readouterr().err
    assert main(["sweep", str(model), "--zip", "--set", "k=1,2", "--set", "c=0,1,2",
                 "--out", str(out)]) == 1
    assert "one length" in capsys.readouterr().err
    assert main(["sweep", str(model), "--set", "k=1:4:4", "--set", "k=1,2",
                 "--out", str(out)]) == 1
    assert "--set k is given twice" in capsys.readouterr().err


def test_a_model_binary_that_cannot_load_here_is_rebuilt_from_its_source(tmp_path, monkeypatch):
    import pickle

    from multibody.codegen.c_engine import CEngine, ModelBinary
    from multibody.integrators import IntegrationOptions
    from multibody.integrators.c_run import run_batch

    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    sys = mass_spring_damper()
    engine = CEngine(sys.equations, {})
    good = engine.binary()
    assert "model.c" in good.sources
    foreign = ModelBinary("f0" * 32, b"\x7fELF not for this machine", good.dims, good.sources)
    foreign = pickle.loads(pickle.dumps(foreign))           # as a Dask worker gets it
    times = np.linspace(0.0, 1.0, 5)
    args = (times, np.array([[1.0, 0.0]]), np.array([[0.1, 4.0, 1.0]]), np.zeros(1),
            IntegrationOptions())
    np.testing.assert_array_equal(run_batch(foreign.library(), foreign.dims, *args)["states"],
                                  run_batch(good.library(), good.dims, *args)["states"])


def test_client_local_starts_and_stops_a_cluster(seed):
    import multiprocessing

    pytest.importorskip("dask.distributed")
    before = set(multiprocessing.active_children())
    remote = seed.sweep({"k": [40.0, 60.0]}, client="local", progress=False, output="final")
    local = seed.sweep({"k": [40.0, 60.0]}, progress=False, output="final")
    np.testing.assert_array_equal(remote["q1"].values, local["q1"].values)
    deadline = time.time() + 10
    while set(multiprocessing.active_children()) - before and time.time() < deadline:
        time.sleep(0.1)
    assert not set(multiprocessing.active_children()) - before


def test_the_local_cluster_listens_on_loopback_only():
    """Scheduler, workers and the scheduler's HTTP server: 127.0.0.1, no fixed port."""
    pytest.importorskip("dask.distributed")
    from multibody.ensemble.distributed import connect

    client, cluster = connect("local")
    try:
        addresses = [cluster.scheduler_address, *client.scheduler_info()["workers"]]
        assert all(a.startswith("tls://127.0.0.1:") for a in addresses), addresses
        http = client.run_on_scheduler(
            lambda dask_scheduler: [s.getsockname()[:2]
                                    for s in dask_scheduler.http_server._sockets.values()])
        assert http and all(host == "127.0.0.1" and port != 8787 for host, port in http), http
    finally:
        client.close()
        cluster.close()


def _listening(client, cluster) -> list[str]:
    """Every address of a cluster: its scheduler, workers and their nannies."""
    workers = client.scheduler_info()["workers"]
    return [cluster.scheduler_address, *workers, *(w["nanny"] for w in workers.values())]


def _what_strangers_get(addresses, stranger) -> dict:
    """``{address: reply}`` from each port to a process without the cluster's credentials.

    It speaks Dask's protocol in plain TCP and in TLS with a certificate of
    its own (``stranger``), and asks each server who it is (the ``identity``
    request every Dask server answers); a refused connection is ``None``.
    """
    import asyncio

    from distributed.comm import connect

    async def ask(target, args):
        comm = await connect(target, timeout=3, **args)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    got = {}
    for address in addresses:
        where = address.split("://", 1)[1]
        for target, args in ((f"tcp://{where}", {}),
                             (f"tls://{where}", stranger.get_connection_args("client"))):
            try:
                got[target] = asyncio.run(asyncio.wait_for(ask(target, args), 6))
            except OSError:                         # refused, closed, or no answer in time
                # (CommClosedError, ssl.SSLError, TimeoutError: all OSErrors; a bug
                # of the test itself must not pass for a refusal)
                got[target] = None
    return got


def test_the_local_cluster_refuses_a_client_without_its_credentials(seed):
    """client='local' is TLS with keys made for it: others cannot connect or run a task."""
    distributed = pytest.importorskip("dask.distributed")
    from distributed.security import Security

    from multibody.ensemble.distributed import connect

    client, cluster = connect("local")
    try:
        addresses = _listening(client, cluster)
        assert all(a.startswith("tls://127.0.0.1:") for a in addresses), addresses
        assert client.run_on_scheduler(os.getuid) == os.getuid()      # its own client can
        got = _what_strangers_get(addresses, Security.temporary())
        assert len(got) == 2 * len(addresses) and not any(got.values()), got
        where = cluster.scheduler_address.split("://", 1)[1]
        for scheme, security in (("tcp", None), ("tls", Security.temporary())):
            with (pytest.raises((OSError, TimeoutError)),
                  distributed.Client(f"{scheme}://{where}", timeout=3,
                                     security=security) as stranger):
                stranger.run_on_scheduler(os.getuid)
        for pid in client.run(os.getpid).values():   # the keys are on no command line
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                assert b"PRIVATE KEY" not in f.read()
    finally:
        client.close()
        cluster.close()
    # and the sweep gives the numbers it gives in threads here
    remote = seed.sweep({"k": [40.0, 60.0]}, client="local", progress=False, output="final")
    here = seed.sweep({"k": [40.0, 60.0]}, progress=False, output="final")
    np.testing.assert_array_equal(remote["q1"].values, here["q1"].values)


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() != 0,
                    reason="needs root to become another user (uid 65534)")
def test_another_user_cannot_reach_the_local_cluster():
    """What the review did: another local user connects to the loopback ports and asks."""
    import json
    import select

    pytest.importorskip("dask.distributed")
    import distributed.comm.tcp  # noqa: F401  (the child cannot read the interpreter's
    from distributed.security import Security  # files as uid 65534: import all first)

    from multibody.ensemble.distributed import connect

    stranger = Security.temporary()
    client, cluster = connect("local")
    try:
        addresses = _listening(client, cluster)
        read, write = os.pipe()
        pid = os.fork()
        if pid == 0:                                 # the other user
            try:
                os.close(read)
                os.setgroups([])
                os.setgid(65534)
                os.setuid(65534)
                got = _what_strangers_get(addresses, stranger)
                os.write(write, json.dumps({k: v is not None for k, v in got.items()})
                         .encode())
            finally:
                os._exit(0)
        os.close(write)
        ready, _, _ = select.select([read], [], [], 120)
        data = os.read(read, 1 << 20) if ready else b""
        os.close(read)
        if not ready:
            os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        got = json.loads(data or b"{}")
        assert len(got) == 2 * len(addresses) and not any(got.values()), got
    finally:
        client.close()
        cluster.close()


def test_outputs_are_variables_of_the_dataset(seed, seed_model):
    from multibody.outputs import spring_potential_energy

    seed.outputs["spring"] = spring_potential_energy(seed_model.k, seed_model.q[0])
    ds = seed.sweep({"k": [40.0, 80.0]}, progress=False)
    final = seed.sweep({"k": [40.0, 80.0]}, progress=False, output="final")
    for run, k in enumerate((40.0, 80.0)):
        expected = 0.5 * k * ds["q1"].values[run] ** 2
        np.testing.assert_allclose(ds["spring"].values[run], expected, rtol=1e-12)
        np.testing.assert_allclose(final["spring"].values[run], expected[-1], rtol=1e-12)
        seed.constants["k"] = k
        seed.integrate()
        np.testing.assert_allclose(ds["spring"].values[run], seed.results["spring"],
                                   rtol=1e-12)


def test_a_sweep_of_a_constrained_model_starts_each_run_on_its_constraints():
    from multibody.models import four_bar

    sys = four_bar(duration=1.0)
    ds = sys.sweep({"q1": [1.0, 1.3]}, grid=False, progress=False)
    assert list(ds["status"].values) == ["ok", "ok"]
    given = dict(sys.initial_conditions)
    dependent = sys.equations.dependent_coordinates
    for run, q1 in enumerate((1.0, 1.3)):
        # The dependent angles solved from where the given ones are, as in the sweep.
        sys.initial_conditions = {**given, "q1": q1}
        sys.initial_conditions = sys.consistent_initial_conditions(
            guess={q: given[q] for q in dependent})
        single = sys.integrate()
        np.testing.assert_allclose(
            np.column_stack([ds[name].values[run] for name in sys.results.names]), single,
            rtol=0, atol=1e-10)
        residuals = sys.results.constraint_residuals
        assert np.abs(np.asarray(residuals, dtype=float)[0]).max() < 1e-10
    sys.initial_conditions = given
    with pytest.raises(InputError, match="dependent state"):
        sys.sweep({sys.equations.dependent_coordinates[0]: [0.5]}, progress=False)
    # First, before the checks of the system's own start (issue 17 item 9): a
    # given q2 the loop does not close at was a ConstraintError about q2, not this.
    sys.initial_conditions["q2"] = 2.5
    with pytest.raises(InputError, match=r"q2: dependent state.*sweep the independent ones"):
        sys.sweep({"q2": [0.1, 0.2]}, progress=False)
    sys.initial_conditions = given
    far = sys.sweep({"d": [3.0, 30.0]}, grid=False, progress=False)   # no closed loop
    assert far["status"].values[0] == "ok" and far["status"].values[1].startswith("not run:")


def test_an_output_named_like_a_coordinate_of_the_dataset_is_refused(seed, seed_model):
    seed.outputs["k"] = seed_model.k * seed_model.q[0]
    with pytest.raises(InputError, match="output name"):
        seed.sweep({"k": [40.0]}, progress=False)


def test_a_swept_constant_named_like_a_state_is_refused():
    """A state k(t) and a constant k: the Dataset cannot have both a coordinate and a variable k."""
    import sympy as sm

    x, v = me.dynamicsymbols("k v")
    k = sm.Symbol("k")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    P = O.locatenew("P", x * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [x], [v], kd_eqs=[x.diff() - v])
    kane.kanes_equations([me.Particle("p", P, 1)], [(P, -k * x * N.x)])
    sys = System(kane, constants={k: 4.0}, initial_conditions={x: 1.0},
                 times=np.linspace(0, 1, 5))
    with pytest.raises(InputError, match=r"k names both a swept constant .* and a state"):
        sys.sweep({k: [1.0, 4.0]}, progress=False)


def _figure_of(plot, monkeypatch, *args):
    from matplotlib.figure import Figure

    figures = []
    save = Figure.savefig
    monkeypatch.setattr(Figure, "savefig",
                        lambda self, *a, **k: (figures.append(self), save(self, *a, **k))[1])
    plot(*args)
    return figures[0]


@pytest.mark.parametrize("grid, values, labels", [
    (True, {"k": [1.0, 2.0], "c": np.linspace(0.0, 1.1, 12)},
     [f"c={v:g}" for v in np.linspace(0.0, 1.1, 12)]),
    (True, {"k": [1.0, 2.0, 3.0]}, ["3 runs"]),
    (False, {"k": [1.0, 2.0, 3.0], "c": [0.1, 0.2, 0.3]}, ["3 samples of k, c"])])
def test_the_sweep_figure_has_a_legend(tmp_path, monkeypatch, grid, values, labels):
    from multibody.ensemble.files import plot_final_states

    sys = mass_spring_damper()
    sys.times = np.linspace(0.0, 0.5, 6)
    ds = sys.sweep(values, grid=grid, progress=False)
    fig = _figure_of(plot_final_states, monkeypatch, ds, tmp_path / "sweep.png")
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == labels
    colors = {tuple(np.ravel(line.get_color())) for line in fig.axes[0].get_lines()}
    assert len(colors) == len(labels)          # twelve lines, twelve colours


def test_runs_stepped_four_at_a_time_are_bit_for_bit_the_integrate_runs(seed):
    # The compiled batch steps DOP853 runs in groups of four (integrators/lanes.c):
    # each run, with its own constants, initial state, steps and failure, must be
    # exactly the run integrate() makes. 13 runs: three groups and a lone run.
    from multibody.errors import IntegrationError
    from multibody.integrators.simulation import prepare

    engine = prepare(seed, warn=False)[4]
    assert engine.wait_optimized(300)              # the quick first library has no lanes
    if engine.batch_library().mb_batch_lanes() != 4:
        pytest.skip("this CPU or compiler has no four-lane batch (runs go one at a time)")
    rng = np.random.default_rng(3)
    values = {"k": rng.uniform(30.0, 90.0, 13), "c": rng.uniform(2.0, 20.0, 13),
              "m_b": rng.uniform(1.0, 3.0, 13), "q1": rng.uniform(-1.0, 1.0, 13),
              "u2": rng.uniform(-2.0, 2.0, 13)}
    full = seed.sweep(values, grid=False, progress=False)
    final = seed.sweep(values, grid=False, progress=False, output="final")
    steps = []
    for i in range(13):
        _single(seed, {key: v[i] for key, v in values.items()})
        stats = seed.results.stats                   # max_steps counts attempted steps
        steps.append(stats.steps + stats.rejected)
    limit = int(np.median(steps))                    # about half the runs stop on it
    limited = seed.sweep(values, grid=False, progress=False, max_steps=limit)
    names = seed.results.names
    for i in range(13):
        run = {key: v[i] for key, v in values.items()}
        single = np.asarray(_single(seed, run))
        np.testing.assert_array_equal(np.column_stack([full[n][i] for n in names]), single)
        np.testing.assert_array_equal([float(final[n][i]) for n in names], single[-1])
        got = np.column_stack([limited[n][i] for n in names])
        try:
            ok = np.asarray(_single(seed, run, max_steps=limit))
        except IntegrationError as error:
            status = str(limited["status"][i].values)
            assert status == str(error), (status, str(error))
            reached = len(error.states)
            np.testing.assert_array_equal(got[:reached], error.states)
            assert np.all(np.isnan(got[reached:]))
        else:
            assert str(limited["status"][i].values) == "ok"
            np.testing.assert_array_equal(got, ok)
    assert set(limited["status"].values) != {"ok"}


def test_a_pendulum_formed_by_multibody_sweeps_four_at_a_time_bit_for_bit():
    # multibody's own forming (a program of z temporaries) has a vector form too.
    from multibody.integrators.simulation import prepare
    from multibody.models import n_link_pendulum_on_cart

    sys = n_link_pendulum_on_cart(3)
    sys.times = np.linspace(0.0, 2.0, 41)
    engine = prepare(sys, warn=False)[4]
    assert engine.wait_optimized(300)
    if engine.batch_library().mb_batch_lanes() != 4:
        pytest.skip("this CPU or compiler has no four-lane batch (runs go one at a time)")
    name = next(iter(sys.constants))
    values = float(sys.constants[name]) * np.linspace(0.8, 1.2, 6)
    ds = sys.sweep({name: values}, progress=False)
    for i, value in enumerate(values):
        sys.constants[name] = value
        single = np.asarray(sys.integrate())
        np.testing.assert_array_equal(
            np.column_stack([ds[n][i] for n in sys.results.names]), single)


def test_lanes_stay_bit_for_bit_under_flags_that_allow_fused_multiply_adds(
        seed_model, tmp_path, monkeypatch):
    # -march=native lets GCC fuse a*b + c (FMA), differently in the scalar and
    # the vector code; the generated source forbids it (codegen/trig_c.py).
    from multibody.integrators.simulation import prepare

    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    monkeypatch.setenv("MULTIBODY_CFLAGS", "-O2 -fno-math-errno -march=native")
    sys = multidof_holonomic(seed_model)
    sys.times = np.linspace(0.0, 4.0, 81)
    engine = prepare(sys, warn=False)[4]
    if engine.batch_library().mb_batch_lanes() != 4:
        pytest.skip("this CPU or compiler has no four-lane batch (runs go one at a time)")
    rng = np.random.default_rng(3)
    values = {"k": rng.uniform(30.0, 90.0, 8), "c": rng.uniform(2.0, 20.0, 8),
              "m_b": rng.uniform(1.0, 3.0, 8), "q1": rng.uniform(-1.0, 1.0, 8)}
    ds = sys.sweep(values, grid=False, progress=False)
    for i in range(8):
        single = np.asarray(_single(sys, {key: v[i] for key, v in values.items()}))
        np.testing.assert_array_equal(
            np.column_stack([ds[n][i] for n in sys.results.names]), single)


def test_the_lanes_are_built_for_a_sweep_only_and_cached(tmp_path, monkeypatch):
    # integrate() compiles the model without its vector form; the first sweep
    # builds the batch library (cached under a key of its own), a second
    # engine of the same model loads it from the cache.
    from multibody.codegen import cache
    from multibody.integrators.simulation import prepare

    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    sys = mass_spring_damper()
    sys.times = np.linspace(0.0, 2.0, 21)
    sys.integrate()
    engine = prepare(sys, warn=False)[4]
    assert engine.wait_optimized(300)
    assert engine.library.mb_batch_lanes() == 1
    assert cache.lookup(engine._batch_key()) is None         # integrate() never built it
    values = {"k": np.linspace(1.0, 3.0, 9)}
    ds = sys.sweep(values, progress=False)
    assert cache.lookup(engine._batch_key()) is not None
    lanes = engine.batch_library().mb_batch_lanes()
    assert lanes in (1, 4) and engine.batch_library() is not engine.library
    for i, k in enumerate(values["k"]):
        sys.constants["k"] = k
        single = np.asarray(sys.integrate())
        np.testing.assert_array_equal(
            np.column_stack([ds[n][i] for n in sys.results.names]), single)
    from multibody.codegen.c_engine import CEngine

    again = CEngine(engine.equations, engine.expressions)
    built = []
    monkeypatch.setattr(again, "_build_batch", lambda *args: built.append(args))
    assert again.batch_library().mb_batch_lanes() == lanes and not built


def test_a_model_the_lanes_cannot_take_is_swept_one_run_at_a_time(tmp_path, monkeypatch):
    # lanes_source gives "" (a model too big, or with a user's C function):
    # the batch library is a cached mark, and the model's own library runs
    # the sweep, one run at a time, bit for bit the integrate() runs.
    from multibody.codegen import c_engine
    from multibody.integrators.simulation import prepare

    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(c_engine, "lanes_source", lambda main: "")
    sys = mass_spring_damper()
    sys.times = np.linspace(0.0, 2.0, 21)
    engine = prepare(sys, warn=False)[4]
    values = {"k": np.linspace(1.0, 3.0, 6)}
    ds = sys.sweep(values, progress=False)
    assert engine.batch_library() is engine.library and engine.optimized
    assert engine.batch_library().mb_batch_lanes() == 1
    assert engine.binary(batch=True).key == engine.binary().key      # what Dask ships
    for i, k in enumerate(values["k"]):
        sys.constants["k"] = k
        single = np.asarray(sys.integrate())
        np.testing.assert_array_equal(
            np.column_stack([ds[n][i] for n in sys.results.names]), single)


def test_the_batch_library_travels_to_dask_workers(tmp_path, monkeypatch):
    # binary(batch=True) is the sweeps' library by value: loaded elsewhere
    # (rebuilt from its source if it cannot load), its blocks are the local ones.
    import pickle

    from multibody.codegen.c_engine import CEngine, ModelBinary
    from multibody.integrators import IntegrationOptions
    from multibody.integrators.c_run import run_batch

    monkeypatch.setenv("MULTIBODY_CACHE_DIR", str(tmp_path))
    engine = CEngine(mass_spring_damper().equations, {})
    binary = pickle.loads(pickle.dumps(engine.binary(batch=True)))
    assert binary.key != engine.binary().key
    assert binary.library().mb_batch_lanes() == engine.batch_library().mb_batch_lanes()
    foreign = ModelBinary("e1" * 32, b"\x7fELF not for this machine", binary.dims,
                          binary.sources)
    times = np.linspace(0.0, 1.0, 5)
    args = (times, np.array([[1.0, 0.0]] * 5), np.linspace([0.1, 4.0, 1.0], [0.5, 6.0, 2.0], 5),
            np.zeros(1), IntegrationOptions())
    local = run_batch(engine.batch_library(), engine.dims, *args)["states"]
    for lib in (binary.library(), foreign.library()):
        assert lib.mb_batch_lanes() == engine.batch_library().mb_batch_lanes()
        np.testing.assert_array_equal(run_batch(lib, binary.dims, *args)["states"], local)
