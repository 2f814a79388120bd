"""Samara drone flight dynamics, reduced near-hover model and passive attitude stability.

Full model (Bai et al. 2022), in the *spinning* craft frame C: origin at the
CoM, z_c the spin axis (up), blade 1 along +y_c and moving along +x_c (the
thrust axis of propeller 1), so ``R_bc = Rz(−φ)`` relative to the
non-spinning frame of :mod:`flapjax.vehicles.samara`.  (The publication's
``e₂`` — propeller 1's thrust axis — is our ``x_c``.)  State
``y = (P_w, Ṗ_w, q_wc, Ω_c)`` (m, m/s, unit quaternion scalar first, rad/s);
inputs the propeller thrusts ``(t_p,1, t_p,2)`` (N)::

    m P̈ = R (x̂ (t_p,1 − t_p,2) + f_w) − m g ẑ,   f_w = ẑ C_T Ω_z² − D Rᵀ Ṗ
    J Ω̇ + Ω × JΩ = τ_prop + τ_w
    τ_prop = −r_m (t_p,1 + t_p,2) ẑ + (κ_p x̂ + h_p ŷ)(t_p,1 − t_p,2)
    τ_w = (−c Ω_x, −c Ω_y, −C_Q Ω_z |Ω_z|) + l_cp ẑ × f_w − κ Ω_z diag(1, 1, 0) Rᵀ Ṗ

with ``D = diag(b, b, b_z)`` (the publication's single ``b`` split into the
in-plane and axial drag derivatives of the rotor, which the blade-element
model gives separately).  ``h_p ŷ (t_p,1 − t_p,2)`` is the moment of the
propeller thrusts about the CoM: the propellers sit on the blades, in the rotor
plane, a height ``h_p = l_cp`` above the CoM, so thrusts ``t_p,1 x̂`` at
``(0, r_m, h_p)`` and ``−t_p,2 x̂`` at ``(0, −r_m, h_p)`` have the moment
``(0, h_p (t_p,1 − t_p,2), −r_m (t_p,1 + t_p,2))`` — the same moment
:class:`flapjax.vehicles.samara.TipPropellers` gives the vehicle model.  The
published equations omit it (``h_p = 0``);
``flight_parameters(prop_lever=False)`` reproduces them.  Hover is a relative
equilibrium: upright, ``Ω_z = Ω* = −√(mg/C_T)`` (spin about −z),
``t_p,1 = t_p,2 = C_Q Ω*²/(2 r_m)``; ``h_p`` does not enter it.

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

from flapjax.frames import quat_rate, quat_to_rotmat
from flapjax.vehicle import GRAVITY

I_CROSS = np.array([[0.0, 1.0], [-1.0, 0.0]])
STATE_NAMES_FULL = ("xi_x", "xi_y", "dxi_x", "dxi_y", "dp_x", "dp_y")
STATE_NAMES_DD = ("xi_x", "xi_y", "dxi_x", "dxi_y")
REDUCED_FIELDS = ("I_d", "I_z", "Omega", "c", "b", "m", "l_cp", "kappa")


class FlightParameters(eqx.Module):
    """Parameters of the full model (SI): see the module docstring."""

    mass: jnp.ndarray
    J: jnp.ndarray  # (3,) diag(I_x, I_y, I_z) in C
    r_m: jnp.ndarray
    kappa_p: jnp.ndarray
    C_T: jnp.ndarray
    C_Q: jnp.ndarray
    b: jnp.ndarray
    b_z: jnp.ndarray
    c: jnp.ndarray
    kappa: jnp.ndarray
    l_cp: jnp.ndarray
    h_p: jnp.ndarray  # height of the propeller thrust line above the CoM (m)
    gravity: float = GRAVITY

    @property
    def hover_spin(self):
        """Signed hover spin rate ``Ω*`` (rad/s, negative: about −z)."""
        return -jnp.sqrt(self.mass * self.gravity / self.C_T)

    @property
    def hover_thrust(self):
        """Each propeller's hover thrust (N)."""
        return self.C_Q * self.hover_spin**2 / (2.0 * self.r_m)

    def reduced(self, Omega=None):
        """The reduced model's parameters as a dict (``I_d = (I_x + I_y)/2``)."""
        return dict(I_d=0.5 * (self.J[0] + self.J[1]), I_z=self.J[2],
                    Omega=self.hover_spin if Omega is None else Omega, c=self.c, b=self.b,
                    m=self.mass, l_cp=self.l_cp, kappa=self.kappa)


def flight_parameters(vehicle=None, *, coefficients: str = "bemt", derivatives=None, J=None,
                      prop_lever: bool = True):
    """:class:`FlightParameters` of a samara vehicle.

    Stability derivatives ``b, b_z, c, κ`` always come from the blade-element
    model (``jax.jacfwd`` of the revolution-averaged wrench at the hover spin);
    ``coefficients="bemt"`` takes ``C_T, C_Q`` from it too, ``"published"``
    the publication's.  ``l_cp`` is the rotor-plane height above the CoM.
    ``J`` (3,): spinning-frame inertia; default the component model's
    ``diag(I_x, I_y, I_z)`` for the default preset, else the vehicle's
    revolution-averaged ``inertia_b`` diagonal (axisymmetric).  ``prop_lever``:
    the propeller thrusts act in the rotor plane (``h_p = l_cp``, default) or,
    as in the published equations, through the CoM (``h_p = 0``).
    """
    from flapjax.vehicles import samara

    v = samara.vehicle() if vehicle is None else vehicle
    d = samara.rotor_derivatives(v) if derivatives is None else derivatives
    if coefficients == "bemt":
        c_t, c_q = d.C_T, d.C_Q
    elif coefficients == "published":
        c_t, c_q = samara.PUBLISHED["C_T"], samara.PUBLISHED["C_Q"]
    else:
        raise ValueError(f"coefficients must be 'bemt' or 'published', got {coefficients!r}")
    if J is not None:
        spin_j = np.asarray(J, dtype=float)
    elif vehicle is None:
        spin_j = samara.spinning_inertia().diagonal()
    else:
        spin_j = np.diagonal(np.asarray(v.inertia_b))
    f = lambda x: jnp.asarray(x, dtype=float)
    return FlightParameters(
        mass=f(v.mass), J=f(spin_j), r_m=f(v.thrusters.r_m), kappa_p=f(v.thrusters.kappa_p),
        C_T=f(c_t), C_Q=f(c_q), b=f(d.b), b_z=f(d.b_z), c=f(d.c), kappa=f(d.kappa),
        l_cp=f(v.hinge_b[2]), h_p=f(v.hinge_b[2] if prop_lever else 0.0),
        gravity=float(v.gravity),
    )


# --- full model --------------------------------------------------------------------------------


def body_forces(prm: FlightParameters, v_c, w_c, thrusts):
    """``(F_c, τ_c)``: total force (without gravity) and moment about the CoM, frame C."""
    t1, t2 = thrusts[0], thrusts[1]
    ez = jnp.array([0.0, 0.0, 1.0])
    drag = jnp.stack([prm.b, prm.b, prm.b_z]) * v_c
    omega_z = w_c[2]
    f_w = ez * (prm.C_T * omega_z**2) - drag
    diff = t1 - t2
    f_prop = jnp.stack([diff, 0.0 * diff, 0.0 * diff])
    tau_prop = jnp.stack([prm.kappa_p * diff, prm.h_p * diff, -prm.r_m * (t1 + t2)])
    tau_b = jnp.stack([-prm.c * w_c[0], -prm.c * w_c[1], -prm.C_Q * omega_z * jnp.abs(omega_z)])
    tau_t = prm.l_cp * jnp.cross(ez, f_w)
    tau_d = -prm.kappa * omega_z * v_c * jnp.array([1.0, 1.0, 0.0])
    return f_prop + f_w, tau_prop + tau_b + tau_t + tau_d


def vector_field(t, y, args):
    """diffrax vector field; ``args = (FlightParameters, thrusts (2,))`` held over the step."""
    prm, thrusts = args
    q, w = y[6:10], y[10:13]
    r = quat_to_rotmat(q)
    v_w = y[3:6]
    force_c, tau_c = body_forces(prm, r.T @ v_w, w, thrusts)
    acc = r @ force_c / prm.mass - jnp.array([0.0, 0.0, prm.gravity])
    dw = (tau_c - jnp.cross(w, prm.J * w)) / prm.J
    return jnp.concatenate([v_w, acc, quat_rate(q, w), dw])


def hover_state(prm: FlightParameters, position_w=(0.0, 0.0, 0.0)):
    """Relative-equilibrium state (13,) and thrusts (2,) of the hover."""
    y = jnp.concatenate([jnp.asarray(position_w, dtype=float), jnp.zeros(3),
                         jnp.array([1.0, 0.0, 0.0, 0.0]),
                         jnp.stack([0.0, 0.0, prm.hover_spin])])
    return y, jnp.stack([prm.hover_thrust, prm.hover_thrust])


def spinning_linear_field(prm: FlightParameters, x, thrusts):
    """Time-invariant model in C: ``x = (v_c, Ω_c, g_c)``, ``g_c = Rᵀ ẑ`` (the world's up)."""
    v, w, gdir = x[:3], x[3:6], x[6:9]
    force_c, tau_c = body_forces(prm, v, w, thrusts)
    dv = force_c / prm.mass - jnp.cross(w, v) - prm.gravity * gdir
    dw = (tau_c - jnp.cross(w, prm.J * w)) / prm.J
    return jnp.concatenate([dv, dw, -jnp.cross(w, gdir)])


def full_linearisation(prm: FlightParameters):
    """``(A (9, 9), eigenvalues)`` of the full model at hover, in C, by ``jax.jacfwd``.

    Eigenvalues: one 0 (``|g_c| = 1``), heave ``−b_z/m``, spin ``−2 C_Q |Ω*| / I_z``
    and six transverse ones, the reduced model's shifted by ``±iΩ*`` when
    ``I_x = I_y``.
    """
    a = _hover_jacobian(prm)
    return a, np.linalg.eigvals(np.asarray(a))


@jax.jit
def _hover_jacobian(prm):
    y, thrusts = hover_state(prm)
    x0 = jnp.concatenate([jnp.zeros(3), y[10:13], jnp.array([0.0, 0.0, 1.0])])
    return jax.jacfwd(lambda x: spinning_linear_field(prm, x, thrusts))(x0)


# --- reduced model -----------------------------------------------------------------------------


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


# --- stability maps ----------------------------------------------------------------------------


def _map_points(base: dict, name_x, xs, name_y, ys, scale_with_spin: bool):
    gx, gy = jnp.meshgrid(jnp.asarray(xs, dtype=float), jnp.asarray(ys, dtype=float),
                          indexing="xy")
    pts = {k: jnp.full(gx.shape, jnp.asarray(v, dtype=float)) for k, v in base.items()}
    pts[name_x], pts[name_y] = gx, gy
    if scale_with_spin and "Omega" in (name_x, name_y):
        # quasi-steady rotor: the drag and damping derivatives grow with |Ω|
        k = jnp.abs(pts["Omega"]) / jnp.abs(jnp.asarray(base["Omega"], dtype=float))
        pts["b"], pts["c"] = pts["b"] * k, pts["c"] * k
    return pts


@jax.jit
def _map_eigs(pts):
    def one(p):
        full = reduced_linear_model(**p).max_real()
        dd = reduced_linear_model(**p, drag_dominated=True).max_real()
        return full, dd, passive_stability(**p)

    flat = jax.tree.map(jnp.ravel, pts)
    out = jax.vmap(one)(flat)
    shape = pts["I_d"].shape
    return tuple(o.reshape(shape) for o in out)


def stability_map(base: dict, name_x: str, xs, name_y: str, ys, *, scale_with_spin=True):
    """Stability over a grid of two reduced-model parameters, by ``jax.vmap``.

    ``base``: the eight reduced-model parameters (e.g. ``FlightParameters.reduced()``).
    Returns a dict of ``(len(ys), len(xs))`` arrays: ``max_real`` (full reduced
    model, 1/s), ``max_real_drag_dominated`` and ``closed_form`` (bool).  Along
    an ``Omega`` axis, ``b`` and ``c`` scale with ``|Ω|`` unless
    ``scale_with_spin=False``.
    """
    for name in (name_x, name_y):
        if name not in REDUCED_FIELDS:
            raise ValueError(f"unknown map parameter {name!r}; valid: {', '.join(REDUCED_FIELDS)}")
    missing = set(REDUCED_FIELDS) - set(base)
    if missing:
        raise ValueError(f"base design lacks {sorted(missing)}")
    base = {k: float(base[k]) for k in REDUCED_FIELDS}
    pts = _map_points(base, name_x, xs, name_y, ys, scale_with_spin)
    full, dd, closed = _map_eigs(pts)
    return {"x_name": name_x, "x": np.asarray(xs, dtype=float), "y_name": name_y,
            "y": np.asarray(ys, dtype=float), "max_real": np.asarray(full),
            "max_real_drag_dominated": np.asarray(dd), "closed_form": np.asarray(closed),
            "base": base}


_AXIS_LABEL = {"l_cp": ("l_cp (mm)", 1e3), "Omega": ("|Ω| (rad/s)", -1.0),
               "kappa": ("κ (mN·s²)", 1e3), "c": ("c (mN·m·s)", 1e3), "b": ("b (mN·s/m)", 1e3),
               "I_d": ("I_d (g·m²)", 1e3), "I_z": ("I_z (g·m²)", 1e3), "m": ("m (g)", 1e3)}


def stability_figure(maps, title="samara: passive attitude stability"):
    """One panel per map: max real part (colour) and the closed-form boundary (contour)."""
    import matplotlib

    matplotlib.use(matplotlib.get_backend())
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(maps), figsize=(5.2 * len(maps), 4.2), squeeze=False)
    for ax, mp in zip(axes[0], maps, strict=True):
        (lx, kx), (ly, ky) = _AXIS_LABEL[mp["x_name"]], _AXIS_LABEL[mp["y_name"]]
        x, y = mp["x"] * kx, mp["y"] * ky
        lim = np.max(np.abs(mp["max_real"]))
        pc = ax.pcolormesh(x, y, mp["max_real"], cmap="RdBu_r", vmin=-lim, vmax=lim,
                           shading="auto")
        ax.contour(x, y, mp["closed_form"].astype(float), levels=[0.5], colors="k")
        ax.contour(x, y, mp["max_real"], levels=[0.0], colors="w", linestyles="--")
        b = mp["base"]
        ax.plot(b[mp["x_name"]] * kx, b[mp["y_name"]] * ky, "k*", ms=10)
        ax.set_xlabel(lx)
        ax.set_ylabel(ly)
        fig.colorbar(pc, ax=ax, label="max Re(λ) (1/s)")
    axes[0][0].set_title("black: closed form (drag-dominated); white dashed: eigenvalues",
                         fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
