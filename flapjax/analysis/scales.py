"""Characteristic scales of a vehicle, written once for trim, linearisation, shooting and LQR.

* force: the weight ``W = m g`` (N); moment: ``W R`` (N·m), ``R`` the wing
  length (tip radius, m) — the scales of the trim residual;
* state (12 rigid-body coordinates, then wing states): ``R`` for positions,
  1 rad for angles, ``R f`` for velocities and ``f`` for rates (``f`` the
  flapping frequency, Hz), 1 for each wing state — the scales of the shooting
  residual, of the linear model's mode energies and of the LQR state weights;
* inputs: :meth:`~flapjax.controls.ControlSpace.scale` (typical magnitude of
  each input), free attitude angles :data:`ATTITUDE_SCALE`;
* LQR weights: Bryson's rule on those scales, ``Q = diag(1/x_s²)``,
  ``R = diag(1/u_s²)`` (:func:`bryson_weights`).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

ATTITUDE_SCALE = 25.0 * np.pi / 180.0  # rad, a free trim attitude angle


def weight(vehicle):
    """``m g`` (N); traceable."""
    return vehicle.mass * vehicle.gravity


def wing_length(vehicle):
    """The longest surface's tip radius ``R`` (m, :attr:`Vehicle.reference_length`); traceable."""
    return vehicle.reference_length


def wrench_scale(vehicle):
    """(6,) scale of a body wrench: weight (N) for forces, weight × wing length (N·m) for moments."""
    w = weight(vehicle)
    wl = w * wing_length(vehicle)
    return jnp.stack([w, w, w, wl, wl, wl])


def frequency(vehicle, u) -> float:
    """Flapping frequency (Hz) of the vehicle at controls ``u`` (concrete)."""
    return float(1.0 / vehicle.period(jnp.asarray(u)))


def state_scale(vehicle, u, n_z: int = 0) -> np.ndarray:
    """(12 + n_z,) state scales: R, 1 rad, R f, f for the rigid body, 1 per actuator state."""
    f = frequency(vehicle, u)
    length = float(wing_length(vehicle))
    return np.array([length] * 3 + [1.0] * 3 + [length * f] * 3 + [f] * 3 + [1.0] * n_z)


def input_scale(vehicle, index=None) -> np.ndarray:
    """Typical magnitudes of the control inputs (all, or those at ``index``)."""
    s = np.asarray(vehicle.controls.scale())
    return s if index is None else s[np.asarray(index, dtype=int)]


def bryson_weights(state_scale, input_scale, Q=None, R=None):
    """LQR weights ``(Q, R)``: the given ones, or Bryson's rule on the scales."""
    q = np.diag(1.0 / np.asarray(state_scale) ** 2) if Q is None else np.asarray(Q, dtype=float)
    r = np.diag(1.0 / np.asarray(input_scale) ** 2) if R is None else np.asarray(R, dtype=float)
    return q, r
