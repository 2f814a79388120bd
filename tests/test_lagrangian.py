"""The generic Lagrangian body + children: structure, conservation, round trips, cross-checks."""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import flapjax
from flapjax.dynamics import articulated as ar
from flapjax.dynamics import lagrangian as lg
from flapjax.dynamics import rigid_body as rb
from flapjax.dynamics.vehicle import FlightDynamics
from flapjax.simulate import as_model
from flapjax.vehicle import AbstractWingMasses

F = 10.0  # Hz, the synthetic bodies' beat


class Flapping(eqx.Module):
    """Three point masses sweeping up and down, moving outwards and back (kg, m)."""

    side: float = eqx.field(static=True)

    def __call__(self, t):
        a = 0.6 * jnp.sin(2 * jnp.pi * F * t)
        r = jnp.array([0.02, 0.05, 0.08]) * (1.0 + 0.2 * jnp.sin(2 * jnp.pi * F * t + 0.3))
        chord = jnp.array([0.0, 0.012, -0.006])  # not on one line: the cloud has full inertia
        pos = jnp.stack([0.01 * jnp.cos(a) + chord, self.side * r * jnp.cos(a), r * jnp.sin(a)], -1)
        return jnp.array([1e-4, 6e-5, 3e-5]), pos


class Tail(eqx.Module):
    """A rigid tail whose centre of mass and inertia change in time (kg, m, kg·m²)."""

    def __call__(self, t):
        s = jnp.sin(2 * jnp.pi * F * t)
        J = jnp.diag(jnp.array([1.0, 2.0 + s, 2.5 - 0.5 * s])) * 1e-7
        return jnp.asarray(2e-4), jnp.array([-0.03 - 0.005 * s, 0.0, 0.002 * s]), J


class Spin(eqx.Module):
    """Carrier: the tail hinged behind the root, yawing."""

    def __call__(self, t):
        return jnp.array([-0.02, 0.0, 0.0]), lg.exp_rotation(jnp.array([0.0, 0.0, 0.4]) *
                                                             jnp.sin(2 * jnp.pi * F * t))


def synthetic(gravity=9.81):
    root = lg.RigidMass(jnp.asarray(2e-3), jnp.array([0.003, 0.0, -0.002]),
                        jnp.diag(jnp.array([2e-7, 5e-7, 6e-7])))
    children = (lg.Child(lg.PointMasses(Flapping(1.0)), None, "wing"),
                lg.Child(lg.RigidMass(mass_fn=Tail()), Spin(), "tail"))
    return lg.Lagrangian(root, children, gravity)


def drag_load(model, t, y):
    """A velocity-dependent load on the root (N, N·m), to make the field non-trivial."""
    v, w = y[rb.VELOCITY], y[rb.OMEGA]
    load = lg.Load(lg.ROOT, jnp.array([[0.01, 0.0, 0.0]]), -1e-3 * v[None] * jnp.abs(v[None]),
                   -1e-6 * w[None])
    return model.load(jnp.zeros(model.size).at[0:3].set(y[rb.POSITION]), t, load)


class SyntheticField(eqx.Module):
    model: lg.Lagrangian
    loaded: bool = eqx.field(static=True, default=True)

    def __call__(self, t, y, args=None):
        m, _, _ = ar.root_coordinates(self.model.frozen(t), y)
        Q = drag_load(m, t, y) if self.loaded else jnp.zeros(m.size)
        return ar.free_root_rates(m, t, y, Q)

    def momentum(self, t, y):
        m, q, qd = ar.root_coordinates(self.model.frozen(t), y)
        return m.momentum(q, qd, t)


def random_state(rng, spin=5.0):
    q = rng.normal(size=4)
    return jnp.concatenate([jnp.asarray(rng.normal(size=3)), jnp.asarray(q / np.linalg.norm(q)),
                            jnp.asarray(rng.normal(size=3)), jnp.asarray(spin * rng.normal(size=3))])


@pytest.fixture(scope="module")
def hawkmoth():
    veh = flapjax.vehicle("hawkmoth", n_strips=3)
    return veh, veh.controls.nominal


@pytest.fixture(scope="module")
def hawk_at_state(hawkmoth):
    """One compiled function: both fields at a state, and inverse vs applied root forces."""
    veh, u = hawkmoth
    fd, af = FlightDynamics(veh), ar.ArticulatedFlight(veh)

    @eqx.filter_jit
    def at_state(t, y, dy):
        model, q, qd = af.coordinates(t, y, u)
        R = model.attitude_ref
        # accelerations of a sampled trajectory: p̈_w = R (v̇_b + ω × v_b), θ̈ = ω̇_b
        acc = R @ (dy[rb.VELOCITY] + jnp.cross(y[rb.OMEGA], y[rb.VELOCITY]))
        qdd = jnp.zeros_like(q).at[0:3].set(acc).at[3:6].set(dy[rb.OMEGA])
        return (fd(t, y, u), af(t, y, u), lg.inverse(model, q, qd, qdd, t)[:6],
                af.applied(t, y, u, model)[:6])

    return at_state, af


@pytest.mark.slow
def test_mass_matrix_symmetric_positive_definite():
    model = synthetic()
    rng = np.random.default_rng(1)
    q, qd = jnp.asarray(0.3 * rng.normal(size=model.size)), jnp.asarray(rng.normal(size=model.size))
    M = eqx.filter_jit(model.mass_matrix)(q, 0.013)
    assert M.shape == (18, 18)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
    assert np.linalg.eigvalsh(M).min() > 0
    # T = ½ q̇ᵀ M q̇ + (linear in q̇) + (explicit-time part): the quadratic part is M
    T = lambda s: model.kinetic_energy(q, s * qd, 0.013)  # noqa: E731
    quad = float(T(1.0) + T(-1.0) - 2 * T(0.0))
    assert quad == pytest.approx(float(qd @ M @ qd), rel=1e-12)


@pytest.mark.slow
def test_hawkmoth_lagrangian_equals_newton_euler(hawk_at_state):
    """The generic Lagrangian (wings as rigid children, constant inertia) = the Newton–Euler field."""
    at_state, _ = hawk_at_state
    rng = np.random.default_rng(0)
    for _ in range(3):
        y, t = random_state(rng), jnp.asarray(rng.uniform(0.0, 0.05))
        a, b = (np.asarray(x) for x in at_state(t, y, jnp.zeros(13))[:2])
        np.testing.assert_allclose(b[7:], a[7:], rtol=0, atol=1e-9 * np.abs(a[7:]).max())
        np.testing.assert_allclose(b[:7], a[:7], rtol=1e-14, atol=1e-14)


@pytest.mark.slow
def test_momentum_conserved_without_forces():
    """Noether: no aerodynamics, no gravity → P and H constant, with time-varying inertia."""
    field = SyntheticField(synthetic(gravity=0.0), loaded=False)
    y0 = rb.rigid_state(velocity_b=jnp.array([1.0, 0.2, -0.3]), omega_b=jnp.array([3.0, -2.0, 5.0]))
    ts = jnp.linspace(0.0, 1.0 / F, 5)

    @eqx.filter_jit
    def run(field, y0, ts):
        sol = diffrax.diffeqsolve(diffrax.ODETerm(field), diffrax.Tsit5(), 0.0, ts[-1], None, y0,
                                  saveat=diffrax.SaveAt(ts=ts), max_steps=4096,
                                  stepsize_controller=diffrax.PIDController(rtol=1e-10, atol=1e-12))
        return sol.ys, jax.vmap(field.momentum)(ts, sol.ys)

    ys, (P, H) = run(field, y0, ts)
    P, H = np.asarray(P), np.asarray(H)
    assert np.abs(np.asarray(ys[-1] - y0)).max() > 0.1  # the body did move and turn
    np.testing.assert_allclose(P, np.broadcast_to(P[0], P.shape), atol=1e-8 * np.abs(P[0]).max())
    np.testing.assert_allclose(H, np.broadcast_to(H[0], H.shape), atol=1e-8 * np.abs(H[0]).max())


@pytest.mark.slow
def test_round_trip_forward_then_inverse(hawkmoth, hawk_at_state):
    """Forward run driven by the blade-element forces; inverse mode on it returns those forces."""
    veh, u = hawkmoth
    at_state, af = hawk_at_state
    y0 = af.hover_state().at[rb.VELOCITY].set(jnp.array([0.3, 0.0, 0.1]))
    t1 = 0.5 * float(veh.period(u))
    sol = diffrax.diffeqsolve(diffrax.ODETerm(lambda t, y, a: af(t, y, u)), diffrax.Tsit5(), 0.0,
                              t1, None, y0, saveat=diffrax.SaveAt(dense=True), max_steps=8192,
                              stepsize_controller=diffrax.PIDController(rtol=1e-11, atol=1e-13))
    for t in np.random.default_rng(3).uniform(0.1 * t1, 0.9 * t1, 2):
        t = jnp.asarray(t)
        _, _, required, aero = (np.asarray(a) for a in at_state(t, sol.evaluate(t),
                                                                sol.derivative(t)))
        np.testing.assert_allclose(required, aero, rtol=0, atol=1e-6 * np.abs(aero).max())


@pytest.mark.slow
def test_inverse_path_matches_solve():
    """A smooth prescribed q(t): inverse forces fed to the partition solve give back q̈."""
    model = synthetic()

    def q_of_t(t):
        return jnp.concatenate([jnp.array([0.1 * t, 0.02 * jnp.sin(30 * t), 0.5 * t * t]),
                                0.3 * jnp.array([jnp.sin(20 * t), t, jnp.cos(10 * t) - 1]),
                                jnp.zeros(18)])

    @eqx.filter_jit
    def check(model, t):
        m = model.frozen(t)
        Q = lg.inverse_path(m, q_of_t, t[None])[0]
        dq = lambda s: jax.jvp(q_of_t, (s,), (jnp.ones_like(s),))[1]  # noqa: E731
        qd, qdd = jax.jvp(dq, (t,), (jnp.ones(()),))
        return lg.solve_partition(m, q_of_t(t), qd, qdd, t, Q, ar.ROOT_FREE), qdd[:6]

    got, want = check(model, jnp.asarray(0.021))
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-10)


@pytest.mark.slow
def test_forward_jacobian_matches_central_differences():
    field = SyntheticField(synthetic())
    y = random_state(np.random.default_rng(5), spin=2.0)
    t, i, j, h = 0.017, 11, 9, 1e-6  # ∂ ω̇_y / ∂ w

    @eqx.filter_jit
    def entries(field, y):
        # one traced copy of the field: jacfwd of the entry at 0, its values at ±h
        g = lambda s: field(t, y.at[j].add(s))[i]  # noqa: E731
        return jax.vmap(lambda s: (g(s), jax.jacfwd(g)(s)))(jnp.array([h, -h, 0.0]))

    values, derivs = entries(field, y)
    assert float(derivs[2]) == pytest.approx(float((values[0] - values[1]) / (2 * h)), rel=1e-6)


class TwoPoints(AbstractWingMasses):
    """A test part: one point per wing at the hinges (kg, m)."""

    mass: jnp.ndarray

    def points(self, vehicle, t, u):
        h = vehicle.surface.hinge_b
        x = jnp.stack([h, h * jnp.array([1.0, -1.0, 1.0])])[:, None, :]
        return jnp.full((2, 1), self.mass), x

    def body(self, vehicle):
        return jnp.asarray(1e-3), jnp.zeros(3), jnp.eye(3) * 1e-8


def test_dispatch_and_bad_input(hawkmoth):
    veh, _ = hawkmoth
    assert isinstance(as_model(veh), FlightDynamics)
    art = eqx.tree_at(lambda v: v.wing_masses, veh, TwoPoints(jnp.asarray(1e-5)),
                      is_leaf=lambda x: x is None)
    assert isinstance(as_model(art), ar.ArticulatedFlight)
    assert isinstance(as_model(art, wing_inertia=False), FlightDynamics)
    bad = np.array(rb.rigid_state())
    bad[8] = np.nan
    with pytest.raises(ValueError, match=r"x0\[8\] \(v\) = nan"):
        flapjax.simulate(art, bad, t1=0.01)
    with pytest.raises(ValueError, match="RigidMass.mass must be positive"):
        lg.RigidMass(jnp.asarray(-1e-3), jnp.zeros(3), jnp.eye(3))
    with pytest.raises(ValueError, match="positive semi-definite"):
        lg.RigidMass(jnp.asarray(1e-3), jnp.zeros(3), -jnp.eye(3))
