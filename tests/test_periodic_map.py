"""The periodic-map analysis: fixed points by Newton (optimistix) and Floquet multipliers."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from flapjax import status as st
from flapjax.analysis import periodic_map as pm
from flapjax.status import ShootingError

A = np.array([[0.5, 0.2, 0.0], [-0.3, 0.8, 0.1], [0.0, 0.4, -0.6]])


def linear(x, b):
    return jnp.asarray(A) @ x + b


def test_linear_map_fixed_point_and_multipliers_are_exact():
    b = jnp.array([1.0, 2.0, -0.5])
    fp = pm.fixed_point(linear, jnp.zeros(3), b, tol=1e-12)
    want = np.linalg.solve(np.eye(3) - A, np.asarray(b))
    assert fp.converged and st.name(fp.status) == "successful"
    np.testing.assert_allclose(np.asarray(fp.value), want, rtol=0, atol=1e-14)
    assert float(fp.residual_max) < 1e-14
    fl = pm.floquet_multipliers(linear, fp.value, b)
    np.testing.assert_allclose(np.asarray(fl.monodromy), A, rtol=0, atol=0)
    np.testing.assert_allclose(np.asarray(fl.image), want, atol=1e-14)
    mu = np.linalg.eigvals(A)
    mu = mu[np.argsort(-np.abs(mu), kind="stable")]
    np.testing.assert_allclose(np.asarray(fl.multipliers), mu, atol=1e-15)
    assert np.all(np.diff(np.abs(np.asarray(fl.multipliers))) <= 0)  # largest modulus first
    # a rotation by 0.3 rad shrunk by 0.9: the complex pair 0.9 e^{±0.3i}
    c, s = np.cos(0.3), np.sin(0.3)
    rot = 0.9 * jnp.array([[c, -s], [s, c]])
    fl = pm.floquet_multipliers(lambda x, _: rot @ x, jnp.zeros(2))
    np.testing.assert_allclose(np.sort_complex(np.asarray(fl.multipliers)),
                               [0.9 * np.exp(-0.3j), 0.9 * np.exp(0.3j)], atol=1e-15)
    np.testing.assert_allclose(float(fl.spectral_radius), 0.9, atol=1e-15)


def logistic_period(x, args):
    """One period ``T`` of ``ẋ = r x (1 − x/K)`` by diffrax (fixed Tsit5 steps)."""
    r, k, t = args
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(lambda _, y, a: a[0] * y * (1.0 - y / a[1])), diffrax.Tsit5(), 0.0, t,
        t / 64, x, args=(r, k), stepsize_controller=diffrax.ConstantStepSize(),
        adjoint=diffrax.ForwardMode(), saveat=diffrax.SaveAt(t1=True))
    return sol.ys[-1]


def coupled(x, args):
    """Two logistic flows, the second pushed by ``sin(x₀ − K₀)`` (zero on the fixed point)."""
    r, k, t = args
    y = logistic_period(x, (r, k, t))
    return y.at[1].add(0.3 * jnp.sin(x[0] - k[0]))


@pytest.mark.slow
def test_nonlinear_flow_map_against_the_analytic_orbit():
    """Fixed point ``x = K`` of the logistic flow map; multipliers ``exp(−r T)`` (triangular)."""
    args = (jnp.array([1.5, 0.7]), jnp.array([2.0, 0.5]), 1.3)
    fp = pm.fixed_point(coupled, jnp.array([1.2, 0.8]), args, tol=1e-12)
    assert fp.converged and int(fp.iterations) < 10
    np.testing.assert_allclose(np.asarray(fp.value), [2.0, 0.5], rtol=0, atol=1e-12)
    fl = pm.floquet_multipliers(coupled, fp.value, args)
    want = np.exp(-np.array([1.5, 0.7]) * 1.3)
    # 64 Tsit5 steps: the flow's own error (~1e-10), not the analysis's
    np.testing.assert_allclose(np.sort(np.asarray(fl.multipliers).real), np.sort(want), rtol=1e-8)
    assert np.all(np.asarray(fl.multipliers).imag == 0)
    np.testing.assert_allclose(float(fl.monodromy[1, 0]), 0.3, atol=1e-12)


def twisted(x, a):
    return jnp.stack([0.5 * x[0] + a[0] * jnp.cos(x[1]),
                      0.3 * x[1] + a[1] * jnp.sin(x[0]) + a[0] * a[1]])


@pytest.mark.slow
def test_fixed_point_derivative_matches_central_differences():
    """``jax.jacfwd`` through the implicit adjoint against float64 central differences."""
    a0 = np.array([0.8, -0.4])

    def solve(a):
        return pm.fixed_point(twisted, jnp.zeros(2), a, tol=1e-12, rtol=1e-13, atol=1e-13).value

    solve_jit = jax.jit(solve)
    jac = np.asarray(jax.jacfwd(solve_jit)(jnp.asarray(a0)))
    h = 1e-6
    fd = np.stack([(np.asarray(solve_jit(a0 + h * e)) - np.asarray(solve_jit(a0 - h * e))) / (2 * h)
                   for e in np.eye(2)], axis=1)
    np.testing.assert_allclose(jac, fd, rtol=0, atol=1e-8)
    # the implicit function theorem itself: (1 − ∂P/∂x) dx*/da = ∂P/∂a
    x = solve_jit(jnp.asarray(a0))
    px = np.asarray(jax.jacfwd(twisted)(x, jnp.asarray(a0)))
    pa = np.asarray(jax.jacfwd(twisted, argnums=1)(x, jnp.asarray(a0)))
    np.testing.assert_allclose((np.eye(2) - px) @ jac, pa, atol=1e-13)
    # vmap over parameters: one batched solve
    batch = jax.vmap(solve)(jnp.stack([a0, 1.1 * a0]))
    np.testing.assert_allclose(np.asarray(batch[0]), np.asarray(x), atol=1e-14)


def test_the_solvers_own_jacobian_gives_exact_first_and_second_derivatives():
    """The evaluated Newton hands its Jacobian at the root to the implicit derivative; a
    derivative of that derivative (a linearisation about a trim, differentiated) still
    pushes tangents through ∂P/∂x.  Both orders against central differences of the one below,
    and the first order equal to the operator optimistix builds from the map."""
    a0 = jnp.asarray([0.8, -0.4])

    def solve(a, evaluated):
        solver = pm.JacobianNewton(rtol=1e-13, atol=1e-13, evaluated=evaluated)
        return pm.fixed_point(twisted, jnp.zeros(2), a, solver=solver, tol=1e-12).value

    first = jax.jit(jax.jacfwd(lambda a: solve(a, True)))
    np.testing.assert_allclose(np.asarray(first(a0)),
                               np.asarray(jax.jacfwd(lambda a: solve(a, False))(a0)),
                               rtol=0, atol=1e-14)
    second = np.asarray(jax.jacfwd(jax.jacfwd(lambda a: solve(a, True)))(a0))
    h = 1e-5
    fd = np.stack([(np.asarray(first(a0 + h * e)) - np.asarray(first(a0 - h * e))) / (2 * h)
                   for e in np.eye(2)], axis=-1)
    assert np.abs(second).max() > 1e-3
    np.testing.assert_allclose(second, fd, rtol=0, atol=1e-8)


def test_free_input_as_an_extra_unknown():
    """The hover orbit's shape: a state and a free input, solved for closure and one more equation."""

    def residual(P, z, _):
        x, a = z[:2], z[2:]
        return jnp.concatenate([P(x, jnp.concatenate([a, jnp.array([0.4])])) - x, x[:1] - 0.2])

    fp = pm.fixed_point(twisted, jnp.array([0.0, 0.0, 0.0]), residual=residual, tol=1e-12)
    x, a0 = np.asarray(fp.value[:2]), float(fp.value[2])
    assert fp.converged and abs(x[0] - 0.2) < 1e-13
    np.testing.assert_allclose(np.asarray(twisted(jnp.asarray(x), jnp.array([a0, 0.4]))), x,
                               atol=1e-13)


def drift(x, _):
    return x + 1.0 + 0.1 * jnp.sin(x)  # P(x) − x = 1 + 0.1 sin x never vanishes


def test_a_map_without_fixed_point_is_reported():
    fp = pm.fixed_point(drift, jnp.zeros(1), tol=1e-9, max_steps=8, throw=False)
    assert not fp.converged
    assert st.name(fp.status) in ("nonlinear_max_steps_reached", "nonlinear_divergence")
    assert float(fp.residual_max) > 0.8
    with pytest.raises(ShootingError, match=r"drift map fixed point did not converge \(status "
                       r"nonlinear_.*max \|residual\| = .*e\+00 > tol 1.0e-09 \(largest component "
                       r"x = ") as info:
        pm.fixed_point(drift, jnp.zeros(1), tol=1e-9, max_steps=8, what="drift map fixed point",
                       names=("x",))
    assert not st.ok(info.value.status)
    # under jit the error is raised in the trace, naming the residual's decade
    with pytest.raises(Exception, match=r"did not converge: residual ~ 1e\+00"):
        eqx.filter_jit(lambda x0: pm.fixed_point(drift, x0, tol=1e-9, max_steps=8).value)(
            jnp.zeros(1))
    # no tolerance given: the solver's own verdict
    fp = pm.fixed_point(drift, jnp.zeros(1), max_steps=8, throw=False)
    assert not fp.converged


def test_monitoring_sees_each_newton_iterate():
    seen = []
    with pm.monitoring(lambda r: seen.append(float(np.max(np.abs(r))))):
        fp = pm.fixed_point(twisted, jnp.zeros(2), jnp.array([0.8, -0.4]), tol=1e-12,
                            monitor=True)
    assert len(seen) == int(fp.iterations) and seen[0] > 1e-2 and seen[-1] < 1e-6
    pm.fixed_point(twisted, jnp.zeros(2), jnp.array([0.8, -0.4]), monitor=True)  # no sink: quiet
    assert len(seen) == int(fp.iterations)


def test_newton_from_the_host_takes_the_same_iterates():
    """fixed_point_stepped: one jitted step per iterate, each residual reported as it comes,
    the same iterates, count and solution as the traced solve; no host callback compiled."""
    seen = []

    def residual(P, z, b):
        return P(z, b) - z

    b = jnp.array([0.8, -0.4])
    traced = pm.fixed_point(twisted, jnp.zeros(2), b, residual=residual, tol=1e-12)
    host = pm.fixed_point_stepped(twisted, jnp.zeros(2), b, residual=residual, tol=1e-12,
                                  progress=lambda r: seen.append(float(np.max(np.abs(r)))))
    assert host.converged and int(host.iterations) == int(traced.iterations) == len(seen)
    np.testing.assert_allclose(np.asarray(host.value), np.asarray(traced.value), rtol=0,
                               atol=1e-15)
    assert seen[0] > 1e-2 and seen[-1] < 1e-10
    fn = pm._Residual(twisted, residual)
    text = pm._host_step.lower(fn, jnp.zeros(2), b, pm.lx.AutoLinearSolver(well_posed=None))
    assert "callback" not in text.as_text()
    stuck = pm.fixed_point_stepped(drift, jnp.zeros(1), tol=1e-9, max_steps=8)
    assert not stuck.converged and int(stuck.iterations) == 8
