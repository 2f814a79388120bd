"""The split-cycle MAV: kinematics, preset, kinked cycle averages and control effectiveness.

Analytic cycle averages of the simple model (``L = k_L φ̇²``, ``D = k_D φ̇²``, one
wing, body at rest, ``φ = A cos 2πu + η`` on each half-stroke, half-stroke rates
``ω_f = ω − δ`` and ``ω_a = ω + σ = ω(ω − δ)/(ω − 2δ)``; ``⟨g⟩ = Σ_half (ω/ω_p) ∫ g du``)::

    ⟨φ̇²⟩ = P = A² ω (ω_f + ω_a)/4,         ⟨φ̇|φ̇|⟩ = N = A² ω (ω_a − ω_f)/4,
    ⟨φ̇² (cos φ, sin φ)⟩ = P Q (cos η, sin η),   ⟨φ̇|φ̇| (cos φ, sin φ)⟩ = N Q (cos η, sin η),

with ``Q = 2 J₁(A)/A`` (Poisson's integral ``∫₀^π cos(A cos x) sin²x dx = π J₁(A)/A``).
A strip at ``r`` on the span ``e = (sin φ, cos φ, 0)`` moves along ``(cos φ, −sin φ, 0)``;
lift is vertical, drag opposes the motion, so in the stroke plane, about the hinge,
with ``k = ½ρ C Σ c r² Δr`` and ``k' = ½ρ C Σ c r³ Δr``::

    F = (−k_D N Q cos η,  k_D N Q sin η,  k_L P)
    M = ( k_L' P Q cos η, −k_L' P Q sin η, k_D' N)

and about the CoM ``M + h × F``.  At hover (δ = η = 0, ω = ω₀): ``P = A²ω₀²/2``,
``∂P/∂ω = A²ω₀`` (so ``∂L/∂ω = k_L A² ω₀``), ``∂P/∂δ = 0``, ``N = 0``, ``∂N/∂ω = 0``,
``∂N/∂δ = A²ω₀/2``.  The right wing is the mirror image (Fy, Mx, Mz change sign).
"""

import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from conftest import central_jacobian
from scipy.special import j1

import flapjax
from flapjax.analysis.averaging import averaged_wrench
from flapjax.kinematics.split_cycle import SplitCycleKinematics, join_phase
from flapjax.vehicles.split_cycle_mav import (
    DEFAULTS,
    INPUTS,
    R_BP,
    hover_omega,
    simple_coefficients,
)

MIRROR = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0])
KIN = SplitCycleKinematics()


def _params(omega, delta, eta, amplitude=0.9, eta_next=None, alpha0=25 * np.pi / 180):
    return jnp.array([amplitude, omega, delta, eta, eta if eta_next is None else eta_next, alpha0])


def spec_stroke(t, omega, delta, eta, amplitude=0.9):
    """SPEC §2.2 as written, for ``0 ≤ t < 2π/ω``."""
    sigma, xi = delta * omega / (omega - 2 * delta), -2 * np.pi * delta / (omega - 2 * delta)
    first = amplitude * jnp.cos((omega - delta) * t) + eta
    second = amplitude * jnp.cos((omega + sigma) * t + xi) + eta
    return jnp.where(t < np.pi / (omega - delta), first, second)


def _random_cases(n=12, seed=3):
    rng = np.random.default_rng(seed)
    omega = rng.uniform(100.0, 400.0, n)
    return list(zip(omega, rng.uniform(-0.49, 0.49, n) * omega, rng.uniform(-0.3, 0.3, n),
                    strict=True))


# --- kinematics --------------------------------------------------------------------------------


@pytest.mark.parametrize("omega, delta, eta", _random_cases())
@pytest.mark.slow
def test_stroke_is_the_spec_formula_with_exact_rates(omega, delta, eta):
    p = _params(omega, delta, eta)
    t = np.linspace(0.0, 2 * np.pi / omega, 41)[:-1] + 1e-4 / omega
    a, da, dda = KIN.angle_rates(jnp.asarray(t * omega / (2 * np.pi)), p)
    np.testing.assert_allclose(a[0], spec_stroke(t, omega, delta, eta), atol=1e-13)
    d1 = jax.vmap(jax.grad(lambda s: spec_stroke(s, omega, delta, eta)))(jnp.asarray(t))
    d2 = jax.vmap(jax.grad(jax.grad(lambda s: spec_stroke(s, omega, delta, eta))))(jnp.asarray(t))
    np.testing.assert_allclose(da[0], d1, atol=1e-10 * omega)
    np.testing.assert_allclose(dda[0], d2, atol=1e-8 * omega**2)


@pytest.mark.parametrize("omega, delta, eta", _random_cases())
def test_continuous_angle_and_rate_at_both_joins(omega, delta, eta):
    """Each half's own formula (SPEC) evaluated at the join, both sides: angle and rate agree,
    the acceleration jumps by the ratio of the squared half-stroke rates."""
    p = _params(omega, delta, eta)
    sigma, xi = delta * omega / (omega - 2 * delta), -2 * np.pi * delta / (omega - 2 * delta)
    first = lambda t: 0.9 * jnp.cos((omega - delta) * t) + eta
    second = lambda t: 0.9 * jnp.cos((omega + sigma) * t + xi) + eta
    for t_join, before, after in ((np.pi / (omega - delta), first, second),
                                  (2 * np.pi / omega, second, lambda t: first(t - 2 * np.pi / omega))):
        for f in (lambda g: g, jax.grad):
            assert float(f(before)(t_join)) == pytest.approx(float(f(after)(t_join)), abs=1e-12 * omega)
        acc = jax.grad(jax.grad(before))(t_join), jax.grad(jax.grad(after))(t_join)
        assert abs(float(acc[0])) != pytest.approx(abs(float(acc[1])), rel=1e-3)
    # the library at the joins, approached from both sides (φ̇ = 0 there, so φ moves as ε²)
    for s in (float(join_phase(p)), 1.0):
        eps = 1e-9
        (a0, r0, _), (a1, r1, _) = (KIN.angle_rates(jnp.asarray(s + e), p) for e in (-eps, eps))
        assert abs(float(a1[0] - a0[0])) < 1e-12
        assert abs(float(r1[0] - r0[0])) < 1e-6 * omega
        assert abs(float(r0[0])) < 1e-6 * omega


@pytest.mark.slow
def test_pitch_flips_with_the_stroke_through_a_smooth_transition():
    p = _params(300.0, 60.0, 0.1)
    s = np.linspace(0.0, 1.0, 401)[:-1] + 1e-3
    a, da, _ = jax.jit(KIN.angle_rates)(jnp.asarray(s), p)
    feather_mid = np.pi / 2 - 25 * np.pi / 180
    # leading edge leads: the feathering angle has the opposite sign of the stroke rate
    moving = np.abs(np.asarray(da[0])) > 0.2 * 0.9 * 300.0
    assert np.all(np.sign(np.asarray(a[2]))[moving] == -np.sign(np.asarray(da[0]))[moving])
    # mid-strokes: tanh(C g_mid)/tanh C of ±(90° − α₀), g_mid = tan(π s_j/2), −cot(π s_j/2)
    mid = KIN.sample_phases(jnp.array([0.25, 0.75]), p)[0]
    half = 0.5 * np.pi * float(join_phase(p))
    expected = feather_mid * np.tanh(6.0 * np.array([np.tan(half), -1.0 / np.tan(half)])) / np.tanh(6.0)
    np.testing.assert_allclose(KIN.angles(mid, p)[2], expected, rtol=1e-14)
    np.testing.assert_allclose(KIN.angles(mid, p)[2], [feather_mid, -feather_mid], rtol=1e-3)
    # without the split the flip is tanh(C sin 2πu)/tanh C, at mid-stroke exactly ±(90° − α₀)
    level = _params(300.0, 0.0, 0.1)
    np.testing.assert_allclose(KIN.angles(jnp.asarray(s), level)[2],
                               feather_mid * np.tanh(6.0 * np.sin(2 * np.pi * s)) / np.tanh(6.0),
                               rtol=1e-13, atol=1e-15)
    # a sharper flip stays longer at ±(90° − α₀)
    sharp = jax.jit(SplitCycleKinematics(flip_sharpness=20.0).angles)(jnp.asarray(s), p)[2]
    assert np.mean(np.abs(np.asarray(sharp)) > 0.99 * feather_mid) > np.mean(
        np.abs(np.asarray(a[2])) > 0.99 * feather_mid)


@pytest.mark.parametrize("omega, delta, eta", _random_cases(6, seed=5))
def test_pitch_rate_is_continuous_at_both_joins(omega, delta, eta):
    """The flip is smooth in time, so its rate does not jump with u̇ at the joins (a wing with
    mass could not make that jump: it would be an impulse on the body)."""
    p = _params(omega, delta, eta)
    for s in (float(join_phase(p)), 1.0):
        (a0, r0, _), (a1, r1, _) = (KIN.angle_rates(jnp.asarray(s + e), p) for e in (-1e-9, 1e-9))
        assert abs(float(a1[2] - a0[2])) < 1e-6
        assert float(r1[2]) == pytest.approx(float(r0[2]), rel=1e-6)
        assert abs(float(r0[2])) > 0.5 * omega  # mid-flip: the rate is large, and equal on both sides


def test_bias_blend_joins_consecutive_cycles_smoothly():
    kin = SplitCycleKinematics(blend_bias=True)
    p, p_next = _params(300.0, 40.0, 0.1, eta_next=-0.05), _params(300.0, 40.0, -0.05)
    end = kin.angle_rates(jnp.asarray(1.0 - 1e-10), p)
    start = kin.angle_rates(jnp.asarray(1e-10), p_next)
    assert float(end[0][0]) == pytest.approx(float(start[0][0]), abs=1e-12)
    assert float(end[1][0]) == pytest.approx(float(start[1][0]), abs=1e-5)
    # blend start (u = 3/4): continuous angle and rate; equal biases give the constant form
    s_34 = float(kin.sample_phases(jnp.asarray(0.75), p)[0])
    a, b = (kin.angle_rates(jnp.asarray(s_34 + e), p) for e in (-1e-10, 1e-10))
    dt = 2e-10 / float(kin.frequency(p))
    assert abs(float(b[0][0] - a[0][0] - a[1][0] * dt)) < 1e-13
    assert abs(float(a[1][0] - b[1][0])) < 1e-5
    s = jnp.linspace(0.0, 1.0, 50)
    const = _params(300.0, 40.0, 0.1)
    np.testing.assert_allclose(kin.angles(s, const), KIN.angles(s, const), atol=1e-15)


@pytest.mark.parametrize("delta_frac", [0.5, 0.7, -0.5])
def test_split_beyond_half_the_frequency_is_rejected(delta_frac):
    with pytest.raises(ValueError, match=r"delta = .* must satisfy \|delta\| < omega/2"):
        KIN.check_params(np.asarray(_params(300.0, delta_frac * 300.0, 0.0)))


def test_sample_phases_map_the_reference_joins_and_weigh_the_halves():
    omega, delta = 300.0, 90.0
    s, ds = KIN.sample_phases(jnp.array([0.0, 0.25, 0.5, 0.75, 1.0]), _params(omega, delta, 0.0))
    s_join = omega / (2 * (omega - delta))
    np.testing.assert_allclose(s, [0.0, 0.5 * s_join, s_join, 0.5 * (1 + s_join), 1.0], atol=1e-15)
    # the two halves' weights integrate to one period
    k_f, k_a = omega / (omega - delta), (omega - 2 * delta) / (omega - delta)
    assert 0.5 * k_f + 0.5 * k_a == pytest.approx(1.0, abs=1e-15)
    np.testing.assert_allclose(np.asarray(ds)[[1, 3]], [k_f, k_a], rtol=1e-14)


# --- the preset --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def simple():
    return flapjax.vehicle("split_cycle_mav", model="simple")


@pytest.fixture(scope="module")
def full():
    return flapjax.vehicle("split_cycle_mav", model="blade_element")


def test_unknown_model_is_rejected():
    with pytest.raises(ValueError, match="unknown model 'cfd'.*simple, blade_element"):
        flapjax.vehicle("split_cycle_mav", model="cfd")


@pytest.mark.slow
def test_geometry_in_our_axes(simple):
    assert np.linalg.det(R_BP) == pytest.approx(1.0)
    np.testing.assert_allclose(simple.hinge_b, [0.0, 0.015, 0.05], atol=1e-15)
    wing = simple.wing
    assert float(wing.moment(2, 1)) == pytest.approx(DEFAULTS["area_moment"], rel=1e-13)
    assert float(jnp.sum(wing.width)) == pytest.approx(DEFAULTS["wing_length"], rel=1e-13)
    assert float(wing.moment(3, 1)) == pytest.approx(
        DEFAULTS["area_moment"] * 0.75 * DEFAULTS["wing_length"], rel=1e-13)  # c R⁴/4
    assert float(simple.mass) == pytest.approx(0.025)
    # body 10 cm tall (z), 3 cm wide (y), 1 cm deep (x)
    jxx, jyy, jzz = np.diag(np.asarray(simple.inertia_b))
    assert jxx == pytest.approx(0.025 * (0.03**2 + 0.1**2) / 12) and jzz < jyy < jxx


@pytest.mark.slow
def test_hover_frequency_comes_from_the_trim(simple, full):
    """Simple model: ``2 k_L ⟨φ̇²⟩ = k_L A² ω₀² = m g`` exactly; both balance the weight."""
    c_l, _ = simple_coefficients(25.0)
    k_l = 0.5 * 1.225 * c_l * DEFAULTS["area_moment"]
    omega0 = np.sqrt(0.025 * 9.81 / (k_l * 0.9**2))
    assert hover_omega("simple") == pytest.approx(omega0, rel=1e-10)
    # the closed form the preset uses is the simple model's trim
    trim = flapjax.hover_trim(simple, n_samples=64)
    assert np.max(np.abs(np.asarray(trim.x))) < 1e-9 * omega0
    assert 40.0 < hover_omega("blade_element") / (2 * np.pi) < 55.0
    for v, n in ((simple, 64), (full, 96)):  # the sample counts the other tests use
        w = np.asarray(averaged_wrench(v, None, n))
        assert w[2] == pytest.approx(float(v.weight), rel=1e-9)
        assert np.max(np.abs(w[[0, 1, 3, 4, 5]])) < 1e-12


def test_out_of_range_split_through_the_vehicle_is_rejected(simple):
    omega0 = hover_omega("simple")
    u = np.zeros(6)
    u[0], u[1] = -0.5 * omega0, 0.3 * omega0  # ω = ω₀/2, δ = 0.3 ω₀ > ω/2
    with pytest.raises(ValueError, match=r"second member \(right\).*delta = .* \|delta\| < omega/2"):
        averaged_wrench(simple, u)


# --- analytic averages of the simple model -----------------------------------------------------


def _constants(v):
    c_l, c_d = simple_coefficients(25.0)
    s21, s31 = float(v.wing.moment(2, 1)), float(v.wing.moment(3, 1))
    half_rho = 0.5 * float(v.surface.aero.rho)
    return dict(kl=half_rho * c_l * s21, kd=half_rho * c_d * s21, kl3=half_rho * c_l * s31,
                kd3=half_rho * c_d * s31, h=np.asarray(v.hinge_b), A=0.9, Q=2 * j1(0.9) / 0.9)


def analytic_wing(k, omega, delta, eta):
    """The left-wing formula's average wrench (6,) in B about the CoM."""
    A, Q = k["A"], k["Q"]
    w_f, w_a = omega - delta, omega * (omega - delta) / (omega - 2 * delta)
    P, N = A**2 * omega * (w_f + w_a) / 4, A**2 * omega * (w_a - w_f) / 4
    f = np.array([-k["kd"] * N * Q * np.cos(eta), k["kd"] * N * Q * np.sin(eta), k["kl"] * P])
    m = np.array([k["kl3"] * P * Q * np.cos(eta), -k["kl3"] * P * Q * np.sin(eta), k["kd3"] * N])
    return np.concatenate([f, m + np.cross(k["h"], f)])


def analytic_average(v, u):
    k, omega0 = _constants(v), hover_omega("simple")
    right = analytic_wing(k, omega0 + u[0], u[1], u[2])
    left = analytic_wing(k, omega0 + u[3], u[4], u[5])
    return left + MIRROR * right


def analytic_effectiveness(v):
    """∂⟨W⟩/∂u at hover from the derivatives in the module docstring."""
    k, w0 = _constants(v), hover_omega("simple")
    A, Q, h = k["A"], k["Q"], k["h"]
    d_f = {"omega": [0, 0, k["kl"] * A**2 * w0], "delta": [-k["kd"] * Q * A**2 * w0 / 2, 0, 0],
           "eta": [0, 0, 0]}
    d_m = {"omega": [k["kl3"] * A**2 * w0 * Q, 0, 0], "delta": [0, 0, k["kd3"] * A**2 * w0 / 2],
           "eta": [0, -k["kl3"] * Q * A**2 * w0**2 / 2, 0]}
    col = {q: np.concatenate([d_f[q], np.asarray(d_m[q]) + np.cross(h, d_f[q])]) for q in d_f}
    left = np.stack([col["omega"], col["delta"], col["eta"]], axis=1)
    return np.concatenate([MIRROR[:, None] * left, left], axis=1)


def test_simple_model_averages_equal_the_analytic_ones(simple):
    omega0 = hover_omega("simple")
    rng = np.random.default_rng(7)
    for _ in range(3):
        u = np.concatenate([rng.uniform(-0.3, 0.3, 2) * omega0, rng.uniform(-0.17, 0.17, 1),
                            rng.uniform(-0.3, 0.3, 2) * omega0, rng.uniform(-0.17, 0.17, 1)])
        np.testing.assert_allclose(averaged_wrench(simple, u, 64), analytic_average(simple, u),
                                   rtol=0, atol=1e-12 * float(simple.weight))


@pytest.mark.slow
def test_simple_model_effectiveness_equals_the_analytic_derivatives(simple):
    eff = flapjax.control_effectiveness(simple, n_samples=64)
    exact = analytic_effectiveness(simple)
    scale = np.max(np.abs(exact), axis=0, keepdims=True)  # per input: its largest entry
    np.testing.assert_allclose(eff.matrix, exact, rtol=1e-8, atol=1e-10 * scale.max())
    nonzero = np.abs(exact) > 1e-12 * scale
    np.testing.assert_allclose(eff.matrix[nonzero], exact[nonzero], rtol=1e-8)
    assert np.all(np.abs(eff.matrix[~nonzero]) < 1e-12 * np.broadcast_to(scale, exact.shape)[~nonzero])
    # zero pattern: no side force; lift and roll only from frequency; fore-aft force, yaw only
    # from the split; pitch from split and bias
    expected = np.array([[0, 1, 0, 0, 1, 0], [0, 0, 0, 0, 0, 0], [1, 0, 0, 1, 0, 0],
                         [1, 0, 0, 1, 0, 0], [0, 1, 1, 0, 1, 1], [0, 1, 0, 0, 1, 0]], bool)
    np.testing.assert_array_equal(nonzero, expected)


# --- kinked averages: convergence and derivatives through the moving joins ----------------------


U_OFF = np.array([0.1, -0.15, 0.05, -0.05, 0.2, -0.1])  # × (ω₀, ω₀, 1, ω₀, ω₀, 1)


def _u_off():
    w0 = hover_omega("blade_element")
    return U_OFF * np.array([w0, w0, 1.0, w0, w0, 1.0])


@pytest.mark.slow
def test_kinked_average_converges_spectrally(full):
    """Gauss on each half-stroke (joins moving with δ) against the composite trapezoid rule.

    Measured (largest component / weight, against 320 samples): Gauss 8: 1.9e-3,
    16: 1.2e-3, 32: 3.6e-5, 48: 3.1e-7, 64: 9.4e-10, 96: 4.6e-13, 128: 4.5e-15;
    trapezoid 64: 1.3e-3, 128: 3.2e-4 (second order).
    """
    u = _u_off()
    ref = np.asarray(averaged_wrench(full, u, 160))
    scale = float(full.weight)
    err = lambda n, m="auto": np.max(np.abs(np.asarray(averaged_wrench(full, u, n, method=m))
                                            - ref)) / scale
    gauss = {n: err(n) for n in (64, 96)}
    assert gauss[96] < 2e-12 and 1e-11 < gauss[64] < 1e-8  # spectral: 9.4e-10 → 4.6e-13
    assert err(64, "trapezoid") > 1e6 * gauss[64]  # ≈ 1e-3: the uniform rule, second order


@pytest.mark.slow
def test_effectiveness_through_moving_joins_matches_central_differences(full):
    u = _u_off()
    eff = flapjax.control_effectiveness(full, u, n_samples=96).matrix
    w0 = hover_omega("blade_element")
    h = np.array([1e-5 * w0, 1e-5 * w0, 1e-6, 1e-5 * w0, 1e-5 * w0, 1e-6])
    fd = central_jacobian(lambda x: averaged_wrench(full, x, 96), u, h)
    scale = np.max(np.abs(fd), axis=0, keepdims=True)
    assert np.all(np.abs(eff - fd) <= 1e-7 * scale), np.max(np.abs(eff - fd) / scale)
    # jacfwd of the average agrees to round-off
    jac = jax.jacfwd(lambda x: averaged_wrench(full, x, 96))(jnp.asarray(u))
    np.testing.assert_allclose(eff, jac, rtol=0, atol=1e-12 * scale.max())


# --- motor and four-bar linkage ----------------------------------------------------------------


@pytest.fixture(scope="module")
def bar():
    from flapjax.actuators.four_bar import design

    return design(0.9, 10e-3, 5e-3)


def test_linkage_swings_the_wing_by_the_stroke_amplitude_without_quick_return(bar):
    lo, hi = bar.range()
    assert (lo, hi) == (pytest.approx(-0.9, abs=1e-12), pytest.approx(0.9, abs=1e-12))
    # closure holds with the coupler angle it implies
    crank = jnp.linspace(0.0, 2 * np.pi, 101)
    phi_r = bar.rocker_angle(crank)
    ex = bar.l0 + bar.l3 * jnp.cos(phi_r) - bar.l1 * jnp.cos(crank)
    ey = bar.l3 * jnp.sin(phi_r) - bar.l1 * jnp.sin(crank)
    np.testing.assert_allclose(jnp.hypot(ex, ey), bar.l2, rtol=1e-13)
    # the reversals sit at crank angles π apart: equal half-turns at constant crank speed
    (t_lo, _), (t_hi, _) = bar.extremes()
    assert abs(np.cos(t_hi - t_lo) + 1.0) < 1e-12
    for x in (t_lo, t_hi):
        assert abs(float(bar.ratio(jnp.asarray(x))[0])) < 1e-12
    dense = bar.stroke(jnp.linspace(-np.pi, np.pi, 20001))
    assert float(jnp.max(dense)) <= 0.9 + 1e-12 and float(jnp.min(dense)) >= -0.9 - 1e-12


@pytest.mark.slow
def test_inverse_kinematics_round_trips_over_the_whole_stroke(bar):
    from flapjax.actuators.four_bar import unwrap

    phi = jnp.linspace(-0.9, 0.9, 2001)
    crank_angle, stroke, ratio = (jax.jit(f) for f in (bar.crank_angle, bar.stroke, bar.ratio))
    for sign in (1.0, -1.0):  # both half-strokes: the two roots
        crank = crank_angle(phi, sign * jnp.ones_like(phi))
        np.testing.assert_allclose(stroke(crank), phi, rtol=0, atol=1e-12)
        assert np.all(np.sign(np.asarray(ratio(crank)[0]))[1:-1] == sign)
        # tan(θ/2) solves the SPEC's quadratic (D + R_x) t² − 2 R_y t + (D − R_x) = 0
        rx, ry = bar.l0 + bar.l3 * jnp.cos(phi + bar.mount), bar.l3 * jnp.sin(phi + bar.mount)
        d = (rx**2 + ry**2 + bar.l1**2 - bar.l2**2) / (2 * bar.l1)
        sn, cs = jnp.sin(crank / 2), jnp.cos(crank / 2)  # the quadratic times cos²(θ/2)
        np.testing.assert_allclose((d + rx) * sn**2 - 2 * ry * sn * cs + (d - rx) * cs**2, 0.0,
                                   atol=1e-15)
    # branch tracking + unwrapping recover a crank turning through three revolutions
    crank = jnp.linspace(0.0, 6 * np.pi, 3001)
    back = unwrap(crank_angle(stroke(crank), ratio(crank)[0]))
    np.testing.assert_allclose(back, crank, rtol=0, atol=1e-9)


def test_a_linkage_that_cannot_close_and_a_bad_voltage_are_rejected():
    from flapjax.actuators.four_bar import FourBar
    from flapjax.actuators.motor import check_voltage

    with pytest.raises(ValueError, match=r"cannot close.*Grashof.*l0, l1, l2, l3 = \[0.01, 0.006"):
        FourBar(l0=0.01, l1=0.006, l2=0.003, l3=0.005)
    for bad in (0.0, -5.0):
        with pytest.raises(ValueError, match="voltage limit must be positive"):
            check_voltage(bad)


def test_wing_load_acts_back_on_the_motor(full):
    """The voltage the inner loop asks grows with the wing's drag and inertia."""
    from flapjax.actuators.motor import WingLoad
    from flapjax.vehicles.split_cycle_mav.drive import crank_reference, drive, wing_load

    act, load = drive(), wing_load(full)
    ref = crank_reference(full, np.zeros(6))
    t = jnp.linspace(0.0, 1.0 / 47.0, 16)

    @jax.jit
    def peak(inertia, drag):
        ld = WingLoad(inertia=inertia, drag=drag)
        return jnp.max(jnp.abs(jax.vmap(lambda s: act.voltage(ref(s)[0], ref(s)[1], ref(s), ld))(t)))

    free, inertia_only, both = (float(peak(jnp.asarray(i), jnp.asarray(d))) for i, d in
                                ((0.0, 0.0), (load.inertia, 0.0), (load.inertia, load.drag)))
    # on the reference with no load the loop asks the back-EMF alone
    emf = act.motor.emf_constant * act.motor.gear_ratio * float(ref(t[0])[1])
    assert free == pytest.approx(emf, rel=1e-12)
    assert free < inertia_only < both


@pytest.mark.slow
def test_supply_voltage_ordering(full):
    """Published ordering: 5 V and 7 V cannot keep the hover wingbeat, 12 V tracks as unlimited.

    Measured (5 cycles): 5 V lift ratio 0.47, saturated throughout; 7 V 0.984, saturated 43 %
    of the beat; 12 V and unlimited 1 − 1e-9, never saturated, stroke error 5e-9 rad.
    """
    from flapjax.vehicles.split_cycle_mav.drive import voltage_study

    study = voltage_study(full, (5.0, 7.0, 12.0, None), n_cycles=2, samples_per_cycle=50)
    assert study[5.0]["lift_ratio"] < 0.9 and study[5.0]["saturated_fraction"] > 0.9
    assert study[7.0]["lift_ratio"] < 0.999 and study[7.0]["saturated_fraction"] > 0.2
    assert study[12.0]["saturated_fraction"] == 0.0 and study[12.0]["peak_voltage_V"] < 12.0
    assert study[12.0]["stroke_error_rad"] < 1e-6 and abs(study[12.0]["lift_ratio"] - 1) < 1e-6
    assert study[12.0] == pytest.approx(study[None], rel=1e-12)
    with pytest.raises(ValueError, match="voltage limit must be positive"):
        voltage_study(full, (0.0,))


@pytest.mark.slow
def test_generic_commands_serve_the_preset(capsys, full):
    from flapjax.cli import main

    assert main(["effectiveness", "split_cycle_mav", "--samples", "96", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["inputs"] == list(INPUTS) and np.array(doc["matrix"]).shape == (6, 6)
    np.testing.assert_allclose(doc["wrench0"][2], float(full.weight), rtol=1e-12)
    assert main(["sweep", "split_cycle_mav", "--input", "delta_l", "--values", "-1000", "0", "1000",
                 "--samples", "32", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose(doc["values"], np.deg2rad([-1000, 0, 1000]))
    fx = np.array(doc["wrench"])[:, 0]
    assert fx[0] > 0 > fx[2]  # a faster aft-going first half (δ < 0) pushes the vehicle forward


# --- the reduced flexible wing: pitch on a torsional spring ------------------------------------


@pytest.mark.slow
def test_flexible_wing_loses_lift_and_pitch_control_near_its_natural_frequency(full, simple):
    """The flip as the rest of a pitch spring (natural frequency r ω₀, ζ = 0.2): stiff, it is
    the rigid wing; nearer the wingbeat frequency the air's pitching moment twists the wing
    to lower angles of attack, and lift and its frequency derivative fall."""
    from flapjax.vehicles.split_cycle_mav import flexible as fx

    study = fx.flexibility_study(full, ratios=(20.0, 5.0, 3.0))
    lift = {r: s["wrench"][2] for r, s in study.items()}
    dlift = {r: s["matrix"][2, 0] for r, s in study.items()}
    assert lift[20.0] == pytest.approx(lift["rigid"], rel=0.03)
    assert dlift[20.0] == pytest.approx(dlift["rigid"], rel=0.03)
    assert lift["rigid"] > lift[20.0] > lift[5.0] > lift[3.0] > 0.5 * lift["rigid"]
    assert dlift[5.0] < 0.8 * dlift["rigid"] and dlift[3.0] < 0.2 * dlift["rigid"]
    for s in study.values():  # mirror images: the left bias's column mirrors the right's
        np.testing.assert_allclose(s["matrix"][:, 2], MIRROR * s["matrix"][:, 1],
                                   atol=1e-9 * np.abs(s["matrix"]).max())
    with pytest.raises(ValueError, match="frequency ratio"):
        fx.flexible_vehicle(full, 0.0)
    with pytest.raises(ValueError, match="massless"):
        fx.flexible_vehicle(simple, 3.0)
