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
    def local(self, t):
        """``(masses (K,), positions (K, 3), rotational inertia (3, 3))`` in the body's frame.

        A rigid body is one point at its CoM plus its inertia about the CoM; a point
        cloud has zero rotational inertia of its own.
        """

    def properties(self, t):
        """``(mass, CoM (3,), inertia about the CoM (3, 3))`` in the body's frame."""
        m, rho, J = self.local(t)
        total = jnp.sum(m)
        c = (m @ rho) / total
        d = rho - c[None, :]
        return total, c, J + jnp.sum(m * jnp.sum(d * d, axis=-1)) * jnp.eye(3) - (d * m[:, None]).T @ d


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

    def local(self, t):
        m, c, J = (self.mass, self.com_k, self.inertia_k) if self.mass_fn is None else self.mass_fn(t)
        return jnp.reshape(m, (1,)), jnp.reshape(c, (1, 3)), J


class PointMasses(MassModel):
    """Point masses ``points_fn(t) -> (m (K,), ρ (K, 3))`` moving in the body's frame (kg, m)."""

    points_fn: object

    def local(self, t):
        m, rho = self.points_fn(t)
        return m, rho, jnp.zeros((3, 3))


class TaylorAt(eqx.Module):
    r"""The second-order Taylor polynomial at ``t0`` of a function of time (any pytree output).

    Lagrange's equations at ``t0`` use a time function's value and first two
    derivatives only, so replacing it by this polynomial is exact there, and the
    function (often itself built on ``jvp``\ s) is differentiated once, not inside
    every derivative of the equations (:meth:`Lagrangian.frozen`).
    """

    coefficients: tuple
    t0: jnp.ndarray

    @classmethod
    def of(cls, fn, t0):
        t0 = jnp.asarray(t0, float)
        first = lambda s: jax.jvp(fn, (s,), (jnp.ones_like(s),))  # noqa: E731
        (f0, f1), (_, f2) = jax.jvp(first, (t0,), (jnp.ones_like(t0),))
        return cls((f0, f1, f2), t0)

    def __call__(self, t):
        s = t - self.t0
        return jax.tree.map(lambda a, b, c: a + s * b + 0.5 * s * s * c, *self.coefficients)


def mass_properties(model: MassModel, t):
    """``(mass, CoM, inertia about the CoM, principal moments, principal axes as columns)``, body frame."""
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

    def frozen(self, t) -> Lagrangian:
        """The model with every time function replaced by its :class:`TaylorAt` ``t`` (exact at t)."""
        def freeze(fn):
            return None if fn is None else TaylorAt.of(fn, t)

        root = self.root
        children = []
        for c in self.children:
            m = c.mass
            if isinstance(m, PointMasses):
                m = PointMasses(freeze(m.points_fn))
            elif isinstance(m, RigidMass) and m.mass_fn is not None:
                m = RigidMass(mass_fn=freeze(m.mass_fn))
            children.append(Child(m, freeze(c.carrier), c.name))
        if isinstance(root, RigidMass) and root.mass_fn is not None:
            root = RigidMass(mass_fn=freeze(root.mass_fn))
        return Lagrangian(root, tuple(children), self.gravity, self.attitude_ref)

    def centred(self, R_wb) -> Lagrangian:
        """The same model with its attitude chart centred on ``R_wb``."""
        return eqx.tree_at(lambda m: m.attitude_ref, self, R_wb)

    # --- poses -------------------------------------------------------------------------------

    def root_pose(self, q, t):
        return q[0:3], self.attitude_ref @ exp_rotation(q[3:6])

    def pose(self, k: int):
        """``pose(q, t) -> (x_w, R_wk)`` of body ``k`` (:data:`ROOT` or a child index)."""
        def f(q, t):
            p, R = self.root_pose(q, t)
            if k == ROOT:
                return p, R
            r, Rbk = self.children[k].frame(q[6 + 6 * k:9 + 6 * k], q[9 + 6 * k:12 + 6 * k], t)
            return p + R @ r, R @ Rbk
        return f

    def _masses(self):
        return (self.root,) + tuple(c.mass for c in self.children)

    def world(self, q, t):
        """Per body ``(points_w (K, 3), R_wk)``: its mass points and orientation in W."""
        p, R = self.root_pose(q, t)
        out = [(p[None, :] + self.root.local(t)[1] @ R.T, R)]
        for k, c in enumerate(self.children):
            r, Rbk = c.frame(q[6 + 6 * k:9 + 6 * k], q[9 + 6 * k:12 + 6 * k], t)
            Rk = R @ Rbk
            out.append(((p + R @ r)[None, :] + c.mass.local(t)[1] @ Rk.T, Rk))
        return out

    def _motion(self, q, qd, t):
        """Per body ``(m, J, x, v, R, ω_w)``: one ``jvp`` of :meth:`world` along ``(q̇, 1)``."""
        t = jnp.asarray(t, float)
        pos, vel = jax.jvp(self.world, (q, t), (qd, jnp.ones_like(t)))
        out = []
        for mm, (x, R), (v, dR) in zip(self._masses(), pos, vel, strict=True):
            m, _, J = mm.local(t)
            out.append((m, J, x, v, R, vee(dR @ R.T)))
        return out

    # --- energies and equations ----------------------------------------------------------------

    def kinetic_energy(self, q, qd, t):
        """``T(q, q̇, t)`` (J)."""
        return sum(0.5 * jnp.sum(m * jnp.sum(v * v, axis=-1)) + 0.5 * w @ (R @ J @ R.T) @ w
                   for m, J, _, v, R, w in self._motion(q, qd, t))

    def potential_energy(self, q, t):
        """``V(q, t) = Σ m g z_c`` (J)."""
        t = jnp.asarray(t, float)
        return sum(self.gravity * (mm.local(t)[0] @ x[:, 2])
                   for mm, (x, _) in zip(self._masses(), self.world(q, t), strict=True))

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
        P, H = jnp.zeros(3), jnp.zeros(3)
        for m, J, x, v, R, w in self._motion(q, qd, t):
            P = P + m @ v
            H = H + m @ jnp.cross(x, v) + R @ J @ R.T @ w
        return P, H

    def load(self, q, t, load: Load):
        """Generalised force (n,) of a :class:`Load` by virtual work."""
        t = jnp.asarray(t, float)
        pose = self.pose(load.body)
        x0, R0 = pose(q, t)
        p, R = self.root_pose(q, t)
        x_w = p[None, :] + load.points_b @ R.T
        rho = (x_w - x0[None, :]) @ R0  # the points in the loaded body's frame, held fixed

        def velocities(qd):
            (_, _), (dx, dR) = jax.jvp(lambda a: pose(a, t), (q,), (qd,))
            return dx[None, :] + rho @ dR.T, vee(dR @ R0.T)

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
