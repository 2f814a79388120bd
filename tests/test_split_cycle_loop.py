"""The split-cycle MAV's closed loop: allocation, the wingbeat hold, tracking and supply limits.

Short horizons (the full 20 s runs are in the benchmark and the report).
"""

import jax.numpy as jnp
import numpy as np
import pytest

from flapjax.analysis.effectiveness import WRENCH_NAMES, control_effectiveness
from flapjax.control.pd import AxisGains, allocation
from flapjax.vehicles.split_cycle_mav import closed_loop as cl
from flapjax.vehicles.split_cycle_mav import loop
from flapjax.vehicles.split_cycle_mav.manoeuvre import AXES, controller, min_jerk, reference
from flapjax.vehicles.split_cycle_mav.preset import vehicle

STEPS = 16  # per wingbeat, enough for these short runs (the default is 32)
CHUNK = 8  # one compiled chunk shared by the runs of a model


@pytest.fixture(scope="module")
def simple():
    v = vehicle("simple")
    eff = np.asarray(control_effectiveness(v, n_samples=64).matrix)
    return v, eff, controller(v, eff)


@pytest.fixture(scope="module")
def simple_model(simple):
    v, _, ctrl = simple
    return loop.closed_loop_model(v, ctrl, body_airflow=False)


def test_allocation_inverts_the_controlled_rows(simple):
    _, eff, ctrl = simple
    rows = [WRENCH_NAMES.index(a) for a in AXES]
    np.testing.assert_allclose(eff[rows] @ np.asarray(ctrl.allocation), np.eye(5), atol=1e-12)
    # least norm: the allocation lies in the row space of the controlled rows
    alloc = np.asarray(ctrl.allocation)
    proj = np.linalg.pinv(eff[rows]) @ eff[rows]
    np.testing.assert_allclose(proj @ alloc, alloc, atol=1e-9 * np.abs(alloc).max())
    with pytest.raises(ValueError, match="Fy"):
        allocation(eff, range(6), WRENCH_NAMES)  # no input makes a side force


def test_axis_gains_are_checked():
    with pytest.raises(ValueError, match="positive"):
        AxisGains(jnp.array([10.0, -1.0]), jnp.array([0.5, 1.0]))


def test_reference_is_minimum_jerk_and_ends_at_the_published_point():
    t = jnp.linspace(0.0, 2.0, 2001)
    s, ds, dds = min_jerk(t, 0.5, 1.5)
    np.testing.assert_allclose(np.gradient(np.asarray(s), np.asarray(t)), ds, atol=2e-5)
    np.testing.assert_allclose(np.gradient(np.asarray(ds), np.asarray(t)), dds, atol=2e-2)
    (p, v, _), (yaw, _, _) = reference(20.0)
    np.testing.assert_allclose(p, [1.0, -1.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    assert float(yaw) == pytest.approx(-np.pi / 2)


def test_wingbeat_mean_nulls_the_wingbeat_harmonics():
    t = np.linspace(0.0, 1.0, 9)
    y = np.zeros((9, 13))
    y[:, 3] = 1.0
    y[:, 0] = 0.3 + np.cos(2 * np.pi * t) + 0.5 * np.sin(6 * np.pi * t)
    mean = np.asarray(cl.wingbeat_mean(jnp.asarray(y[0]), jnp.asarray(y[1:])))
    assert mean[0] == pytest.approx(0.3, abs=1e-14)


def test_controls_are_held_once_per_wingbeat(simple_model):
    m = simple_model
    run = cl.fly(m, 6 * m.period, steps=STEPS, chunk=CHUNK)
    u, t_s, states = run["u"][0], run["t_state"][0], run["state"][0]
    assert u.shape == (6, 6)
    # the command of wingbeat k is the controller's output on the one sample it sees:
    # the mean state of wingbeat k − 1, timed at its middle
    np.testing.assert_allclose(t_s[1:], (np.arange(5) + 0.5) * m.period, rtol=1e-12)
    for k in range(6):
        np.testing.assert_allclose(np.asarray(m.controller(t_s[k], jnp.asarray(states[k]))[0]),
                                   u[k], rtol=1e-12, atol=1e-15)
    # within the wingbeat the wing's parameters go from the last command to the held one
    y = m.initial_state()
    args = (jnp.asarray(u[3]), jnp.asarray(u[2]), 3 * m.period, jnp.inf)
    p_new, p_old = (np.asarray(m.vehicle.controls.wing_params(jnp.asarray(x))[0]) for x in (u[3], u[2]))
    start = np.asarray(m.params_at(3 * m.period, args, 0)[0])
    end = np.asarray(m.params_at(4 * m.period, args, 0)[0])
    np.testing.assert_allclose(start, p_old, atol=1e-12)
    np.testing.assert_allclose(end, p_new, atol=1e-12)
    assert np.asarray(m.field(3.5 * m.period, y, args)).shape == y.shape


def test_simple_model_tracks_and_converges(simple_model):
    m = simple_model
    y0 = m.initial_state().at[0].set(-0.004)  # 4 mm behind the reference
    run = cl.fly(m, 40 * m.period, y0=y0, steps=STEPS, chunk=CHUNK)
    st, t = run["state"][0], run["t_state"][0]
    (p_ref, _, _), _ = reference(t)
    x_err = np.abs(st[:, 0] - np.asarray(p_ref)[:, 0])
    assert x_err[0] == pytest.approx(0.004)
    # the forward loop (10 rad/s, ζ = 0.5) has taken most of it out after 0.85 s
    assert np.mean(x_err[-10:]) < 0.4 * x_err[0]
    err = np.linalg.norm(st[:, :3] - np.asarray(p_ref), axis=1)
    assert np.all(err < 0.03)
    assert cl.measures(run)["max_attitude_error_rad"] < np.radians(8.0)  # near level
    assert cl.measures(run)["clipped_fraction"] == 0.0


def test_supply_limits_order_the_tracking(simple):
    v, _, ctrl = simple
    m = loop.closed_loop_model(v, ctrl, motor=True, body_airflow=False)
    # the inner loop (150 Hz) needs the default 32 steps per wingbeat
    study = cl.saturation_study((5.0, 7.0, 12.0, None), duration=32 * m.period, model=m,
                                chunk=CHUNK)
    low, mid, high, free = (study[k] for k in (5.0, 7.0, 12.0, None))
    assert free["saturated_fraction"] == 0.0
    # 5 V is below the hover back-EMF: at the limit nearly always, and the vehicle falls
    assert low["saturated_fraction"] > 0.9
    assert low["max_error_m"] > 10 * free["max_error_m"]
    # 7 V saturates over much of the stroke and loses the hover
    assert mid["saturated_fraction"] > 0.3
    assert mid["max_error_m"] > 5 * free["max_error_m"]
    # 12 V hardly reaches its limit and tracks as the unlimited drive does
    assert high["saturated_fraction"] < 0.05
    assert abs(high["max_error_m"] - free["max_error_m"]) < 0.2 * free["max_error_m"] + 1e-3


def test_bad_voltages_are_rejected(simple_model):
    for bad in (0.0, -5.0, float("nan")):
        with pytest.raises(ValueError, match="voltage"):
            cl.saturation_study((bad,), model=simple_model)
    with pytest.raises(ValueError, match="unknown case"):
        cl.model_for("rigid")


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "split_cycle_mav", "--manoeuvre", "--voltage", "0"],
     "--voltage must be a positive supply limit"),
    (["simulate", "split_cycle_mav", "--manoeuvre", "--voltage", "-7"],
     "--voltage must be a positive supply limit"),
    (["simulate", "split_cycle_mav", "--voltage", "7"], "add --manoeuvre"),
    (["simulate", "hawkmoth", "--manoeuvre"], "hawkmoth simulates hover"),
])
def test_bad_manoeuvre_options_are_one_line_errors(capsys, argv, needle):
    from flapjax.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1, err
