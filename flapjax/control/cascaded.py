"""A cascaded hover controller (Ma et al. 2013's structure for the RoboBee), for any vehicle.

Three loops, sampled once per control interval ``dt`` (s) with the controls
held in between (as :func:`flapjax.fly` applies them):

* altitude PID → desired lift
  ``F = m (g + ω_z² e_z − 2 ζ_z ω_z ż + k_i ∫e_z dt) / (cos φ cos θ)``;
* lateral PD → desired tilt: the horizontal acceleration
  ``a = ω_l² e_h − 2 ζ_l ω_l v_h`` (position error and velocity in the heading
  frame, world axes turned by the yaw) asks for pitch ``θ_d = a_x / g`` and roll
  ``φ_d = −a_y / g`` (body z tilted towards ``a``; positive pitch is nose-down);
* attitude PD → desired torques
  ``M_x = J_xx (ω_a² (φ_d − φ) − 2 ζ_a ω_a D φ)``, likewise ``M_y`` with θ,
  the rate ``D`` taken through the first-order high-pass filter
  ``λ s / (s + λ)`` of the Euler angle (its low-pass state is discretised
  exactly over ``dt``), not from a gyro.

The demanded ``(F − W, M_x, M_y)`` becomes the controls through the inverse of
the control-effectiveness rows ``(Fz, Mx, My)`` at the trim
(``allocation``).  Controls beyond the inputs' limits are held at the limit and
flagged (per-sample info ``"saturated"``), never passed on.  The memory is
``(∫e_z dt, roll_lp, pitch_lp)``; :meth:`CascadedHover.init` gives it for a
starting state.  A ``reference`` (world position, m, or ``reference(t)``) replaces
``position_ref``.

:func:`sampled_closed_loop` linearises the law by ``jax.jacfwd`` and closes it
on the averaged linear model discretised with a zero-order hold: the
multipliers of the sampled loop, on which the gains are tuned
(:func:`tune_attitude_bandwidth`).
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.control.base import AbstractController, evaluate
from flapjax.control.feedback import twelve_state, zoh
from flapjax.frames import euler_zyx_to_rotmat

WRENCH_ROWS = ("Fz", "Mx", "My")


class CascadedGains(eqx.Module):
    """Bandwidths (rad/s), damping ratios, integral gain (1/s³) and filter rate λ (rad/s)."""

    attitude_bandwidth: float = 40.0
    attitude_damping: float = 0.7
    lateral_bandwidth: float = 10.0
    lateral_damping: float = 0.8
    altitude_bandwidth: float = 10.0
    altitude_damping: float = 0.8
    altitude_integral: float = 0.2 * 10.0**3
    filter_rate: float = 150.0


class CascadedHover(AbstractController):
    """The cascaded hover law, a controller for :func:`flapjax.fly` (module docstring)."""

    u_trim: jnp.ndarray  # (n_u,)
    allocation: jnp.ndarray  # (n_u, 3): δu = allocation @ (δF_z, M_x, M_y)
    position_ref: jnp.ndarray  # (3,) world, m
    mass: jnp.ndarray  # kg
    gravity: float
    inertia_xy: jnp.ndarray  # (J_xx, J_yy), kg·m²
    u_low: jnp.ndarray
    u_high: jnp.ndarray
    dt: float  # s, control interval
    gains: CascadedGains

    def init(self, t0=0.0, y0=None, reference=None):
        """Memory for a start at ``y0`` (the filter's low-pass state at the starting angles)."""
        roll, pitch = (0.0, 0.0) if y0 is None else tuple(twelve_state(jnp.asarray(y0))[3:5])
        return jnp.stack([jnp.zeros(()), jnp.asarray(roll), jnp.asarray(pitch)])

    def demand(self, x, memory, position_ref=None):
        """``((F_z − W, M_x, M_y), next memory)`` from the 12-state (set point ``position_ref``,
        default the controller's own)."""
        g, k = self.gravity, self.gains
        roll, pitch, yaw = x[3], x[4], x[5]
        v_w = euler_zyx_to_rotmat(yaw, pitch, roll) @ x[6:9]
        e = (self.position_ref if position_ref is None else position_ref) - x[:3]
        c, s = jnp.cos(yaw), jnp.sin(yaw)
        e_h = jnp.stack([c * e[0] + s * e[1], -s * e[0] + c * e[1]])
        v_h = jnp.stack([c * v_w[0] + s * v_w[1], -s * v_w[0] + c * v_w[1]])
        a_h = k.lateral_bandwidth**2 * e_h - 2.0 * k.lateral_damping * k.lateral_bandwidth * v_h
        pitch_d, roll_d = a_h[0] / g, -a_h[1] / g
        a_z = (k.altitude_bandwidth**2 * e[2] - 2.0 * k.altitude_damping * k.altitude_bandwidth
               * v_w[2] + k.altitude_integral * memory[0])
        lift = self.mass * (g + a_z) / (jnp.cos(roll) * jnp.cos(pitch))
        rate = k.filter_rate * (jnp.stack([roll, pitch]) - memory[1:3])
        wa = k.attitude_bandwidth
        torque = self.inertia_xy * (wa * wa * (jnp.stack([roll_d, pitch_d]) - jnp.stack([roll, pitch]))
                                    - 2.0 * k.attitude_damping * wa * rate)
        blend = 1.0 - jnp.exp(-k.filter_rate * self.dt)
        lowpass = memory[1:3] + blend * (jnp.stack([roll, pitch]) - memory[1:3])
        nxt = jnp.concatenate([memory[:1] + e[2] * self.dt, lowpass])
        return jnp.concatenate([(lift - self.mass * g)[None], torque]), nxt

    def unsaturated(self, x, memory, position_ref=None):
        """``(u before the limits, next memory)`` from the 12-state (linear analysis uses this)."""
        wrench, nxt = self.demand(x, memory, position_ref)
        return self.u_trim + self.allocation @ wrench, nxt

    def __call__(self, t, y, reference, memory):
        r = evaluate(reference, t)
        u, nxt = self.unsaturated(twelve_state(y), memory,
                                  None if r is None else jnp.asarray(r, dtype=float))
        held = jnp.clip(u, self.u_low, self.u_high)
        return held, nxt, {"saturated": jnp.any(held != u)}


def cascaded_hover(vehicle, trim, effectiveness, *, gains=None, position_ref=(0.0, 0.0, 0.0),
                   dt=None, inputs=None) -> CascadedHover:
    """:class:`CascadedHover` about ``trim`` with the allocation from ``effectiveness``.

    ``inputs``: the three inputs that realise ``(Fz, Mx, My)`` (default: the
    trim's free inputs); ``dt`` defaults to one wingbeat at the trim.
    """
    names = tuple(trim.free if inputs is None else inputs)
    eff = np.asarray(effectiveness.matrix)
    rows = [effectiveness.outputs.index(n) for n in WRENCH_ROWS]
    cols = [vehicle.controls.index(n) for n in names]
    sub = eff[np.ix_(rows, cols)]
    if len(cols) != 3 or np.linalg.cond(sub) > 1e12:
        raise ValueError(f"{vehicle.name}: inputs {names} cannot realise (Fz, Mx, My) "
                         f"independently (effectiveness block {sub.tolist()})")
    alloc = np.zeros((vehicle.controls.size, 3))
    alloc[cols] = np.linalg.inv(sub)
    lim = np.asarray(vehicle.controls.limits)
    eps = 1e-9 * np.maximum(1.0, np.abs(lim))
    u_trim = np.asarray(trim.u, dtype=float)
    dt = float(vehicle.period(jnp.asarray(u_trim))) if dt is None else float(dt)
    inertia = np.asarray(vehicle.inertia_b)
    return CascadedHover(
        u_trim=jnp.asarray(u_trim), allocation=jnp.asarray(alloc),
        position_ref=jnp.asarray(position_ref, dtype=float), mass=jnp.asarray(vehicle.mass),
        gravity=float(vehicle.gravity), inertia_xy=jnp.asarray([inertia[0, 0], inertia[1, 1]]),
        u_low=jnp.asarray(lim[:, 0] + eps[:, 0]), u_high=jnp.asarray(lim[:, 1] - eps[:, 1]),
        dt=dt, gains=CascadedGains() if gains is None else gains,
    )


def sampled_closed_loop(controller: CascadedHover, model, delay: float = 0.0) -> np.ndarray:
    """Multipliers of the sampled loop: the law (linearised by ``jacfwd``) on the ZOH-discretised
    averaged ``model`` (:class:`~flapjax.analysis.linearize.LinearModel`) about its trim.

    ``delay`` (s, ``0 ≤ delay < dt``): time between a command and its effect on
    the averaged wrench — the actuators settle on a new steady state, which the
    averaged model does not contain; the plant then sees the previous command
    for ``delay`` and the new one for ``dt − delay`` of each interval.
    """
    dt = controller.dt
    if not 0.0 <= delay < dt:
        raise ValueError(f"delay must lie in [0, dt = {dt:.4g}) s, got {delay!r}")
    n, m = model.n_states, model.n_inputs
    a_late, b_new = zoh(model.A, model.B, dt - delay)
    a_early, b_old = zoh(model.A, model.B, delay)
    a_d, b_old = a_late @ a_early, a_late @ b_old
    x0 = jnp.asarray(model.x_trim, dtype=float)
    c0 = controller.init().at[1:3].set(x0[3:5])
    # ((∂u/∂x, ∂u/∂c), (∂c⁺/∂x, ∂c⁺/∂c)) of the law at the trim
    (hx, hc), (gx, gc) = jax.tree.map(np.asarray,
                                      jax.jacfwd(controller.unsaturated, argnums=(0, 1))(x0, c0))
    k = gc.shape[0]
    law = np.hstack([hx, hc])
    # state (x, c, u_{k−1}): x⁺ = A_d x + B_new u_k + B_old u_{k−1}, u_k = law (x, c)
    loop = np.zeros((n + k + m, n + k + m))
    loop[:n, :n] = a_d
    loop[:n, :n + k] += b_new @ law
    loop[:n, n + k:] = b_old
    loop[n:n + k, :n], loop[n:n + k, n:n + k] = gx, gc
    loop[n + k:, :n + k] = law
    # the law leaves the heading free: yaw is an exact integrator of r (multiplier 1), drop it
    keep = [i for i in range(loop.shape[0]) if i != model.state_index("yaw")]
    return np.linalg.eigvals(loop[np.ix_(keep, keep)])


def scaled_gains(gains: CascadedGains, attitude_bandwidth: float, ratio: float = 4.0):
    """Gains with the attitude bandwidth ``ω_a``, the lateral and altitude bandwidths
    ``ω = ω_a / ratio`` and the altitude integral gain ``0.2 ω³`` (its pole near ``−ω/3``)."""
    w = attitude_bandwidth / ratio
    return eqx.tree_at(lambda g: (g.attitude_bandwidth, g.lateral_bandwidth, g.altitude_bandwidth,
                                  g.altitude_integral),
                       gains, (attitude_bandwidth, w, w, 0.2 * w**3))


def tune_attitude_bandwidth(controller: CascadedHover, model, candidates=None, ratio: float = 4.0,
                            delay: float = 0.0):
    """The attitude bandwidth (rad/s) minimising the sampled loop's spectral radius.

    ``delay`` (s): as :func:`sampled_closed_loop` (a vehicle's actuator settling time).

    Lateral and altitude bandwidths follow at ``1/ratio`` of it (time-scale
    separation, :func:`scaled_gains`).  The heading is not controlled (its multiplier 1 is left out,
    :func:`sampled_closed_loop`).  Returns ``(controller with the tuned gains, spectral radius)``.
    """
    candidates = np.linspace(10.0, 150.0, 29) if candidates is None else np.asarray(candidates)
    best = None
    for wa in candidates:
        gains = scaled_gains(controller.gains, float(wa), ratio)
        trial = eqx.tree_at(lambda c: c.gains, controller, gains)
        radius = float(np.max(np.abs(sampled_closed_loop(trial, model, delay))))
        if best is None or radius < best[1]:
            best = (trial, radius)
    return best
