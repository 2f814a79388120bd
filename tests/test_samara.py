"""Samara revolving-wing drone: BEMT, hover trim, passive stability, figures of merit, control."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.aero.wrench import wrench
from flapjax.dynamics.rigid_body import rigid_state
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.kinematics.revolving import RevolvingKinematics
from flapjax.vehicles import samara
from flapjax.vehicles.samara import dynamics as dyn
from flapjax.vehicles.samara import spinning


@pytest.fixture(scope="module")
def samara_v():
    return flapjax.vehicle("samara")


@pytest.fixture(scope="module")
def samara8():
    """Fewer strips where only the consistency of derivatives is checked."""
    return samara.vehicle(n_strips=8)


@pytest.fixture(scope="module")
def prm():
    return samara.flight_parameters()


@pytest.fixture(scope="module")
def step_run(prm):
    """Full spinning model (component inertia): hover at 1 m, 0.2 m step in x at t = 1 s."""
    return samara.lateral_step(prm, altitude=1.0, step=(0.2, 0.0), t_step=1.0, t_final=18.0)


def test_revolving_kinematics_rates():
    k = RevolvingKinematics()
    p = jnp.array([0.3, 4.0])
    a, da, dda = jax.jit(k.angle_rates)(jnp.array([0.1, 0.7]), p)
    np.testing.assert_allclose(a[0], 2 * np.pi * np.array([0.1, 0.7]))
    np.testing.assert_allclose(da[0], 2 * np.pi * 4.0)
    np.testing.assert_allclose(a[2], 0.3 - np.pi / 2)
    np.testing.assert_allclose(dda, 0.0, atol=1e-12)
    m = jax.jit(k.motion)(jnp.asarray(0.0), p)
    # spin about -z_s: the wing's angular velocity in S
    np.testing.assert_allclose(m.R_sg @ m.omega_g, [0, 0, -2 * np.pi * 4.0], atol=1e-12)


@pytest.mark.slow
def test_rotor_coefficients_beside_published(samara_v):
    ct_i, cq_i = samara.rotor_coefficients(inflow=True)
    ct_0, cq_0 = samara.rotor_coefficients(inflow=False)
    pub_t, pub_q = samara.PUBLISHED["C_T"], samara.PUBLISHED["C_Q"]
    print(f"C_T/C_T,pub: inflow {ct_i / pub_t:.4f}, no inflow {ct_0 / pub_t:.4f}; "
          f"C_Q/C_Q,pub: inflow {cq_i / pub_q:.4f}, no inflow {cq_0 / pub_q:.4f}")
    assert 0.8 < ct_i / pub_t < 1.2 and 0.7 < cq_i / pub_q < 1.3
    assert ct_0 > 1.3 * ct_i  # inflow lowers the angle of attack
    # quasi-steady: independent of the spin rate
    np.testing.assert_allclose(samara.rotor_coefficients(True, samara_v, spin_rate=40.0),
                               (ct_i, cq_i), rtol=1e-10)


@pytest.mark.slow
def test_inflow_solves_momentum_balance(samara8):
    v = samara8
    v_i = np.asarray(samara.induced_velocity(v, 25.0))
    assert np.all(v_i > 0)
    from flapjax.analysis.averaging import wing_motions

    u = samara.hover_controls(v, 25.0)
    m = jax.tree.map(lambda x: x[..., 0], wing_motions(v.surface, v.controls.wing_params(u)[0],
                                                     np.zeros(1)))
    inflow = v.aero.inflow
    spin, axial, z_g, t_g = inflow.rotor_state(m.R_sg, m.omega_g, jnp.zeros(3))
    w = v.wing
    res = jax.jit(jax.vmap(lambda vi, r, c: inflow.residual(vi, v.aero, z_g, axial, r, c,
                                                            r * spin * t_g[0],
                                                            r * spin * t_g[2])))(
        jnp.asarray(v_i), w.r, w.chord)
    scale = 4 * np.pi * np.asarray(w.r) * v_i**2
    assert np.max(np.abs(np.asarray(res)) / scale) < 1e-9


def _with_pitch(v, pitch):
    c = v.controls
    return v.replace(controls=type(c)(
        names=c.names, units=c.units, nominal=c.nominal, ranges=c.ranges, limits=c.limits,
        A_left=c.A_left, b_left=c.b_left.at[0].set(pitch), A_right=c.A_right,
        b_right=c.b_right.at[0].set(pitch)))


@pytest.mark.slow
def test_inflow_gradient_matches_finite_differences(samara8):
    c_t = lambda pitch: samara.rotor_wrench(_with_pitch(samara8, pitch), 20.0,
                                            n_samples=2)[2] / 400.0
    value_and_grad = jax.jit(jax.vmap(jax.value_and_grad(c_t)))  # one compile for all three
    p0, h = 19.5 * np.pi / 180, 1e-5
    values, grads = value_and_grad(jnp.array([p0, p0 + h, p0 - h]))
    fd = (values[1] - values[2]) / (2 * h)
    assert np.isfinite(grads[0])
    np.testing.assert_allclose(grads[0], fd, rtol=1e-6)


def test_rotor_pairing_cancels_in_plane_force(samara_v):
    u = samara.hover_controls(samara_v, 25.0, 0.05)
    ws = np.asarray(jax.jit(jax.vmap(lambda t: wrench(samara_v, t, u)))(
        jnp.array([0.0, 0.013, 0.07])))
    np.testing.assert_allclose(ws[:, [0, 1, 3, 4]], 0.0, atol=1e-15)


@pytest.mark.slow
def test_hover_trim_matches_closed_form(samara8):
    v = samara8
    res = flapjax.hover_trim(v, n_samples=4)
    ct, cq = samara.rotor_coefficients(True, v)
    om, tp = samara.closed_form_hover(float(v.mass), ct, cq, float(v.thrusters.r_m))
    om_pub, tp_pub = samara.closed_form_hover(float(v.mass), samara.PUBLISHED["C_T"],
                                              samara.PUBLISHED["C_Q"], 0.25)
    print(f"hover: trim {float(res.value('spin_rate')):.6f} rad/s, "
          f"{float(res.value('thrust')) * 1e3:.4f} mN; closed form (BEMT) {om:.6f} rad/s "
          f"{tp * 1e3:.4f} mN; closed form (published C_T, C_Q) {om_pub:.4f} rad/s "
          f"{tp_pub * 1e3:.4f} mN")
    assert abs(float(res.value("spin_rate")) / om - 1) < 1e-9
    assert abs(float(res.value("thrust")) / tp - 1) < 1e-9


@pytest.mark.slow
def test_derivatives_match_finite_differences(samara_v):
    # same vehicle and samples as flight_parameters(): the jitted derivatives are reused
    d = samara.rotor_derivatives(samara_v, 25.0)
    h = 1e-4
    steps = np.concatenate([np.eye(6), -np.eye(6)]) * h
    # the revolution average of the wrench is exact to 1e-16 with 4 samples already
    f = jax.jit(jax.vmap(lambda x: samara.rotor_wrench(samara_v, 25.0, x[:3], x[3:], n_samples=4)))
    w = np.asarray(f(jnp.asarray(steps)))
    fd = (w[:6] - w[6:]).T / (2 * h)
    np.testing.assert_allclose(np.asarray(d.jacobian), fd, atol=1e-9)
    assert d.b > 0 and d.c > 0 and d.kappa > 0
    np.testing.assert_allclose(d.l_cp, samara_v.hinge_b[2], rtol=1e-6)


def test_closed_form_criterion_agrees_with_eigenvalues():
    n = 10_000
    rng = np.random.default_rng(0)
    logu = lambda lo, hi: 10 ** rng.uniform(np.log10(lo), np.log10(hi), n)
    p = dict(I_d=logu(5e-5, 2e-3), I_z=logu(1e-4, 4e-3), Omega=-logu(5, 80),
             c=logu(1e-4, 3e-2), b=logu(3e-3, 1e-1), m=logu(0.01, 0.1),
             l_cp=rng.uniform(-0.03, 0.05, n), kappa=rng.uniform(-2e-3, 3e-3, n))
    p = {k: jnp.asarray(v) for k, v in p.items()}
    eig_real = jax.jit(jax.vmap(
        lambda q: samara.reduced_linear_model(**q, drag_dominated=True).max_real()))(p)
    closed = np.asarray(jax.jit(jax.vmap(lambda q: samara.passive_stability(**q)))(p))
    stable = np.asarray(eig_real) < 0
    print(f"stable fraction {stable.mean():.3f}")
    assert 0.1 < stable.mean() < 0.9
    assert np.array_equal(stable, closed)


@pytest.mark.slow
def test_component_inertia_is_a_two_blade_rotor(prm):
    j = np.asarray(prm.J)
    # blades along y_c: small inertia about the blade axis, large about the in-plane normal
    assert j[1] < 0.05 * j[0]
    np.testing.assert_allclose(j[2], j[0], rtol=0.02)
    np.testing.assert_allclose(samara.vehicle().inertia_b[0, 0], 0.5 * (j[0] + j[1]), rtol=1e-12)


def test_reduced_model_is_the_full_linearisation_for_axisymmetric_body(prm):
    base = prm.reduced()
    axi = prm.__class__(**{**{k: getattr(prm, k) for k in prm.__dataclass_fields__},
                           "J": jnp.array([base["I_d"], base["I_d"], prm.J[2]])})
    _, ev = samara.full_linearisation(axi)
    red = np.asarray(samara.reduced_linear_model(**base).eigenvalues())
    extra = [0.0, -float(prm.b_z / prm.mass), -float(2 * prm.C_Q * abs(prm.hover_spin) / prm.J[2])]
    got = np.sort(np.real(ev))
    want = np.sort(np.concatenate([np.real(red), extra]))
    np.testing.assert_allclose(got, want, atol=1e-8)
    # imaginary parts shifted by the spin
    shift = abs(float(prm.hover_spin))
    for lam in red:
        assert np.min(np.abs(ev - (lam + 1j * shift)) * np.abs(ev - (lam - 1j * shift))) < 1e-6
    _, ev_c = samara.full_linearisation(prm)
    print("reduced:", np.round(red, 3), "\nfull (component inertia):", np.round(ev_c, 3))
    assert np.max(ev_c.real) < 1e-12  # the two-blade rotor itself is passively stable
    assert np.max(red.real) > 0.1  # while the axisymmetric reduced model calls it unstable


def test_stability_map_and_figure(prm, tmp_path):
    base = prm.reduced()
    mp = samara.stability_map(base, "l_cp", np.linspace(-0.02, 0.04, 7), "kappa",
                              np.linspace(-1e-3, 2e-3, 5))
    assert mp["max_real"].shape == (5, 7)
    assert np.array_equal(mp["max_real_drag_dominated"] < 0, mp["closed_form"])
    from flapjax import report

    path = report.save_figure(samara.stability_figure([mp]), tmp_path / "map.png")
    assert path.stat().st_size > 1000


def test_figures_of_merit():
    fm = samara.figures_of_merit()
    print(fm)
    assert fm["eta_w"] == pytest.approx(0.36, abs=0.01)
    assert fm["eta_p"] == pytest.approx(0.33, abs=0.01)
    own = samara.bemt_figures_of_merit()
    assert 0.2 < own["eta_w"] < 0.6


def test_propeller_moment_matches_vehicle_thrusters(samara_v, prm):
    """The full model's propeller wrench is the vehicle's TipPropellers at phase 0 (C = B)."""
    t1, t2 = 0.06, 0.035
    u = samara.hover_controls(samara_v, 25.0, 0.5 * (t1 + t2)).at[2].set(t1 - t2)
    w_b = np.asarray(samara_v.thrusters.wrench(samara_v, 0.0, u))
    z3 = jnp.zeros(3)
    f_on, m_on = dyn.body_forces(prm, z3, z3, jnp.array([t1, t2]))
    f_off, m_off = dyn.body_forces(prm, z3, z3, jnp.zeros(2))
    np.testing.assert_allclose(np.asarray(f_on - f_off), w_b[:3], atol=1e-15)
    np.testing.assert_allclose(np.asarray(m_on - m_off), w_b[3:], rtol=1e-9, atol=1e-15)
    published = samara.flight_parameters(prop_lever=False)
    assert float(published.h_p) == 0.0 and float(prm.h_p) == pytest.approx(float(prm.l_cp))


@pytest.mark.slow
def test_position_law_has_unstable_internal_dynamics(prm):
    """Inverting f → p (the published law, h = 0) leaves right-half-plane zeros."""
    z0 = samara.transmission_zeros(prm)
    z_pub = samara.transmission_zeros(samara.flight_parameters(prop_lever=False))
    z_h = samara.transmission_zeros(prm, samara.OUTPUT_HEIGHT, model="design")
    print("zeros f->p:", np.round(z0, 3), "\nwithout lever arm:", np.round(z_pub, 3),
          f"\nf->p + h n (h = {samara.OUTPUT_HEIGHT} m, design model):", np.round(z_h, 3))
    assert 0.01 < z0[0].real < 0.1 and 0.05 < z_pub[0].real < 0.2
    assert np.max(z_h.real) < -0.5
    g0 = samara.NDIGains.from_poles(output_height=0.0)
    assert samara.averaged_closed_loop_eigenvalues(prm, g0)[0].real > 0.01
    assert samara.averaged_closed_loop_eigenvalues(prm)[0].real < -0.3


@pytest.mark.slow
def test_indi_settles_after_lateral_step_on_averaged_model(prm):
    run = samara.reduced_lateral_step(prm, step=(0.2, 0.0), t_final=15.0)
    m = samara.step_metrics(run)
    print(m)
    assert m["settled"] and m["settling_time_s"] < 13.0
    assert m["final_lateral_error_m"] < 0.004 and m["final_force_N"] < 1e-3
    assert m["saturated_fraction"] == 0.0


@pytest.mark.slow
def test_full_model_hovers_then_settles_after_lateral_step(prm, step_run):
    run = step_run
    before = run["t"] < run["t_step"]
    y0, _ = dyn.hover_state(prm, (0.0, 0.0, 1.0))
    assert np.max(np.abs(run["y"][before][:, :6] - np.asarray(y0[:6]))) < 1e-9
    m = samara.step_metrics(run)
    print({k: round(v, 4) if isinstance(v, float) else v for k, v in m.items()})
    assert m["settled"] and m["settling_time_s"] < 13.0
    assert m["peak_lateral_error_m"] < 0.25 and m["overshoot_m"] < 0.01
    assert m["final_lateral_error_m"] < 0.004
    assert m["final_force_N"] < 1e-3 and m["final_tilt_deg"] < 0.1  # internal dynamics decay
    assert m["saturated_fraction"] == 0.0 and m["min_thrust_N"] > 0.0
    assert m["peak_altitude_error_m"] < 0.03


@pytest.mark.slow
def test_cli_simulate_samara(capsys):
    import json

    from flapjax.cli import main

    assert main(["simulate", "samara", "--controller", "ndi", "--duration", "2", "--step", "0.05",
                 "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["controller"] == "ndi" and doc["step_m"] == 0.05
    assert len(doc["t"]) == len(doc["position_w"]) == 40
    assert doc["metrics"]["saturated_fraction"] == 0.0
    assert main(["simulate", "samara", "--step", "0"]) == 2
    assert main(["simulate", "samara", "--controller", "lqr"]) == 2


@pytest.mark.slow
def test_floquet_exponents_of_the_loop_on_the_full_model(prm):
    """Exact linearisation of the sampled loop over one revolution (component inertia)."""
    lam = samara.floquet_exponents(prm)
    lam0 = samara.floquet_exponents(prm, samara.NDIGains.from_poles(output_height=0.0))
    print("default:", np.round(lam[:4], 3), "\nh = 0:", np.round(lam0[:4], 3))
    assert lam[0].real < -0.3
    assert lam0[0].real > 0.01


def test_bad_inputs_raise_clear_errors(samara_v, prm):
    with pytest.raises(ValueError, match="r_root"):
        samara.vehicle(r_root=0.3)
    with pytest.raises(ValueError, match="blade_pitch"):
        samara.rotor_coefficients(True, samara.vehicle(blade_pitch_deg=-5.0, n_strips=4))
    with pytest.raises(ValueError, match="spin_rate"):
        samara.rotor_coefficients(True, samara_v, spin_rate=0.0)
    with pytest.raises(ValueError, match="spin_rate"):
        flapjax.averaged_wrench(samara_v, [0.0, 0.05, 0.0])
    base = dict(I_d=3e-4, I_z=7e-4, Omega=-25.0, c=6e-3, b=2.5e-2, m=0.035, l_cp=0.015,
                kappa=7e-4)
    with pytest.raises(ValueError, match="I_d"):
        samara.reduced_linear_model(**{**base, "I_d": 0.0})
    with pytest.raises(ValueError, match="b must be positive"):
        samara.reduced_linear_model(**{**base, "b": 0.0}, drag_dominated=True)
    with pytest.raises(ValueError, match="lateral_pole"):
        samara.NDIGains.from_poles(lateral_pole=0.0)
    with pytest.raises(ValueError, match="step"):
        samara.lateral_step(prm, step=(0.2, np.nan))


@pytest.mark.slow
def test_ndi_step_metrics_unchanged(step_run):
    import regression

    regression.assert_matches(regression.ndi_values(step_run), rtol=regression.RTOL_ADAPTIVE)


@pytest.mark.slow
def test_inflow_failure_is_reported(samara8):
    """One bracketed-Newton iteration leaves the annulus balance open: status and error."""
    import equinox as eqx

    from flapjax import status as st
    from flapjax.aero.inflow import MomentumInflow
    from flapjax.analysis.averaging import wing_motions

    v = samara8
    u = samara.hover_controls(v, 25.0)
    m = jax.tree.map(lambda x: x[..., 0], wing_motions(v.surface, v.controls.wing_params(u)[0],
                                                     np.zeros(1)))
    good = v.aero.inflow
    _, res, status = good.solution(v.wing, v.aero, m.R_sg, m.omega_g, jnp.zeros(3))
    assert np.max(np.asarray(res)) < good.tol and np.all(np.asarray(st.ok(status)))
    bad = MomentumInflow(n_blades=good.n_blades, iterations=1)
    _, res, status = bad.solution(v.wing, v.aero, m.R_sg, m.omega_g, jnp.zeros(3))
    assert set(st.name(status).tolist()) == {"max_steps_reached"}
    v_bad = v.replace(aero=eqx.tree_at(lambda a: a.inflow, v.aero, bad))
    with pytest.raises(Exception, match=r"BEMT inflow .* did not converge: residual ~ 1e"):
        flapjax.averaged_wrench(v_bad, u)
    quiet = MomentumInflow(n_blades=good.n_blades, iterations=1, throw=False)
    w = flapjax.averaged_wrench(v.replace(aero=eqx.tree_at(lambda a: a.inflow, v.aero, quiet)), u)
    assert np.all(np.isfinite(np.asarray(w)))


# --- the samara on the generic free-flight dynamics (vehicles/samara/spinning.py) ---


@pytest.fixture(scope="module")
def spun():
    """The samara on the generic dynamics, blade held on the spinning body; 8 strips, published fit."""
    return spinning.spinning_vehicle(n_strips=8, closure_power=0)


@pytest.mark.slow
def test_hover_of_the_spinning_body_is_the_revolving_trim(spun, samara8):
    """Upright spin with v̇_z = ω̇_z = 0 on the vector field = the non-spinning hover trim."""
    hover = spinning.spinning_hover(spun)
    ct, cq = samara.rotor_coefficients(True, samara8)  # the trim equals this closed form (above)
    om, tp = samara.closed_form_hover(float(samara8.mass), ct, cq, float(samara8.thrusters.r_m))
    print(f"spinning-frame hover {hover.omega_z:.9f} rad/s, {hover.thrust * 1e3:.6f} mN; "
          f"revolving blade {om:.9f} rad/s; residual {hover.residual:.2e}")
    assert hover.converged and hover.residual < 1e-12
    assert hover.omega_z < 0  # spin about −z, as the tip propellers drive it
    assert abs(-hover.omega_z / om - 1) < 1e-9
    assert abs(hover.thrust / tp - 1) < 1e-9


@pytest.mark.slow
def test_torque_free_spin_conserves_momentum_while_the_axis_wobbles(spun):
    """No air, no gravity: world momentum constant; z is the intermediate axis, so the spin wobbles."""
    y0 = spinning.hover_state(-25.0).at[10].set(0.01)
    u = jnp.zeros(2)
    tr = flapjax.simulate(spun, y0, 0.5, u=u, control_dt=0.01, saves_per_interval=1,
                          aerodynamics=False, gravity=False, rtol=1e-10, atol=1e-12)
    dyn = FlightDynamics(spun, aerodynamics=False, gravity=False)
    p0, h0 = dyn.momentum_world(0.0, jnp.asarray(tr.y[0]), u)
    p1, h1 = dyn.momentum_world(float(tr.t[-1]), jnp.asarray(tr.y[-1]), u)
    print(f"|Δh|/|h| = {float(jnp.linalg.norm(h1 - h0) / jnp.linalg.norm(h0)):.2e}, "
          f"ω_x {tr.y[0, 10]:.3f} → {np.abs(tr.y[:, 10]).max():.3f} rad/s")
    assert float(jnp.linalg.norm(p1 - p0)) < 1e-12
    assert float(jnp.linalg.norm(h1 - h0) / jnp.linalg.norm(h0)) < 1e-7
    assert np.abs(tr.y[:, 10]).max() > 5 * abs(tr.y[0, 10])


def test_propellers_ride_on_the_held_blade(spun):
    """Held blade (φ = 0): propeller 1 at +y pushes +x at every instant, as in the full model's C."""
    u = jnp.array([0.05, 0.01])
    for t in (0.0, 0.37):
        w = np.asarray(spun.thrusters.wrench(spun, t, u))
        np.testing.assert_allclose(w[:3], [0.01, 0.0, 0.0], atol=1e-15)


def test_state_maps_to_the_full_model_layout():
    q = jnp.array([np.cos(0.2), 0.0, 0.0, np.sin(0.2)])  # 0.4 rad about z
    y = rigid_state([1.0, 2.0, 3.0], q, [1.0, 0.0, 0.0], [0, 0, -20.0])
    full = np.asarray(spinning.full_state(y))
    np.testing.assert_allclose(full[3:6], [np.cos(0.4), np.sin(0.4), 0.0], atol=1e-15)
    np.testing.assert_allclose(full[[0, 1, 2, 12]], [1.0, 2.0, 3.0, -20.0])
    np.testing.assert_allclose(np.asarray(spinning.thrust_controls(jnp.array([0.06, 0.04]))),
                               [0.05, 0.02])


def test_bad_mass_model_name():
    with pytest.raises(ValueError, match="wings"):
        samara.component_model({**samara.DEFAULTS}, wings="shell")
