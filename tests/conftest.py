import os
import signal

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest

# A run started in the background by a shell without job control (`make test &`,
# nohup) inherits SIGINT ignored, and multibody rightly leaves an ignored Ctrl-C
# ignored; the tests that press Ctrl-C need Python's own handler.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(autouse=True)
def _close_figures():
    """Each test's matplotlib figures are closed after it (they would pile up)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")


@pytest.fixture(scope="session")
def seed_model():
    """The seed's SymPy objects, derived once per test session."""
    from multibody.models.multidof_holonomic import derive

    return derive()


@pytest.fixture(scope="session")
def bicycle_model():
    """The Whipple bicycle's SymPy objects, derived once per test session (about 5 s)."""
    from multibody.models.whipple_bicycle import derive

    return derive()


@pytest.fixture(scope="session")
def bicycle(bicycle_model):
    """The benchmark bicycle's System; its compiled functions are shared by the tests."""
    from multibody.models.whipple_bicycle import whipple_bicycle

    return whipple_bicycle(bicycle_model, speed=5.0)


@pytest.fixture(scope="session")
def four_bar_model():
    from multibody.models.four_bar import derive

    return derive()


@pytest.fixture(scope="session")
def rod_pendulum():
    """``build(formed)``: a bob at (x, y) on a rod, x independent, y dependent, x^2 + y^2 = l^2.

    A sympy ``System`` (formed by ``form_eoms()`` or, unformed, by multibody);
    constants m = 1, g = 9.81, l = 2. Its mass matrix, with the constraint
    rows, is not symmetric. Returns ``(System, (x, y, u_x, u_y))``.
    """
    import sympy as sm
    import sympy.physics.mechanics as me

    from multibody import System

    def build(formed: bool = False, **options):
        x, y, ux, uy = me.dynamicsymbols("x y u_x u_y")
        m, g, l = sm.symbols("m g l")
        N = me.ReferenceFrame("N")
        O = me.Point("O")
        O.set_vel(N, 0)
        P = O.locatenew("P", x * N.x + y * N.y)
        P.set_vel(N, ux * N.x + uy * N.y)
        system = me.System(N, O)
        system.add_coordinates(x, independent=True)
        system.add_coordinates(y, independent=False)
        system.add_speeds(ux, independent=True)
        system.add_speeds(uy, independent=False)
        system.add_kdes(x.diff() - ux, y.diff() - uy)
        system.add_bodies(me.Particle("bob", P, m))
        system.add_holonomic_constraints(x ** 2 + y ** 2 - l ** 2)
        system.add_loads(me.Force(P, -m * g * N.y))
        if formed:
            system.form_eoms()
        return System(system, constants={m: 1.0, g: 9.81, l: 2.0}, **options), (x, y, ux, uy)
    return build


@pytest.fixture(scope="module")
def dask_client():
    """A Dask ``LocalCluster`` of two worker processes on 127.0.0.1, stopped after the module."""
    distributed = pytest.importorskip("dask.distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None,
                                       scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


@pytest.fixture
def interrupt_sweep(monkeypatch):
    """``interrupt_sweep(*modules)``: Ctrl-C (a real SIGINT to the main thread) at the
    first progress update of a sweep, through the ``progress_bar`` of ``modules``."""
    import contextlib
    import threading

    main = threading.get_ident()

    class Bar:
        sent = False

        def update(self, n=1):
            if not Bar.sent:
                Bar.sent = True
                signal.pthread_kill(main, signal.SIGINT)

    @contextlib.contextmanager
    def bar(*args, **kwargs):
        yield Bar()

    def interrupt(*modules):
        for module in modules:
            monkeypatch.setattr(module, "progress_bar", bar)
    return interrupt
