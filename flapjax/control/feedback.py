"""State feedback for :func:`flapjax.fly`: the sampled-data LQR about a hover trim.

:class:`StateFeedback` (a controller of :mod:`flapjax.control.base`):
``u = u_ref − K (x ⊖ x_ref)`` on the 12-state chart of the rigid body, its gain
the discrete LQR of the averaged model linearised at the trim for controls held
over one control interval (zero-order hold).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import scipy.linalg

from flapjax.analysis.linearize import linearize
from flapjax.analysis.scales import bryson_weights
from flapjax.analysis.trim import hover_trim
from flapjax.control.base import AbstractController, evaluate
from flapjax.dynamics import rigid_body as rb
from flapjax.frames import rotmat_to_euler_zyx


def twelve_state(y):
    """``(x, y, z, roll, pitch, yaw, u, v, w, p, q, r)`` of a state vector (Euler angles from q)."""
    yaw, pitch, roll = rotmat_to_euler_zyx(rb.rotation(y[rb.QUAT]))
    return jnp.concatenate([y[rb.POSITION], jnp.stack([roll, pitch, yaw]), y[7:13]])


def _wrap(a):
    return jnp.mod(a + jnp.pi, 2.0 * jnp.pi) - jnp.pi


class StateFeedback(AbstractController):
    """``u = u_trim − K δx`` on the 12-state error (``δx = twelve_state(y) − x_trim``, angles wrapped).

    A memoryless controller for :func:`flapjax.fly`; the attitude error is the
    difference of the ZYX Euler angles computed from the quaternion, the
    coordinates the averaged linear model is written in.  A ``reference``
    (world position, m, ``(3,)`` or ``reference(t)``) moves the position set
    point by that much; ``None`` holds ``x_trim``.  ``K`` is an array leaf: the
    gains can be differentiated through a flight.
    """

    u_trim: jnp.ndarray
    K: jnp.ndarray
    x_trim: jnp.ndarray

    def __call__(self, t, y, reference, memory):
        x_ref = self.x_trim
        r = evaluate(reference, t)
        if r is not None:
            x_ref = x_ref.at[:3].add(jnp.asarray(r, dtype=float))
        dx = twelve_state(y) - x_ref
        dx = jnp.concatenate([dx[:3], _wrap(dx[3:6]), dx[6:]])
        return self.u_trim - self.K @ dx, memory, {}


def zoh(a, b, t):
    """``(e^{A t}, ∫₀ᵗ e^{A s} ds B)``: the zero-order-hold discretisation, by Van Loan's block
    exponential."""
    n, m = b.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n], blk[:n, n:] = a, b
    ex = scipy.linalg.expm(blk * t)
    return ex[:n, :n], ex[:n, n:]


def discrete_lqr(model, dt, Q=None, R=None, *, inputs=None):
    """Sampled-data LQR: ``δu_k = −K δx_k`` held for ``dt`` (s) on the averaged linear ``model``.

    ZOH discretisation (:func:`zoh`) and the discrete Riccati equation with ``Q dt``, ``R dt``;
    weights default to Bryson's rule on the model's scales, as in
    :func:`flapjax.analysis.linearize.lqr`.  Returns ``(K, closed-loop multipliers)``.
    """
    idx = list(range(model.n_inputs)) if inputs is None else [model.input_index(n) for n in inputs]
    q, r = bryson_weights(model.state_scale, model.input_scale[idx], Q, R)
    a_d, b_d = zoh(model.A, model.B[:, idx], dt)
    try:
        s = scipy.linalg.solve_discrete_are(a_d, b_d, q * dt, r * dt)
    except (np.linalg.LinAlgError, ValueError) as err:
        raise ValueError(f"sampled LQR: no stabilising Riccati solution ({err})") from None
    k_sub = np.linalg.solve(r * dt + b_d.T @ s @ b_d, b_d.T @ s @ a_d)
    k = np.zeros((model.n_inputs, model.n_states))
    k[idx] = k_sub
    mult = np.linalg.eigvals(a_d - b_d @ k_sub)
    if not np.all(np.abs(mult) < 1.0):
        raise ValueError(f"sampled LQR: closed-loop multiplier {mult[np.argmax(abs(mult))]:.4g} "
                         "is not inside the unit circle")
    return k, mult


def lqr_controller(vehicle, trim=None, **options) -> StateFeedback:
    """The sampled LQR :class:`StateFeedback` about ``trim``, for :func:`flapjax.fly`.

    ``flapjax.fly(vehicle, lqr_controller(vehicle, trim), None, t1)``;
    options and design as :func:`lqr_design`, which also returns the linear
    model and the closed-loop multipliers.
    """
    return lqr_design(vehicle, trim, **options)[0]


def lqr_design(vehicle, trim=None, *, Q=None, R=None, inputs=None, control_dt=None,
               reference=None):
    """:class:`StateFeedback` for :func:`flapjax.fly` from the averaged model linearised at ``trim``.

    The gain is the sampled-data LQR (:func:`discrete_lqr`) for controls held
    over ``control_dt`` (default one wingbeat, the :func:`flapjax.fly` default).
    ``reference``: a :class:`~flapjax.analysis.periodic.PeriodicOrbit`; then the
    set point is the orbit's state at phase 0 and its controls, so a controller
    sampled once per wingbeat sees zero error on the orbit (stroboscopic
    feedback).  Otherwise the set point is the averaged trim.
    Returns ``(controller, linear_model, closed_loop_multipliers)``.
    """
    trim = hover_trim(vehicle) if trim is None else trim
    model = linearize(vehicle, trim)
    if control_dt is None:
        control_dt = float(vehicle.period(jnp.asarray(trim.u)))
    k, mult = discrete_lqr(model, control_dt, Q, R, inputs=inputs)
    if reference is None:
        u_ref, x_ref = jnp.asarray(model.u_trim), jnp.asarray(model.x_trim)
    else:
        u_ref, x_ref = jnp.asarray(reference.u), twelve_state(jnp.asarray(reference.y0))
    return StateFeedback(u_ref, jnp.asarray(k), x_ref), model, mult
