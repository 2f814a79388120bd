"""simulate(): trajectories, errors, open-loop departure and LQR closed loop on the periodic model."""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from flapjax.analysis.periodic import periodic_orbit
from flapjax.control.feedback import lqr_design
from flapjax.simulate import (
    IntegrationError,
    Trajectory,
    as_model,
    simulate,
    trim_state_vector,
)


class Oscillator(eqx.Module):
    """ẍ = −ω² x + u: a custom model with no vehicle."""

    omega: float = 2.0
    state_names: tuple = eqx.field(static=True, default=("x", "v"))

    def __call__(self, t, y, u):
        return jnp.stack([y[1], -self.omega**2 * y[0] + u[0]])


@pytest.mark.slow
def test_custom_model_exact_solution_and_progress():
    calls = []
    tr = simulate(Oscillator(), jnp.array([1.0, 0.0]), 3.0, u=jnp.zeros(1), control_dt=0.5,
                  saves_per_interval=5, rtol=1e-10, atol=1e-12,
                  progress=lambda done, total: calls.append((done, total)))
    assert isinstance(tr, Trajectory)
    assert tr.t.shape == (31,) and np.allclose(tr.t, np.linspace(0, 3, 31))
    np.testing.assert_allclose(tr["x"], np.cos(2 * tr.t), atol=1e-8)
    assert calls and calls[-1][0] == pytest.approx(3.0)


def test_a_chunked_flight_compiles_its_chunk_once():
    """The first chunk's carry is typed as the loop returns it (no weakly typed leaf), so the
    chunks after it reuse its compiled program."""
    import sys

    run_chunk = sys.modules["flapjax.simulate"]._run_chunk._cached
    n = run_chunk._cache_size()
    tr = simulate(Oscillator(omega=3.0), jnp.array([1.0, 0.0]), 2.0, u=jnp.zeros(1),
                  control_dt=0.25, saves_per_interval=2, chunk_time=0.5)
    assert tr.t[-1] == pytest.approx(2.0)
    assert run_chunk._cache_size() == n + 1


@pytest.mark.slow
def test_horizon_not_a_multiple_of_the_interval():
    tr = simulate(Oscillator(), jnp.array([1.0, 0.0]), 1.3, u=jnp.zeros(1), control_dt=0.5,
                  saves_per_interval=2, rtol=1e-10, atol=1e-12)
    assert tr.t[-1] == pytest.approx(1.3) and np.all(np.diff(tr.t) > 0)
    np.testing.assert_allclose(tr["x"], np.cos(2 * tr.t), atol=1e-8)


@pytest.mark.slow
def test_max_steps_raises_with_interval(hawkmoth):
    with pytest.raises(IntegrationError, match=r"t = 0 .*max_steps=3"):
        simulate(hawkmoth, None, 0.05, max_steps=3)


def test_nan_vector_field_raises():
    class Blowup(eqx.Module):
        def __call__(self, t, y, u):
            return jnp.where(t > 0.3, jnp.nan, 1.0) * y

    with pytest.raises(IntegrationError, match=r"t = 0.25 … 0.5 s: the solver reached max_steps"):
        simulate(Blowup(), jnp.ones(2), 1.0, u=jnp.zeros(1), control_dt=0.25)
    with pytest.raises(ValueError, match="x0 must be finite"):
        simulate(Blowup(), jnp.array([1.0, np.nan]), 1.0, u=jnp.zeros(1), control_dt=0.25)


def test_bad_initial_state_is_named(hawkmoth):
    """The shape is the model's state size (wing states included), checked before any solve."""
    from flapjax.vehicles.hawkmoth import passive_pitch_vehicle

    u = np.asarray(hawkmoth.controls.nominal)
    with pytest.raises(ValueError, match=r"x0 must have shape \(13,\), got shape \(5,\): the "
                                         r"state of hawkmoth is 13 rigid-body states"):
        simulate(hawkmoth, np.zeros(5), 0.1, u=u)
    with pytest.raises(ValueError, match=r"x0 must have shape \(13,\), got shape \(1, 13\)"):
        simulate(hawkmoth, np.zeros((1, 13)), 0.1, u=u)
    y0 = np.array(as_model(hawkmoth).hover_state())
    y0[4] = np.nan
    with pytest.raises(ValueError, match=r"x0 must be finite, got x0\[4\] \(qx\) = nan"):
        simulate(hawkmoth, y0, 0.1, u=u)
    passive = passive_pitch_vehicle()
    with pytest.raises(ValueError, match=r"x0 must have shape \(17,\), got shape \(13,\): .*13 "
                                         r"rigid-body states .* then 4 actuator states "
                                         r"\(wing_pitch_angle_left, "):
        simulate(passive, np.asarray(y0[:13]), 0.1)
    with pytest.raises(ValueError, match=r"x0 must have shape \(2,\), got shape \(3,\): one "
                                         r"entry per state of the model: x, v"):
        simulate(Oscillator(), jnp.zeros(3), 1.0, u=jnp.zeros(1), control_dt=0.5)


def test_bad_controls_rejected(hawkmoth):
    u = np.array(hawkmoth.controls.nominal)
    u[0] = 10.0
    with pytest.raises(ValueError, match="phi_amp"):
        simulate(hawkmoth, None, 0.05, u=u)


@pytest.mark.slow
def test_named_states_and_switches(hawkmoth):
    on = simulate(hawkmoth, None, 2 / 26.0, wing_inertia=True)
    off = simulate(hawkmoth, None, 2 / 26.0, wing_inertia=False)
    assert on.state_names[:4] == ("x", "y", "z", "qw")
    np.testing.assert_allclose(on["q"], on.omega_b[:, 1])
    np.testing.assert_allclose(np.linalg.norm(on.quat_wb, axis=1), 1.0, atol=1e-9)
    # the wings' inertia rocks the body differently
    assert np.max(np.abs(on.omega_b[:, 1] - off.omega_b[:, 1])) > 1.0
    assert on.euler_zyx.shape == (on.t.shape[0], 3)


@pytest.mark.slow
def test_open_loop_hover_from_trim_departs(hawkmoth, trim):
    """Hover at the averaged trim is unstable: the full periodic model leaves it."""
    y0 = trim_state_vector(as_model(hawkmoth), trim.attitude_wb)
    tr = simulate(hawkmoth, y0, 0.5, u=trim.u)
    drift = np.max(np.linalg.norm(tr.position_w, axis=1))
    pitch_dev = np.ptp(np.degrees(tr.euler_zyx[:, 1]))
    print(f"open loop from trim: {drift * 100:.1f} cm, pitch range {pitch_dev:.1f} deg in 0.5 s")
    assert drift > 0.02


@pytest.mark.slow
def test_lqr_holds_position_on_periodic_model(hawkmoth, trim):
    """Sampled LQR on the averaged model, flying the full periodic model with wing inertia."""
    orbit = periodic_orbit(hawkmoth, trim.u, wing_inertia=True)
    ctrl, _, mult = lqr_design(hawkmoth, trim, reference=orbit)
    assert np.all(np.abs(mult) < 1)
    y0 = jnp.asarray(orbit.y0).at[0].add(3e-3).at[2].add(-2e-3).at[7].add(0.02)
    tr = simulate(hawkmoth, y0, 2.0, controller=ctrl)
    err = np.max(np.linalg.norm(tr.position_w, axis=1))
    print(f"LQR, 2 s / 52 wingbeats: max position error {err * 1e3:.2f} mm, "
          f"final {np.linalg.norm(tr.final[:3]) * 1e3:.3f} mm")
    assert err < 0.01
    assert np.linalg.norm(tr.final[:3]) < 1e-3


@pytest.mark.slow
def test_too_few_steps_status_without_throw(hawkmoth):
    from flapjax import status as st

    tr = simulate(hawkmoth, None, 0.2, max_steps=3, throw=False)
    assert st.name(tr.status) == "max_steps_reached" and not tr.converged
    assert tr.t.shape == (1,) and np.all(np.isfinite(tr.y))
    ok = simulate(hawkmoth, None, 2 / 26.0)
    assert ok.converged and ok.to_dict()["status"] == "successful"


@pytest.mark.slow
def test_progress_advances_once_per_wingbeat_at_the_cli_chunking():
    """``flapjax simulate hawkmoth --duration 1`` reports after each of its 26 wingbeats."""
    from flapjax.cli.flight import progress_chunk

    class Decay(eqx.Module):
        def __call__(self, t, y, u):
            return -y

        def period(self, u):
            return jnp.asarray(1.0 / 26.0)

    calls = []
    simulate(Decay(), jnp.ones(2), 1.0, u=jnp.zeros(1), chunk_time=progress_chunk(1.0),
                     progress=lambda done, total: calls.append((done, total)))
    done = [d for d, _ in calls]
    assert len(calls) >= 10 and done == sorted(done)
    np.testing.assert_allclose(done[-1], 1.0)
