"""A generic Lagrangian multibody model: a free root body and child bodies with moving mass.

Coordinates
-----------
``q = (p_w, θ, d_1, φ_1, …, d_N, φ_N)`` (``6 + 6N``; m and rad).  The root body
(frame B) sits at ``p_w`` (world position of its origin O) with attitude
``R_wb = R_ref exp([θ]×)``: a *local rotation-vector chart* centred on the
reference attitude ``attitude_ref`` (a field).  The chart is regular for
``|θ| < 2π`` (unique for ``|θ| < π``); the forward field re-centres it on the
current attitude at every evaluation (``θ = 0``, ``θ̇ = ω_b``, ``θ̈ = ω̇_b``), so
free flight never meets its singularity.  Child k has frame K with origin
``r_k = r̄_k(t) + d_k`` (B coordinates) and ``R_bk = R̄_k(t) exp([φ_k]×)``: 6
coordinates relative to the root about a prescribed *carrier* motion
``(r̄_k, R̄_k)(t)`` (default the root frame itself).  Prescribed wing motion lives
in the carrier (``d = φ = 0``) or in prescribed values of ``(d, φ)(t)``.

Mass
----
:class:`RigidMass`: mass, centre of mass and inertia about it, in the body's
frame, constant arrays or an equinox Module ``t -> (m, c, J)`` (a rigid body
whose mass properties vary in time; the kinetic energy is
``½ m |ẋ_c|² + ½ ωᵀ J ω``).  :class:`PointMasses`: ``t -> (m_i, ρ_i)``, points
that move in the body's frame (bones following wing segments); the kinetic
energy ``½ Σ m_i |ẋ_i|²`` is exact, including the cloud's own relative angular
momentum.  Either way the mass properties at time t are available
(:func:`mass_properties`: mass, CoM, inertia, principal axes).

Equations
---------
``T(q, q̇, t)`` from the bodies' world velocities (``jax.jvp`` of their poses
along ``(q̇, 1)``), ``V(q, t) = Σ m g z_c``.  Lagrange's equations
``d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q = Q`` are evaluated without the Christoffel
tensor: the left side at ``(q, q̇, q̈, t)`` is one ``jvp`` of ``∂T/∂q̇`` along
``(q̇, q̈, 1)`` minus ``∂T/∂q`` (:meth:`Lagrangian.inertial`); it is affine in
``q̈`` with matrix ``M(q, t) = ∂²T/∂q̇²`` (:meth:`Lagrangian.mass_matrix`).
Applied forces enter by virtual work (:meth:`Lagrangian.load`):
``Q = Σ (∂ẋ_i/∂q̇)ᵀ F_i + (∂ω_k/∂q̇)ᵀ M_k``.  T is invariant under a global
translation and rotation at every t, so without applied forces the total
linear and angular momentum (:meth:`Lagrangian.momentum`) are conserved even
with time-varying inertia (Noether).
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.dynamics.rigid_body import quat_exp, rotation
from flapjax.frames import vee

ROOT = -1  # body index of the root in loads


def exp_rotation(rotvec):
    """``exp([θ]×)`` (smooth at zero, to the second derivative needed by the equations)."""
    return rotation(quat_exp(rotvec))


def _check_concrete(value, what: str, *, positive=False):
    """NumPy checks of a concrete mass array (traced values pass)."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, jax.errors.TracerArrayConversionError, jax.errors.ConcretizationTypeError):
        return
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} must be finite, got {a.tolist()}")
    if positive and np.any(a <= 0):
        raise ValueError(f"{what} must be positive, got {a.tolist()} kg")


class MassModel(eqx.Module):
    """Mass of one body in its own frame, a function of time (see module docstring)."""

    @abc.abstractmethod
    def kinetic(self, pose, q, qd, t):
        """Kinetic energy (J) for ``pose(q, t) -> (x_w, R_wk)``."""

    @abc.abstractmethod
    def com(self, pose, q, t):
        """``(mass, world centre of mass)``."""

    @abc.abstractmethod
    def momentum(self, pose, q, qd, t):
        """Linear momentum and angular momentum about the world origin, W."""

    @abc.abstractmethod
    def properties(self, t):
        """``(mass, CoM (3,), inertia about the CoM (3, 3))`` in the body's frame."""


def _velocity(f, q, qd, t):
    """Value and time derivative of ``f(q, t)`` along ``(q̇, 1)``."""
    return jax.jvp(f, (q, t), (qd, jnp.ones_like(t)))


class RigidMass(MassModel):
    """Mass ``m`` (kg), CoM ``c`` (m) and inertia about it ``J`` (kg·m²) in the body's frame.

    ``mass_fn``: an optional callable pytree ``t -> (m, c, J)`` replacing the constants.
    """

    mass: jnp.ndarray | None = None
    com_k: jnp.ndarray | None = None
    inertia_k: jnp.ndarray | None = None
    mass_fn: object = None

    def __check_init__(self):
        if self.mass_fn is None:
            _check_concrete(self.mass, "RigidMass.mass", positive=True)
            _check_concrete(self.com_k, "RigidMass.com_k")
            try:
                J = np.asarray(self.inertia_k, dtype=float)
            except (TypeError, jax.errors.TracerArrayConversionError,
                    jax.errors.ConcretizationTypeError):
                return
            if J.shape != (3, 3) or not np.all(np.isfinite(J)) or np.any(
                    np.linalg.eigvalsh(0.5 * (J + J.T)) < 0):
                raise ValueError(f"RigidMass.inertia_k must be a finite positive semi-definite "
                                 f"(3, 3) tensor, got {J.tolist()}")

    def properties(self, t):
        if self.mass_fn is not None:
            return self.mass_fn(t)
        return self.mass, self.com_k, self.inertia_k

    def _com_w(self, pose):
        def f(q, t):
            x, R = pose(q, t)
            return x + R @ self.properties(t)[1]
        return f

    def kinetic(self, pose, q, qd, t):
        m, _, J = self.properties(t)
        _, v = _velocity(self._com_w(pose), q, qd, t)
        R, dR = _velocity(lambda a, b: pose(a, b)[1], q, qd, t)
        w = vee(dR @ R.T)
        return 0.5 * m * (v @ v) + 0.5 * w @ (R @ J @ R.T) @ w

    def com(self, pose, q, t):
        return self.properties(t)[0], self._com_w(pose)(q, t)

    def momentum(self, pose, q, qd, t):
        m, _, J = self.properties(t)
        x, v = _velocity(self._com_w(pose), q, qd, t)
        R, dR = _velocity(lambda a, b: pose(a, b)[1], q, qd, t)
        w = vee(dR @ R.T)
        return m * v, m * jnp.cross(x, v) + R @ J @ R.T @ w


class PointMasses(MassModel):
    """Point masses ``points_fn(t) -> (m (K,), ρ (K, 3))`` moving in the body's frame (kg, m)."""

    points_fn: object

    def _points_w(self, pose):
        def f(q, t):
            x, R = pose(q, t)
            return x + self.points_fn(t)[1] @ R.T
        return f

    def kinetic(self, pose, q, qd, t):
        m = self.points_fn(t)[0]
        _, v = _velocity(self._points_w(pose), q, qd, t)
        return 0.5 * jnp.sum(m * jnp.sum(v * v, axis=-1))

    def com(self, pose, q, t):
        m = self.points_fn(t)[0]
        x = self._points_w(pose)(q, t)
        return jnp.sum(m), (m @ x) / jnp.sum(m)

    def momentum(self, pose, q, qd, t):
        m = self.points_fn(t)[0]
        x, v = _velocity(self._points_w(pose), q, qd, t)
        return m @ v, m @ jnp.cross(x, v)

    def properties(self, t):
        m, rho = self.points_fn(t)
        total = jnp.sum(m)
        c = (m @ rho) / total
        d = rho - c
        J = jnp.sum(m * jnp.sum(d * d, axis=-1)) * jnp.eye(3) - (d * m[:, None]).T @ d
        return total, c, J


def mass_properties(model: MassModel, t):
    """``(mass, CoM, inertia about the CoM, principal moments, principal axes as columns)``."""
    m, c, J = model.properties(t)
    moments, axes = jnp.linalg.eigh(0.5 * (J + J.T))
    return m, c, J, moments, axes


class Child(eqx.Module):
    """A child body: its mass and its carrier ``carrier(t) -> (r̄_b, R̄_bk)`` (None: the root frame)."""

    mass: MassModel
    carrier: object = None
    name: str = eqx.field(static=True, default="child")

    def frame(self, d, phi, t):
        if self.carrier is None:
            r0, R0 = jnp.zeros(3), jnp.eye(3)
        else:
            r0, R0 = self.carrier(t)
        return r0 + d, R0 @ exp_rotation(phi)


class Load(eqx.Module):
    """Forces ``forces_b`` (N, 3) at ``points_b`` (N, 3) and couples ``moments_b`` (N, 3) on one body.

    All in the root frame B (m, N, N·m); ``body`` is the child's index or :data:`ROOT`.
    """

    body: int = eqx.field(static=True)
    points_b: jnp.ndarray
    forces_b: jnp.ndarray
    moments_b: jnp.ndarray


class Lagrangian(eqx.Module):
    """Root body + children; ``g`` (m/s²) along −z_w; see the module docstring."""

    root: MassModel
    children: tuple[Child, ...]
    gravity: float = 9.81
    attitude_ref: jnp.ndarray = eqx.field(default_factory=lambda: jnp.eye(3))

    @property
    def size(self) -> int:
        return 6 + 6 * len(self.children)

    @property
    def coordinate_names(self) -> tuple[str, ...]:
        names = ["x", "y", "z", "theta_x", "theta_y", "theta_z"]
        for c in self.children:
            names += [f"{c.name}.{a}" for a in ("dx", "dy", "dz", "phi_x", "phi_y", "phi_z")]
        return tuple(names)

    @property
    def coordinate_units(self) -> tuple[str, ...]:
        return ("m",) * 3 + ("rad",) * 3 + (("m",) * 3 + ("rad",) * 3) * len(self.children)

    @property
    def force_units(self) -> tuple[str, ...]:
        """Units of the generalised forces conjugate to the coordinates."""
        return ("N",) * 3 + ("N·m",) * 3 + (("N",) * 3 + ("N·m",) * 3) * len(self.children)

    def centred(self, R_wb) -> Lagrangian:
        """The same model with its attitude chart centred on ``R_wb``."""
        return eqx.tree_at(lambda m: m.attitude_ref, self, R_wb)

    # --- poses -------------------------------------------------------------------------------

    def root_pose(self, q, t):
        return q[0:3], self.attitude_ref @ exp_rotation(q[3:6])

    def pose(self, k: int):
        """``pose(q, t) -> (x_w, R_wk)`` of body ``k`` (:data:`ROOT` or a child index)."""
        if k == ROOT:
            return self.root_pose
        child = self.children[k]

        def f(q, t):
            p, R = self.root_pose(q, t)
            r, Rbk = child.frame(q[6 + 6 * k:9 + 6 * k], q[9 + 6 * k:12 + 6 * k], t)
            return p + R @ r, R @ Rbk
        return f

    def _bodies(self):
        return [(ROOT, self.root)] + [(k, c.mass) for k, c in enumerate(self.children)]

    # --- energies and equations ----------------------------------------------------------------

    def kinetic_energy(self, q, qd, t):
        """``T(q, q̇, t)`` (J)."""
        t = jnp.asarray(t, float)
        return sum(m.kinetic(self.pose(k), q, qd, t) for k, m in self._bodies())

    def potential_energy(self, q, t):
        """``V(q, t) = Σ m g z_c`` (J)."""
        t = jnp.asarray(t, float)
        total = 0.0
        for k, m in self._bodies():
            mass, x = m.com(self.pose(k), q, t)
            total = total + mass * self.gravity * x[2]
        return total

    def mass_matrix(self, q, t):
        """``M(q, t) = ∂²T/∂q̇²`` (symmetric, positive definite for positive masses)."""
        grad = jax.grad(self.kinetic_energy, argnums=1)
        return jax.jacfwd(lambda qd: grad(q, qd, t))(jnp.zeros_like(q))

    def inertial(self, q, qd, qdd, t):
        """``d/dt ∂T/∂q̇ − ∂T/∂q + ∂V/∂q`` at ``(q, q̇, q̈, t)``: one ``jvp``, affine in ``q̈``."""
        t = jnp.asarray(t, float)
        p = jax.grad(self.kinetic_energy, argnums=1)
        _, dp = jax.jvp(p, (q, qd, t), (qd, qdd, jnp.ones_like(t)))
        dT = jax.grad(self.kinetic_energy, argnums=0)(q, qd, t)
        dV = jax.grad(self.potential_energy, argnums=0)(q, t)
        return dp - dT + dV

    def bias(self, q, qd, t):
        """``h(q, q̇, t)``: Coriolis, centrifugal, explicit-time and gravity terms (``q̈ = 0``)."""
        return self.inertial(q, qd, jnp.zeros_like(q), t)

    def momentum(self, q, qd, t):
        """Total linear momentum (kg·m/s) and angular momentum about the world origin (kg·m²/s), W."""
        t = jnp.asarray(t, float)
        P, H = jnp.zeros(3), jnp.zeros(3)
        for k, m in self._bodies():
            dP, dH = m.momentum(self.pose(k), q, qd, t)
            P, H = P + dP, H + dH
        return P, H

    def load(self, q, t, load: Load):
        """Generalised force (n,) of a :class:`Load` by virtual work."""
        t = jnp.asarray(t, float)
        pose = self.pose(load.body)
        x0, R0 = pose(q, t)
        p, R = self.root_pose(q, t)
        x_w = p + load.points_b @ R.T
        rho = (x_w - x0) @ R0  # the points in the loaded body's frame, held fixed

        def velocities(qd):
            (_, _), (dx, dR) = jax.jvp(lambda a: pose(a, t), (q,), (qd,))
            return dx + rho @ dR.T, vee(dR @ R0.T)

        _, transpose = jax.vjp(velocities, jnp.zeros_like(q))
        F_w = load.forces_b @ R.T
        M_w = jnp.sum(load.moments_b, axis=0) @ R.T
        return transpose((F_w, M_w))[0]


def solve_partition(model: Lagrangian, q, qd, qdd_prescribed, t, Q, free):
    """``q̈_f = M_ff⁻¹(Q_f − h_f − M_fp q̈_p)`` for the coordinates ``free`` (static tuple).

    ``qdd_prescribed`` (n,) holds the prescribed accelerations (its free entries are
    ignored); ``Q`` (n,) the applied generalised forces.  ``h_f + M_fp q̈_p`` is the
    inertial term at ``q̈_f = 0`` and ``M_ff`` the Jacobian of that affine function in
    ``q̈_f`` (``jax.linearize``: the bias is computed once).
    """
    idx = jnp.asarray(free)
    base = qdd_prescribed.at[idx].set(0.0)

    def rows(a):
        return model.inertial(q, qd, base.at[idx].set(a), t)[idx]

    r, lin = jax.linearize(rows, jnp.zeros(len(free)))
    M_ff = jax.vmap(lin, out_axes=1)(jnp.eye(len(free)))
    return jnp.linalg.solve(M_ff, Q[idx] - r)


def inverse(model: Lagrangian, q, qd, qdd, t):
    """Generalised forces (n,) the applied (non-conservative) forces must supply for ``(q, q̇, q̈)``."""
    return model.inertial(q, qd, qdd, t)


def inverse_path(model: Lagrangian, q_of_t, times):
    """:func:`inverse` along a smooth prescribed ``q(t)`` (``q̇``, ``q̈`` by ``jax.jvp``), (n_t, n)."""
    def one(t):
        t = jnp.asarray(t, float)
        dq = lambda s: jax.jvp(q_of_t, (s,), (jnp.ones_like(s),))[1]  # noqa: E731
        qd, qdd = jax.jvp(dq, (t,), (jnp.ones_like(t),))
        return inverse(model, q_of_t(t), qd, qdd, t)
    return jax.vmap(one)(jnp.asarray(times, float))
