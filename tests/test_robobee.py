"""RoboBee: preset, passive hinge, steady state, effectiveness, trim, open and closed loop."""

import dataclasses

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import central_jacobian

import flapjax
from flapjax.analysis import steady_state
from flapjax.dynamics import coupled
from flapjax.dynamics.wings import wing_mass_properties
from flapjax.vehicles import robobee
from flapjax.vehicles.robobee.flight import tilt_deg

DEG = np.pi / 180.0
QUAD = dict(n_samples=16, method="trapezoid")  # one compile shared by every check here


@pytest.fixture(scope="module")
def bee():
    return flapjax.vehicle("robobee")


@pytest.mark.slow
def test_preset_carries_the_published_values(bee):
    s = bee.surface
    wm = wing_mass_properties(s.planform, s.mass)
    # about the chord line through the hinge: the stroke axis when the chord is vertical
    stroke_inertia = float(wm.inertia_g[0, 0]) * 1e12  # mg·mm²
    assert abs(stroke_inertia - 51.0) < 1.0
    np.testing.assert_allclose(float(s.planform.area), 54.4e-6, rtol=1e-12)
    np.testing.assert_allclose(float(bee.mass), 80e-6)
    assert bee.controls.names == ("phi0", "phi_p", "phi_r")
    assert [a.coordinate for a in bee.actuators] == ["stroke", "pitch"]


@pytest.mark.parametrize("override,words", [
    (dict(frequency=0.0), "frequency must be positive"),
    (dict(frequency=-120.0), "frequency must be positive"),
    (dict(hinge_stiffness=0.0), "hinge_stiffness must be positive"),
    (dict(hinge_stiffness=float("nan")), "hinge_stiffness must be positive"),
    (dict(actuator_damping_ratio=-0.2), "actuator_damping_ratio"),
    (dict(max_stroke_deg=95.0), "max_stroke_deg"),
    (dict(wingspan=1.0), "unknown robobee parameter"),
])
def test_bad_parameters_are_named(override, words):
    with pytest.raises(ValueError, match=words):
        flapjax.vehicle("robobee", **override)


def test_saturating_command_is_refused_with_the_stroke_it_would_need(bee):
    """A command whose steady stroke exceeds the transmission's travel is outside the model."""
    lim = float(bee.controls.limits[0, 1])
    gain = float(bee.actuators[0].response(120.0)[0])
    np.testing.assert_allclose(lim * gain, 75 * DEG, rtol=1e-12)
    with pytest.raises(ValueError, match=r"phi0 = .* outside what the model can represent"):
        flapjax.averaged_wrench(bee, [1.2 * lim, 0.0, 0.0])
    u = [0.9 * lim, 0.0, 0.3]
    assert float(robobee.stroke_peak(bee, u)) > 75 * DEG  # a combination past the travel is reported


@pytest.mark.slow
def test_hinge_natural_frequency_without_air_is_sqrt_k_over_i():
    """No air, no damping, stroke held: the released hinge swings at exactly √(k_h / I_ψ)."""
    v = flapjax.vehicle("robobee", rho=1e-300, hinge_damping=0.0)
    u = jnp.array([0.0, 0.0, 0.0])
    s = v.surface
    i_psi = float(wing_mass_properties(s.planform, s.mass).inertia_g[1, 1])
    omega = np.sqrt(1e-5 / i_psi)
    psi0 = 0.1
    z0 = jnp.array([0.0, 0.0, 0.0, 0.0, psi0, 0.0, psi0, 0.0])
    ts = jnp.linspace(0.0, 10 * 2 * np.pi / omega, 201)
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda t, z, a: coupled.tethered_rates(v, t, z, u)), diffrax.Dopri8(),
        0.0, ts[-1], None, z0, saveat=diffrax.SaveAt(ts=ts),
        stepsize_controller=diffrax.PIDController(rtol=1e-12, atol=1e-14), max_steps=20000)
    psi = np.asarray(sol.ys)[:, [4, 6]]
    want = psi0 * np.cos(omega * np.asarray(ts))
    np.testing.assert_allclose(psi, np.stack([want, want], axis=1), atol=1e-8)
    assert 1000 < omega < 3000  # rad/s: about twice the 120 Hz wingbeat


@pytest.mark.slow
def test_hinge_rows_decouple_exactly_with_added_mass(bee):
    """Body held: each pitch hinge's acceleration from one evaluation (slope e·J e plus the
    added-mass inertia) equals the coupled affine solve of every hinge row; added mass matters."""
    u = bee.controls.nominal
    z = jnp.array([0.3, 400.0, 0.25, 380.0, -0.4, 50.0, -0.35, 60.0])
    t, zero = 1.3e-3, jnp.zeros(3)
    slots, qdd = coupled.tethered_accelerations(bee, t, z, u)
    idx = coupled.inertial_slots(slots)

    def rows(x):
        q = coupled.with_slots(coupled.kinematic_accelerations(t, slots), idx, x)
        return coupled.slot_rows(bee, t, u, slots, q, coupled.member_motions(bee, t, u, slots, q),
                                 zero, zero, zero, zero, zero)

    solved = np.asarray(coupled.solve_affine(rows, len(idx)))
    np.testing.assert_allclose([float(qdd[j]) for j in idx], solved, rtol=1e-10)
    no_am = dataclasses.replace(bee.surface.aero, added_mass=False)
    light = bee.replace(surfaces=(eqx.tree_at(lambda s: s.aero, bee.surface, no_am),))
    _, q_light = coupled.tethered_accelerations(light, t, z, u)
    assert abs(float(q_light[idx[0]]) - solved[0]) > 1e-3 * abs(solved[0])


@pytest.mark.slow
def test_steady_stroke_is_the_filter_response_and_the_wing_pitches_passively(bee):
    """Steady state at the nominal command: each stroke is |H| A sin(ωt + ∠H) exactly (a linear
    filter), both wings alike; the hinge feathers the wing by tens of degrees."""
    u = bee.controls.nominal
    ss = flapjax.periodic_steady_state(bee, u)
    phase = np.linspace(0.0, 1.0, 64, endpoint=False)
    zs = np.asarray(steady_state.states_at(bee, ss.z0, u, phase))
    gain, lag = (float(x) for x in bee.actuators[0].response(120.0))
    want = gain * float(u[0]) * np.sin(2 * np.pi * phase + lag)
    np.testing.assert_allclose(zs[:, 0], want, atol=1e-7)
    np.testing.assert_allclose(zs[:, 2], zs[:, 0], atol=1e-12)
    np.testing.assert_allclose(zs[:, 6], zs[:, 4], atol=1e-12)
    pitch_amp = 0.5 * np.ptp(zs[:, 4]) / DEG
    assert 20.0 < pitch_amp < 60.0, pitch_amp


# --- through the periodic steady state: effectiveness, trim, linear model, flight --------------


@pytest.fixture(scope="module")
def trim(bee):
    return flapjax.hover_trim(bee, **QUAD)


@pytest.fixture(scope="module")
def effectiveness(bee, trim):
    return flapjax.control_effectiveness(bee, trim.u, **QUAD)


@pytest.mark.slow
def test_effectiveness_through_the_steady_state_matches_central_differences(bee, trim,
                                                                           effectiveness):
    u = np.asarray(trim.u)
    fd = central_jacobian(lambda x: np.asarray(flapjax.averaged_wrench(bee, x, **QUAD)), u,
                          [1e-5] * u.size)
    # row-relative; a row zero by symmetry (Mz) against 1e-3 of its physical scale
    # (weight, or weight × wing length, per rad), far below every other row
    scale = float(bee.weight) * np.array([1, 1, 1] + [float(bee.reference_length)] * 3)
    row = np.maximum(np.abs(fd).max(axis=1), 1e-3 * scale)[:, None]
    assert np.max(np.abs(effectiveness.matrix - fd) / row) < 1e-6
    # structure: lift from φ₀, pitch moment from φ_p, roll moment (and side force) from φ_r
    m = np.asarray(effectiveness.matrix) / row
    assert m[2, 0] > 0.99 and abs(m[4, 1]) > 0.99 and abs(m[3, 2]) > 0.99
    assert np.all(np.abs(m[[2, 4, 3], [1, 2, 1]]) < 1e-9)


@pytest.mark.slow
def test_hover_trim_balances_weight_with_zero_pitch_and_roll_inputs(bee, trim):
    assert trim.converged
    assert np.max(np.abs(trim.scaled_residual)) <= 1e-9
    w = np.asarray(flapjax.averaged_wrench(bee, trim.u, **QUAD))
    np.testing.assert_allclose(w[2], float(bee.weight), rtol=1e-9)
    assert abs(float(trim.u[1])) < 1e-10 and abs(float(trim.u[2])) < 1e-10  # symmetry
    assert 10 * DEG < float(trim.u[0]) < float(bee.controls.limits[0, 1])


@pytest.mark.slow
def test_open_loop_leaves_hover_and_the_cascaded_controller_holds_it(bee, trim, effectiveness):
    """From rest in hover at the trim (wings on their steady state): open loop tilts past 30° or
    drifts past 5 cm within 0.5 s; the cascaded controller holds 1 cm and 5° for 2 s."""
    ol = flapjax.simulate(bee, None, 0.5, u=trim.u)
    drift = np.linalg.norm(ol.position_w, axis=1)
    assert tilt_deg(ol).max() > 30.0 or drift.max() > 0.05
    ctrl = robobee.cascaded_controller(bee, trim, effectiveness=effectiveness)
    cl = flapjax.simulate(bee, None, 2.0, controller=ctrl)
    assert cl.converged and cl.t[-1] == pytest.approx(2.0)
    assert np.linalg.norm(cl.position_w, axis=1).max() < 0.01
    assert tilt_deg(cl).max() < 5.0
    lim = np.asarray(bee.controls.limits)
    assert np.all((cl.u > lim[:, 0]) & (cl.u < lim[:, 1]))


@pytest.mark.slow
def test_forced_response_follows_the_actuator_filter(bee):
    """Bode sweep by vmap: the steady stroke's first harmonic is |H(f)| A at every drive
    frequency; the passive pitch responds with it."""
    from flapjax.vehicles.robobee.response import forced_response

    grid = np.linspace(40.0, 260.0, 23)  # the report's grid: one compiled sweep for both
    pick = np.searchsorted(grid, [60.0, 120.0, 180.0])
    freqs = grid[pick]
    r = {k: x[pick] for k, x in forced_response(bee, grid).items()}
    gain = np.array([float(bee.actuators[0].response(f)[0]) for f in freqs])
    np.testing.assert_allclose(r["stroke_amplitude"], gain * float(bee.controls.nominal[0]),
                               rtol=1e-7)
    assert np.all(r["residual"] < 1e-9)
    assert np.all(r["pitch_amplitude"] > 1 * DEG)
    with pytest.raises(ValueError, match="positive Hz"):
        forced_response(bee, [0.0, 100.0])


@pytest.mark.slow
def test_every_report_file_is_strict_json(capsys, tmp_path, trim, effectiveness):
    """``flapjax report robobee``; here, after the trim, effectiveness, flights and forced
    response above, whose compiled programs the report's own calls reuse."""
    from test_cli import check_report_is_strict_json

    docs = check_report_is_strict_json(capsys, tmp_path, "robobee")
    assert set(docs["flight.json"]["flights"]) == {"none", "pid"}
