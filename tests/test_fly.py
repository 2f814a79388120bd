"""Controlled flight as one pure function: ``flapjax.fly`` under jit, vmap and grad.

Exact cases first (a sampled scalar loop whose discrete map is known in closed
form), then the hawkmoth under the sampled LQR: ``fly`` against the host driver
``simulate``, ``vmap`` against a Python loop, and the gradient of a tracking cost
with respect to the gain matrix against float64 central differences.
"""

from __future__ import annotations

from typing import ClassVar

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax import status as st
from flapjax.control.base import AbstractController, CosineHold, WingbeatMean, evaluate


class Integrator(eqx.Module):
    """``ẏ = u``: a sampled loop on it has an exact discrete map."""

    state_names: tuple = eqx.field(static=True, default=("y",))

    def __call__(self, t, y, u):
        return u

    def period(self, u):
        return jnp.asarray(0.1)


class Proportional(AbstractController):
    """``u = k (r − y)``, ``r`` the reference (0 without one); info: the measured state."""

    k: jnp.ndarray

    def __call__(self, t, y, reference, memory):
        r = evaluate(reference, t)
        r = jnp.zeros_like(y) if r is None else r
        return self.k * (r - y), memory, {"measured": y}


class Ramp(eqx.Module):
    def __call__(self, t):
        return jnp.atleast_1d(2.0 * t)


DT, T1 = 0.1, 1.0


@pytest.mark.slow
def test_sampled_loop_is_the_exact_discrete_map():
    """Zero-order hold over ``dt``: ``y_{k+1} = (1 − k dt) y_k``; saved states in between are linear."""
    f = flapjax.fly(Integrator(), Proportional(jnp.asarray(3.0)), jnp.ones(1), T1, saves=4)
    n = round(T1 / DT)
    samples = np.asarray(f.y[::4, 0])
    np.testing.assert_allclose(samples, (1 - 3.0 * DT) ** np.arange(n + 1), rtol=1e-12)
    np.testing.assert_allclose(f.t[::4], DT * np.arange(n + 1), atol=1e-15)
    assert f.y.shape == (4 * n + 1, 1) and f.u.shape == (4 * n + 1, 1)
    assert bool(f.converged) and float(f.t_fail) == np.inf
    # the controls are held: constant within each interval, the law at its start
    np.testing.assert_allclose(np.asarray(f.u[1:5, 0]), -3.0)
    np.testing.assert_allclose(np.asarray(f.info["measured"][:, 0]), samples[:-1], rtol=1e-12)


@pytest.mark.slow
def test_gradient_in_the_gain_is_the_analytic_one():
    """``d y_N / d k = −N dt (1 − k dt)^{N−1}``: reverse and forward mode through the whole loop."""
    n = round(T1 / DT)

    def final(c, adjoint=None):
        return flapjax.fly(Integrator(), c, jnp.ones(1), T1, adjoint=adjoint).y[-1, 0]

    g = eqx.filter_grad(final)(Proportional(jnp.asarray(3.0)))
    exact = -n * DT * (1 - 3.0 * DT) ** (n - 1)
    np.testing.assert_allclose(float(g.k), exact, rtol=1e-10)
    tangent = jax.jvp(lambda k: final(Proportional(k), diffrax.ForwardMode()),
                      (jnp.asarray(3.0),), (jnp.asarray(1.0),))[1]
    np.testing.assert_allclose(float(tangent), exact, rtol=1e-10)


@pytest.mark.slow
def test_vmap_over_gain_leaves_and_references():
    gains = jnp.asarray([0.5, 3.0, 7.0])
    batched = eqx.filter_vmap(
        lambda c: flapjax.fly(Integrator(), c, jnp.ones(1), T1).y[-1])(Proportional(gains))
    looped = jnp.stack([flapjax.fly(Integrator(), Proportional(k), jnp.ones(1), T1).y[-1]
                        for k in gains])
    np.testing.assert_allclose(np.asarray(batched), np.asarray(looped), rtol=1e-12)
    # a reference read at each sample: r(t_k) = 2 t_k, and the loop y_{k+1} = y_k + k dt (r_k − y_k)
    f = flapjax.fly(Integrator(), Proportional(jnp.asarray(5.0)), jnp.zeros(1), T1,
                    reference=Ramp(), saves=1)
    y = [0.0]
    for k in range(10):
        y.append(y[-1] + 5.0 * DT * (2.0 * k * DT - y[-1]))
    np.testing.assert_allclose(np.asarray(f.y[:, 0]), y, rtol=1e-12, atol=1e-14)


def test_wingbeat_mean_feedback_sees_the_interval_mean():
    """``ẏ = u`` with a held ``u``: the state is linear over an interval, its mean the midpoint."""
    f = flapjax.fly(Integrator(), WingbeatMean(Proportional(jnp.asarray(2.0))), jnp.ones(1), 0.3,
                    saves=2)
    y = np.asarray(f.y[::2, 0])
    seen = np.asarray(f.info["measured"][:, 0])
    np.testing.assert_allclose(seen[0], 1.0)
    np.testing.assert_allclose(seen[1:], 0.5 * (y[:-2] + y[1:-1]), rtol=1e-12)


class PathIntegrator(Integrator):
    """``ẏ = u(t)``, the controls taken as a function of time (``control_path``)."""

    control_path: ClassVar[bool] = True

    def __call__(self, t, y, u_path):
        return u_path(t)


def test_cosine_hold_is_the_exact_blend_and_a_flight_continues_from_its_end():
    """``ẏ = u`` under the raised-cosine hold: ``∫₀¹ (1 − cos πτ)/2 dτ = ½``, so
    ``y_{k+1} = y_k + dt (u_{k−1} + u_k)/2`` with ``u_k = −3 y_k`` and ``u_{−1}`` the start.
    A flight continued from its end (``y[-1]``, ``memory``, ``measured``) is the same flight."""
    ctrl = CosineHold(Proportional(jnp.asarray(3.0)), start=jnp.asarray([0.5]))
    kw = dict(control_dt=DT, saves=4, steps=16, solver=diffrax.Tsit5())
    f = flapjax.fly(PathIntegrator(), ctrl, jnp.ones(1), 0.6, **kw)
    y, u_prev = [1.0], 0.5
    for _ in range(6):
        u = -3.0 * y[-1]
        y.append(y[-1] + DT * 0.5 * (u_prev + u))
        u_prev = u
    np.testing.assert_allclose(np.asarray(f.y[::4, 0]), y, rtol=1e-9)
    # the controls reach each command at the end of its interval, from the last one
    np.testing.assert_allclose(np.asarray(f.u[4::4, 0]), -3.0 * np.asarray(f.y[:-1:4, 0]), rtol=1e-12)
    first = flapjax.fly(PathIntegrator(), ctrl, jnp.ones(1), 0.3, **kw)
    rest = flapjax.fly(PathIntegrator(), ctrl, first.y[-1], 0.6, t0=0.3, memory=first.memory,
                       measured=first.measured, **kw)
    np.testing.assert_allclose(np.asarray(rest.y), np.asarray(f.y[12:]), rtol=1e-13)


class Push(AbstractController):
    """``u = 1`` while ``y < 0.45``: a law that cannot act beyond that (its envelope)."""

    def __call__(self, t, y, reference, memory):
        return jnp.ones(1), memory, {}

    def envelope(self, t, y):
        return y[0] < 0.45


@pytest.mark.slow
def test_a_flight_that_leaves_the_envelope_ends_there_with_its_status():
    f = flapjax.fly(Integrator(), Push(), jnp.zeros(1), 1.0, steps=2, throw=False)
    assert st.name(f.status) == "outside_envelope"
    np.testing.assert_allclose(float(f.t_fail), 0.5)  # the first sample with y ≥ 0.45
    np.testing.assert_allclose(np.asarray(f.y[-1]), [0.5], rtol=1e-12)  # frozen there
    with pytest.raises(Exception, match="outside_envelope"):
        flapjax.fly(Integrator(), Push(), jnp.zeros(1), 1.0, steps=2)


class Blowup(eqx.Module):
    """``ẏ = y²``: from ``y(0) = 1`` the solution ``1/(1 − t)`` leaves every bound before ``t = 1``."""

    def __call__(self, t, y, u):
        return y * y

    def period(self, u):
        return jnp.asarray(0.25)


@pytest.mark.slow
def test_a_flight_that_fails_has_a_status_and_a_time():
    f = flapjax.fly(Blowup(), None, jnp.ones(1), 2.0, u=jnp.zeros(1), max_steps=64, throw=False)
    assert not bool(f.converged)
    assert st.name(f.status) in ("max_steps_reached", "nonfinite")
    np.testing.assert_allclose(float(f.t_fail), 0.75)  # the interval [0.75, 1.0] holds the pole
    assert np.all(np.isfinite(np.asarray(f.y)))
    last_good = np.asarray(f.y)[f.t <= 0.75 + 1e-12][-1]
    np.testing.assert_allclose(np.asarray(f.y)[f.t > 0.75], last_good[None].repeat(
        int(np.sum(f.t > 0.75)), 0))
    np.testing.assert_allclose(float(last_good[0]), 4.0, rtol=1e-5)
    with pytest.raises(Exception, match="fly: the flight failed"):
        flapjax.fly(Blowup(), None, jnp.ones(1), 2.0, u=jnp.zeros(1), max_steps=64)


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="AbstractController"):
        flapjax.fly(Integrator(), lambda t, y, m: (y, m), jnp.ones(1), 1.0)
    with pytest.raises(ValueError, match="t1 must be finite"):
        flapjax.fly(Integrator(), None, jnp.ones(1), -1.0, u=jnp.zeros(1))
    with pytest.raises(ValueError, match="y0 must be finite"):
        flapjax.fly(Integrator(), None, jnp.asarray([np.nan]), 1.0, u=jnp.zeros(1))
    with pytest.raises(ValueError, match="saves"):
        flapjax.fly(Integrator(), None, jnp.ones(1), 1.0, u=jnp.zeros(1), saves=0)


# --- the hawkmoth under the sampled LQR ---------------------------------------------------------


@pytest.fixture(scope="module")
def moth_loop(hawkmoth, trim):
    from flapjax.simulate import as_model, trim_state_vector

    ctrl = flapjax.lqr_controller(hawkmoth, trim)
    y0 = trim_state_vector(as_model(hawkmoth), trim.attitude_wb).at[0].add(2e-3)
    return ctrl, y0


@pytest.mark.slow
def test_fly_is_the_host_simulation(hawkmoth, moth_loop):
    ctrl, y0 = moth_loop
    f = flapjax.fly(hawkmoth, ctrl, y0, 0.2)
    tr = flapjax.simulate(hawkmoth, y0, 0.2, controller=ctrl)
    np.testing.assert_allclose(np.asarray(f.t), tr.t, atol=1e-15)
    np.testing.assert_allclose(np.asarray(f.y), tr.y, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.asarray(f.u), tr.u, rtol=0, atol=1e-12)
    assert int(f.num_steps) == tr.num_steps
    # the default start is rest in hover with every part on its steady state
    np.testing.assert_allclose(np.asarray(flapjax.initial_state(hawkmoth)),
                               np.asarray(as_model_hover(hawkmoth)))


def as_model_hover(vehicle):
    from flapjax.simulate import as_model

    return as_model(vehicle).hover_state()


@pytest.mark.slow
def test_vmap_over_initial_states_equals_a_loop(hawkmoth, moth_loop):
    ctrl, y0 = moth_loop
    Y0 = jnp.stack([y0, y0.at[2].add(1e-3), y0.at[7].add(-0.01)])
    batched = jax.vmap(lambda y: flapjax.fly(hawkmoth, ctrl, y, 0.2).y[-1])(Y0)
    looped = jnp.stack([flapjax.fly(hawkmoth, ctrl, y, 0.2).y[-1] for y in Y0])
    np.testing.assert_allclose(np.asarray(batched), np.asarray(looped), rtol=0, atol=1e-9)


@pytest.mark.slow
def test_gain_gradient_through_the_full_flight_matches_central_differences(hawkmoth, moth_loop):
    """``eqx.filter_grad`` of a position-error cost reaches ``K``; checked along a random direction."""
    ctrl, y0 = moth_loop
    opts = dict(rtol=1e-10, atol=1e-12)

    @eqx.filter_jit
    def cost(c):
        return jnp.sum(flapjax.fly(hawkmoth, c, y0, 0.2, **opts).y[:, :3] ** 2)

    g = eqx.filter_jit(eqx.filter_grad(cost))(ctrl)
    assert np.all(np.isfinite(np.asarray(g.K))) and float(jnp.max(jnp.abs(g.K))) > 0
    d = jax.random.normal(jax.random.PRNGKey(0), ctrl.K.shape)
    h = 1e-4
    shifted = [eqx.tree_at(lambda c: c.K, ctrl, ctrl.K + s * h * d) for s in (1, -1)]
    fd = (float(cost(shifted[0])) - float(cost(shifted[1]))) / (2 * h)
    exact = float(jnp.sum(g.K * d))
    print(f"directional derivative: grad {exact:.10g}, central differences {fd:.10g}")
    assert abs(fd - exact) <= 1e-5 * abs(exact)
