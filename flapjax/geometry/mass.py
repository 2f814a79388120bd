"""Mass properties of simple bodies and their assemblies.

Positions in the body frame B (m), masses in kg, inertia tensors in kg·m² about
each part's own centre of mass unless a name says otherwise.  NumPy at set-up
time; with traced inputs (a preset's traceable builder) the same arithmetic in
``jax.numpy``, and the checks, which need values, left to the builder's own
``check``.
"""

from __future__ import annotations

from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np


def xp(*values):
    """``jax.numpy`` if any of ``values`` is traced, else NumPy (set-up values stay NumPy)."""
    traced = any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(values))
    return jnp if traced else np


@dataclass(frozen=True)
class Part:
    """A rigid part: mass (kg), centre of mass (m, in B), inertia about its CoM."""

    name: str
    mass: float
    position: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        if xp(self.mass) is jnp:
            return
        if not (np.isfinite(self.mass) and self.mass > 0):
            raise ValueError(f"part {self.name!r}: mass must be positive, got {self.mass!r} kg")


def ellipsoid_of_revolution(name, mass, length, position_x, *, radius=None, density=1100.0):
    """Prolate ellipsoid along body x: semi-axes ``(L/2, a, a)``.

    Without ``radius`` the radius follows from the mass at ``density`` (kg/m³).
    """
    x = xp(mass, length, position_x, radius)
    if x is np and not (length > 0):
        raise ValueError(f"part {name!r}: length must be positive, got {length!r} m")
    a_x = 0.5 * length
    if radius is None:
        radius = x.sqrt(mass / (density * 4.0 / 3.0 * np.pi * a_x))
    ixx = 0.4 * mass * radius**2
    iyy = 0.2 * mass * (a_x**2 + radius**2)
    if x is jnp:
        zero = 0.0 * mass
        return Part(name, mass, jnp.stack([zero + position_x, zero, zero]),
                    jnp.diag(jnp.stack([ixx, iyy, iyy]))), radius
    return Part(
        name,
        float(mass),
        np.array([position_x, 0.0, 0.0]),
        np.diag([ixx, iyy, iyy]),
    ), float(radius)


def box(name, mass, size, position):
    """Uniform cuboid with edge lengths ``size = (l_x, l_y, l_z)`` (m) along the body axes
    (traceable: under a trace its values are not checked)."""
    x = xp(mass, size, position)
    if x is jnp:
        lx, ly, lz = (jnp.asarray(c, float) for c in size)
        inertia = mass / 12.0 * jnp.diag(jnp.stack([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2]))
        return Part(name, mass, jnp.stack([jnp.asarray(c, float) for c in position]), inertia)
    lx, ly, lz = (float(c) for c in size)
    if not all(np.isfinite(c) and c > 0 for c in (lx, ly, lz)):
        raise ValueError(f"part {name!r}: box edges must be positive, got {size!r} m")
    inertia = mass / 12.0 * np.diag([ly**2 + lz**2, lx**2 + lz**2, lx**2 + ly**2])
    return Part(name, float(mass), np.asarray(position, dtype=float), inertia)


def point_mass(name, mass, position):
    x = xp(mass, position)
    if x is jnp:
        return Part(name, mass, jnp.stack([jnp.asarray(c, float) for c in position]),
                    jnp.zeros((3, 3)))
    return Part(name, float(mass), np.asarray(position, dtype=float), np.zeros((3, 3)))


def assemble(parts):
    """Total mass, centre of mass and inertia about that centre (parallel axis)."""
    x = xp(*[(p.mass, p.position, p.inertia) for p in parts])
    mass = sum(p.mass for p in parts)
    com = sum(p.mass * p.position for p in parts) / mass
    inertia = x.zeros((3, 3))
    for p in parts:
        d = p.position - com
        inertia = inertia + p.inertia + p.mass * (x.dot(d, d) * x.eye(3) - x.outer(d, d))
    return mass, com, inertia
