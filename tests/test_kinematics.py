import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from flapjax.frames import vee, wing_rotation_sg
from flapjax.kinematics.base import relative_omega_g
from flapjax.kinematics.harmonic import HarmonicKinematics

KIN = HarmonicKinematics()
DEG = np.pi / 180


def params(phi_amp=55, phi0=5, alpha_amp=45, alpha0=-3, theta_amp=8, theta0=2, f=26.0):
    return jnp.array([phi_amp * DEG, phi0 * DEG, alpha_amp * DEG, alpha0 * DEG,
                      theta_amp * DEG, theta0 * DEG, f])


def test_harmonic_waveform_values():
    p = params()
    a = KIN.angles(0.0, p)  # mid-downstroke
    np.testing.assert_allclose(a, [5 * DEG, 10 * DEG, -48 * DEG], atol=1e-14)
    a = KIN.angles(0.25, p)  # stroke reversal: α = α₀, φ at its maximum
    np.testing.assert_allclose(a, [60 * DEG, -6 * DEG, -3 * DEG], atol=1e-14)


@settings(deadline=None, max_examples=15)
@given(st.floats(0.0, 2.0))
def test_rates_match_central_differences(s):
    p = params()
    f = float(p[6])
    a, da, dda = KIN.angle_rates(jnp.asarray(s), p)
    h = 1e-6
    ang = lambda x: np.asarray(KIN.angles(jnp.asarray(x), p))
    fd1 = (ang(s + h) - ang(s - h)) / (2 * h) * f
    fd2 = (ang(s + h) - 2 * ang(s) + ang(s - h)) / h**2 * f**2
    np.testing.assert_allclose(da, fd1, rtol=1e-7, atol=1e-6 * np.abs(fd1).max())
    np.testing.assert_allclose(dda, fd2, rtol=1e-3, atol=1e-3 * np.abs(fd2).max())


def test_relative_angular_velocity_matches_rotation_derivative():
    p = params()
    f = float(p[6])
    for s in (0.05, 0.3, 0.61, 0.9):
        m = KIN.motion(jnp.asarray(s), p)
        h = 1e-6
        r = lambda x: np.asarray(wing_rotation_sg(*KIN.angles(jnp.asarray(x), p)))
        dr = (r(s + h) - r(s - h)) / (2 * h) * f
        np.testing.assert_allclose(m.omega_g, vee(jnp.asarray(r(s).T @ dr)), rtol=1e-7, atol=1e-5)
        w = lambda x: np.asarray(KIN.motion(jnp.asarray(x), p).omega_g)
        np.testing.assert_allclose(m.domega_g, (w(s + h) - w(s - h)) / (2 * h) * f, rtol=1e-6,
                                   atol=1e-3)


def test_motion_on_array_matches_pointwise():
    p = params()
    s = np.linspace(0, 1, 7)
    m = KIN.motion(jnp.asarray(s), p)
    for k in range(7):
        mk = KIN.motion(jnp.asarray(s[k]), p)
        np.testing.assert_allclose(m.R_sg[..., k], mk.R_sg, atol=1e-15)
        np.testing.assert_allclose(m.omega_g[:, k], mk.omega_g, atol=1e-12)


@settings(deadline=None, max_examples=20)
@given(st.floats(10, 80), st.floats(-25, 25), st.floats(-25, 25))
def test_stroke_reverses_at_declared_phases(phi_amp, phi0, theta_amp):
    p = params(phi_amp=phi_amp, phi0=phi0, theta_amp=theta_amp)
    for s in KIN.reversal_phases:
        _, da, _ = KIN.angle_rates(jnp.asarray(s), p)
        assert abs(float(da[0])) < 1e-12 and abs(float(da[1])) < 1e-12


def test_omega_formula_zero_for_frozen_wing():
    a = jnp.array([0.3, 0.2, -0.4])
    np.testing.assert_allclose(relative_omega_g(a, jnp.zeros(3)), 0.0)
    # pure feathering rate spins the wing about -y_g
    np.testing.assert_allclose(relative_omega_g(a, jnp.array([0.0, 0.0, 2.0])), [0, -2.0, 0])


def test_rates_match_the_analytic_derivatives_of_the_waveforms():
    """φ = φ_amp sin x + φ₀, θ = θ_amp cos 2x + θ₀, α = (α_amp/tanh C) tanh(C g) + α₀ with
    x = 2πs, g = −cos x: first and second time derivatives written out by hand (d/dt = f d/ds)."""
    p = params()
    phi_amp, _, alpha_amp, _, theta_amp, _, f = np.asarray(p)
    c = KIN.c_alpha
    s = np.linspace(0.0, 1.3, 27)  # off the unit interval too: phase is not wrapped
    _, da, dda = (np.asarray(x) for x in KIN.angle_rates(jnp.asarray(s), p))
    w, x = 2 * np.pi * f, 2 * np.pi * s
    g, dg, ddg = -np.cos(x), w * np.sin(x), w**2 * np.cos(x)
    sech2 = 1.0 / np.cosh(c * g) ** 2
    k = alpha_amp / np.tanh(c)
    rates = np.stack([phi_amp * w * np.cos(x),
                      -2 * w * theta_amp * np.sin(2 * x),
                      k * c * sech2 * dg])
    accelerations = np.stack([-phi_amp * w**2 * np.sin(x),
                              -4 * w**2 * theta_amp * np.cos(2 * x),
                              k * c * sech2 * (ddg - 2 * c * np.tanh(c * g) * dg**2)])
    for got, want in ((da, rates), (dda, accelerations)):
        scale = np.abs(want).max(axis=1, keepdims=True)
        np.testing.assert_allclose(got / scale, want / scale, rtol=0, atol=1e-13)
