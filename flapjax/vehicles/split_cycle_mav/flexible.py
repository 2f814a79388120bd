"""The reduced flexible wing: the split-cycle wing's pitch as a torsional spring (issue item 7).

The rigid flip ``α(s)`` (:func:`flapjax.kinematics.split_cycle.feathering`) becomes the
rest angle of a passive pitch hinge (:class:`flapjax.actuators.hinge.FollowingHinge`)
with the wing's own pitch inertia ``I`` about the hinge axis, natural frequency
``ω_n = r ω₀`` (``r``: the frequency ratio) and damping ratio ``ζ``::

    k = I ω_n²,   c = 2 ζ I ω_n.

The pitch then answers the air's pitching moment (the centre of pressure lies aft of the
quarter-chord axis) and the stroke's inertial coupling; its periodic steady state is
solved with the averages (:mod:`flapjax.analysis.steady_state`), so averages and the
effectiveness (``jax.jacfwd`` through that solve) are those of the flexing wing.

Columns.  With a hinge the cycle average runs over one period of the vehicle in a
uniform rule in time (:mod:`flapjax.analysis.averaging`), so both wings must beat at
one frequency and the split ``δ``, which moves the joins, is left out: the columns are
the symmetric frequency change ``∂/∂Δω = ∂/∂d_omega_r + ∂/∂d_omega_l`` (its Fz entry
the lift's frequency derivative) and the biases ``eta_r``, ``eta_l``.  Measured
convergence of the uniform rule (ratio 20, 96 → 384 samples): Fz 0.11 %, ``∂My/∂η``
0.33 %; the derivatives with respect to ``δ`` moved by 100 % (hence left out).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from flapjax.actuators.hinge import FollowingHinge
from flapjax.analysis.averaging import averaged_wrench
from flapjax.dynamics.wings import wing_mass_properties
from flapjax.vehicle import as_array

PITCH_DAMPING = 0.2
RATIOS = (20.0, 8.0, 5.0, 4.0, 3.0, 2.5)
#: columns of the flexible effectiveness: the symmetric frequency change, then per wing
COLUMNS = ("d_omega_sym", "eta_r", "eta_l")
_DIRECTIONS = np.array([[1.0, 0, 0, 1.0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0, 0, 1.0]])


def pitch_spring(vehicle, ratio: float, damping: float = PITCH_DAMPING):
    """``(k, c)`` (N·m/rad, N·m·s/rad) of the pitch spring of ``vehicle``'s wing (module
    docstring): natural frequency ``ratio`` times the hover wingbeat frequency, damping
    ratio ``damping``, the wing's own pitch inertia."""
    if not (np.isfinite(ratio) and ratio > 0):
        raise ValueError(f"flexible wing: frequency ratio must be positive, got {ratio!r}")
    if not (np.isfinite(damping) and damping > 0):
        raise ValueError(f"flexible wing: damping ratio must be positive, got {damping!r}")
    s = vehicle.surface
    if not float(s.mass) > 0:
        raise ValueError("flexible wing: the wing has no mass (the simple model's wings are "
                         "massless); use the blade-element model or give wing_mass")
    inertia = float(wing_mass_properties(s.planform, s.mass).inertia_g[1, 1])
    w = float(ratio) * float(vehicle.controls.b_left[1])
    return as_array(inertia * w * w), as_array(2.0 * damping * inertia * w)


def flexible_vehicle(vehicle, ratio: float, damping: float = PITCH_DAMPING):
    """``vehicle`` (a split-cycle preset with wing mass) with its pitch on a spring of natural
    frequency ``ratio`` times the hover wingbeat frequency and damping ratio ``damping``."""
    k, c = pitch_spring(vehicle, ratio, damping)
    kin = vehicle.surface.kinematics
    hinge = FollowingHinge(stiffness=k, damping=c, surface=0, coordinate="pitch",
                           params=(0, len(kin.param_names)), kinematics=kin)
    return dataclasses.replace(vehicle, actuators=(hinge,))


def flexible_effectiveness(vehicle, n_samples: int = 96):
    """``(wrench (6,), matrix (6, 3))`` at the trim ``u = 0``: the averaged wrench and its
    derivatives (``jax.jvp`` along :data:`COLUMNS`), SI."""
    u0 = jnp.zeros(vehicle.controls.size)

    def wrench(u):
        return jnp.asarray(averaged_wrench(vehicle, u, n_samples))

    cols = [jax.jvp(wrench, (u0,), (jnp.asarray(d),)) for d in _DIRECTIONS]
    return np.asarray(cols[0][0]), np.stack([np.asarray(c[1]) for c in cols], axis=1)


def flexibility_study(vehicle, ratios=RATIOS, damping: float = PITCH_DAMPING,
                      n_samples: int = 96) -> dict:
    """``{ratio: {"wrench", "matrix"}}`` for each natural-frequency ratio, and ``"rigid"``
    (the rigid flip) for comparison: how the averages and the effectiveness
    change as the wingbeat frequency nears the wing's pitch frequency.

    Measured (blade-element preset, ζ = 0.2, 96 samples; rigid: lift 245.3 mN,
    ∂Fz/∂Δω 1.66 mN·s/rad, ∂My/∂η −5.44 mN·m/rad): ratio 8: 241.7 mN, 1.60, −5.31;
    5: 220.6, 1.22, −4.70; 4: 191.5, 0.79, −4.61; 3: 147.0, 0.19, −2.40; 2.5: 69.4,
    −0.98, +1.73 (the pitch control reverses); 2: −17 mN (no lift).
    """
    out = {}
    wrench, matrix = flexible_effectiveness(vehicle, n_samples)
    out["rigid"] = {"wrench": wrench, "matrix": matrix}
    for r in ratios:
        w, b = flexible_effectiveness(flexible_vehicle(vehicle, r, damping), n_samples)
        out[float(r)] = {"wrench": w, "matrix": b}
    return out
