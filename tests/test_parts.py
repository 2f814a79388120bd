"""The parts a vehicle is assembled from, exercised by two vehicles that exist only here.

* a flapper with two segment surfaces per side whose motions differ (their own
  amplitudes, feathering, deviation, sharpness, hinges and stroke planes);
* a flapper whose stroke comes from a second-order actuator ODE and whose
  pitch is a passive hinge;

and a passive hinge on a body spun at a constant rate.
"""

import sys
from pathlib import Path

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import central_jacobian

import flapjax
from flapjax.actuators import SecondOrderActuator
from flapjax.analysis.averaging import rule_for
from flapjax.controls import ControlSpace
from flapjax.dynamics import coupled, flight_dynamics
from flapjax.dynamics.wings import wing_mass_properties
from flapjax.frames import rot_y
from flapjax.geometry.planform import rectangular
from flapjax.kinematics.harmonic import HarmonicKinematics
from flapjax.vehicle import Surface
from flapjax.vehicles.hawkmoth import passive_pitch_vehicle

sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
from numpy_baseline import wing_average  # noqa: E402  (hand-written NumPy blade elements)

DEG = np.pi / 180.0
N_H = len(HarmonicKinematics.param_names)


def _space(names, units, nominal, ranges, a_left, b_left, a_right, b_right):
    big = np.array([[-1e3, 1e3]] * len(names))
    return ControlSpace(names=tuple(names), units=tuple(units), nominal=jnp.asarray(nominal),
                        ranges=jnp.asarray(ranges), limits=jnp.asarray(big),
                        A_left=jnp.asarray(a_left), b_left=jnp.asarray(b_left),
                        A_right=jnp.asarray(a_right), b_right=jnp.asarray(b_right))


# --- two segments per side ---------------------------------------------------------------------


def two_segment_vehicle():
    moth = flapjax.vehicle("hawkmoth")
    aero = moth.surface.aero
    inner = Surface(planform=rectangular(0.02, 0.02 * 0.018, root_offset=0.002, n_strips=4),
                    hinge_b=jnp.array([0.002, 0.004, 0.010]), R_bs=jnp.eye(3),
                    kinematics=HarmonicKinematics(), aero=aero, mass=jnp.asarray(2e-5),
                    params=(0, N_H), name="inner")
    outer = Surface(planform=rectangular(0.025, 0.025 * 0.012, root_offset=0.0, n_strips=5),
                    hinge_b=jnp.array([0.001, 0.024, 0.011]), R_bs=rot_y(0.15),
                    kinematics=HarmonicKinematics(c_alpha=2.0), aero=aero,
                    mass=jnp.asarray(1.5e-5), params=(N_H, 2 * N_H), name="outer")
    # inputs: phi_amp (outer swings 1.2×), inner alpha_amp, outer alpha0, d_phi_amp
    names = ("phi_amp", "alpha_amp_inner", "alpha0_outer", "d_phi_amp")
    a_l, a_r = np.zeros((2 * N_H, 4)), np.zeros((2 * N_H, 4))
    for a, sign in ((a_l, -0.5), (a_r, 0.5)):
        a[0, 0], a[N_H + 0, 0] = 1.0, 1.2
        a[2, 1] = 1.0
        a[N_H + 3, 2] = 1.0
        a[0, 3], a[N_H + 0, 3] = sign, 1.2 * sign
    b = np.zeros(2 * N_H)
    b[3] = 5 * DEG  # inner alpha0
    b[N_H + 2] = 40 * DEG  # outer alpha_amp
    b[N_H + 4] = 6 * DEG  # outer deviation amplitude
    b[6] = b[N_H + 6] = 26.0
    controls = _space(names, ("rad",) * 4, [55 * DEG, 45 * DEG, -5 * DEG, 3 * DEG],
                      [[0.5, 1.4], [0.3, 1.2], [-0.4, 0.4], [-0.4, 0.4]], a_l, b, a_r, b)
    return flapjax.Vehicle(name="two-segment", mass=moth.mass, inertia_b=moth.inertia_b,
                           attitude_wb=jnp.eye(3), surfaces=(inner, outer),
                           controls=controls).check()


def _hand_average(vehicle, u, n):
    """Σ over segments and sides of the NumPy blade-element average (mirror for the right)."""
    phase, weight = rule_for(vehicle, n)
    c = vehicle.controls
    p_l = np.asarray(c.A_left) @ u + np.asarray(c.b_left)
    p_r = np.asarray(c.A_right) @ u + np.asarray(c.b_right)
    total = np.zeros(6)
    for s in vehicle.surfaces:
        w = s.planform
        args = (np.asarray(w.r), np.asarray(w.chord), np.asarray(w.width), w.pitch_axis,
                float(s.aero.rho), s.kinematics.c_alpha, np.asarray(s.R_bs), np.asarray(s.hinge_b))
        lo, hi = s.params
        total += wing_average(p_l[lo:hi], phase, weight, *args)
        total += wing_average(p_r[lo:hi], phase, weight, *args) * np.array([1, -1, 1, -1, 1, -1])
    return total


@pytest.mark.slow
def test_two_segment_average_matches_hand_written_computation():
    v = two_segment_vehicle()
    u = np.asarray(v.controls.nominal)
    got = np.asarray(flapjax.averaged_wrench(v, u, n_samples=64))
    want = _hand_average(v, u, 64)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
    # the segments are not copies of each other: each contributes its own share
    one = flapjax.Vehicle(name="inner only", mass=v.mass, inertia_b=v.inertia_b,
                          attitude_wb=v.attitude_wb, surfaces=v.surfaces[:1], controls=v.controls)
    inner = np.asarray(flapjax.averaged_wrench(one, u, n_samples=64))
    assert np.abs(got - inner).max() > 0.2 * np.abs(inner).max()


@pytest.mark.slow
def test_two_segment_effectiveness_matches_central_differences():
    v = two_segment_vehicle()
    u = np.asarray(v.controls.nominal)
    eff = flapjax.control_effectiveness(v, u, n_samples=32)
    fd = central_jacobian(lambda x: _hand_average(v, x, 32), u, [1e-5] * u.size)
    row = np.abs(fd).max(axis=1, keepdims=True) + 1e-30
    assert np.max(np.abs(eff.matrix - fd) / row) < 1e-7
    # every input moves something, and d_phi_amp rolls the vehicle
    assert abs(eff.entry("Mx", "d_phi_amp")) > 1e-3 * np.abs(eff.matrix[3]).max() > 0


@pytest.mark.slow
def test_multi_surface_vehicle_refuses_the_single_surface_view():
    v = two_segment_vehicle()
    with pytest.raises(ValueError, match="has 2 surfaces"):
        _ = v.wing


# --- second-order stroke actuator + passive pitch hinge ----------------------------------------


ACT = SecondOrderActuator(omega_n=jnp.asarray(2 * np.pi * 60.0), zeta=jnp.asarray(0.4),
                          gain=jnp.asarray(1.0), surface=0, coordinate="stroke",
                          params=(N_H, N_H + 4))
F = 26.0


def actuated_vehicle():
    """The passive-pitch hawkmoth with its stroke driven by ``ACT`` (inputs amp, bias, alpha0, d_amp)."""
    base = passive_pitch_vehicle()
    hinge = base.actuators[0]
    gain, lag = (float(x) for x in ACT.response(F))
    names = ("stroke_cmd_amp", "stroke_cmd_bias", "alpha0", "d_stroke_cmd_amp")
    n = N_H + 4
    a_l, a_r = np.zeros((n, 4)), np.zeros((n, 4))
    for a, sign in ((a_l, -0.5), (a_r, 0.5)):
        a[N_H, 0], a[N_H + 1, 1], a[3, 2], a[N_H, 3] = 1.0, 1.0, 1.0, sign
    b = np.zeros(n)
    b[6], b[N_H + 2], b[N_H + 3] = F, F, -lag  # the command leads by the filter's lag
    controls = _space(names, ("rad",) * 4, [55 * DEG / gain, -3 * DEG / gain, 0.0, 2 * DEG],
                      [[0.5, 1.5], [-0.2, 0.2], [-0.3, 0.3], [-0.2, 0.2]], a_l, b, a_r, b)
    return flapjax.Vehicle(name="actuated", mass=base.mass, inertia_b=base.inertia_b,
                           attitude_wb=base.attitude_wb, surfaces=base.surfaces,
                           actuators=(ACT, hinge), controls=controls).check()


@pytest.fixture(scope="module")
def actuated():
    return actuated_vehicle()


@pytest.mark.slow
def test_actuated_stroke_average_matches_the_prescribed_steady_response(actuated):
    """The filter's periodic response is a harmonic stroke: the average equals the passive-pitch
    hawkmoth's with φ_amp = |H| A and φ₀ = bias (the command leads by the filter's lag)."""
    u = np.array(actuated.controls.nominal)
    u[3] = 0.0  # symmetric
    gain, _ = (float(x) for x in ACT.response(F))
    passive = passive_pitch_vehicle()
    up = np.array(passive.controls.nominal)
    c = passive.controls
    up[c.index("phi_amp")], up[c.index("phi0")] = gain * u[0], u[1]
    up[c.index("alpha0")] = u[2]
    kw = dict(n_samples=16, method="trapezoid")  # as the effectiveness check: one compile
    got = np.asarray(flapjax.averaged_wrench(actuated, u, **kw))
    want = np.asarray(flapjax.averaged_wrench(passive, up, **kw))
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-7 * np.abs(want).max())
    assert np.abs(want).max() > 1e-3


@pytest.mark.slow
def test_actuated_effectiveness_matches_central_differences(actuated):
    u = np.asarray(actuated.controls.nominal)
    kw = dict(n_samples=16, method="trapezoid")
    eff = flapjax.control_effectiveness(actuated, u, **kw)
    fd = central_jacobian(lambda x: np.asarray(flapjax.averaged_wrench(actuated, x, **kw)), u,
                          [1e-5] * u.size)
    row = np.abs(fd).max(axis=1, keepdims=True) + 1e-30
    assert np.max(np.abs(eff.matrix - fd) / row) < 1e-6


# --- a passive hinge on a rolling body ---------------------------------------------------------


def _still_wing_controls(v):
    """No stroke; the hinge at rest 30° from the stroke-plane normal (the chord out of it)."""
    u = np.asarray(v.controls.nominal).copy()
    u[v.controls.index("phi_amp")] = 0.0
    u[v.controls.index("alpha0")] = 30 * DEG
    return jnp.asarray(u)


@pytest.mark.slow
def test_hinge_responds_to_body_roll_rate():
    """Body spun at a constant roll rate p, wing at rest relative to it, hinge at its rest angle:
    without air the hinge accelerates by −e·(ω × J ω + s × (ω × (ω × h)))/(e·J e) (J, s about
    the hinge, e = ∂Ω/∂α̇), the same on both members; with air the load grows as p² too."""
    v = passive_pitch_vehicle()
    u = _still_wing_controls(v)
    s = v.surface
    alpha0 = float(u[v.controls.index("alpha0")])
    z = jnp.array([alpha0, 0.0, alpha0, 0.0])
    wm = wing_mass_properties(s.planform, s.mass)
    motion = s.kinematics.motion(jnp.asarray(0.0), s.take(v.controls.wing_params(u)[0]))
    R = np.asarray(s.R_bs @ motion.R_sg)
    J, first = R @ np.asarray(wm.inertia_g) @ R.T, R @ np.asarray(wm.first_moment_g)
    e = R @ np.array([0.0, -1.0, 0.0])
    h = np.asarray(s.hinge_b)
    airless = v.replace(aero=eqx.tree_at(lambda a: a.rho, v.aero, 1e-300))

    def accel(vehicle, p):
        return np.asarray(coupled.tethered_rates(vehicle, 0.0, z, u, jnp.zeros(3),
                                                 jnp.array([p, 0.0, 0.0])))[[1, 3]]

    np.testing.assert_array_equal(accel(v, 0.0), 0.0)  # nothing moves: no load
    for p in (5.0, 10.0):
        w = np.array([p, 0.0, 0.0])
        hand = -(e @ (np.cross(w, J @ w) + np.cross(first, np.cross(w, np.cross(w, h))))) / (e @ J @ e)
        np.testing.assert_allclose(accel(airless, p), [hand, hand], rtol=1e-10)
        assert abs(hand) > 1e-2  # rad/s²: the hinge feels the roll (0 if it did not)
    np.testing.assert_allclose(accel(v, 10.0), 4.0 * accel(v, 5.0), rtol=1e-9)
    assert np.abs(accel(v, 10.0) - accel(airless, 10.0)).max() > 1e-3 * abs(accel(v, 10.0)[0])


@pytest.mark.slow
def test_free_flight_with_hinges_conserves_momentum():
    """No air, no gravity, body set rolling: hinges swing, total P and H stay constant."""
    v = passive_pitch_vehicle()
    u = _still_wing_controls(v)
    dyn = flight_dynamics(v, aerodynamics=False, gravity=False)
    alpha0 = float(u[v.controls.index("alpha0")])
    y0 = dyn.hover_state(jnp.array([alpha0, 0.0, alpha0, 0.0])).at[10].set(8.0).at[11].set(2.0)
    tr = flapjax.simulate(dyn, y0, 0.05, u=u, solver=diffrax.Dopri8(), rtol=1e-11, atol=1e-13,
                          saves_per_interval=8, max_steps=20000)
    p, h = jax.vmap(lambda t, y: dyn.momentum_world(t, y, u))(jnp.asarray(tr.t),
                                                            jnp.asarray(tr.y))
    p, h = np.asarray(p), np.asarray(h)
    dp = np.max(np.linalg.norm(p - p[0], axis=1)) / np.linalg.norm(p[0])
    dh = np.max(np.linalg.norm(h - h[0], axis=1)) / np.linalg.norm(h[0])
    assert dp < 1e-8 and dh < 1e-8
    alpha = np.asarray(tr.y)[:, 13]
    assert np.ptp(alpha) > 1e-4  # the hinge swings with the roll (it stays put when the body does)
