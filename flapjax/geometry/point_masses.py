"""Mass properties of a cloud of point masses, traceable (JAX): a wing's bones at one instant.

``point_mass_properties(masses (K,), positions (K, 3))`` → total mass (kg), centre
of mass (m), inertia tensor about the centre of mass (kg·m²),
``I = Σ m_k (|d_k|² 𝟙 − d_k d_kᵀ)`` with ``d_k`` the point relative to the
centre, and its principal moments (ascending) and axes (columns, right-handed),
all in the frame of ``positions``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp


class MassProperties(eqx.Module):
    """Mass (kg), CoM (3,) m, inertia about the CoM (3, 3) kg·m², principal moments (3,), axes (3, 3)."""

    mass: jnp.ndarray
    com: jnp.ndarray
    inertia: jnp.ndarray
    principal_moments: jnp.ndarray
    principal_axes: jnp.ndarray


def point_mass_properties(masses, positions) -> MassProperties:
    """:class:`MassProperties` of point masses (module docstring)."""
    mass = jnp.sum(masses)
    com = masses @ positions / mass
    d = positions - com[None]
    inertia = (jnp.sum(masses * jnp.sum(d * d, axis=1)) * jnp.eye(3)
               - jnp.einsum("k,ki,kj->ij", masses, d, d))
    moments, axes = jnp.linalg.eigh(inertia)
    axes = axes.at[:, 2].multiply(jnp.sign(jnp.linalg.det(axes)))  # right-handed
    return MassProperties(mass, com, inertia, moments, axes)
