"""Sweeps with events and impacts: every run's events against closed forms, integrate(), Dask."""

import contextlib

import numpy as np
import pytest

from multibody import Event, System
from multibody.ensemble import events_table
from multibody.errors import InputError
from multibody.models import mass_spring_damper
from multibody.models.contact_models import bouncing_ball, derive_ball

G = 9.81


def ball_impacts(h: float, e: float, count: int) -> np.ndarray:
    """The first ``count`` impact times of a ball dropped from ``h``: t1 = sqrt(2h/g), ..."""
    t1 = np.sqrt(2 * h / G)
    v1 = G * t1
    flights = 2 * e ** np.arange(1, count) * v1 / G
    return t1 + np.concatenate(([0.0], np.cumsum(flights)))


def test_a_sweep_of_bouncing_balls_gives_every_impact_of_every_run():
    sys = bouncing_ball(duration=3.0)
    es, heights = [0.3, 0.5, 0.8], [0.5, 1.0, 2.0]
    ds = sys.sweep({"e": es, "z": heights}, progress=False)
    assert set(ds["status"].values) == {"ok"}
    table = events_table(ds)
    for run in range(9):
        e, h = float(ds["e"][run]), float(ds["initial_z"][run])
        rows = table[table["run"] == run]
        impacts = rows[rows["event"] == "impact"]
        assert len(impacts) >= 3
        exact = ball_impacts(h, e, len(impacts))
        np.testing.assert_allclose(impacts["t"], exact, rtol=0, atol=1e-9)
        every = ball_impacts(h, e, 100)
        if every[-1] > 3.0:              # not at rest by the end: every impact before it
            assert len(impacts) == np.sum(every < 3.0)
        # Newton's law: the impulse m (1 + e) v_k, v_k = e^(k-1) v1 (m = 1)
        v = np.sqrt(2 * G * h) * e ** np.arange(len(impacts))
        np.testing.assert_allclose(impacts["impulse"], (1 + e) * v, rtol=1e-9)
        assert (impacts["contact"] == "floor").all()
        t_inf = np.sqrt(2 * h / G) * (1 + e) / (1 - e)
        if t_inf < 3.0:                  # at rest on the floor just before the accumulation
            rest = rows[rows["event"] == "rest"]["t"].to_numpy()
            assert len(rest) == 1 and 0 < t_inf - rest[0] < 1e-3
            after = ds["time"].values > rest[0]
            np.testing.assert_allclose(ds["z"].values[run, after], 0.0, atol=1e-12)


def test_each_run_of_an_impact_sweep_is_the_run_done_alone():
    sys = bouncing_ball(duration=2.0)
    ds = sys.sweep({"e": [0.4, 0.9], "z": [0.7, 1.3]}, progress=False)
    table = events_table(ds)
    for run in range(4):
        sys.constants["e"] = float(ds["e"][run])
        sys.initial_conditions["z"] = float(ds["initial_z"][run])
        states = sys.integrate(progress=False)
        np.testing.assert_array_equal(ds["z"].values[run], states[:, 1])
        alone = sys.results.events.reset_index(drop=True)
        mine = table[table["run"] == run].drop(columns="run").reset_index(drop=True)
        assert list(mine.columns) == list(alone.columns)
        assert list(mine["event"]) == list(alone["event"])
        for column in ("t", "z", "v_z", "impulse"):
            np.testing.assert_array_equal(mine[column].to_numpy(dtype=float),
                                          alone[column].to_numpy(dtype=float))


def test_one_thread_and_two_give_the_same_dataset():
    sys = bouncing_ball(duration=2.0)
    parameters = {"e": np.linspace(0.2, 0.9, 8), "z": [0.5, 1.5]}
    one = sys.sweep(parameters, progress=False, n_jobs=1)
    two = sys.sweep(parameters, progress=False, n_jobs=2)
    assert one.equals(two)


def _free_ball(duration: float):
    ball = derive_ball()
    sys = System(ball.kane, constants={ball.m: 1.0, ball.g: G},
                 initial_conditions={ball.z: 1.0}, times=np.linspace(0.0, duration, 121))
    return sys, ball


def test_a_user_event_with_a_reset_in_a_sweep():
    # no rest rule for a user's reset: the runs end before the bounces accumulate, at
    # 3 t1 (1.35 s for the first)
    sys, ball = _free_ball(1.3)
    bounce = Event(ball.z, direction=-1, reset={ball.vz: -0.5 * ball.vz}, name="bounce")
    ds = sys.sweep({"g": [9.81, 4.0], "z": [1.0, 2.0]}, events=[bounce], progress=False)
    table = events_table(ds)
    for run in range(4):
        g, h = float(ds["g"][run]), float(ds["initial_z"][run])
        t1 = np.sqrt(2 * h / g)
        exact = t1 + np.concatenate(([0.0], np.cumsum(2 * 0.5 ** np.arange(1, 60) * t1)))
        found = table[table["run"] == run]
        assert (found["event"] == "bounce").all() and found["contact"].eq("").all()
        np.testing.assert_allclose(found["t"], exact[exact < 1.3], rtol=0, atol=1e-9)
        # just before each bounce: falling at e^k sqrt(2 g h)
        speeds = np.sqrt(2 * g * h) * 0.5 ** np.arange(len(found))
        np.testing.assert_allclose(found["v_z"], -speeds, rtol=1e-8)
    assert np.isnan(ds["event_impulse"].values).all()


def test_a_terminal_event_ends_its_run_and_the_states_after_it_are_nan():
    sys, ball = _free_ball(1.0)
    level = Event(ball.z - 0.25, direction=-1, terminal=True, name="low")
    heights = np.array([0.5, 1.0, 6.0])            # the last falls only to 6 - g/2 > 0.25
    ds = sys.sweep({"z": heights}, events=[level], progress=False)
    assert list(ds["status"].values) == ["ok"] * 3
    t_stop = np.sqrt(2 * (heights - 0.25) / G)
    stopped = t_stop < 1.0
    np.testing.assert_allclose(ds["stop_time"].values[stopped], t_stop[stopped], atol=1e-10)
    assert list(ds["stop_event"].values) == ["low", "low", ""]
    assert np.isnan(ds["stop_time"].values[2])
    for run in range(3):
        sys.initial_conditions[ball.z] = float(heights[run])
        states = sys.integrate(progress=False, events=[level])
        z = ds["z"].values[run]
        np.testing.assert_array_equal(z[:len(states)], states[:, 1])   # integrate()'s rows
        assert (len(states) < 121) == stopped[run]
        assert np.isnan(z[len(states):]).all()
    final = sys.sweep({"z": heights}, events=[level], progress=False, output="final")
    assert np.isnan(final["z"].values[:2]).all() and np.isfinite(final["z"].values[2])
    np.testing.assert_array_equal(final["event_time"].values, ds["event_time"].values)


def test_events_without_resets_in_a_sweep_are_the_closed_form_crossings():
    sys = mass_spring_damper()
    sys.constants.update({"c": 0.0, "m": 1.0})
    sys.initial_conditions.update({"x": 1.0, "v": 0.0})
    sys.times = np.linspace(0.0, 10.0, 101)
    ks = np.array([1.0, 4.0, 9.0])
    ds = sys.sweep({"k": ks}, events=[Event(sys.states[0], name="through 0")], progress=False)
    for run, k in enumerate(ks):
        w = np.sqrt(k)
        exact = (np.pi / 2 + np.pi * np.arange(40)) / w
        found = ds["event_time"].values[ds["event_run"].values == run]
        np.testing.assert_allclose(found, exact[exact < 10.0], rtol=0, atol=1e-8)
    assert list(ds["stop_event"].values) == ["", "", ""]


def test_a_failing_run_is_its_status_and_keeps_its_events_so_far():
    sys, ball = _free_ball(1.0)
    # e = 1/(g - 8.81): g = 8.81 divides by zero at the first bounce, and that run
    # fails there; the others go on (e = 0.5 and 2)
    bounce = Event(ball.z, direction=-1, reset={ball.vz: -ball.vz / (ball.g - 8.81)},
                   name="bounce")
    ds = sys.sweep({"g": [10.81, 8.81, 9.31]}, events=[bounce], progress=False)
    status = list(ds["status"].values)
    assert status[0] == "ok" and status[2] == "ok"
    assert "non-finite" in status[1] and "bounce" in status[1]
    t1 = np.sqrt(2 / 8.81)
    z = ds["z"].values[1]
    assert np.isfinite(z[ds["time"].values < t1]).all() and np.isnan(z[-1])
    np.testing.assert_allclose(ds["event_time"].values[ds["event_run"].values == 1], [t1],
                               atol=1e-9)


def test_bad_numbers_of_a_swept_impact_are_refused_before_any_run():
    sys = bouncing_ball()
    with pytest.raises(InputError, match=r"run 2: the Impact 'floor' has restitution 1.5"):
        sys.sweep({"e": [0.5, 0.8, 1.5]}, progress=False)
    with pytest.raises(InputError, match=r"run 1: the contact 'floor' starts with its gap"):
        sys.sweep({"z": [1.0, -0.5]}, progress=False)


def test_a_state_named_like_a_variable_of_the_events_is_refused():
    import sympy.physics.mechanics as me

    event, v = me.dynamicsymbols("event v")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    P = O.locatenew("P", event * N.x)
    P.set_vel(N, v * N.x)
    kane = me.KanesMethod(N, [event], [v], kd_eqs=[event.diff() - v])
    kane.kanes_equations([me.Particle("p", P, 1.0)], [(P, -event * N.x)])
    sys = System(kane, initial_conditions={event: 1.0}, times=np.linspace(0, 1, 5))
    with pytest.raises(InputError, match="event would name both"):
        sys.sweep({"v": [0.0, 1.0]}, events=[Event(event)], progress=False)


def test_an_event_sweep_is_written_as_netcdf(tmp_path):
    xr = pytest.importorskip("xarray")
    from multibody.ensemble.files import save_netcdf

    ds = bouncing_ball(duration=1.0).sweep({"e": [0.5, 0.6]}, progress=False)
    with contextlib.ExitStack() as stack:
        with contextlib.suppress(ImportError):
            import dask

            # xarray locks files through the current Dask client, if any: another test
            # module's cluster, closed, may still be taken for it
            stack.enter_context(dask.config.set(scheduler="synchronous"))
        path = save_netcdf(ds, tmp_path / "sweep.nc")
        with xr.open_dataset(path, engine="scipy") as back:
            assert list(back["event_name"].values) == list(ds["event_name"].values)
            assert list(back["state"].values) == ["x", "z", "v_x", "v_z"]
            np.testing.assert_array_equal(back["event_time"].values,
                                          ds["event_time"].values)


def test_events_table_says_when_a_dataset_has_no_events():
    sys = mass_spring_damper()
    ds = sys.sweep({"k": [1.0]}, progress=False)
    with pytest.raises(InputError, match="no events"):
        events_table(ds)


def test_ctrl_c_keeps_the_finished_runs_of_an_impact_sweep(interrupt_sweep):
    from multibody.ensemble import hybrid_runs, local

    interrupt_sweep(hybrid_runs, local)           # one thread, and the threads' pool
    sys = bouncing_ball(duration=2.0)
    with pytest.warns(RuntimeWarning, match="the sweep was stopped"):
        ds = sys.sweep({"e": np.linspace(0.1, 0.9, 400)}, n_jobs=2, output="final")
    status = ds["status"].values
    done, not_run = np.sum(status == "ok"), np.sum(status == "not run (the sweep was stopped)")
    assert ds.attrs["interrupted"] == 1 and done > 0 and not_run > 0
    assert done + not_run == len(status)
    ran = set(np.unique(ds["event_run"].values))
    assert ran == set(np.flatnonzero(status == "ok"))       # no events of a run not made


def test_a_dask_cluster_gives_the_same_events(dask_client):
    sys = bouncing_ball(duration=2.0)
    parameters = {"e": np.linspace(0.2, 0.9, 6), "z": [0.5, 1.5]}
    local = sys.sweep(parameters, progress=False)
    remote = sys.sweep(parameters, client=dask_client, progress=False)
    assert local.equals(remote)
    assert local.attrs == remote.attrs
    # and a user's event with a reset, the System going to the workers by pickle
    free, ball = _free_ball(1.2)
    bounce = Event(ball.z, direction=-1, reset={ball.vz: -0.5 * ball.vz}, name="bounce")
    here = free.sweep({"g": [9.81, 4.0, 6.0]}, events=[bounce], progress=False)
    there = free.sweep({"g": [9.81, 4.0, 6.0]}, events=[bounce], progress=False,
                       client=dask_client)
    assert here.equals(there)


def test_the_contact_guides_sweep_example_runs_as_printed():
    import re
    from pathlib import Path

    guide = Path(__file__).resolve().parents[1] / "docs" / "guides" / "contact.md"
    blocks = [b for b in re.findall(r"^```python\n(.*?)^```", guide.read_text(), re.S | re.M)
              if "table = events_table(ds)" in b]
    assert len(blocks) == 1
    names: dict = {}
    exec(compile(blocks[0], str(guide), "exec"), names)
    assert names["table"].event.value_counts().to_dict() == {"impact": 10954, "rest": 733}
    first = names["table"][names["table"].event == "impact"].groupby("run").t.first()
    np.testing.assert_allclose(first.to_numpy(), np.sqrt(2 * names["ds"]["initial_z"] / G),
                               rtol=0, atol=1e-12)
