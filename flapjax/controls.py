"""Control spaces: named, flat control vectors and their map onto wing parameters.

A :class:`ControlSpace` names each entry of the control vector ``u`` (SI
values), gives its nominal value, the published sweep range, a hard physical
limit and a display unit, and maps ``u`` affinely onto the per-wing parameter
vectors of the vehicle's kinematics family::

    p_left  = A_left  @ u + b_left
    p_right = A_right @ u + b_right

Symmetric / antisymmetric groupings are one such map: a symmetric input X
and its antisymmetric partner ΔX = X_right − X_left give
``X_left = X − ΔX/2`` and ``X_right = X + ΔX/2``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from flapjax.arrays import host
from flapjax.text import index_of

_DISPLAY = {"rad": ("deg", 180.0 / np.pi), "rad/s": ("deg/s", 180.0 / np.pi)}


def display_unit(unit: str) -> tuple[str, float]:
    """Human unit and factor SI → human for an SI unit name."""
    return _DISPLAY.get(unit, (unit, 1.0))


class ControlSpace(eqx.Module):
    names: tuple[str, ...] = eqx.field(static=True)
    units: tuple[str, ...] = eqx.field(static=True)  # SI unit of each input
    nominal: jnp.ndarray  # (n,) SI
    ranges: jnp.ndarray  # (n, 2) published sweep range, SI
    limits: jnp.ndarray  # (n, 2) hard physical limits (open interval), SI
    A_left: jnp.ndarray  # (n_params, n)
    b_left: jnp.ndarray  # (n_params,)
    A_right: jnp.ndarray
    b_right: jnp.ndarray
    # kinematic parameters that some input moves (rows of A with a non-zero entry)
    active: tuple[int, ...] = eqx.field(static=True, default=None)

    def __post_init__(self):
        if self.active is None:
            a = np.abs(np.asarray(self.A_left)) + np.abs(np.asarray(self.A_right))
            object.__setattr__(self, "active", tuple(int(i) for i in np.flatnonzero(a.sum(1))))

    @property
    def size(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return index_of(self.names, name, "input", "valid inputs")

    def wing_params(self, u):
        """Per-wing kinematic parameters ``(p_left, p_right)`` for controls ``u``."""
        return self.A_left @ u + self.b_left, self.A_right @ u + self.b_right

    def scale(self):
        """A typical magnitude per input (half its sweep range), for scaling."""
        r = np.asarray(self.ranges)
        return np.maximum(0.5 * (r[:, 1] - r[:, 0]), 1e-12)

    def with_nominal(self, **values) -> ControlSpace:
        """A copy with some nominal values replaced (SI)."""
        nominal = np.array(self.nominal)
        for name, value in values.items():
            nominal[self.index(name)] = value
        return eqx.tree_at(lambda c: c.nominal, self, jnp.asarray(nominal))

    def check(self, u) -> np.ndarray:
        """Validate a concrete control vector; return it as a float64 array.

        Raises ``ValueError`` naming the input and value for a wrong length, a
        non-finite entry, or a value outside the input's physical limits.
        """
        return check_controls(self, u)


def check_controls(space: ControlSpace, u, name: str | None = None) -> np.ndarray:
    """:meth:`ControlSpace.check` for one vector ``(n,)`` or a grid ``(m, n)``.

    The error names the input, its value and, for a grid, the first bad row;
    ``name`` (the caller's argument name, e.g. ``"us"``) is added to it.
    """
    arg = "" if name is None else f" {name}"
    try:
        u = np.asarray(u, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"controls{arg} must be an array of numbers (SI), got {u!r}") from None
    n = len(space.names)
    if u.ndim not in (1, 2) or u.shape[-1] != n:
        want = f"({n},)" if u.ndim < 2 else f"(m, {n})"
        what = "control vector" if u.ndim < 2 else "control grid"
        raise ValueError(f"{what}{arg} must have shape {want}, got {u.shape}")
    lim = host(space.limits)
    ok = np.isfinite(u) & (lim[:, 0] < u) & (u < lim[:, 1])
    if ok.all():
        return u
    row = 0 if u.ndim == 1 else int(np.flatnonzero(~ok.all(axis=1))[0])
    values = u if u.ndim == 1 else u[row]
    where = "" if u.ndim == 1 else f"row {row} of the control grid{arg}: "
    i = int(np.flatnonzero(~ok.reshape(-1, n)[row])[0])
    name, value = space.names[i], values[i]
    if not np.isfinite(value):
        raise ValueError(f"{where}input {name} must be finite, got {value}")
    unit, k = display_unit(space.units[i])
    raise ValueError(
        f"{where}input {name} = {value * k:.6g} {unit} is outside what the model can "
        f"represent ({lim[i, 0] * k:.6g} < {name} < {lim[i, 1] * k:.6g} {unit})"
    )


def symmetric_antisymmetric(
    param_names: tuple[str, ...],
    inputs: dict[str, dict],
    fixed: dict[str, float],
) -> ControlSpace:
    """Build a control space of symmetric inputs and antisymmetric partners.

    ``inputs`` maps each input name to ``dict(param=..., kind="sym"|"anti",
    unit=..., nominal=..., range=(lo, hi), limits=(lo, hi))`` (SI).  ``fixed``
    sets the remaining kinematic parameters, the same on both wings.
    """
    n_p, names = len(param_names), tuple(inputs)
    a_l, a_r = np.zeros((n_p, len(names))), np.zeros((n_p, len(names)))
    b = np.zeros(n_p)
    for j, name in enumerate(names):
        spec = inputs[name]
        i = param_names.index(spec["param"])
        if spec["kind"] == "sym":
            a_l[i, j] = a_r[i, j] = 1.0
        elif spec["kind"] == "anti":
            a_l[i, j], a_r[i, j] = -0.5, 0.5
        else:
            raise ValueError(f"input {name}: kind must be 'sym' or 'anti', got {spec['kind']!r}")
    for pname, value in fixed.items():
        b[param_names.index(pname)] = value
    return ControlSpace(
        names=names,
        units=tuple(inputs[n]["unit"] for n in names),
        nominal=jnp.asarray([inputs[n]["nominal"] for n in names], dtype=float),
        ranges=jnp.asarray([inputs[n]["range"] for n in names], dtype=float),
        limits=jnp.asarray([inputs[n]["limits"] for n in names], dtype=float),
        A_left=jnp.asarray(a_l),
        b_left=jnp.asarray(b),
        A_right=jnp.asarray(a_r),
        b_right=jnp.asarray(b),
    )
