import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.aero.coefficients import ThinPlate
from flapjax.analysis.averaging import cycle_average, quadrature


@pytest.mark.parametrize("method,breaks,tol", [("trapezoid", None, 1e-14),
                                               ("gauss", (0.25, 0.75), 1e-12)])
def test_rules_integrate_trigonometric_polynomials(method, breaks, tol):
    phase, weight = quadrature(32, method, breaks)
    np.testing.assert_allclose(weight.sum(), 1.0, rtol=1e-15)
    for k in range(1, 8):
        np.testing.assert_allclose(weight @ np.cos(2 * np.pi * k * phase), 0.0, atol=tol)
    np.testing.assert_allclose(weight @ np.sin(2 * np.pi * phase) ** 2, 0.5, rtol=1e-14)


def test_cycle_average_of_a_pytree():
    out = cycle_average(lambda t: {"a": jnp.sin(t) ** 2, "b": jnp.stack([t * 0 + 1.0, jnp.cos(t)])},
                        2 * np.pi, 16)
    np.testing.assert_allclose(out["a"], 0.5, rtol=1e-14)
    np.testing.assert_allclose(out["b"], [1.0, 0.0], atol=1e-15)


def test_bad_rules_are_named():
    with pytest.raises(ValueError, match="n_samples"):
        quadrature(1)
    with pytest.raises(ValueError, match="multiple of 2"):
        quadrature(33, "gauss", (0.25, 0.75))
    with pytest.raises(ValueError, match="unknown averaging method"):
        quadrature(8, "simpson")


def _errors(v, ns, method, **kw):
    ref = np.asarray(flapjax.averaged_wrench(v, n_samples=512, method="gauss", **kw))
    scale = np.abs(ref).max()
    return np.array([np.abs(np.asarray(flapjax.averaged_wrench(v, n_samples=n, method=method, **kw))
                            - ref).max() / scale for n in ns])


@pytest.mark.slow
def test_gauss_rule_converges_spectrally_in_hover(hawkmoth):
    """Splitting at stroke reversal makes each piece analytic: error falls exponentially."""
    errs = _errors(hawkmoth, [16, 32, 64, 128], "gauss")  # observed 2e-4, 5e-7, 1e-12, 2e-15
    assert errs[-1] < 1e-13
    # exponential: log-error roughly linear in n, each doubling at least squares the error
    assert np.all(errs[1:-1] < errs[:-2] ** 1.5)


@pytest.mark.slow
def test_trapezoid_rule_in_hover_is_algebraic(hawkmoth):
    """|U| U is not smooth where the stroke reverses, so the uniform rule is algebraic there."""
    errs = _errors(hawkmoth, [32, 64, 128, 256], "trapezoid")
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all((orders > 3.5) & (orders < 5.0))  # observed ≈ 4: algebraic, not spectral
    assert errs[-1] < 1e-7


@pytest.mark.slow
def test_trapezoid_rule_is_spectral_for_a_smooth_integrand_in_forward_flight(hawkmoth):
    """Forward flight keeps U ≠ 0 all beat; with coefficients smooth on the whole circle
    (thin plate) the integrand is analytic and the uniform rule converges exponentially.
    (Fits extended by flat-plate symmetry have kinks at 0° and 90°, met in forward flight.)"""
    v = eqx.tree_at(lambda v: v.aero.coefficients, hawkmoth, ThinPlate())
    # 2 m/s along the body's long axis, 55° out of the stroke plane: the normal inflow never
    # lets a strip's air speed vanish
    tilt = np.radians(55.0)
    kw = dict(velocity_b=2.0 * jnp.array([np.cos(tilt), 0.0, np.sin(tilt)]))
    ref = np.asarray(flapjax.averaged_wrench(v, n_samples=512, method="trapezoid", **kw))
    errs = [np.abs(np.asarray(flapjax.averaged_wrench(v, n_samples=n, method="trapezoid", **kw))
                   - ref).max() / np.abs(ref).max() for n in (16, 32, 64, 128)]
    assert errs[-1] < 1e-13  # observed 4e-3, 6e-5, 8e-9, 7e-16
    assert errs[2] < errs[1] ** 1.5 and errs[1] < errs[0] ** 1.5


@pytest.mark.slow
def test_jit_cache_follows_each_vehicle_object():
    """Vehicles of one structure share a compiled function but never each other's arrays;
    a collected vehicle leaves the per-object cache, and traced vehicles never enter it."""
    import gc

    import jax

    from flapjax.analysis import dispatch

    a = flapjax.vehicle("hawkmoth", rho=1.225)
    b = flapjax.vehicle("hawkmoth", rho=2.45)
    w_a = np.asarray(flapjax.averaged_wrench(a, None, 16))
    w_b = np.asarray(flapjax.averaged_wrench(b, None, 16))
    np.testing.assert_allclose(w_b, 2.0 * w_a, rtol=1e-12)  # every force ∝ ρ
    np.testing.assert_allclose(flapjax.averaged_wrench(a, None, 16), w_a, rtol=0)
    assert dispatch._FLAT.get(b) is not None
    key = id(b)
    del b
    gc.collect()
    assert key not in dispatch._FLAT.ids()  # (other collected objects may leave with it)
    n = len(dispatch._FLAT)
    lift = jax.jit(lambda rho: flapjax.averaged_wrench(a.replace(aero=eqx.tree_at(
        lambda m: m.rho, a.aero, rho)), None, 16)[2])
    np.testing.assert_allclose(lift(2.45), w_b[2], rtol=1e-12)
    assert len(dispatch._FLAT) == n


def test_a_body_at_rest_given_as_zeros_is_the_call_without_it(hawkmoth):
    """``velocity_b = omega_b = 0`` given explicitly is the body at rest: the same compiled
    program as leaving them out (a report passing the hover's reference velocity compiles
    nothing new)."""
    from flapjax.analysis import dispatch

    w = np.asarray(flapjax.averaged_wrench(hawkmoth, None, 16))
    (jitted,) = [f for (fn, static), f in dispatch._flatten(hawkmoth)[2].items()
                 if fn.__name__ == "_average" and static[0] == 16]
    n = jitted._cache_size()
    z = np.zeros(3)
    again = flapjax.averaged_wrench(hawkmoth, None, 16, velocity_b=z, omega_b=z)
    assert jitted._cache_size() == n
    np.testing.assert_array_equal(np.asarray(again), w)
