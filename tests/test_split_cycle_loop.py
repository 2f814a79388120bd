"""The split-cycle MAV's closed loop: allocation, the wingbeat hold, tracking and supply limits.

Short horizons (the full 20 s runs are in the benchmark and the report).
"""

import jax.numpy as jnp
import numpy as np
import pytest

from flapjax.analysis.effectiveness import WRENCH_NAMES, control_effectiveness
from flapjax.control.base import Blend, Held
from flapjax.control.pd import AxisGains, allocation
from flapjax.vehicles.split_cycle_mav import closed_loop as cl
from flapjax.vehicles.split_cycle_mav import loop
from flapjax.vehicles.split_cycle_mav.manoeuvre import AXES, Manoeuvre, controller, min_jerk, reference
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_controls_are_held_once_per_wingbeat(simple_model):
    m = simple_model
    run = cl.fly(m, 6 * m.period, steps=STEPS, chunk=CHUNK)
    u, t_s, states = run["u"][0], run["t_state"][0], run["state"][0]
    assert u.shape == (6, 6)
    # the command of wingbeat k is the controller's output on the one sample it sees:
    # the mean state of wingbeat k − 1, timed at its middle
    np.testing.assert_allclose(t_s[1:], (np.arange(5) + 0.5) * m.period, rtol=1e-12)
    for k in range(6):
        u_k = m.controller(t_s[k], jnp.asarray(states[k]), Manoeuvre(), None)[0]
        np.testing.assert_allclose(np.asarray(u_k), u[k], rtol=1e-12, atol=1e-15)
    # within the wingbeat the wing's parameters go from the last command to the held one,
    # their rates zero at both ends
    y = m.initial_state()
    path = Blend(jnp.asarray(u[2]), jnp.asarray(u[3]), jnp.asarray(3 * m.period), jnp.asarray(m.period))
    p_new, p_old = (np.asarray(m.vehicle.controls.wing_params(jnp.asarray(x))[0]) for x in (u[3], u[2]))
    start = [np.asarray(x) for x in m.params_at(3 * m.period, path, 0)]
    end = [np.asarray(x) for x in m.params_at(4 * m.period, path, 0)]
    np.testing.assert_allclose(start[0], p_old, atol=1e-12)
    np.testing.assert_allclose(end[0], p_new, atol=1e-12)
    np.testing.assert_allclose(start[1], 0.0, atol=1e-9)
    np.testing.assert_allclose(end[1], 0.0, atol=1e-9)
    assert np.asarray(m(3.5 * m.period, y, path)).shape == y.shape
    assert run["status"] == ["successful"] and np.isinf(run["t_fail"][0])


@pytest.mark.slow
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


@pytest.mark.slow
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


def test_bad_voltages_are_rejected():
    for bad in (0.0, -5.0, float("nan")):  # refused before any model is built
        with pytest.raises(ValueError, match="voltage"):
            cl.saturation_study((bad,))
    with pytest.raises(ValueError, match="unknown case"):
        cl.model_for("rigid")


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "split_cycle_mav", "--manoeuvre", "--voltage", "0"],
     "--voltage must be a positive supply limit"),
    (["simulate", "split_cycle_mav", "--manoeuvre", "--voltage", "-7"],
     "--voltage must be a positive supply limit"),
    (["simulate", "split_cycle_mav", "--voltage", "7"], "add --manoeuvre"),
    (["simulate", "hawkmoth", "--manoeuvre"], "hawkmoth does not take it"),
])
def test_bad_manoeuvre_options_are_one_line_errors(capsys, argv, needle):
    from flapjax.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1, err


def test_allocation_is_least_norm_in_range_scaled_inputs():
    """``S (B_c S)⁺``: delivers the demand, and is the pseudo-inverse in scaled inputs."""
    rng = np.random.default_rng(4)
    b = rng.normal(size=(6, 6)) * np.array([1e-4, 1e-4, 1e-3, 1e-5, 1e-5, 1e-5])[:, None]
    scale = np.array([90.0, 90.0, 0.175, 90.0, 90.0, 0.175])
    rows = [0, 2, 3, 4, 5]
    a = allocation(b, rows, scale=scale)
    np.testing.assert_allclose(b[rows] @ a, np.eye(5), atol=1e-8)
    np.testing.assert_allclose(a, scale[:, None] * np.linalg.pinv(b[rows] * scale), rtol=1e-9)
    assert not np.allclose(a, allocation(b, rows), rtol=1e-3)  # SI least norm differs
    with pytest.raises(ValueError, match="scales"):
        allocation(b, rows, scale=-scale)


def _momentum_drift(steps, u):
    """Largest change of the world momentum (linear, angular) over two wingbeats of the simple
    model with 0.1 g wings, no air and no gravity, ``u`` held, relative to its scale."""
    import dataclasses

    import diffrax
    import jax

    from flapjax.dynamics.stepping import held_steps

    v = vehicle("simple", wing_mass=cl.WING_MASS)
    m = loop.closed_loop_model(v, controller(v), body_airflow=False)
    m = dataclasses.replace(m, dyn=dataclasses.replace(m.dyn, aerodynamics=False, gravity=False))
    args = Held(u)
    n = 32
    ys = held_steps(m, m.initial_state(), args, 0.0, 2 * m.period, 2 * steps, n, diffrax.Tsit5())

    def momentum(t, y):
        jets = jnp.concatenate([m.wing(t, y, args, s)[0] for s in (0, 1)])
        return jnp.concatenate(m.dyn.momentum_world(0.0, y[:m.n_flight], jets))

    h = np.asarray(jax.vmap(momentum)(2 * m.period * jnp.arange(1, n + 1) / n, ys))
    return float(np.max(np.ptp(h, axis=0)) / np.max(np.abs(h)))


@pytest.mark.slow
def test_flapping_wings_with_mass_conserve_momentum_in_free_space():
    """No air, no gravity: the world momentum of body + 0.1 g wings is constant.  With the
    split (δ ≠ 0) the stroke acceleration jumps at each join, so fixed steps conserve it
    to first order in the step; a pitch rate that jumped there (a flip written in the
    reference phase) would be an impulse the body never feels and would not converge.

    Measured (drift / scale over two wingbeats) at 32, 64, 128, 256 steps per wingbeat:
    δ = 0: 0.10, 5e-4, 2.7e-6, 5e-8; δ = 0.07 ω₀, η = 0.05: 0.17, 0.088, 0.052, 0.012.
    """
    w0 = float(vehicle("simple").controls.b_left[1])
    assert _momentum_drift(128, jnp.zeros(6)) < 1e-5
    split = jnp.array([0.0, 0.07 * w0, 0.05, 0.0, 0.07 * w0, 0.05])
    assert _momentum_drift(128, split) < _momentum_drift(32, split) / 2.5


@pytest.mark.slow
def test_hover_starts_on_the_periodic_motion(simple_model):
    """The start whose first wingbeat averages to rest: the body moves at the reversal."""
    import diffrax

    from flapjax.dynamics.stepping import held_steps

    y0 = cl.periodic_start(simple_model, steps=STEPS)
    rest = simple_model.initial_state()
    assert np.max(np.abs(np.asarray(y0 - rest)[7:13])) > 1e-3
    u = simple_model.controller.u_trim
    ys = held_steps(simple_model, y0, Held(u), 0.0, simple_model.period, STEPS, cl.SAVES,
                    diffrax.Tsit5())
    mean = cl.wingbeat_mean(y0, ys)
    np.testing.assert_allclose(np.asarray(mean), np.asarray(rest[:13]), atol=1e-9)


@pytest.mark.slow
def test_hover_multipliers_of_the_simple_loop_are_inside_the_unit_circle(simple_model):
    """The wingbeat map at hover: the lateral position is neutral (no input moves it), every
    other multiplier lies inside the unit circle (measured: the largest 0.9986)."""
    lam = cl.hover_multipliers(simple_model, settle=8, steps=STEPS)
    assert np.sum(np.abs(np.abs(lam) - 1.0) < 1e-6) == 2
    assert np.abs(lam[2]) < 1.0
    with pytest.raises(ValueError, match="within the hover"):
        cl.hover_multipliers(simple_model, settle=100)


@pytest.mark.slow
def test_the_enhanced_case_flies_unsteady_strips_from_its_quasi_steady_twins_start():
    """The "enhanced" case: the controller of the quasi-steady design model, two wake states
    per strip and wing, the run started on the quasi-steady twin's periodic motion with the
    wake at rest; its mean lift at the design trim is the tethered unsteady average's."""
    import flapjax

    enhanced, twin = cl.model_for("enhanced"), cl.model_for("wing_inertia")
    n_strips = len(enhanced.vehicle.surfaces[0].planform.r)
    assert len(enhanced.state_names) == len(twin.state_names) + 2 * 2 * n_strips
    np.testing.assert_array_equal(np.asarray(enhanced.controller.allocation),
                                  np.asarray(twin.controller.allocation))
    y0, y_twin = np.asarray(cl.start_state(enhanced)), np.asarray(cl.periodic_start(twin))
    n = twin.n_flight
    np.testing.assert_allclose(y0[:n], y_twin[:n], rtol=0, atol=1e-14)
    assert np.all(y0[n:enhanced.n_flight] == 0.0)
    np.testing.assert_allclose(y0[enhanced.n_flight:], y_twin[n:], rtol=0, atol=0)
    ratio = (flapjax.averaged_wrench(vehicle("simple", unsteady=True))[2]
             / flapjax.averaged_wrench(vehicle("simple"))[2])
    assert 0.8 < float(ratio) < 0.87  # measured 0.834: the lag of the fitted lift
