"""Cycle-averaged 6-DOF rigid-body model about hover: linearisation, modes, LQR.

State (12,), world position and ZYX Euler angles of ``R_wb`` with body-axis
velocity and rate (:data:`STATE_NAMES`)::

    x = (x, y, z,  roll, pitch, yaw,  u, v, w,  p, q, r)
         m (W)     rad (ZYX of R_wb)   m/s (B)   rad/s (B)

With ``R_wb = Rz(yaw) Ry(pitch) Rx(roll)`` (positive pitch nose-down,
:mod:`flapjax.frames`), the averaged vector field is

    ṗ_w = R_wb v_b
    (roll, pitch, yaw)˙ = E(roll, pitch)⁻¹ ω_b          (ZYX Euler kinematics)
    v̇_b = ⟨F⟩(u, v_b, ω_b)/m + R_wbᵀ (0, 0, −g) − ω_b × v_b
    ω̇_b = J⁻¹ (⟨M⟩(u, v_b, ω_b) − ω_b × J ω_b)

with the cycle-averaged aerodynamic wrench ``⟨F, M⟩`` of the wings (and
thrusters) at a steady body motion (general strip path), total mass ``m`` and
inertia ``J = inertia_b`` about the CoM.  The wings' own inertial reaction is
left out: over a periodic wingbeat of a body held steady it averages to zero.
This is the averaged model of hovering-insect flight-dynamics studies
(Taylor & Thomas 2003; Sun & Xiong 2005).

:func:`linearize` returns ``A = ∂f/∂x`` and ``B = ∂f/∂u`` at a trim by
``jax.jacfwd``, in a :class:`LinearModel` whose states are *deviations* from
the trim state ``x_trim`` (zero position, trimmed Euler angles, at rest) and
inputs deviations from ``u_trim``.  :func:`modes` gives eigenvalues, damping,
periods or doubling/halving times and mode shapes, each mode assigned to the
longitudinal set (x, z, pitch, u, w, q) or the lateral set (y, roll, yaw, v,
p, r) by the share of its scaled eigenvector's energy.  :func:`lqr` designs
``δu = −K δx``; :func:`to_statespace` exports a ``python-control``
``StateSpace``.
"""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from flapjax.analysis.averaging import averaged_wrench
from flapjax.analysis.lqr import LQRSolution, lqr, to_statespace  # noqa: F401  (re-exported)
from flapjax.analysis.modes import (  # noqa: F401  (re-exported)
    LATERAL_STATES,
    LONGITUDINAL_STATES,
    Mode,
    Modes,
    _classify,
    modes,
)
from flapjax.analysis.scales import input_scale, state_scale
from flapjax.analysis.trim import TrimError, failure_message, hover_trim
from flapjax.frames import euler_zyx_to_rotmat, rotmat_to_euler_zyx

STATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")
STATE_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
_LON = np.array([n in LONGITUDINAL_STATES for n in STATE_NAMES])


# --- the averaged vector field (traceable) -----------------------------------------------------


def euler_rates(euler_rpy, w_b):
    """ZYX Euler-angle rates ``(roll, pitch, yaw)˙`` for body rate ``w_b`` (rad/s)."""
    roll, pitch = euler_rpy[0], euler_rpy[1]
    sr, cr = jnp.sin(roll), jnp.cos(roll)
    tp, cp = jnp.tan(pitch), jnp.cos(pitch)
    p, q, r = w_b[0], w_b[1], w_b[2]
    return jnp.stack([p + sr * tp * q + cr * tp * r, cr * q - sr * r, (sr * q + cr * r) / cp])


def attitude_of(euler_rpy):
    """``R_wb`` from ``(roll, pitch, yaw)`` (rad)."""
    return euler_zyx_to_rotmat(euler_rpy[2], euler_rpy[1], euler_rpy[0])


def rigid_body_rates(vehicle, x, wrench_b):
    """ẋ of the 12-state rigid body under a body wrench (6,) plus gravity."""
    euler, v_b, w_b = x[3:6], x[6:9], x[9:12]
    r_wb = attitude_of(euler)
    g_w = jnp.stack([0.0 * vehicle.mass, 0.0 * vehicle.mass, -vehicle.gravity + 0.0 * vehicle.mass])
    j = vehicle.inertia_b
    dv = wrench_b[:3] / vehicle.mass + r_wb.T @ g_w - jnp.cross(w_b, v_b)
    dw = jnp.linalg.solve(j, wrench_b[3:] - jnp.cross(w_b, j @ w_b))
    return jnp.concatenate([r_wb @ v_b, euler_rates(euler, w_b), dv, dw])


def averaged_vector_field(vehicle, x, u, *, n_samples, method="auto"):
    """Cycle-averaged ``ẋ = f̄(x, u)`` (12,) for the state of :data:`STATE_NAMES`."""
    wrench = averaged_wrench(vehicle, u, n_samples, velocity_b=x[6:9], omega_b=x[9:12],
                             method=method)
    return rigid_body_rates(vehicle, x, wrench)


def trim_state(attitude_wb):
    """The 12-state of hover at attitude ``attitude_wb``: origin, at rest."""
    yaw, pitch, roll = rotmat_to_euler_zyx(jnp.asarray(attitude_wb))
    z3 = jnp.zeros(3)
    return jnp.concatenate([z3, jnp.stack([roll, pitch, yaw]), z3, z3])


@eqx.filter_jit
def _jacobians(vehicle, x0, u0, n_samples, method):
    f = lambda x, u: averaged_vector_field(vehicle, x, u, n_samples=n_samples, method=method)
    a, b = jax.jacfwd(f, argnums=(0, 1))(x0, u0)
    return f(x0, u0), a, b


# --- the linear model ------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class LinearModel:
    """``δẋ = A δx + B δu`` about a trim (NumPy arrays, SI units).

    ``state_scale`` / ``input_scale`` are characteristic magnitudes (default
    Bryson weights of :func:`lqr`; mode energies are measured on ``δx /
    state_scale``).  ``equilibrium_residual`` is ``f̄(x_trim, u_trim)``, zero
    at an exact trim.
    """

    A: np.ndarray
    B: np.ndarray
    state_names: tuple[str, ...] = STATE_NAMES
    input_names: tuple[str, ...] = ()
    state_units: tuple[str, ...] = STATE_UNITS
    input_units: tuple[str, ...] = ()
    x_trim: np.ndarray | None = None
    u_trim: np.ndarray | None = None
    attitude_wb: np.ndarray | None = None
    state_scale: np.ndarray | None = None
    input_scale: np.ndarray | None = None
    equilibrium_residual: np.ndarray | None = None
    vehicle_name: str = ""

    def __post_init__(self):
        a, b = np.asarray(self.A, dtype=float), np.asarray(self.B, dtype=float)
        n = a.shape[0]
        if a.shape != (n, n):
            raise ValueError(f"A must be square, got shape {a.shape}")
        if b.ndim != 2 or b.shape[0] != n:
            raise ValueError(f"B must have shape ({n}, m), got {b.shape}")
        if len(self.state_names) != n:
            raise ValueError(f"{len(self.state_names)} state names for {n} states")
        names = self.input_names or tuple(f"u{j}" for j in range(b.shape[1]))
        if len(names) != b.shape[1]:
            raise ValueError(f"{len(names)} input names for {b.shape[1]} inputs")
        put = lambda k, v: object.__setattr__(self, k, v)
        put("A", a)
        put("B", b)
        put("input_names", tuple(names))
        if len(self.state_units) != n:
            put("state_units", ("",) * n)
        if len(self.input_units) != b.shape[1]:
            put("input_units", ("",) * b.shape[1])
        put("state_scale", _ones_or(self.state_scale, n, "state_scale"))
        put("input_scale", _ones_or(self.input_scale, b.shape[1], "input_scale"))

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[1]

    def state_index(self, name: str) -> int:
        return _index(self.state_names, name, "state")

    def input_index(self, name: str) -> int:
        return _index(self.input_names, name, "input")

    def modes(self, **options):
        return modes(self, **options)

    def lqr(self, Q=None, R=None, **options):
        return lqr(self, Q, R, **options)

    def to_statespace(self):
        return to_statespace(self)

    def submodel(self, states, inputs=None) -> LinearModel:
        """The model restricted to named states (and inputs), e.g. :data:`LONGITUDINAL_STATES`."""
        si = [self.state_index(s) for s in states]
        ii = list(range(self.n_inputs)) if inputs is None else [self.input_index(n) for n in inputs]
        pick = lambda v, idx: None if v is None else np.asarray(v)[idx]
        return LinearModel(
            A=self.A[np.ix_(si, si)], B=self.B[np.ix_(si, ii)],
            state_names=tuple(self.state_names[i] for i in si),
            input_names=tuple(self.input_names[i] for i in ii),
            state_units=tuple(self.state_units[i] for i in si),
            input_units=tuple(self.input_units[i] for i in ii),
            x_trim=pick(self.x_trim, si), u_trim=pick(self.u_trim, ii),
            attitude_wb=self.attitude_wb, state_scale=self.state_scale[si],
            input_scale=self.input_scale[ii],
            equilibrium_residual=pick(self.equilibrium_residual, si),
            vehicle_name=self.vehicle_name,
        )

    def to_dict(self) -> dict:
        opt = lambda v: None if v is None else np.asarray(v).tolist()
        return {
            "vehicle": self.vehicle_name,
            "state_names": list(self.state_names), "state_units": list(self.state_units),
            "input_names": list(self.input_names), "input_units": list(self.input_units),
            "A": self.A.tolist(), "B": self.B.tolist(),
            "x_trim": opt(self.x_trim), "u_trim": opt(self.u_trim),
            "attitude_wb": opt(self.attitude_wb),
            "equilibrium_residual": opt(self.equilibrium_residual),
            "units": {"A": "d(state_i/s)/d(state_j): row unit state_units[i]/s per column "
                           "unit state_units[j]",
                      "B": "d(state_i/s)/d(input_j): state_units[i]/s per input_units[j]",
                      "x_trim": "state_units", "u_trim": "input_units",
                      "attitude_wb": "-, rotation matrix body to world",
                      "equilibrium_residual": "state_units[i]/s"},
        }


def _ones_or(v, n, name):
    if v is None:
        return np.ones(n)
    v = np.asarray(v, dtype=float)
    if v.shape != (n,) or not np.all(v > 0):
        raise ValueError(f"{name} must be ({n},) positive, got {v}")
    return v


def _index(names, name, what):
    try:
        return names.index(name)
    except ValueError:
        raise ValueError(f"unknown {what} {name!r}; valid: {', '.join(names)}") from None


def characteristic_scales(vehicle, u):
    """State scales: wing length R, 1 rad, R f and f (f the flapping frequency)."""
    return state_scale(vehicle, u)


def linearize(vehicle, trim=None, *, n_samples=None, method=None) -> LinearModel:
    """Linear cycle-averaged model about a hover trim (default: :func:`hover_trim` of ``vehicle``).

    ``trim`` is a converged :class:`~flapjax.analysis.trim.TrimResult` of
    this same vehicle (same mass); its quadrature is reused unless
    ``n_samples`` / ``method`` are given.
    """

    if trim is None:
        trim = hover_trim(vehicle)
    if np.ndim(trim.converged) != 0:
        raise ValueError("linearize takes a single trim; index the batch first")
    if not bool(trim.converged):
        raise TrimError("cannot linearise: " + failure_message(trim, vehicle), trim)
    n = int(trim.n_samples if n_samples is None else n_samples)
    method = trim.method if method is None else method
    x0 = trim_state(trim.attitude_wb)
    u0 = jnp.asarray(trim.u)
    f0, a, b = _jacobians(vehicle, x0, u0, n, method)
    c = vehicle.controls
    return LinearModel(
        A=np.asarray(a), B=np.asarray(b), state_names=STATE_NAMES, input_names=c.names,
        state_units=STATE_UNITS, input_units=c.units, x_trim=np.asarray(x0),
        u_trim=np.asarray(u0), attitude_wb=np.asarray(trim.attitude_wb),
        state_scale=state_scale(vehicle, u0), input_scale=input_scale(vehicle),
        equilibrium_residual=np.asarray(f0), vehicle_name=vehicle.name,
    )
