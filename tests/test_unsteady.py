"""Unsteady strip aerodynamics: Wagner's state model against the exact Wagner and Theodorsen
functions, regularity at U = 0, the quasi-steady limit, and the aero states in the vehicle."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from flapjax.aero import unsteady as us

#: the points the issue names (0 is 0⁺)
S_POINTS = [0.0, 2.0, 10.0, 20.0, 100.0]
K_POINTS = [0.1, 0.3, 1.0]
#: the two-exponential fit cannot follow the exact function's algebraic tail (1 − O(1/s)) nor
#: Theodorsen's logarithmic behaviour near k = 0: its error on these points is below 1 % of the
#: steady lift for φ(s) and below 2 % for C(k) (measured 0.009 at s = 100 and 0.014 at k = 0.3).
PHI_TOL, C_TOL = 0.01, 0.02


def test_exact_wagner_two_inversions_agree():
    """The exact reference: the cosine inversion of Im C against the sine inversion of Re C."""
    from scipy.integrate import quad

    def sine(s):
        f = lambda k: (np.real(us.theodorsen_exact(k)) - 0.5) / k
        head, _ = quad(lambda k: f(k) * np.sin(k * s), 0.0, 1.0, limit=400)
        tail, _ = quad(f, 1.0, np.inf, weight="sin", wvar=s, limlst=200)
        return 0.5 + 2.0 / np.pi * (head + tail)

    s = np.array([1.0, 5.0, 50.0])
    np.testing.assert_allclose(us.wagner_exact(s), [sine(x) for x in s], atol=1e-8)
    assert us.wagner_exact([0.0])[0] == 0.5
    assert abs(us.wagner_exact([1e4])[0] - 1.0) < 1e-3  # the lift builds to its steady value


@pytest.mark.slow
def test_indicial_lift_integrates_its_own_equations():
    """The integrated step response equals the model's closed form 1 − Σ A exp(−β s)."""
    m = us.Wagner()
    s = np.array([0.0, 0.7, 2.0, 10.0, 20.0, 100.0])
    closed = 1.0 - sum(a * np.exp(-b * s) for a, b in zip(m.gains, m.rates, strict=True))
    np.testing.assert_allclose(np.asarray(us.indicial_lift(m, s)), closed, atol=1e-10)


def test_indicial_lift_against_exact_wagner():
    m = us.Wagner()
    phi = np.asarray(us.indicial_lift(m, S_POINTS))
    assert phi[0] == pytest.approx(0.5, abs=1e-14)  # half the lift at once
    np.testing.assert_allclose(phi, us.wagner_exact(S_POINTS), atol=PHI_TOL)


def test_frequency_response_against_theodorsen():
    m = us.Wagner()
    c = us.frequency_response(m, K_POINTS)
    np.testing.assert_allclose(c, us.theodorsen_exact(K_POINTS), atol=C_TOL)
    # the state matrices give Jones' closed form, and the exact limits C(0) = 1, C(∞) = ½
    k = np.asarray(K_POINTS)
    closed = 1.0 - sum(a * 1j * k / (1j * k + b) for a, b in zip(m.gains, m.rates, strict=True))
    np.testing.assert_allclose(c, closed, atol=1e-14)
    assert us.frequency_response(m, [0.0])[0] == pytest.approx(1.0, abs=1e-14)
    assert abs(us.frequency_response(m, [1e9])[0] - 0.5) < 1e-8
    assert abs(us.theodorsen_exact([1e6])[0] - 0.5) < 1e-6


def test_wrong_coefficients_fail_the_reference():
    """The reference test can fail: a lag ten times too slow misses Wagner's function."""
    slow = us.Wagner(rates=(0.00455, 0.03))
    err = np.abs(np.asarray(us.indicial_lift(slow, S_POINTS)) - us.wagner_exact(S_POINTS))
    assert err.max() > 5 * PHI_TOL


def test_states_regular_at_zero_speed():
    """At U = 0 the rates vanish (states hold) and their derivatives are finite."""
    m = us.Wagner()
    x = jnp.array([[0.3, -0.2]])
    rate = lambda u: m.rates_of(u, jnp.array([0.01]), jnp.array([1.0]), x)
    assert np.all(np.asarray(rate(jnp.zeros(1))) == 0.0)
    d = jax.jacfwd(rate)(jnp.zeros(1))
    assert np.all(np.isfinite(np.asarray(d)))


def test_bad_parameters_are_named():
    with pytest.raises(ValueError, match="lift must be one of"):
        us.Wagner(lift="lev")
    with pytest.raises(ValueError, match="rate must be positive"):
        us.Wagner(rates=(0.1, -0.3))
    with pytest.raises(ValueError, match="s must be"):
        us.indicial_lift(us.Wagner(), [-1.0])


# --- the unsteady strip in the vehicle ---------------------------------------------------

import flapjax  # noqa: E402
from flapjax.analysis.steady_state import periodic_steady_state  # noqa: E402
from flapjax.dynamics.vehicle import FlightDynamics  # noqa: E402
from flapjax.vehicles.samara import spinning  # noqa: E402


@pytest.mark.slow
def test_steady_spin_is_the_quasi_steady_strip():
    """A blade in steady motion, states at their steady values: the unsteady strip's field is the
    quasi-steady one (lag, Kramer at zero pitch rate, apparent mass all vanish)."""
    qs = spinning.spinning_vehicle(n_strips=4)
    us_ = spinning.spinning_vehicle(n_strips=4, unsteady=True)
    y = spinning.hover_state(-24.9).at[7:10].set(jnp.array([0.3, -0.2, 0.1]))  # moving steadily
    u = qs.controls.nominal
    f_qs = FlightDynamics(qs)(0.0, y, u)
    dyn = FlightDynamics(us_)
    y_us = dyn.with_steady_aero(0.0, y, u)
    f_us = dyn(0.0, y_us, u)
    assert y_us.shape == (13 + 2 * 4 * 2,)
    np.testing.assert_allclose(np.asarray(f_us[:13]), np.asarray(f_qs), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.asarray(f_us[13:]), 0.0, atol=1e-12)  # states at rest
    # away from their steady values the states move, and the forces differ
    f_off = dyn(0.0, y_us.at[13:].set(0.0), u)
    assert np.all(np.asarray(f_off[13:]) != 0.0)
    assert abs(float(f_off[9] - f_us[9])) > 1e-3 * abs(float(f_us[9]))


def test_state_names_and_switch(hawkmoth):
    v = flapjax.vehicle("hawkmoth", n_strips=3, unsteady=True)
    dyn = FlightDynamics(v)
    assert dyn.n_z == 3 * 2 * 2 and v.has_states and not hawkmoth.has_states
    assert dyn.state_names[13] == "wing_wagner0_strip0_left"
    assert flapjax.aero.unsteady.with_unsteady(v, False).surface.aero.unsteady is None
    with pytest.raises(ValueError, match="unsteady must be"):
        flapjax.vehicle("hawkmoth", unsteady="yes")


@pytest.mark.slow
def test_aero_states_are_periodic():
    """The tethered periodic steady state carries the aero states (not reset each cycle):
    closure residual ≤ 1e-9 scaled, and the states move over the wingbeat."""
    v = flapjax.vehicle("hawkmoth", n_strips=3, unsteady=True)
    ss = periodic_steady_state(v)
    assert float(ss.scaled_residual) <= 1e-9
    from flapjax.analysis.steady_state import states_at
    zs = np.asarray(states_at(v, ss.z0, v.controls.nominal, np.linspace(0, 1, 9)))
    np.testing.assert_allclose(zs[-1], zs[0], atol=1e-9 * np.abs(zs).max())
    assert np.ptp(zs, axis=0).min() > 1e-3 * np.abs(zs).max()
    # mirror symmetry of the wingbeat: left and right states equal at the same phase
    np.testing.assert_allclose(zs[:, :6], zs[:, 6:], atol=1e-12 * np.abs(zs).max())


@pytest.mark.slow
def test_effectiveness_through_aero_states_matches_differences():
    """jacfwd through the periodic aero states against central differences (float64)."""
    v = flapjax.vehicle("hawkmoth", n_strips=3, unsteady=True)
    u0 = v.controls.nominal
    b = np.asarray(flapjax.control_effectiveness(v, u0).matrix)
    h = 1e-5
    for j in (0, 1):
        e = np.zeros_like(np.asarray(u0))
        e[j] = h
        fd = (np.asarray(flapjax.averaged_wrench(v, u0 + e)) -
              np.asarray(flapjax.averaged_wrench(v, u0 - e))) / (2 * h)
        np.testing.assert_allclose(b[:, j], fd, rtol=1e-6, atol=1e-9 * np.abs(b).max())


@pytest.mark.slow
def test_slow_motion_recovers_quasi_steady():
    """Reduced frequency k = c/(2Φr) ∝ chord: as the chord shrinks the unsteady mean lift
    tends to the quasi-steady one (the preset's strip: fit and Kramer's force; the unsteady
    strip's apparent-mass force has no mean, test below).  The slow state (β₁ = 0.0455) is
    quasi-steady only for k ≪ 0.05: with the chord 3 % of the hawkmoth's (k ≈ 0.02 at r₂)
    Re(1 − C(k)) ≈ A₁ (k/β₁)² / (1 + (k/β₁)²) ≈ 2 %.  (A hundredth of the chord makes the
    strip states too stiff for the steady state's fixed Tsit5 steps: its shooting fails.)"""
    def ratio(scale):
        area = flapjax.vehicles.hawkmoth.DEFAULTS["wing_area"] * scale
        qs = flapjax.vehicle("hawkmoth", n_strips=3, wing_area=area)
        us_ = flapjax.vehicle("hawkmoth", n_strips=3, wing_area=area, unsteady=True)
        return float(flapjax.averaged_wrench(us_)[2] / flapjax.averaged_wrench(qs)[2])

    deficits = [abs(ratio(scale) - 1.0) for scale in (1.0, 0.1, 0.03)]
    assert deficits[0] > deficits[1] > deficits[2] and deficits[2] < 0.05


@pytest.mark.slow
def test_hinge_slope_includes_theodorsen_inertia(monkeypatch):
    """The passive pitch hinge's known slope (added mass + Theodorsen's apparent inertia) gives
    the same accelerations as the general affine solve, which differentiates the moment."""
    from flapjax.dynamics import coupled

    v = flapjax.vehicle("robobee", n_strips=3, unsteady=True)
    u = v.controls.nominal
    n_act = coupled.actuator_size(v)
    z = jnp.concatenate([jnp.array([0.3, 40.0, 0.5, -300.0, 0.3, 40.0, 0.5, -300.0])[:n_act],
                         0.1 * jnp.arange(coupled.state_size(v) - n_act)])
    t = 0.3 / float(1.0 / v.period(u))
    _, fast = coupled.tethered_accelerations(v, t, z, u)
    monkeypatch.setattr(coupled, "_one_per_member", lambda *a: False)
    _, general = coupled.tethered_accelerations(v, t, z, u)
    np.testing.assert_allclose(np.asarray(jnp.stack(fast)), np.asarray(jnp.stack(general)),
                               rtol=1e-10)


@pytest.mark.slow
def test_samara_hover_modes():
    """The hover is an equilibrium of the linearised field (f(x₀) = 0), the constraint
    |g_b| = 1 gives one zero eigenvalue, and the pitch-rate physics (Theodorsen's moment, the
    ¾-chord downwash) damps rotation about the blade span: the span-rate entry and the
    least-stable real part both fall."""
    from flapjax.vehicles.samara import modes

    qs = modes.hover_modes(spinning.spinning_vehicle(n_strips=6))
    us_v = spinning.spinning_vehicle(n_strips=6, unsteady=True)
    us_ = modes.hover_modes(us_v)
    assert qs.eigenvalues.shape == (9,) and us_.eigenvalues.shape == (9 + 2 * 6 * 2,)
    for m in (qs, us_):
        assert np.min(np.abs(m.eigenvalues)) < 1e-8 * np.max(np.abs(m.eigenvalues))
    dyn = FlightDynamics(us_v)
    u = jnp.asarray([us_.hover.thrust, 0.0])
    y = dyn.with_steady_aero(0.0, spinning.hover_state(us_.hover.omega_z), u)
    x0 = jnp.concatenate([jnp.zeros(3), y[10:13], jnp.array([0.0, 0.0, 1.0]), y[13:]])
    f = np.asarray(modes.reduced_field(dyn, x0, u))
    assert np.max(np.abs(f[:6])) < 1e-9 and np.max(np.abs(f[9:])) < 1e-9
    i = qs.state_names.index("omega_y")
    assert us_.A[i, i] < qs.A[i, i]
    assert us_.eigenvalues[0].real < qs.eigenvalues[0].real
    assert qs.hover.omega_z == pytest.approx(us_.hover.omega_z, rel=1e-10)  # steady: same hover
    # why the blade-element hover diverges where the lumped model's holds (modes docstring): the
    # spin axis is the intermediate principal axis, and only the lumped model's rotational
    # damping c, isotropic, acts about the blade's span; put on the strips' Jacobian it leaves
    # no eigenvalue more than 1 /s above the lumped model's least-stable mode
    from flapjax.vehicles.samara.preset import spinning_inertia

    for inertia in (np.diag(np.asarray(us_v.inertia_b)), np.diag(np.asarray(spinning_inertia()))):
        assert inertia[0] > inertia[2] > inertia[1]
    lumped = modes.lumped_modes(6)
    for m in (qs, us_):
        assert m.eigenvalues[0].real > 10.0 and abs(m.eigenvalues[0].imag) == 0.0
        damped = m.A.copy()
        damped[i, i] -= modes.lumped_span_damping(6)
        assert np.linalg.eigvals(damped).real.max() < lumped[1].real + 1.0


@pytest.mark.slow
def test_apparent_mass_has_no_mean_force():
    """The apparent-mass force is −d/dt of the apparent momentum: over a periodic wingbeat on a
    body at rest its mean vanishes (the circulatory part is the same with it or without it)."""
    on = flapjax.vehicle("hawkmoth", n_strips=3, unsteady=us.Wagner())
    off = flapjax.vehicle("hawkmoth", n_strips=3, unsteady=us.Wagner(apparent_mass=False))
    f_on = np.asarray(flapjax.averaged_wrench(on, n_samples=128))[:3]
    f_off = np.asarray(flapjax.averaged_wrench(off, n_samples=128))[:3]
    np.testing.assert_allclose(f_on, f_off, atol=1e-6 * float(on.weight))
