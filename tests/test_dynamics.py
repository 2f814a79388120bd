"""Rigid body, wing mass properties and the coupled body + wings equations."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.analysis.averaging import cycle_average
from flapjax.dynamics import flight_dynamics, wings
from flapjax.dynamics import rigid_body as rb
from flapjax.simulate import simulate


def _asym_controls(v):
    c = v.controls
    u = c.nominal.at[c.index("d_phi_amp")].set(0.2).at[c.index("theta_amp")].set(0.2)
    return u.at[c.index("d_alpha0")].set(0.1)


def test_wing_plate_properties(hawkmoth):
    wm = wings.wing_mass_properties(hawkmoth.wing, hawkmoth.wing_mass)
    w = hawkmoth.wing
    # span-wise CoM is the area centroid; chordwise at the half chord behind the pitch axis
    assert np.isclose(wm.com_g[1], w.moment(1, 1) / w.area, rtol=1e-12)
    assert np.isclose(wm.com_g[0], (w.pitch_axis - 0.5) * w.moment(0, 2) / w.area, rtol=1e-12)
    assert wm.com_g[2] == 0.0
    J = np.asarray(wm.inertia_g)
    assert np.allclose(J, J.T) and np.all(np.linalg.eigvalsh(J) > 0)
    # thin plate: perpendicular-axis theorem J_zz = J_xx + J_yy
    assert np.isclose(J[2, 2], J[0, 0] + J[1, 1], rtol=1e-12)


def test_body_only_mass_properties(hawkmoth):
    m_b, s_b, i_b = wings.body_only(hawkmoth)
    assert np.isclose(m_b, hawkmoth.mass - 2 * 48.33e-6)
    assert np.all(np.linalg.eigvalsh(np.asarray(i_b)) > 0)
    # lumping the wings back at the hinges restores the preset's CoM (the origin)
    h1, h2 = wings.hinges(hawkmoth.surface)
    assert np.allclose(s_b + hawkmoth.wing_mass * (h1 + h2), 0.0, atol=1e-18)


def test_aero_assembly_matches_core_wrench(hawkmoth):
    dyn = flight_dynamics(hawkmoth)
    u = _asym_controls(hawkmoth)
    y = dyn.hover_state().at[7:13].set(jnp.array([0.3, -0.1, 0.2, 1.0, -2.0, 0.5]))
    for t in (0.0, 0.0071, 0.023):
        mine = dyn.aero_wrench(t, y, u, dyn.motions(t, y, u))
        core = flapjax.wrench(hawkmoth, t, u, y[7:10], y[10:13])
        np.testing.assert_allclose(mine, core, rtol=1e-13, atol=1e-16)


def test_massless_wings_reduce_to_rigid_body(hawkmoth):
    light = hawkmoth.replace(wing_mass=jnp.asarray(0.0))
    u = _asym_controls(light)
    on, off = flight_dynamics(light, wing_inertia=True), flight_dynamics(light, wing_inertia=False)
    y = on.hover_state().at[7:13].set(jnp.array([0.3, -0.1, 0.2, 1.0, -2.0, 0.5]))
    np.testing.assert_allclose(on(0.01, y, u), off(0.01, y, u), rtol=1e-12, atol=1e-12)


def test_rigid_body_matches_euler_equations(hawkmoth):
    """Wings lumped, no forces: m v̇ = −m ω × v, J ω̇ = −ω × J ω."""
    dyn = flight_dynamics(hawkmoth, wing_inertia=False, aerodynamics=False, gravity=False)
    v, w = jnp.array([0.3, -0.1, 0.2]), jnp.array([1.0, -2.0, 0.5])
    y = dyn.hover_state().at[7:10].set(v).at[10:13].set(w)
    dy = dyn(0.0, y, hawkmoth.controls.nominal)
    J = hawkmoth.inertia_b
    np.testing.assert_allclose(dy[7:10], -jnp.cross(w, v), rtol=1e-12)
    np.testing.assert_allclose(dy[10:13], -jnp.linalg.solve(J, jnp.cross(w, J @ w)), rtol=1e-10)
    q = y[rb.QUAT]
    np.testing.assert_allclose(dy[3:7], 0.5 * flapjax.frames.quat_mul(q, jnp.r_[0.0, w]),
                               atol=1e-15)


def test_chart_round_trip():
    key = jax.random.PRNGKey(0)
    y = rb.rigid_state(jnp.array([1.0, 2, 3]), rb.quat_exp(jnp.array([0.3, -0.2, 0.1])),
                       jnp.array([0.1, 0.2, 0.3]), jnp.array([-1.0, 0.5, 2.0]))
    d = 0.1 * jax.random.normal(key, (12,))
    np.testing.assert_allclose(rb.boxminus(rb.boxplus(y, d), y), d, atol=1e-14)
    np.testing.assert_allclose(rb.boxminus(y, y), 0.0, atol=1e-15)


@pytest.mark.slow
def test_tethered_inertial_wrench_averages_to_zero(hawkmoth):
    u = _asym_controls(hawkmoth)
    period = 1.0 / 26.0
    inst = jax.vmap(lambda t: wings.inertial_wrench(hawkmoth, t, u))(
        jnp.linspace(0.0, period, 33))
    scale = np.max(np.abs(np.asarray(inst)), axis=0)
    assert scale[0] > 1e-3 and scale[2] > 1e-3  # tens of mN peak, a large share of the weight
    mean = cycle_average(lambda t: wings.inertial_wrench(hawkmoth, t, u), period, 128)
    print("peak |inertial wrench|:", scale, "cycle average:", np.asarray(mean))
    assert np.all(np.abs(np.asarray(mean)) <= 1e-12 * np.max(scale))


@pytest.mark.slow
def test_tethered_inertial_wrench_integrates_to_zero(hawkmoth):
    """The same by the ODE solver: ∫₀ᵀ of the inertial wrench, to solver tolerance."""
    u = _asym_controls(hawkmoth)
    period = 1.0 / 26.0
    term = diffrax.ODETerm(lambda t, y, a: wings.inertial_wrench(hawkmoth, t, u))
    sol = diffrax.diffeqsolve(
        term, diffrax.Dopri8(), 0.0, period, None, jnp.zeros(6),
        stepsize_controller=diffrax.PIDController(rtol=1e-11, atol=1e-16), max_steps=10000)
    mean = np.asarray(sol.ys[-1]) / period
    peak = np.max(np.abs(np.asarray(jax.vmap(lambda t: wings.inertial_wrench(hawkmoth, t, u))(
        jnp.linspace(0.0, period, 33)))))
    assert np.all(np.abs(mean) < 1e-9 * peak)


@pytest.mark.slow
def test_momentum_conserved_100_wingbeats(hawkmoth):
    """No aerodynamics, no gravity: total P and H of body + wings conserved to 1e-9."""
    u = _asym_controls(hawkmoth)
    dyn = flight_dynamics(hawkmoth, aerodynamics=False, gravity=False)
    y0 = dyn.hover_state().at[7].set(0.3).at[9].set(-0.1).at[10].set(2.0).at[12].set(-1.0)
    tr = simulate(dyn, y0, 100 / 26.0, u=u, solver=diffrax.Dopri8(), rtol=1e-12, atol=1e-14,
                  saves_per_interval=1, max_steps=20000, chunk_time=50 / 26.0)
    p, h = jax.vmap(lambda t, y: dyn.momentum_world(t, y, u))(jnp.asarray(tr.t),
                                                            jnp.asarray(tr.y))
    p, h = np.asarray(p), np.asarray(h)
    dp = np.max(np.linalg.norm(p - p[0], axis=1)) / np.linalg.norm(p[0])
    dh = np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0])
    print(f"100 wingbeats: max relative change of P {dp:.2e}, of H {dh:.2e}")
    assert dp < 1e-9 and dh < 1e-9
    # the body itself does rock: the wings exchange momentum with it
    assert np.ptp(tr.omega_b[:, 1]) > 1.0


@pytest.mark.slow
@pytest.mark.parametrize("wing_inertia", [False, True])
def test_vector_field_is_finite_and_differentiable(hawkmoth, wing_inertia):
    dyn = flight_dynamics(hawkmoth, wing_inertia=wing_inertia)
    y = dyn.hover_state()
    jac = jax.jacfwd(lambda y: dyn(0.01, y, hawkmoth.controls.nominal))(y)
    assert np.all(np.isfinite(np.asarray(jac)))
