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
import scipy.linalg

from flapjax.analysis.averaging import averaged_wrench_traced
from flapjax.frames import euler_zyx_to_rotmat, rotmat_to_euler_zyx

STATE_NAMES = ("x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r")
STATE_UNITS = ("m", "m", "m", "rad", "rad", "rad", "m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s")
LONGITUDINAL_STATES = ("x", "z", "pitch", "u", "w", "q")
LATERAL_STATES = ("y", "roll", "yaw", "v", "p", "r")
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
    wrench = averaged_wrench_traced(vehicle, u, x[6:9], x[9:12], n_samples=n_samples,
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
    p_left, _ = vehicle.controls.wing_params(jnp.asarray(u))
    f = float(vehicle.kinematics.frequency(p_left))
    length = float(vehicle.wing.tip_radius)
    return np.array([length] * 3 + [1.0] * 3 + [length * f] * 3 + [f] * 3)


def linearize(vehicle, trim=None, *, n_samples=None, method=None) -> LinearModel:
    """Linear cycle-averaged model about a hover trim (default: :func:`hover_trim` of ``vehicle``).

    ``trim`` is a converged :class:`~flapjax.analysis.trim.TrimResult` of
    this same vehicle (same mass); its quadrature is reused unless
    ``n_samples`` / ``method`` are given.
    """
    from flapjax.analysis.trim import TrimError, failure_message, hover_trim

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
        state_scale=characteristic_scales(vehicle, u0), input_scale=c.scale(),
        equilibrium_residual=np.asarray(f0), vehicle_name=vehicle.name,
    )


# --- modes -------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Mode:
    """One eigenvalue of A with its characteristics (SI: 1/s, rad/s, s)."""

    eigenvalue: complex
    damping_ratio: float  # −Re λ / |λ| (1 for a stable real root, −1 unstable, nan at 0)
    natural_frequency: float  # |λ|, rad/s
    period: float  # 2π / |Im λ| (s); inf for a real root
    time_to_double: float  # ln 2 / Re λ for Re λ > 0 (s); inf otherwise
    time_to_half: float  # ln 2 / −Re λ for Re λ < 0 (s); inf otherwise
    eigenvector: np.ndarray  # complex (n,), unit norm on the scaled state
    longitudinal_fraction: float  # share of scaled eigenvector energy in longitudinal states
    group: str  # "longitudinal" or "lateral"
    kind: str  # "neutral", "stable/unstable real", "stable/unstable oscillatory"

    def to_dict(self) -> dict:
        inf = lambda t: None if not np.isfinite(t) else float(t)
        return {
            "eigenvalue": [float(self.eigenvalue.real), float(self.eigenvalue.imag)],
            "damping_ratio": inf(self.damping_ratio),
            "natural_frequency_rad_s": float(self.natural_frequency),
            "period_s": inf(self.period),
            "time_to_double_s": inf(self.time_to_double),
            "time_to_half_s": inf(self.time_to_half),
            "group": self.group, "kind": self.kind,
            "longitudinal_fraction": float(self.longitudinal_fraction),
        }


@dataclasses.dataclass(frozen=True)
class Modes:
    """All modes of a model, sorted by group then real part."""

    modes: tuple[Mode, ...]
    state_names: tuple[str, ...]

    def __iter__(self):
        return iter(self.modes)

    def __len__(self):
        return len(self.modes)

    def __getitem__(self, i):
        return self.modes[i]

    @property
    def eigenvalues(self) -> np.ndarray:
        return np.array([m.eigenvalue for m in self.modes])

    @property
    def longitudinal(self) -> tuple[Mode, ...]:
        return tuple(m for m in self.modes if m.group == "longitudinal")

    @property
    def lateral(self) -> tuple[Mode, ...]:
        return tuple(m for m in self.modes if m.group == "lateral")

    @property
    def stable(self) -> bool:
        return bool(np.all(self.eigenvalues.real < 0))

    def rows(self):
        """Table rows, one per real root or conjugate pair (Im ≥ 0)."""
        out = []
        for m in self.modes:
            if m.eigenvalue.imag < 0:
                continue
            lam = m.eigenvalue
            t = m.time_to_double if np.isfinite(m.time_to_double) else m.time_to_half
            out.append((m.group, f"{lam.real:.4g}{lam.imag:+.4g}j", m.damping_ratio,
                        m.natural_frequency, m.period, t, m.kind))
        return out

    def table(self) -> str:
        from flapjax.text import table

        return table(["group", "eigenvalue [1/s]", "damping", "wn [rad/s]", "period [s]",
                      "t_double/half [s]", "kind"], self.rows())

    def to_dict(self) -> dict:
        return {"state_names": list(self.state_names),
                "modes": [m.to_dict() for m in self.modes]}


def _classify(lam, tol):
    re, im = lam.real, lam.imag
    if abs(lam) <= tol:
        return "neutral"
    sign = "stable" if re < -tol else ("unstable" if re > tol else "neutral")
    shape = "oscillatory" if abs(im) > tol else "real"
    return f"{sign} {shape}" if sign != "neutral" else f"neutral {shape}"


def modes(model: LinearModel, *, zero_tol: float | None = None) -> Modes:
    """Eigen-analysis of ``model.A``; ``zero_tol`` (1/s) marks neutral roots."""
    lam, vec = np.linalg.eig(model.A)
    if zero_tol is None:
        zero_tol = 1e-9 * max(1.0, float(np.max(np.abs(lam))))
    lon = np.array([n in LONGITUDINAL_STATES for n in model.state_names])
    out = []
    for k in range(lam.size):
        lk = complex(lam[k])
        if abs(lk.imag) <= zero_tol:
            lk = complex(lk.real, 0.0)
        if abs(lk.real) <= zero_tol:
            lk = complex(0.0, lk.imag)
        v = vec[:, k] / model.state_scale
        v = v / np.linalg.norm(v)
        energy = np.abs(v) ** 2
        frac = float(energy[lon].sum())
        wn = abs(lk)
        re, im = lk.real, abs(lk.imag)
        out.append(Mode(
            eigenvalue=lk,
            damping_ratio=float(-re / wn) if wn > 0 else float("nan"),
            natural_frequency=float(wn),
            period=float(2 * np.pi / im) if im > 0 else float("inf"),
            time_to_double=float(np.log(2) / re) if re > 0 else float("inf"),
            time_to_half=float(np.log(2) / -re) if re < 0 else float("inf"),
            eigenvector=vec[:, k] / np.linalg.norm(vec[:, k]),
            longitudinal_fraction=frac,
            group="longitudinal" if frac >= 0.5 else "lateral",
            kind=_classify(lk, zero_tol),
        ))
    out.sort(key=lambda m: (m.group != "longitudinal", m.eigenvalue.real, m.eigenvalue.imag))
    return Modes(tuple(out), tuple(model.state_names))


# --- control design and export -----------------------------------------------------------------


class LQRSolution(tuple):
    """``(K, S, E)`` as from ``control.lqr``: gain (m, n), Riccati solution, closed-loop poles.

    ``δu = −K δx`` with ``K`` over all of the model's inputs (rows of inputs
    left out of the design are zero).
    """

    def __new__(cls, K, S, E):
        return super().__new__(cls, (K, S, E))

    K = property(lambda self: self[0])
    S = property(lambda self: self[1])
    E = property(lambda self: self[2])


def lqr(model: LinearModel, Q=None, R=None, *, inputs=None) -> LQRSolution:
    """Continuous LQR for ``model`` (cost ∫ δxᵀQδx + δuᵀRδu dt).

    Defaults are Bryson's rule on the model's characteristic scales,
    ``Q = diag(1/state_scale²)``, ``R = diag(1/input_scale²)``; ``inputs``
    restricts the design to named inputs (``R`` then sized for those).
    Raises ``ValueError`` if the Riccati equation has no stabilising
    solution (an uncontrollable unstable mode) or a closed-loop pole is not
    in the open left half-plane.
    """
    idx = list(range(model.n_inputs)) if inputs is None else [model.input_index(n) for n in inputs]
    b = model.B[:, idx]
    q = np.diag(1.0 / model.state_scale**2) if Q is None else np.asarray(Q, dtype=float)
    r = np.diag(1.0 / model.input_scale[idx] ** 2) if R is None else np.asarray(R, dtype=float)
    n, m = model.n_states, len(idx)
    if q.shape != (n, n):
        raise ValueError(f"Q must have shape ({n}, {n}), got {q.shape}")
    if r.shape != (m, m):
        raise ValueError(f"R must have shape ({m}, {m}), got {r.shape}")
    try:
        s = scipy.linalg.solve_continuous_are(model.A, b, q, r)
    except (np.linalg.LinAlgError, ValueError) as err:
        used = ", ".join(model.input_names[i] for i in idx)
        raise ValueError(f"LQR: no stabilising Riccati solution ({err}); "
                         f"is every unstable mode controllable by {used}?") from None
    k_sub = np.linalg.solve(r, b.T @ s)
    k = np.zeros((model.n_inputs, n))
    k[idx] = k_sub
    e = np.linalg.eigvals(model.A - model.B @ k)
    if not np.all(e.real < 0):
        worst = e[np.argmax(e.real)]
        raise ValueError(f"LQR: closed-loop pole {worst:.4g} is not stable")
    return LQRSolution(k, s, e)


def to_statespace(model: LinearModel):
    """``control.StateSpace`` with all states as outputs (C = I, D = 0), signals named."""
    import control

    n = model.n_states
    return control.ss(
        model.A, model.B, np.eye(n), np.zeros((n, model.n_inputs)),
        states=list(model.state_names), inputs=list(model.input_names),
        outputs=list(model.state_names), name=model.vehicle_name or "flapjax",
    )
