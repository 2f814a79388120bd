"""The samara's reduced near-hover model and its passive-stability criterion (Routh–Hurwitz).

Reduced model (non-spinning frame; inclination ``ξ`` = small rotation angles of
the spin axis about world x and y, horizontal position ``p``,
``I× = [[0, 1], [−1, 0]]``, signed spin ``Ω*`` about +z)::

    m p̈ + b ṗ = m g I× ξ
    I_d ξ̈ + I_z Ω* I× ξ̇ + c ξ̇ = (l_cp b I× − κ Ω*) ṗ

The component model's rotor is far from axisymmetric: blades along ``y_c``
give ``I_y`` ≈ 1/50 of ``I_x`` (and ``I_x`` slightly above ``I_z``, so the spin
is about the intermediate principal axis — unstable without torques, made
stable here by the rotor's damping ``c``).  The reduced model's ``I_d`` is the
revolution average ``(I_x + I_y)/2``.  It is the exact linearisation of the
full model for an axisymmetric body
(``I_x = I_y = I_d``): the transverse angular momentum in the world frame is
``I_d ξ̇ + I_z Ω* I× ξ`` to first order.  In the spinning frame the same
linearisation is time-invariant and its transverse eigenvalues are the
reduced model's shifted by ``±iΩ*`` (equal real parts).  For the component
model's far-from-axisymmetric rotor the two differ where it matters: at the
nominal design the reduced model's slow pair is ``+0.153 ± 3.08i`` 1/s
(passively unstable), the full model's ``−0.118 ± 21.67i`` in C (stable); with
``J = (I_d, I_d, I_z)`` the full model reproduces the reduced real parts.  The
reduced model's stability maps can therefore misjudge a two-bladed rotor near
the boundary.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.vehicle import GRAVITY

I_CROSS = np.array([[0.0, 1.0], [-1.0, 0.0]])
STATE_NAMES_FULL = ("xi_x", "xi_y", "dxi_x", "dxi_y", "dp_x", "dp_y")
STATE_NAMES_DD = ("xi_x", "xi_y", "dxi_x", "dxi_y")
REDUCED_FIELDS = ("I_d", "I_z", "Omega", "c", "b", "m", "l_cp", "kappa")


class ReducedModel(eqx.Module):
    """Linear near-hover model ``ẋ = A x`` (states in ``state_names``; rad, rad/s, m/s)."""

    A: jnp.ndarray
    state_names: tuple[str, ...] = eqx.field(static=True)

    def eigenvalues(self):
        return jnp.linalg.eigvals(self.A)

    def max_real(self):
        return jnp.max(jnp.real(self.eigenvalues()))


def _check_reduced(values: dict, drag_dominated: bool):
    concrete = {k: v for k, v in values.items() if not isinstance(v, jax.core.Tracer)}
    for name in REDUCED_FIELDS:
        if name not in concrete:
            continue
        x = np.asarray(concrete[name], dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError(f"samara reduced model: {name} must be finite, got {x}")
        if name in ("I_d", "m") and np.any(x <= 0):
            raise ValueError(f"samara reduced model: {name} must be positive, got {x}")
        if name == "I_z" and np.any(x < 0):
            raise ValueError(f"samara reduced model: I_z must be ≥ 0, got {x}")
        if name == "b" and np.any(x <= 0 if drag_dominated else x < 0):
            raise ValueError(
                f"samara reduced model: b must be {'positive' if drag_dominated else '≥ 0'}, "
                f"got {x}"
            )


def reduced_rhs(x, prm: dict, drag_dominated: bool, gravity=GRAVITY):
    """Right-hand side of the reduced equations in first-order form."""
    ix = jnp.asarray(I_CROSS)
    xi, dxi = x[0:2], x[2:4]
    m, b = prm["m"], prm["b"]
    dp = m * gravity / b * (ix @ xi) if drag_dominated else x[4:6]
    ddxi = (-(prm["I_z"] * prm["Omega"]) * (ix @ dxi) - prm["c"] * dxi
            + prm["l_cp"] * b * (ix @ dp) - prm["kappa"] * prm["Omega"] * dp) / prm["I_d"]
    if drag_dominated:
        return jnp.concatenate([dxi, ddxi])
    ddp = (m * gravity * (ix @ xi) - b * dp) / m
    return jnp.concatenate([dxi, ddxi, ddp])


def reduced_linear_model(I_d, I_z, Omega, c, b, m, l_cp, kappa, drag_dominated=False, *,
                         gravity=GRAVITY) -> ReducedModel:
    """Reduced near-hover model with ``A`` from ``jax.jacfwd`` of the equations (module doc).

    ``Omega`` is the signed spin rate about +z (negative for the propeller-driven
    spin).  States ``(ξ_x, ξ_y, ξ̇_x, ξ̇_y, ṗ_x, ṗ_y)``; with ``drag_dominated``
    the ``m p̈`` term is dropped, ``ṗ = (mg/b) I× ξ``, and the states are the
    first four.  Concrete inputs are validated (``ValueError`` naming the field);
    traced inputs (``vmap``) are not.
    """
    prm = dict(I_d=I_d, I_z=I_z, Omega=Omega, c=c, b=b, m=m, l_cp=l_cp, kappa=kappa)
    _check_reduced(prm, drag_dominated)
    prm = {k: jnp.asarray(v, dtype=float) for k, v in prm.items()}
    n = 4 if drag_dominated else 6
    a = jax.jacfwd(lambda x: reduced_rhs(x, prm, drag_dominated, gravity))(jnp.zeros(n))
    return ReducedModel(A=a, state_names=STATE_NAMES_DD if drag_dominated else STATE_NAMES_FULL)


def routh_hurwitz_terms(I_d, I_z, Omega, c, b, m, l_cp, kappa, *, gravity=GRAVITY):
    """``(c / I_d, H)`` of :func:`passive_stability`; stable iff both are positive."""
    mg = m * gravity
    om2 = Omega * Omega
    h = c * c * l_cp + c * I_z * kappa * om2 / b - mg * I_d * kappa * kappa * om2 / (b * b)
    return c / I_d, h


def passive_stability(I_d, I_z, Omega, c, b, m, l_cp, kappa, *, gravity=GRAVITY):
    """Closed-form passive attitude stability of the drag-dominated reduced model.

    Derivation.  Dropping ``m p̈``, ``ṗ = (mg/b) I× ξ``; with ``I×² = −I``::

        I_d ξ̈ + (c I + I_z Ω I×) ξ̇ + mg (l_cp I + (κΩ/b) I×) ξ = 0.

    ``I×`` acts on ``z = ξ_x + i ξ_y`` as multiplication by ``−i``, so the four
    eigenvalues are the roots of ``p(s) = s² + (a₁ + i b₁) s + (a₀ + i b₀)`` and
    of its conjugate, with ``a₁ = c/I_d``, ``b₁ = −I_z Ω/I_d``,
    ``a₀ = mg l_cp/I_d``, ``b₀ = −mg κ Ω/(b I_d)``.  The real quartic
    ``p p̄ = (s² + a₁s + a₀)² + (b₁s + b₀)²`` has coefficients
    ``c₃ = 2a₁``, ``c₂ = a₁² + 2a₀ + b₁²``, ``c₁ = 2(a₁a₀ + b₁b₀)``,
    ``c₀ = a₀² + b₀²``, and its third Hurwitz determinant factorises:
    ``c₃c₂c₁ − c₁² − c₃²c₀ = 4 (a₁² + b₁²)(a₁²a₀ + a₁b₁b₀ − b₀²)``.
    By Liénard–Chipart (``c₀ > 0``, ``c₂ > 0``, ``Δ₁ = c₃ > 0``, ``Δ₃ > 0``;
    ``c₂ > 0`` and ``c₀ > 0`` follow from the other two since ``a₀ > −b₁²/4``) the
    hover is asymptotically stable iff ``a₁ > 0`` and ``a₁²a₀ + a₁b₁b₀ − b₀² > 0``,
    i.e. (multiplying by ``I_d³/(mg) > 0``)::

        c > 0   and   c² l_cp + c I_z κ Ω²/b − mg I_d κ² Ω²/b² > 0.

    Only ``Ω²`` enters: the criterion holds for either spin direction.  Returns a
    boolean array (broadcasts, ``jax.vmap``-able).
    """
    a1, h = routh_hurwitz_terms(I_d, I_z, Omega, c, b, m, l_cp, kappa, gravity=gravity)
    return (a1 > 0) & (h > 0)

