"""Wing planforms cut into spanwise strips.

A :class:`Wing` is a set of strips ``(r_i, c_i, Δr_i)``: span position of the
strip's pitch-axis point measured from the hinge along ``y_g`` (m), chord (m)
and width (m).  The pitch axis lies at ``pitch_axis`` (fraction of the chord
from the leading edge) on every strip.  Planform integrals are sums over strips,
``Σ r^j c^k Δr``; they are leaves of the pytree, so geometry is differentiable.

Planform builders (NumPy, run once when a preset is built; :func:`beta_planform`
is also pure ``jax.numpy`` in its length, area and radii, so a preset built from
traced parameters gets traced strips — the checks then run only on concrete values):

* :func:`rectangular` — constant chord;
* :func:`elliptic` — ``c(r̂) ∝ sqrt(1 - r̂²)`` (root chord largest);
* :func:`beta_planform` — Ellington's β-distribution ``c(r̂) ∝ r̂^(p-1)(1-r̂)^(q-1)``
  fitted to span, area and ``r̂₂``.  Its strips are Gauss–Jacobi nodes, so area
  and the first three area moments are *exact* with two or more strips.

Strip rules for the others: ``"midpoint"`` (equal widths) or ``"gauss"``
(Gauss–Legendre nodes, widths = weights).  ``r̂`` is measured over the wing
length from ``root_offset`` to ``root_offset + length``.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.scipy import special as jspecial
from scipy import special as scipy_special


class Wing(eqx.Module):
    """A planform cut into strips.  Lengths in m."""

    r: jnp.ndarray  # (n,) strip span position from the hinge, m
    chord: jnp.ndarray  # (n,) chord, m
    width: jnp.ndarray  # (n,) strip width Δr, m
    pitch_axis: float = 0.25  # pitch-axis position, fraction of chord from the leading edge

    @property
    def n_strips(self) -> int:
        return int(self.r.shape[0])

    def moment(self, j: int, k: int):
        """Planform moment ``Σ r^j c^k Δr`` (m^(j+k+1))."""
        return jnp.sum(self.r**j * self.chord**k * self.width)

    @property
    def area(self):
        return self.moment(0, 1)

    @property
    def tip_radius(self):
        return self.r[-1] + 0.5 * self.width[-1]

    def check(self, name: str = "wing") -> None:
        """Raise ``ValueError`` for non-physical concrete geometry."""
        for field in ("r", "chord", "width"):
            value = np.asarray(getattr(self, field))
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name}.{field} must be finite, got {value}")
        if np.any(np.asarray(self.chord) <= 0) or np.any(np.asarray(self.width) <= 0):
            raise ValueError(f"{name}: chords and strip widths must be positive")
        if not 0.0 <= float(self.pitch_axis) <= 1.0:
            raise ValueError(
                f"{name}.pitch_axis must lie on the chord (0..1 from the leading edge), "
                f"got {self.pitch_axis}"
            )


def concrete(*xs) -> bool:
    """Whether every argument is a concrete value (not a JAX tracer): checks run on those."""
    return not any(isinstance(x, jax.core.Tracer) for x in jax.tree_util.tree_leaves(xs))


def _check_span_area(length: float, area: float, root_offset: float) -> None:
    if not concrete(length, area, root_offset):
        return
    if not (np.isfinite(length) and length > 0):
        raise ValueError(f"wing length must be positive and finite, got {length!r} m")
    if not (np.isfinite(area) and area > 0):
        raise ValueError(f"wing area must be positive and finite, got {area!r} m^2")
    if not (np.isfinite(root_offset) and root_offset >= 0):
        raise ValueError(f"wing root_offset must be ≥ 0, got {root_offset!r} m")


def _strip_rule(n: int, rule: str):
    """Nodes and weights on r̂ ∈ [0, 1]."""
    if n < 1:
        raise ValueError(f"n_strips must be ≥ 1, got {n}")
    if rule == "midpoint":
        return (np.arange(n) + 0.5) / n, np.full(n, 1.0 / n)
    if rule == "gauss":
        x, w = np.polynomial.legendre.leggauss(n)
        return 0.5 * (x + 1.0), 0.5 * w
    raise ValueError(f"unknown strip rule {rule!r}; use 'midpoint' or 'gauss'")


def _from_shape(shape, length, area, root_offset, n, rule, pitch_axis) -> Wing:
    _check_span_area(length, area, root_offset)
    rhat, w = _strip_rule(n, rule)
    # normalise the shape so that the continuous planform has the given area
    xq, wq = np.polynomial.legendre.leggauss(200)
    norm = np.sum(0.5 * wq * shape(0.5 * (xq + 1.0)))
    chord = shape(rhat) / norm * area / length
    return Wing(
        r=jnp.asarray(root_offset + rhat * length),
        chord=jnp.asarray(chord),
        width=jnp.asarray(w * length),
        pitch_axis=pitch_axis,
    )


def rectangular(length, area, *, root_offset=0.0, n_strips=20, rule="gauss", pitch_axis=0.25):
    """Constant-chord wing of the given length (m) and area (m²)."""
    return _from_shape(np.ones_like, length, area, root_offset, n_strips, rule, pitch_axis)


def elliptic(length, area, *, root_offset=0.0, n_strips=20, rule="gauss", pitch_axis=0.25):
    """Quarter-ellipse chord ``c ∝ sqrt(1 - r̂²)`` (largest at the root)."""
    return _from_shape(
        lambda x: np.sqrt(1.0 - x**2), length, area, root_offset, n_strips, rule, pitch_axis
    )


def _ellington_r1(r2_hat):
    return (r2_hat / 0.929) ** (1.0 / 0.732)


def check_beta(r2_hat, r1_hat=None) -> None:
    """``ValueError`` naming the first ``(r̂₁, r̂₂)`` (scalars or design columns) that no β
    planform has (NumPy; see :func:`beta_parameters`)."""
    r2 = np.asarray(r2_hat, dtype=float)
    bad = ~((r2 > 0) & (r2 < 1))
    if np.any(bad):
        raise ValueError(f"r̂2 (second-moment radius / length) must lie in (0, 1), got "
                         f"{float(r2.reshape(-1)[np.flatnonzero(bad.reshape(-1))[0]])!r}")
    r1 = _ellington_r1(r2) if r1_hat is None else np.asarray(r1_hat, dtype=float)
    r1, r2 = np.broadcast_arrays(r1, r2)
    var = r2**2 - r1**2
    ok = (r1 > 0) & (r1 < 1) & (var > 0) & (r1 * (1 - r1) > var)
    if not np.all(ok):
        k = np.flatnonzero(~ok.reshape(-1))[0]
        raise ValueError(
            f"no β planform has r̂1={float(r1.reshape(-1)[k]):.4g}, "
            f"r̂2={float(r2.reshape(-1)[k]):.4g} (need r̂1 < r̂2 and r̂2² < r̂1)"
        )


def beta_parameters(r2_hat, r1_hat=None):
    """β-distribution exponents ``(p, q)`` from the non-dimensional radii (traceable).

    Without ``r1_hat`` it comes from Ellington's empirical relation
    ``r̂₂ = 0.929 r̂₁^0.732``.  Moments: ``r̂₁ = p/(p+q)``,
    ``r̂₂² = p(p+1)/((p+q)(p+q+1))``.
    """
    if concrete(r1_hat, r2_hat):
        check_beta(r2_hat, r1_hat)
    if r1_hat is None:
        r1_hat = _ellington_r1(r2_hat)
    var = r2_hat**2 - r1_hat**2
    s = r1_hat * (1.0 - r1_hat) / var - 1.0
    return r1_hat * s, (1.0 - r1_hat) * s


def _numerics(*xs):
    """``(numpy, special)`` for concrete arguments (a preset builds in milliseconds, with
    no small compilations), ``(jax.numpy, jax.scipy.special)`` under a trace."""
    return (np, scipy_special) if concrete(*xs) else (jnp, jspecial)


def gauss_jacobi(n: int, a, b):
    """Nodes (ascending) and weights of ``n``-point Gauss–Jacobi quadrature for the weight
    ``(1 − x)^a (1 + x)^b`` on ``[-1, 1]``, by the Golub–Welsch eigenproblem (traceable in
    ``a`` and ``b``; the weights are normalised to sum to 1)."""
    xp, _ = _numerics(a, b)
    k = xp.arange(n, dtype=float)
    s = 2.0 * k + a + b
    first = (b - a) / (a + b + 2.0)
    diag = xp.where(k == 0, first, (b * b - a * a) / xp.where(k == 0, 1.0, s * (s + 2.0)))
    m = xp.arange(1, n, dtype=float)
    t = 2.0 * m + a + b
    off = xp.sqrt(4.0 * m * (m + a) * (m + b) * (m + a + b) / (t * t * (t + 1.0) * (t - 1.0)))
    J = xp.diag(diag) + xp.diag(off, 1) + xp.diag(off, -1)
    x, v = xp.linalg.eigh(J)
    w = v[0] ** 2
    return x, w / xp.sum(w)


def beta_planform(
    length, area, r2_hat, *, r1_hat=None, root_offset=0.0, n_strips=20, pitch_axis=0.25
) -> Wing:
    """β-distribution planform fitted exactly to length, area and ``r̂₂`` (traceable).

    Strips sit at Gauss–Jacobi nodes for the weight ``r̂^(p-1)(1-r̂)^(q-1)``; the
    strip "area" ``c_i Δr_i`` is the quadrature weight, so ``Σ c Δr`` and
    ``Σ r̂^k c Δr`` for ``k ≤ 2n-1`` equal the continuous planform's integrals.
    """
    _check_span_area(length, area, root_offset)
    if n_strips < 1:
        raise ValueError(f"n_strips must be ≥ 1, got {n_strips}")
    p, q = beta_parameters(r2_hat, r1_hat)
    xp, special = _numerics(p, q, length, area, root_offset)
    x, w = gauss_jacobi(n_strips, q - 1.0, p - 1.0)  # weight (1-x)^(q-1) (1+x)^(p-1)
    rhat = 0.5 * (x + 1.0)
    log_beta = special.gammaln(p) + special.gammaln(q) - special.gammaln(p + q)
    chord_hat = xp.exp((p - 1.0) * xp.log(rhat) + (q - 1.0) * xp.log1p(-rhat) - log_beta)
    chord = chord_hat * area / length  # mean chord = area / length
    width = w * area / chord
    return Wing(
        r=jnp.asarray(root_offset + rhat * length, dtype=float),
        chord=jnp.asarray(chord, dtype=float),
        width=jnp.asarray(width, dtype=float),
        pitch_axis=pitch_axis,
    )
