"""Periodic hover orbit, Floquet multipliers, averaged-model comparison, wing steady states."""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.analysis.periodic import (
    ShootingError,
    _minus,
    _plus,
    floquet,
    flow,
    flow_setup,
)
from flapjax.dynamics import flight_dynamics
from flapjax.vehicles.hawkmoth import passive_pitch_vehicle


@pytest.fixture(scope="module")
def comparison(hawkmoth, trim):
    return flapjax.compare_averaging(hawkmoth, trim)


@pytest.mark.slow
def test_orbit_closes_and_floquet_table(comparison):
    for orbit in (comparison.orbit_rigid, comparison.orbit_inertia):
        assert orbit.residual_norm <= 1e-10
        # three translations and yaw are neutral: four multipliers equal 1
        assert np.sum(np.abs(orbit.multipliers - 1.0) < 1e-8) == 4
    print("\nFloquet exponents beside the averaged model's eigenvalues (hawkmoth hover):")
    print(comparison.table())
    # hover is unstable in all three models
    assert comparison.eigenvalues.real.max() > 0
    assert comparison.exponents_rigid.real.max() > 0
    assert comparison.exponents_inertia.real.max() > 0


@pytest.mark.slow
def test_floquet_multipliers_match_finite_differences(hawkmoth, trim):
    """jacfwd monodromy (the default 256 Tsit5 steps per period) against central differences."""
    import diffrax

    orbit = flapjax.periodic_orbit(hawkmoth, trim.u, steps=256)
    dyn = flight_dynamics(hawkmoth, wing_inertia=True)
    setup = flow_setup(diffrax.Tsit5(), steps=256)
    y0, u = jnp.asarray(orbit.y0), jnp.asarray(orbit.u)

    @eqx.filter_jit
    def g(dyn, delta):
        y1, _ = flow(dyn, _plus(y0, delta), u, 0.0, orbit.period, setup)
        return _minus(y1, y0)

    scale = np.array([1e-2] * 3 + [1.0] * 3 + [1.0] * 3 + [26.0] * 3)
    h = 1e-5 * scale
    cols = []
    for j in range(12):
        e = np.zeros(12)
        e[j] = h[j]
        cols.append((np.asarray(g(dyn, jnp.asarray(e))) - np.asarray(g(dyn, jnp.asarray(-e))))
                    / (2 * h[j]))
    mono_fd = np.stack(cols, axis=1)
    # the monodromy itself, entrywise in scaled coordinates
    ms = orbit.monodromy * scale[None, :] / scale[:, None]
    fds = mono_fd * scale[None, :] / scale[:, None]
    print("max |M_jacfwd - M_fd| (scaled):", np.abs(ms - fds).max(), "of", np.abs(ms).max())
    assert np.abs(ms - fds).max() < 1e-6 * np.abs(ms).max()
    # multipliers away from the four neutral ones (a repeated eigenvalue is ill-conditioned)
    mu = orbit.multipliers
    keep = np.abs(mu - 1.0) > 1e-6
    from flapjax.analysis.periodic import match

    mu_fd, _ = floquet(mono_fd, orbit.period)
    mu_fd = match(mu[keep], mu_fd[np.argsort(np.abs(mu_fd - 1.0))[4:]])
    err = np.abs(mu[keep] - mu_fd) / np.abs(mu[keep])
    print("multipliers", mu, "max rel. error against finite differences", err.max())
    assert err.max() < 1e-6


@pytest.mark.slow
def test_shooting_failure_names_residual(hawkmoth):
    with pytest.raises(ShootingError, match=r"did not converge in 1 iterations.*‖x\(T\) − x\(0\)‖ = "):
        flapjax.periodic_orbit(hawkmoth, hawkmoth.controls.nominal, max_iter=1, steps=64,
                               wing_inertia=False)


@pytest.mark.slow
def test_shooting_max_steps_is_reported(hawkmoth):
    with pytest.raises(ShootingError, match="max_steps=10"):
        flapjax.periodic_orbit(hawkmoth, steps=None, max_steps=10, wing_inertia=False)


def test_bad_free_inputs(hawkmoth):
    with pytest.raises(ValueError, match="free must name 6 inputs"):
        flapjax.periodic_orbit(hawkmoth, free=("phi_amp",))


# --- passive pitch -----------------------------------------------------------------------------


@pytest.fixture(scope="module")
def passive():
    return passive_pitch_vehicle()


@pytest.mark.slow
def test_passive_pitch_steady_state(passive):
    import regression

    from flapjax.analysis.steady_state import states_at

    ss = flapjax.periodic_steady_state(passive)
    assert np.max(np.abs(np.asarray(ss.residual))) < 1e-10
    u = jnp.asarray(passive.controls.nominal)
    zs = np.asarray(eqx.filter_jit(lambda v, z: states_at(v, z, u, np.linspace(0, 1, 65)))(
        passive, ss.z0))
    alpha = np.degrees(zs[:, 0])
    print(f"passive pitch amplitude {alpha.max():.1f} / {alpha.min():.1f} deg")
    assert 30 < alpha.max() < 70 and -70 < alpha.min() < -30
    # the trajectory closes on the steady state, and both wings agree (symmetric inputs)
    np.testing.assert_allclose(zs[-1], np.asarray(ss.z0), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(zs[:, :2], zs[:, 2:], rtol=1e-12, atol=1e-12)
    # the same averages and states as the kinematics-family implementation it replaced
    regression.assert_matches(regression.passive_values(passive))


@pytest.mark.slow
def test_steady_state_derivative_by_implicit_function_theorem(passive):
    """dz₀/du through the implicit adjoint against central differences."""
    from conftest import central_jacobian

    u0 = np.asarray(passive.controls.nominal)
    j = [passive.controls.index(n) for n in ("phi_amp", "alpha0", "d_phi_amp")]

    def z0(x):
        u = jnp.asarray(u0).at[jnp.asarray(j)].set(x)
        return flapjax.periodic_steady_state(passive, u).flat

    f = eqx.filter_jit(z0)
    jac = np.asarray(jax.jacfwd(f)(jnp.asarray(u0[j])))
    fd = central_jacobian(lambda x: np.asarray(f(jnp.asarray(x))), u0[j], [1e-5] * 3)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


@pytest.mark.slow
def test_effectiveness_through_steady_state(passive):
    """control_effectiveness, unchanged, differentiates through periodic_steady_state."""
    n = 16
    eff = flapjax.control_effectiveness(passive, n_samples=n)
    u0 = np.asarray(passive.controls.nominal)
    from conftest import central_jacobian

    h = 1e-4 * passive.controls.scale()
    fd = central_jacobian(lambda u: np.asarray(flapjax.averaged_wrench(passive, u, n_samples=n)),
                          u0, h)
    m = np.asarray(eff.matrix)
    row = np.abs(m).max(axis=1, keepdims=True)
    err = np.abs(m - fd) / row
    print("max error / row scale:", err.max())
    assert err.max() < 1e-6


@pytest.mark.slow
def test_floquet_multipliers_unchanged(comparison):
    import regression

    regression.assert_matches(regression.floquet_values(comparison))


@pytest.mark.slow
def test_orbit_failure_status(hawkmoth):
    from flapjax import status as st

    o = flapjax.periodic_orbit(hawkmoth, hawkmoth.controls.nominal, max_iter=1, steps=64,
                               wing_inertia=False, throw=False)
    assert st.name(o.status) == "nonlinear_max_steps_reached" and not o.converged
    with pytest.raises(ShootingError, match=r"status nonlinear_max_steps_reached") as info:
        flapjax.periodic_orbit(hawkmoth, hawkmoth.controls.nominal, max_iter=1, steps=64,
                               wing_inertia=False)
    assert st.name(info.value.status) == "nonlinear_max_steps_reached"


@pytest.mark.slow
def test_failed_wing_steady_state_is_reported(passive):
    """A shooting solve that cannot close is reported, never passed silently into an average."""
    from flapjax import status as st

    ss = flapjax.periodic_steady_state(passive, newton_steps=1, throw=False)
    assert st.name(ss.status) == "nonlinear_max_steps_reached" and float(ss.residual_max) > 1e-6
    with pytest.raises(ShootingError, match=r"actuator steady state did not close .*max "
                       r"\|z\(T\) − z\(0\)\| = .* > tol"):
        flapjax.periodic_steady_state(passive, newton_steps=1)
    # a hinge with a negative spring has no periodic steady state: every average raises,
    # naming the actuator steady state and the residual
    hinge = passive.actuators[0]
    bad = eqx.tree_at(lambda v: v.actuators, passive,
                      (eqx.tree_at(lambda h: h.stiffness, hinge, -50.0 * hinge.stiffness),))
    with pytest.raises(Exception, match=r"actuator periodic steady state did not converge: "
                       r"residual"):
        flapjax.averaged_wrench(bad, n_samples=16)
    assert st.name(flapjax.periodic_steady_state(passive).status) == "successful"


def test_match_keeps_conjugate_pairs_and_names_a_mode_the_average_lacks():
    from flapjax.analysis.floquet import match, modes_the_average_lacks

    avg = np.array([4.4 + 13.4j, 4.4 - 13.4j, 0, 0, -0.46 + 4.48j, -0.46 - 4.48j, -3.10, -20.7])
    flo = np.array([4.6 - 12.8j, 11.9, -9.1 + 10.8j, 4.6 + 12.8j, 1e-15, -3.18, 0, -9.1 - 10.8j])
    m = match(avg, flo)
    np.testing.assert_allclose(m, [4.6 + 12.8j, 4.6 - 12.8j, 0, 0, -9.1 + 10.8j, -9.1 - 10.8j,
                                   -3.18, 11.9], atol=1e-12)
    rel = np.abs(m - avg) / np.maximum(np.abs(avg), 1e-6)
    notes = modes_the_average_lacks(avg, m, rel, 1e-6)
    assert any("+11.9 1/s (real, unstable) that the average lacks" in n and "-20.7" in n
               for n in notes), notes
    assert not any("+4.6" in n for n in notes)
