"""Hover trim: weight balance, attitude freedom, failures, batches, implicit gradients."""

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import flapjax
from flapjax.analysis.trim import TrimError, hover_trim, trim_batch, trim_residual
from flapjax.metadata import VehicleInfo


def world_force(v, r):
    w = np.asarray(flapjax.averaged_wrench(v, r.u, n_samples=r.n_samples))
    return np.asarray(r.attitude_wb) @ w[:3], w[3:]


def test_default_trim_balances_weight(hawkmoth, trim):
    assert bool(trim.converged)
    assert trim.free == ("phi_amp", "phi0", "alpha0")
    assert trim.equations == ("Fx", "Fz", "My") and trim.solver == "Newton"
    assert np.max(np.abs(np.asarray(trim.residual))) <= 1e-9
    # re-evaluating the public averaged wrench reproduces the balance
    f_w, m_b = world_force(hawkmoth, trim)
    np.testing.assert_allclose(f_w, [0.0, 0.0, float(hawkmoth.weight)], rtol=0, atol=1e-9)
    np.testing.assert_allclose(m_b, 0.0, atol=1e-9)
    # only the free inputs moved, and they stayed inside their ranges
    moved = np.flatnonzero(np.asarray(trim.u) != np.asarray(hawkmoth.controls.nominal))
    assert set(moved) <= {hawkmoth.controls.index(n) for n in trim.free}
    assert not np.any(np.asarray(trim.outside_range))
    assert 2 <= int(trim.iterations) <= 20


@pytest.mark.slow
def test_trim_with_pitch_free(hawkmoth):
    r = hover_trim(hawkmoth, free=("phi_amp", "alpha0", "pitch"))
    assert bool(r.converged) and r.solver == "Newton"
    f_w, m_b = world_force(hawkmoth, r)
    np.testing.assert_allclose(f_w, [0.0, 0.0, float(hawkmoth.weight)], atol=1e-9)
    np.testing.assert_allclose(m_b, 0.0, atol=1e-9)
    assert float(r.attitude[0]) == pytest.approx(float(r.value("pitch")))
    assert float(r.attitude[1]) == 0.0


@pytest.mark.slow
def test_non_square_trim_uses_least_squares(hawkmoth):
    r = hover_trim(hawkmoth, free=("phi_amp", "phi0", "alpha0", "pitch"))
    assert r.solver == "Levenberg-Marquardt"
    assert bool(r.converged)
    assert np.max(np.abs(np.asarray(r.residual))) <= 1e-9


@pytest.mark.slow
def test_impossible_trim_raises_a_readable_error(hawkmoth):
    heavy = 10 * float(hawkmoth.mass)
    with pytest.raises(TrimError) as info:
        hover_trim(hawkmoth, free=("phi_amp",), mass=heavy)
    msg = str(info.value)
    assert re.search(r"largest residual (Fx|Fz|My) = -?[0-9.e+-]+ N", msg), msg
    assert "phi_amp" in msg and "range 30 to 80 deg" in msg
    assert info.value.result is not None and not bool(info.value.result.converged)
    # without throwing, the status is returned
    r = hover_trim(hawkmoth, free=("phi_amp",), mass=heavy, throw=False)
    assert not bool(r.converged)
    # ten times the weight cannot be balanced inside phi_amp's limits: a real residual remains
    assert np.max(np.abs(np.asarray(r.residual))) > 1e-4


@pytest.mark.slow
def test_trim_within_ranges_option(hawkmoth):
    # 2 g trims inside the published ranges, 2.5 g needs phi_amp beyond 80 deg
    assert bool(hover_trim(hawkmoth, mass=2.0e-3, throw=False, bounds="ranges").converged)
    r = hover_trim(hawkmoth, mass=2.5e-3, throw=False, bounds="ranges")
    assert not bool(r.converged) and bool(r.outside_range[0])
    assert bool(hover_trim(hawkmoth, mass=2.5e-3, throw=False).converged)
    with pytest.raises(TrimError, match="phi_amp = 8"):
        hover_trim(hawkmoth, mass=2.5e-3, bounds="ranges")


@pytest.mark.slow
def test_batch_flags_failures_and_solves_the_rest(hawkmoth, trim):
    masses = jnp.array([1.0e-3, 1.456330e-3, 2.0e-3, 2.5e-3, 15e-3])
    b = trim_batch(hawkmoth, masses)
    ok = np.asarray(b.converged)
    assert ok.tolist() == [True, True, True, True, False]
    assert np.max(np.abs(np.asarray(b.residual)[ok])) <= 1e-9
    np.testing.assert_allclose(np.asarray(b.u)[1], np.asarray(trim.u), atol=1e-12)
    # stroke amplitude grows with weight
    assert np.all(np.diff(np.asarray(b.x)[:4, 0]) > 0)


def test_throw_under_vmap_is_refused(hawkmoth):
    with pytest.raises(ValueError, match="throw=False"):
        jax.vmap(lambda m: hover_trim(hawkmoth, mass=m).x)(jnp.array([1e-3, 2e-3]))


@pytest.mark.slow
def test_trim_gradient_wrt_mass_matches_finite_differences(hawkmoth):
    m0 = float(hawkmoth.mass)
    dx = jax.jacfwd(lambda m: hover_trim(hawkmoth, mass=m, throw=False).x)(jnp.asarray(m0))
    h = 1e-4 * m0
    xp = np.asarray(hover_trim(hawkmoth, mass=m0 + h).x)
    xm = np.asarray(hover_trim(hawkmoth, mass=m0 - h).x)
    fd = (xp - xm) / (2 * h)
    np.testing.assert_allclose(np.asarray(dx), fd, rtol=1e-5)
    assert np.all(np.isfinite(np.asarray(dx)))


def test_bad_options_name_the_problem(hawkmoth):
    with pytest.raises(ValueError, match="unknown input 'flap'"):
        hover_trim(hawkmoth, free=("flap",))
    with pytest.raises(ValueError, match="twice"):
        hover_trim(hawkmoth, free=("phi_amp", "phi_amp"))
    with pytest.raises(ValueError, match="unknown trim equation"):
        hover_trim(hawkmoth, equations=("Lift",))
    with pytest.raises(ValueError, match="vehicle 'custom' declares no default trim inputs"):
        hover_trim(eqx_rename(hawkmoth, "custom", info=VehicleInfo()))


def eqx_rename(v, name, **fields):
    import dataclasses

    return dataclasses.replace(v, name=name, **fields)


def test_defaults_come_from_the_vehicle_not_its_name(hawkmoth, trim):
    """A renamed vehicle keeps the trim inputs its preset attached to it."""
    r = hover_trim(eqx_rename(hawkmoth, "renamed"))
    assert r.free == trim.free
    np.testing.assert_allclose(np.asarray(r.x), np.asarray(trim.x), rtol=1e-12)


def test_residual_is_weight_plus_aero(hawkmoth, trim):
    from flapjax.analysis.trim import make_problem

    p = make_problem(hawkmoth, None, hawkmoth.controls.nominal)
    x0 = jnp.asarray(hawkmoth.controls.nominal)[jnp.array(p.input_index)]
    r = np.asarray(jax.jit(lambda x: trim_residual(p, hawkmoth, hawkmoth.controls.nominal, x))(x0))
    w = np.asarray(flapjax.averaged_wrench(hawkmoth, n_samples=p.n_samples))
    g_b = np.asarray(hawkmoth.attitude_wb).T @ np.array([0.0, 0.0, -hawkmoth.gravity])
    np.testing.assert_allclose(r, w + np.concatenate([float(hawkmoth.mass) * g_b, np.zeros(3)]),
                               atol=1e-15)


@pytest.mark.slow
@settings(deadline=None, max_examples=6)
@given(mass_g=st.floats(1.0, 2.5))
def test_trim_balances_any_mass_in_range(hawkmoth, mass_g):
    r = hover_trim(hawkmoth, mass=mass_g * 1e-3)
    v = hawkmoth.replace(mass=jnp.asarray(mass_g * 1e-3))
    f_w, _ = world_force(v, r)
    np.testing.assert_allclose(f_w, [0.0, 0.0, mass_g * 1e-3 * hawkmoth.gravity], atol=1e-9)


@pytest.mark.slow
def test_trim_failure_status_and_message(hawkmoth):
    """A trim that runs out of Newton steps: a message with throw=True, the status with throw=False."""
    from flapjax import status as st

    with pytest.raises(TrimError, match=r"status nonlinear_max_steps_reached.*largest residual"
                       r".*or raise max_steps") as info:
        hover_trim(hawkmoth, max_steps=1)
    assert st.name(info.value.status) == "nonlinear_max_steps_reached"
    r = hover_trim(hawkmoth, max_steps=1, throw=False)
    assert st.name(r.status) == "nonlinear_max_steps_reached" and not bool(r.converged)
    heavy = hover_trim(hawkmoth, free=("phi_amp",), mass=10 * float(hawkmoth.mass), throw=False)
    assert st.name(heavy.status) == "residual_too_large"
    b = trim_batch(hawkmoth, jnp.array([1.456330e-3, 15e-3]))
    # ten times the mass has no trim: the row fails on its own (since the traced presets its
    # Newton runs out of steps beyond the limits instead of stopping outside them)
    names = st.name(b.status).tolist()
    assert names[0] == "successful" and names[1] in ("outside_limits",
                                                     "nonlinear_max_steps_reached")
    assert not bool(b.converged[1])
    assert bool(hover_trim(hawkmoth).to_dict()["status"] == "successful")
