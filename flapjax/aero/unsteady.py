"""Unsteady strip aerodynamics: Wagner's lag of the circulation, apparent mass, pitch-rate moment.

Thin-airfoil theory per strip, in the wing frame G of :mod:`flapjax.aero.blade_element`
(``x_g`` towards the leading edge, ``z_g`` the chord normal, ``y_g`` the span):
semichord ``b = c/2``, pitch axis at ``x̂₀`` (fraction of chord from the leading
edge), ``U = |U|`` the strip's speed in its chordwise plane, ``α̇ = −Ω_y`` the pitch
rate that raises the angle of attack.

Downwash at the ¾-chord point
    ``w₃/₄ = −U_n + α̇ c (0.75 − x̂₀)``, the air's velocity normal to the chord
    there (positive with lift); ``−U_n`` is the pitch axis's, and the point lies
    ``(0.75 − x̂₀) c`` aft of it, so the pitch rate enters.

Wagner lag (state space, ``n = len(gains)`` states per strip)
    Wagner's indicial function is approximated by
    ``φ(s) = 1 − Σ A_k exp(−β_k s)``, ``s`` the distance travelled in semichords.
    With ``ṡ = U/b`` the states obey

        ẋ_k = (U/b) β_k (A_k w₃/₄ − x_k),   w_eff = (1 − Σ A_k) w₃/₄ + Σ x_k.

    The equations are written in travelled distance: ``U`` multiplies the rates
    and nothing divides by it, so at stroke reversal (``U → 0``) the rates vanish
    and the states hold their values (the wake's memory) — regular and
    differentiable there.  A strip in steady motion has ``x_k = A_k w₃/₄`` and
    ``w_eff = w₃/₄``: the quasi-steady strip.

    Default coefficients: R. T. Jones (1940), ``A = (0.165, 0.335)``,
    ``β = (0.0455, 0.3)``.  Chosen because it is a fit to Wagner's function for the
    two-dimensional flat plate in incompressible flow (the strip's own problem), the
    set most used in state-space strip models (Leishman's textbook lists it beside
    W. P. Jones' 0.165/0.041, 0.335/0.32, which differs by a few per cent in the
    rates), and it gives ``φ(0⁺) = 0.5`` and ``C(0) = 1`` exactly.  Its error
    against the exact function is measured in ``tests/test_unsteady.py`` (below 1 %
    of the steady lift at s = 0⁺ … 100, below 0.015 in ``C(k)`` at k = 0.1 … 1).

How the lag meets the fitted (LEV-augmented) coefficients (``Wagner.lift``)
    Let ``δ = w_eff − w₃/₄`` (zero in steady motion).

    * ``"fitted"`` (default; as Taha, Hajj & Beran 2014 apply Wagner to the
      fitted lift curve): the fit is evaluated at the effective flow
      ``(U_c, U_n − δ)``, i.e. at the lagged angle of attack, and scaled by the
      true speed: per unit ``½ρcΔr``,
      ``f = |U| [C_L(α_eff) (−U_n + δ, U_c) − C_D(α_eff) (U_c, U_n − δ)]``.
      The whole LEV-inclusive force then builds up with the wake (the LEV's
      own circulation is shed into the same wake).
    * ``"attached"``: only the attached-flow (thin-airfoil) part lags: the
      fitted quasi-steady force plus the attached-flow normal force of ``δ``,
      ``2π δ U_c`` per unit ``½ρcΔr`` along the chord normal (the flat plate's
      potential normal force ``2π U_c w`` without leading-edge suction, which the
      leading-edge vortex takes: Polhamus' analogy).

    Both are exactly the quasi-steady fit in steady motion and vanish with ``U``.
    The pitch-rate circulatory lift's quasi-steady value is Kramer's
    rotational force ``π(0.75 − x̂₀) ρ α̇ U c² Δr`` (the ``α̇`` part of
    ``πρUc w₃/₄``): the unsteady strip always includes it, whatever
    ``AeroModel.rotational`` says (the ¾-chord downwash is part of this model).
    Circulatory forces act at the model's centre of pressure (quarter chord by default).

Non-circulatory (apparent mass), Theodorsen (1935)
    Per unit span, ``a = 2x̂₀ − 1`` the pitch axis in semichords aft of mid-chord,
    ``h`` plunge (down), ``α`` nose-up:

        L_nc = π ρ b² (ḧ + U α̇ − b a α̈),
        M_nc = π ρ b² (b a ḧ − U b (½ − a) α̇ − b² (⅛ + a²) α̈)   (about the axis).

    ``L_nc`` is the normal acceleration of the half-chord point *in the wing
    frame* times ``πρb²``: the existing added-mass force of
    :mod:`flapjax.aero.blade_element` (the frame's rotation gives the ``U α̇``
    term: a strip translating at ``U`` and pitching at ``α̇`` has
    ``d/dt U_n = −U α̇`` in G).  Acting at the half chord, ``a b`` ahead of the
    axis, it accounts for ``π ρ b² a b (ḧ + U α̇ − b a α̈)`` of ``M_nc``.  The
    rest, which the added-mass force does not have, is

        ΔM = −π ρ b³ (½ U α̇ + ⅛ b α̈)

    (the pitch-rate damping, and the apparent inertia of the plate about its
    mid-chord).  The unsteady strip therefore uses the added-mass force (on,
    whatever ``AeroModel.added_mass`` says, when ``apparent_mass`` is on) and adds
    ``ΔM`` — nothing is counted twice.  ``U`` is the strip's speed and ``α̈``
    the time derivative of ``α̇`` with the body's rate held (as the added-mass
    force takes it).

    The added-mass force (Sane & Dickinson's form) is the normal part
    ``−m_a U̇_n z_g`` of the rate of change of the strip's apparent momentum
    ``m_a U_n z_g`` (``m_a = πρb²Δr``, ``U_n`` at the half chord, components in G).
    The unsteady strip adds the part from the turning of ``z_g``,
    ``−m_a U_n (ω × z_g)``, whose chordwise component is ``−m_a U_n ω_y`` (the
    spanwise one is dropped, as every strip force's).  The apparent-mass force is
    then ``−d/dt(m_a U_n z_g)`` (Kirchhoff's; Lamb, *Hydrodynamics*, ch. VI), whose
    mean over a periodic motion of the wing on a body at rest is zero, as
    potential-flow theory requires (the normal part alone is not: +48 % of the
    hawkmoth's quasi-steady mean lift, ``benchmarks/unsteady.py``).  It acts at the
    half chord; Theodorsen's small-angle ``L_nc`` is its linearisation.

Limits
    The states follow the wing's own motion with the body's rate held, as the
    added-mass force does: the apparent mass does not react to the body's
    accelerations in free flight.  The tethered periodic steady state integrates the
    states with fixed Tsit5 steps (:data:`flapjax.analysis.steady_state.STEPS` per
    period): stable while ``(U/b) β_max T / STEPS ≲ 3``, i.e. a strip travels at most
    about ten semichords per step.  Articulated segments refuse the model.  What
    the choice of ``lift`` changes is measured by ``benchmarks/unsteady.py --lift-modes``
    (hawkmoth: the lag takes a large share of the mean lift at its k ≈ 0.6).

Validation functions (NumPy / JAX on the model's own state matrices):
:func:`indicial_lift` (the step response, by integrating the state equations),
:func:`frequency_response` (``C(k)``), and the exact references
:func:`wagner_exact` and :func:`theodorsen_exact` (SciPy Hankel functions).
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np

#: R. T. Jones (1940) approximation of Wagner's function (module docstring)
JONES_GAINS = (0.165, 0.335)
JONES_RATES = (0.0455, 0.3)
LIFT_MODES = ("fitted", "attached")


class Wagner(eqx.Module):
    """Wagner's indicial lift in state space, ``len(gains)`` states per strip (module docstring).

    ``gains`` ``A_k`` and ``rates`` ``β_k`` (per semichord travelled); default
    R. T. Jones.  ``lift``: ``"fitted"`` or ``"attached"``.  ``apparent_mass``:
    the non-circulatory force and moment.
    """

    gains: tuple[float, ...] = eqx.field(static=True, default=JONES_GAINS)
    rates: tuple[float, ...] = eqx.field(static=True, default=JONES_RATES)
    lift: str = eqx.field(static=True, default="fitted")
    apparent_mass: bool = eqx.field(static=True, default=True)
    name: str = eqx.field(static=True, default="R. T. Jones (1940)")

    def __check_init__(self):
        if self.lift not in LIFT_MODES:
            raise ValueError(f"Wagner: lift must be one of {LIFT_MODES}, got {self.lift!r}")
        if len(self.gains) != len(self.rates) or not self.gains:
            raise ValueError(f"Wagner: gains {self.gains} and rates {self.rates} must be "
                             "non-empty and of equal length")
        if any(not (float(b) > 0.0) for b in self.rates):
            raise ValueError(f"Wagner: every rate must be positive, got {self.rates}")
        if not 0.0 <= sum(self.gains) < 1.0:
            raise ValueError(f"Wagner: the gains must sum to [0, 1) (φ(0⁺) = 1 − ΣA), got "
                             f"{self.gains} (sum {sum(self.gains)})")

    @property
    def size(self) -> int:
        """States per strip."""
        return len(self.gains)

    @property
    def direct(self) -> float:
        """``1 − Σ A_k``: the lift fraction at ``s = 0⁺``."""
        return 1.0 - float(sum(self.gains))

    def state_matrices(self):
        """``(A, B, C, D)`` in travelled distance ``s``: ``dx/ds = A x + B w``, ``w_eff = C x + D w``."""
        beta = np.asarray(self.rates, float)
        return (-np.diag(beta), (beta * np.asarray(self.gains, float))[:, None],
                np.ones((1, self.size)), np.array([[self.direct]]))

    def equilibrium(self, w34):
        """States of steady motion, ``x_k = A_k w₃/₄``: (n_strips, size) for ``w34`` (n_strips,)."""
        return w34[:, None] * jnp.asarray(self.gains)[None, :]

    def rates_of(self, speed, semichord, w34, x):
        """``ẋ`` (n_strips, size) for strips of ``speed`` (m/s), ``semichord`` (m) and downwash
        ``w34`` (m/s), each (n_strips,), states ``x`` (n_strips, size); no division by ``U``."""
        beta, gain = jnp.asarray(self.rates)[None, :], jnp.asarray(self.gains)[None, :]
        return (speed / semichord)[:, None] * beta * (gain * w34[:, None] - x)

    def deficit(self, w34, x):
        """``δ = w_eff − w₃/₄ = Σ x_k − Σ A_k w₃/₄`` (m/s), (n_strips,)."""
        return jnp.sum(x, axis=-1) - float(sum(self.gains)) * w34


def three_quarter_downwash(wing, u_n, omega_y):
    """``w₃/₄ = −U_n − Ω_y c (0.75 − x̂₀)`` per strip (m/s; ``α̇ = −Ω_y``)."""
    return -u_n - omega_y * wing.chord * (0.75 - wing.pitch_axis)


def pitch_moment_correction(wing, rho, speed, omega_y, domega_y):
    """``ΔM_y`` per strip (N·m, about the pitch axis, ``y_g``): Theodorsen's moment less the
    added-mass force's (module docstring), ``−ΔM`` since a nose-up moment is ``−M_y``."""
    b = 0.5 * wing.chord
    return -jnp.pi * rho * b**3 * (0.5 * speed * omega_y + 0.125 * b * domega_y) * wing.width


def pitch_inertia_correction(wing, rho):
    """Apparent inertia (kg·m²) of the pitch coordinate from ``ΔM``: ``π ρ Σ b⁴ Δr / 8``."""
    b = 0.5 * wing.chord
    return 0.125 * jnp.pi * rho * jnp.sum(b**4 * wing.width)


# --- validation: the model's own step and frequency responses, and the exact functions ---

def indicial_lift(model: Wagner, s, *, steps_per_unit: int = 20):
    """Circulatory lift fraction ``w_eff / w`` after an impulsive start, at travelled distances
    ``s`` (semichords, ≥ 0; ``0`` means ``0⁺``): the model's state equations
    (:meth:`Wagner.rates_of`, ``U = b = 1``, ``w = 1``) integrated from rest by diffrax."""
    s = np.asarray(s, float)
    if s.ndim != 1 or np.any(s < 0) or not np.all(np.isfinite(s)):
        raise ValueError(f"indicial_lift: s must be a 1-D array of finite distances ≥ 0 "
                         f"(semichords), got {s}")
    order = np.argsort(s)
    end = float(s.max()) if s.size else 0.0
    one = jnp.ones(1)
    term = diffrax.ODETerm(lambda t, x, args: model.rates_of(one, one, one, x))
    n = max(int(np.ceil(end * steps_per_unit)), 1)
    sol = diffrax.diffeqsolve(term, diffrax.Tsit5(), 0.0, max(end, 1e-12), max(end, 1e-12) / n,
                              jnp.zeros((1, model.size)), saveat=diffrax.SaveAt(ts=jnp.asarray(s[order])),
                              stepsize_controller=diffrax.ConstantStepSize(), max_steps=n + 1)
    out = model.direct + jnp.sum(sol.ys[:, 0, :], axis=-1)
    return out[np.argsort(order)]


def frequency_response(model: Wagner, k):
    """Lift deficiency ``C(k) = D + C (ik − A)⁻¹ B`` from the state matrices, reduced
    frequencies ``k = ω b / U`` (> 0); complex array like ``k``."""
    k = np.asarray(k, float)
    if np.any(k < 0) or not np.all(np.isfinite(k)):
        raise ValueError(f"frequency_response: k must be finite and ≥ 0, got {k}")
    a, b, c, d = model.state_matrices()
    eye = np.eye(model.size)
    one = lambda kk: (d + c @ np.linalg.solve(1j * kk * eye - a, b))[0, 0]
    return np.vectorize(one, otypes=[complex])(k)


def theodorsen_exact(k):
    """Theodorsen's ``C(k) = H₁⁽²⁾(k) / (H₁⁽²⁾(k) + i H₀⁽²⁾(k))`` (SciPy Hankel functions), ``k > 0``."""
    from scipy.special import hankel2

    k = np.asarray(k, float)
    if np.any(k <= 0):
        raise ValueError(f"theodorsen_exact: k must be > 0, got {k}")
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def wagner_exact(s):
    """Wagner's function by the inverse Fourier transform of Theodorsen's function:
    ``φ(s) = 1 + (2/π) ∫₀^∞ G(k)/k cos(ks) dk`` (``G = Im C``; Bisplinghoff, Ashley &
    Halfman, *Aeroelasticity*, §5-6), by QUADPACK's Fourier integral (``quad``, weight
    ``cos``); ``φ(0⁺) = ½``."""
    from scipy.integrate import quad

    def one(si):
        if si == 0.0:
            return 0.5
        g = lambda k: np.imag(theodorsen_exact(k)) / k
        # G/k has a log singularity at 0: on (0, a], a = min(1, 1/s) (less than a sixth of a
        # period of the cosine), integrate in t = ln k down to k = e⁻⁶⁰; beyond a by
        # QUADPACK's Fourier-weighted rule
        a = min(1.0, 1.0 / si)
        head, _ = quad(lambda t: g(np.exp(t)) * np.cos(np.exp(t) * si) * np.exp(t), -60.0,
                       np.log(a), limit=400)
        tail, _ = quad(g, a, np.inf, weight="cos", wvar=si, limlst=200)
        return 1.0 + 2.0 / np.pi * (head + tail)

    s = np.asarray(s, float)
    if np.any(s < 0):
        raise ValueError(f"wagner_exact: s must be ≥ 0, got {s}")
    return np.vectorize(one, otypes=[float])(s)



def resolve(unsteady) -> Wagner | None:
    """A preset's ``unsteady`` argument: ``False``/``None`` → ``None``, ``True`` → :class:`Wagner`,
    a model → itself."""
    if unsteady is None or unsteady is False:
        return None
    if unsteady is True:
        return Wagner()
    if isinstance(unsteady, Wagner):
        return unsteady
    raise ValueError(f"unsteady must be True, False or a Wagner model, got {unsteady!r}")


def with_unsteady(vehicle, unsteady=True):
    """``vehicle`` with every surface's aero model given the unsteady strip model
    (:func:`resolve`; ``False`` makes every surface quasi-steady again)."""
    model = resolve(unsteady)
    surfaces = tuple(eqx.tree_at(lambda s: s.aero.unsteady, s, model, is_leaf=lambda x: x is None)
                     for s in vehicle.surfaces)
    return eqx.tree_at(lambda v: v.surfaces, vehicle, surfaces).check()
